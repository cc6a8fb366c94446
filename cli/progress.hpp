// A one-line progress display on stderr for long work: "convert  12/40 files  30%  3.1 s, ~7 s left".
// Redrawn in place (at most 10 times a second) when stderr is a terminal; otherwise silent until
// finish(), so logs stay clean.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace bvhtok::cli {

class ProgressLine {
 public:
  ProgressLine(std::string label, int total, std::string unit);
  /// Marks one more item done (thread-safe).
  void step();
  /// Prints the final line ("convert  40/40 files  100%  9.8 s").
  void finish();

 private:
  void draw(bool final_line);
  std::string label_, unit_;
  int total_, done_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::mutex mutex_;
};

/// The progress line of a training run: "step 120/2000  <details>  8.10 steps/s  ~232 s left".
/// On a terminal it is redrawn in place at most 5 times a second; otherwise one line every 100
/// steps. The last step always prints, and ends the line.
class TrainingProgressLine {
 public:
  TrainingProgressLine();
  /// Whether step `step` of `steps` is shown; the first call also fixes where the run started
  /// (a resumed run counts its rate from there).
  bool due(long step, long steps);
  /// Prints step `step` of `steps` with `details` (call only when due() said so).
  void draw(long step, long steps, const std::string& details);

 private:
  bool tty_;
  long first_step_ = -1;
  std::chrono::steady_clock::time_point start_, last_;
};

/// printf into a string ("%.1f" of 2.25 -> "2.2"), for progress details.
std::string format(const char* pattern, ...) __attribute__((format(printf, 1, 2)));

}  // namespace bvhtok::cli
