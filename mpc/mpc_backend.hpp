#pragma once
// The MPC back ends, by name (scenario files: `backend: sqp | ipopt`). Parsed in one place.
#include <optional>
#include <string_view>

namespace dtmr::mpc {

enum class MpcBackend { kSqp, kIpopt };

inline const char* ToString(MpcBackend backend) {
  return backend == MpcBackend::kSqp ? "sqp" : "ipopt";
}

inline std::optional<MpcBackend> ParseMpcBackend(std::string_view name) {
  for (MpcBackend b : {MpcBackend::kSqp, MpcBackend::kIpopt}) {
    if (name == ToString(b)) return b;
  }
  return std::nullopt;
}

}  // namespace dtmr::mpc
