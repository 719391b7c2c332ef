#pragma once
// dtmr-check: the independent certificate checker. Trusted base: this file, checker.cpp,
// check_main.cpp, sha256.hpp/.cpp, GMP (exact rationals) and nlohmann-json (a JSON tokenizer, not
// geometry). It uses nothing else of dtmr. What a valid certificate proves: proofs/SOUNDNESS.md.
#include <map>
#include <string>
#include <vector>

#include <gmpxx.h>

namespace dtmr::proofs {

enum class CheckStatus { kValid, kInvalid, kUnreadable };

// What a certificate states (filled in as far as it could be read).
struct Statement {
  std::string scenario, controller, failure, verdict, state;  // state: [x, y, theta] as written
  long step = -1;
  std::string ToString() const {  // "safe: c0 under f2 at step 40 of paper_sim"
    return verdict + ": " + controller + " under " + failure + " at step " + std::to_string(step) +
           " of " + scenario;
  }
};

struct CheckResult {
  CheckStatus status = CheckStatus::kUnreadable;
  std::string reason;  // first reason for kInvalid / kUnreadable
  Statement statement;
};

using Q = mpq_class;
struct QPoint {
  Q x, y;
  friend QPoint operator+(const QPoint& a, const QPoint& b) { return {a.x + b.x, a.y + b.y}; }
  friend QPoint operator-(const QPoint& a, const QPoint& b) { return {a.x - b.x, a.y - b.y}; }
  friend QPoint operator*(const Q& s, const QPoint& a) { return {s * a.x, s * a.y}; }
  friend bool operator==(const QPoint& a, const QPoint& b) { return a.x == b.x && a.y == b.y; }
  Q Dot(const QPoint& o) const { return x * o.x + y * o.y; }
  QPoint Perp() const { return {-y, x}; }  // turned by +90 degrees
  // (b - this) x (c - this): > 0 iff c is strictly left of the directed line this -> b.
  Q Turn(const QPoint& b, const QPoint& c) const { return (b - *this).Perp().Dot(c - *this); }
  // On the closed segment ab, given that this, a and b are collinear.
  bool Between(const QPoint& a, const QPoint& b) const { return (a - *this).Dot(b - *this) <= 0; }
};
using QPolygon = std::vector<QPoint>;

// The trusted inputs (trusted.json, written by `dtmr trusted` and reviewed by a person).
struct TrustedInputs {
  std::string scenario, scenario_digest, bounds_digest;
  std::map<std::string, Q> robot;  // radius, v_max, omega_max
  Q dt;
  std::vector<QPolygon> map;  // the workspace, then the obstacles: simple, counter-clockwise
  // Per failure: traction, steering, speed_loss, yaw_drift, wind_x, wind_y.
  std::map<std::string, std::map<std::string, Q>> failures;
  std::map<std::string, std::string> controllers;  // name -> the failure model it plans with
};

// The trusted deviation bounds (bounds.json). `plan_chord`: sigma_a/sigma_b are the half-widths
// along/across the plan's chords, else along x/y. A null sigma is kept as "unbounded".
struct TrustedBounds {
  bool plan_chord = false;
  std::string digest;  // SHA-256 of the file's bytes
  struct Pair {
    std::vector<Q> sigma_a, sigma_b;
    bool bounded = true;
  };
  std::map<std::pair<std::string, std::string>, Pair> pairs;
};

// Parsers of the trusted files. On malformed input they return false with `error` set.
bool ParseTrustedInputs(const std::string& text, TrustedInputs* out, std::string* error);
bool ParseTrustedBounds(const std::string& text, TrustedBounds* out, std::string* error);

// Checks one certificate. `trusted` and `bounds` may be null (then the certificate proves its
// own statement about the map, plan and sigmas it contains).
CheckResult CheckCertificate(const std::string& text, const TrustedInputs* trusted,
                             const TrustedBounds* bounds);

// The command line shared by dtmr-check and `dtmr check`:
//   [--trusted FILE --bounds FILE] [--run CERT_DIR] [--] [CERTIFICATE...]
// Exit 0 all valid, 1 any invalid, 2 any unreadable or a usage error. `trusted_text` (may be
// empty) supplies trusted inputs already converted by the caller (then --trusted is an error).
int CheckMain(const std::vector<std::string>& args, const std::string& trusted_text = "",
              const std::string& trusted_name = "");

}  // namespace dtmr::proofs
