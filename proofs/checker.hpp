#pragma once
// dtmr-check: the independent certificate checker. Trusted base: this file, checker.cpp,
// check_main.cpp, GMP (exact rationals) and nlohmann-json (a JSON parser, not geometry). It uses
// nothing else of dtmr. What a valid certificate proves: proofs/SOUNDNESS.md.
#include <map>
#include <string>
#include <vector>

#include <gmpxx.h>

namespace dtmr::proofs {

enum class CheckStatus { kValid, kInvalid, kUnreadable };

struct CheckResult {
  CheckStatus status = CheckStatus::kUnreadable;
  std::string reason;   // first reason for kInvalid / kUnreadable; the statement for kValid
  std::string verdict;  // "safe" | "unsafe" when readable
};

using Q = mpq_class;
struct QPoint {
  Q x, y;
};

// The trusted inputs (trusted_inputs.json, or a scenario converted by `dtmr check`).
struct TrustedInputs {
  Q robot_radius, v_max, omega_max, dt;
  std::vector<QPoint> workspace;
  std::vector<std::vector<QPoint>> obstacles;
  struct Failure {
    Q traction, steering, speed_loss, yaw_drift;
  };
  std::map<std::string, Failure> failures;
};

// The trusted deviation bounds (bounds.json); a null sigma is kept as "unbounded".
struct TrustedBounds {
  struct Pair {
    std::vector<Q> sigma_x, sigma_y;
    bool bounded = true;
  };
  std::map<std::pair<std::string, std::string>, Pair> pairs;
};

// Parsers of the trusted files. On malformed input they return false with `error` set.
bool ParseTrustedInputs(const std::string& text, TrustedInputs* out, std::string* error);
bool ParseTrustedBounds(const std::string& text, TrustedBounds* out, std::string* error);

// Checks one certificate. `trusted` and `bounds` may be null (then the certificate proves its
// own statement about the map and sigmas it contains).
CheckResult CheckCertificate(const std::string& text, const TrustedInputs* trusted,
                             const TrustedBounds* bounds);

// The command line shared by dtmr-check and `dtmr check`:
//   [--trusted FILE] [--bounds FILE] CERTIFICATE...
// Exit 0 all valid, 1 any invalid (first reason per file on stderr), 2 any unreadable or usage.
// `trusted_text` (may be empty) supplies trusted inputs already converted by the caller.
int CheckMain(const std::vector<std::string>& args, const std::string& trusted_text = "",
              const std::string& trusted_name = "");

}  // namespace dtmr::proofs
