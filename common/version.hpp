#pragma once
// dtmr's version (the CMake project version), for --version and for the files dtmr writes.
namespace dtmr {

const char* Version();

}  // namespace dtmr
