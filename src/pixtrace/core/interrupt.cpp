#include "pixtrace/core/interrupt.h"

#include <atomic>
#include <csignal>
#include <cstring>

#include "pixtrace/core/error.h"

namespace pixtrace {

namespace {

std::atomic<int> received{0};
struct sigaction previousInt, previousTerm;
int guards = 0;

extern "C" void recordSignal(int signal) {
  if (received.exchange(signal) != 0) {
    // The second signal: the user means it. Temporaries left behind are removed by the next run.
    std::signal(signal, SIG_DFL);
    std::raise(signal);
  }
}

}  // namespace

InterruptGuard::InterruptGuard() {
  if (guards++ > 0) return;
  received = 0;
  struct sigaction action;
  std::memset(&action, 0, sizeof action);
  action.sa_handler = recordSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, &previousInt);
  sigaction(SIGTERM, &action, &previousTerm);
}

InterruptGuard::~InterruptGuard() {
  if (--guards > 0) return;
  sigaction(SIGINT, &previousInt, nullptr);
  sigaction(SIGTERM, &previousTerm, nullptr);
}

int pendingInterrupt() { return received.load(); }

void throwIfInterrupted(const std::string& what) {
  int signal = received.load();
  if (signal == 0) return;
  const char* name = signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "a signal";
  throw Error(what, std::string("interrupted by ") + name +
                        "; finished frames are kept and recorded, run the same command again to resume");
}

}  // namespace pixtrace
