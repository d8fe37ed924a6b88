#include "progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>
#include <unistd.h>

namespace afm::cli {

namespace {

// AFM_PROGRESS_DELAY_S: seconds of work before the line shows (default 1; 0 shows it
// from the start, e.g. for a test of a short run).
double delay_s() {
  const char* v = std::getenv("AFM_PROGRESS_DELAY_S");
  if (v == nullptr || *v == '\0') return 1.0;
  char* end = nullptr;
  const double d = std::strtod(v, &end);
  return (end != nullptr && *end == '\0' && std::isfinite(d) && d >= 0.0) ? d : 1.0;
}

}  // namespace

ProgressLine::ProgressLine(std::string label, bool enabled)
    : label_(std::move(label)), enabled_(enabled && isatty(STDERR_FILENO) != 0), delay_s_(delay_s()) {}

ProgressLine::~ProgressLine() { finish(); }

std::string human_duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  if (s < 60) return fmt::format("{} s", s);
  if (s < 3600) return fmt::format("{} min {:02} s", s / 60, s % 60);
  return fmt::format("{} h {:02} min", s / 3600, (s % 3600) / 60);
}

void ProgressLine::update(double fraction, const std::string& detail) {
  if (!enabled_) return;
  const auto now = Clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < delay_s_ || now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const double f = std::clamp(fraction, 0.0, 1.0);
  constexpr int kWidth = 24;
  const int fill = static_cast<int>(std::floor(f * kWidth));
  // ETA from the mean rate so far: elapsed (1 - f) / f.
  const std::string eta = f > 0.0 ? "ETA " + human_duration(elapsed * (1.0 - f) / f) : "ETA -";
  std::string line = fmt::format("{} [{}{}] {:3.0f} %, {}", label_, std::string(fill, '#'),
                                 std::string(kWidth - fill, ' '), 100.0 * f, eta);
  if (!detail.empty()) line += ", " + detail;
  std::cerr << "\r" << line << "\033[K" << std::flush;
  shown_ = true;
}

void ProgressLine::finish() {
  if (shown_) std::cerr << "\r\033[K" << std::flush;
  shown_ = false;
}

}  // namespace afm::cli
