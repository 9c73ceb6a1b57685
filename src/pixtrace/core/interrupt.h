// Interruption by SIGINT/SIGTERM (issue 13): long commands finish or abandon the frame in
// hand instead of dying mid-write, then exit non-zero with one line; a rerun resumes.
// Every output is written to a temporary name and renamed, so a frame abandoned at any point
// leaves no file under a final name; a second signal kills the process at once.
#pragma once

#include <string>

namespace pixtrace {

/// While alive, the first SIGINT or SIGTERM only records itself (the work checks between
/// frames); a second one has the default effect. Restores the previous handlers when destroyed.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

/// The signal received since the innermost guard was created, or 0.
int pendingInterrupt();

/// Throws Error("<what>: interrupted by SIG...") when a signal arrived; call between frames.
void throwIfInterrupted(const std::string& what);

}  // namespace pixtrace
