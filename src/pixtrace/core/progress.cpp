#include "pixtrace/core/progress.h"

#include <cstdio>
#include <unistd.h>

namespace pixtrace {

ProgressReporter::ProgressReporter(long total, std::string label, bool quiet)
    : total_(total), label_(std::move(label)), enabled_(!quiet && isatty(STDERR_FILENO)) {
  start_ = lastPrint_ = std::chrono::steady_clock::now();
}

ProgressReporter::~ProgressReporter() { done(); }

void ProgressReporter::update(long n) {
  done_ += n;
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  // Only the thread that finds the line stale reprints; a race merely skips one refresh.
  if (now - lastPrint_ < std::chrono::milliseconds(250)) return;
  lastPrint_ = now;
  print(false);
}

void ProgressReporter::done() {
  if (finished_) return;
  finished_ = true;
  if (enabled_) print(true);
}

void ProgressReporter::print(bool final) {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  long done = done_.load();
  double rate = elapsed > 0 ? done / elapsed : 0;
  double eta = rate > 0 ? (total_ - done) / rate : 0;
  std::fprintf(stderr, "\r%s: %ld/%ld (%.2f/s, %s %.1fs)  ", label_.c_str(), done, total_, rate,
               final ? "took" : "ETA", final ? elapsed : eta);
  if (final) std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace pixtrace
