#pragma once
// A one-line progress display on stderr for anything that takes more than a second. It redraws
// at most every 0.2 s and only once the task has run for 1 s.
#include <chrono>
#include <cstdio>
#include <string>

namespace dtmr::cli {

class Progress {
 public:
  explicit Progress(std::string label) : label_(std::move(label)), start_(Clock::now()) {}
  ~Progress() { Done(); }

  void Update(double done, double total, const std::string& detail = "") {
    const auto now = Clock::now();
    if (now - start_ < std::chrono::seconds(1) || now - last_ < std::chrono::milliseconds(200)) {
      return;
    }
    last_ = now;
    shown_ = true;
    std::fprintf(stderr, "\r[%s] %5.1f%% %s   ", label_.c_str(),
                 total > 0 ? 100.0 * done / total : 0.0, detail.c_str());
    std::fflush(stderr);
  }
  void Done() {
    if (shown_)
      std::fprintf(stderr, "\r[%s] done in %.1f s%30s\n", label_.c_str(),
                   std::chrono::duration<double>(Clock::now() - start_).count(), "");
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  Clock::time_point start_, last_{};
  bool shown_ = false;
};

}  // namespace dtmr::cli
