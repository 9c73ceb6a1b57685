// Progress on a terminal: work done, rate and ETA. Silent when stderr is not a TTY or quiet.
#pragma once

#include <atomic>
#include <chrono>
#include <string>

namespace pixtrace {

/// Reports progress of `total` units of work named `label` on stderr.
class ProgressReporter {
 public:
  ProgressReporter(long total, std::string label, bool quiet);
  ~ProgressReporter();
  /// Marks n more units done (thread safe).
  void update(long n = 1);
  /// Prints the final line (if shown) and stops reporting.
  void done();

 private:
  void print(bool final);
  long total_;
  std::string label_;
  bool enabled_;
  std::atomic<long> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point lastPrint_;
  bool finished_ = false;
};

}  // namespace pixtrace
