#include "progress.hpp"

#include <unistd.h>

#include <cstdarg>
#include <cstdio>

namespace bvhtok::cli {

ProgressLine::ProgressLine(std::string label, int total, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

void ProgressLine::step() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++done_;
  const auto now = std::chrono::steady_clock::now();
  if (tty_ && (now - last_draw_ > std::chrono::milliseconds(100) || done_ == total_)) {
    last_draw_ = now;
    draw(false);
  }
}

void ProgressLine::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  draw(true);
}

void ProgressLine::draw(bool final_line) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int percent = total_ > 0 ? static_cast<int>(100.0 * done_ / total_) : 100;
  char line[256];
  int n = std::snprintf(line, sizeof line, "%s  %d/%d %s  %3d%%  %.1f s", label_.c_str(), done_, total_,
                        unit_.c_str(), percent, elapsed);
  if (!final_line && done_ > 0 && done_ < total_ && n > 0 && n < static_cast<int>(sizeof line))
    std::snprintf(line + n, sizeof line - static_cast<std::size_t>(n), ", ~%.0f s left",
                  elapsed / done_ * (total_ - done_));
  std::fprintf(stderr, "%s%s%s%s", tty_ ? "\r" : "", line, tty_ ? "\033[K" : "", final_line ? "\n" : "");
  std::fflush(stderr);
}

TrainingProgressLine::TrainingProgressLine()
    : tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()), last_(start_) {}

bool TrainingProgressLine::due(long step, long steps) {
  if (first_step_ < 0) first_step_ = step - 1;
  if (step == steps) return true;
  if (!tty_) return step % 100 == 0;
  return std::chrono::steady_clock::now() - last_ >= std::chrono::milliseconds(200);
}

void TrainingProgressLine::draw(long step, long steps, const std::string& details) {
  const auto now = std::chrono::steady_clock::now();
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? (step - first_step_) / elapsed : 0;
  std::fprintf(stderr, "%sstep %ld/%ld  %s  %.2f steps/s  ~%.0f s left%s%s", tty_ ? "\r" : "", step, steps, details.c_str(),
               rate, rate > 0 ? (steps - step) / rate : 0.0, tty_ ? "\033[K" : "", (!tty_ || step == steps) ? "\n" : "");
  std::fflush(stderr);
}

std::string format(const char* pattern, ...) {
  va_list args, again;
  va_start(args, pattern);
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, pattern, args);
  va_end(args);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(&out[0], out.size() + 1, pattern, again);
  va_end(again);
  return out;
}

}  // namespace bvhtok::cli
