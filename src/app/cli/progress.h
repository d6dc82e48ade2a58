#pragma once
// A progress bar on stderr for runs that take more than a second: the stage and its fraction.
// Nothing is drawn before one second has passed, nothing at all when stderr is not a terminal
// (logs and tests stay clean) or under --quiet, and the bar is erased when done.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace mvemcal {

class Progress {
 public:
  // quiet (--quiet): nothing is drawn.
  explicit Progress(std::string label, bool quiet = false)
      : label_(std::move(label)),
        start_(std::chrono::steady_clock::now()),
        enabled_(!quiet && isatty(fileno(stderr)) != 0) {}
  ~Progress() { Done(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // fraction in [0, 1]; `what` is the current step.
  void Update(double fraction, const std::string& what = "") {
    if (!enabled_) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed < 1.0) return;
    const int width = 30;
    const int filled = static_cast<int>(fraction * width + 0.5);
    std::string bar(static_cast<size_t>(std::max(0, std::min(width, filled))), '#');
    bar.resize(width, ' ');
    std::fprintf(stderr, "\r%s [%s] %3.0f%% %.1f s %s\033[K", label_.c_str(), bar.c_str(),
                 100.0 * fraction, elapsed, what.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }
  void Done() {
    if (drawn_) {
      std::fprintf(stderr, "\r\033[K");
      std::fflush(stderr);
      drawn_ = false;
    }
  }

 private:
  std::string label_;
  std::chrono::steady_clock::time_point start_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace mvemcal
