#include "common/version.hpp"

namespace dtmr {

const char* Version() {
  return DTMR_VERSION;
}

}  // namespace dtmr
