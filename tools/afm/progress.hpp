// Progress of long work on stderr, with an ETA (issue 21): shown only when stderr is a
// terminal, not with -q, and only once the work has run for a second (the environment
// variable AFM_PROGRESS_DELAY_S sets another delay, 0 for at once); redrawn at most ten
// times a second on one line, which finish() clears.
#pragma once

#include <chrono>
#include <string>

namespace afm::cli {

class ProgressLine {
 public:
  /// `label`: what runs ("afm dem pulloff"). `enabled`: false for -q.
  ProgressLine(std::string label, bool enabled);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  /// `fraction` of the work done (0..1); `detail` is printed after the bar ("3/10 files").
  void update(double fraction, const std::string& detail = {});
  /// Clears the line (also done by the destructor).
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  bool enabled_;
  bool shown_ = false;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_{};
  double delay_s_ = 1.0;
};

/// "12 s", "3 min 05 s", "1 h 02 min": a duration as a person reads it.
std::string human_duration(double seconds);

}  // namespace afm::cli
