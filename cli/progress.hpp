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

}  // namespace bvhtok::cli
