#pragma once
// A progress display on stderr for anything that takes more than a second. On a terminal it
// redraws one line (with \r) at most every 0.2 s; otherwise (a CI log, a file) it prints a plain
// line every 5 s, so that a log holds lines, not one line of kilobytes. `--quiet` silences it.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace dtmr::cli {

class Progress {
 public:
  explicit Progress(std::string label)
      : label_(std::move(label)), start_(Clock::now()), terminal_(::isatty(STDERR_FILENO) == 1) {}
  ~Progress() { Done(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Set once by main from --quiet: no progress output at all.
  static void SetQuiet(bool quiet) { quiet_ = quiet; }
  static bool quiet() { return quiet_; }

  void Update(double done, double total, const std::string& detail = "") {
    if (quiet_) return;
    const auto now = Clock::now();
    const auto interval =
        terminal_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
    if (now - start_ < std::chrono::seconds(1) || now - last_ < interval) return;
    last_ = now;
    shown_ = true;
    const double percent = total > 0 ? 100.0 * done / total : 0.0;
    if (terminal_) {
      std::fprintf(stderr, "\r[%s] %5.1f%% %s   ", label_.c_str(), percent, detail.c_str());
    } else {
      std::fprintf(stderr, "[%s] %5.1f%% %s\n", label_.c_str(), percent, detail.c_str());
    }
    std::fflush(stderr);
  }
  void Done() {
    if (shown_) {
      const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
      if (terminal_) {
        std::fprintf(stderr, "\r[%s] done in %.1f s%30s\n", label_.c_str(), seconds, "");
      } else {
        std::fprintf(stderr, "[%s] done in %.1f s\n", label_.c_str(), seconds);
      }
    }
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  static inline bool quiet_ = false;
  std::string label_;
  Clock::time_point start_, last_{};
  bool terminal_;
  bool shown_ = false;
};

}  // namespace dtmr::cli
