#include "stop_request.hpp"

#include <atomic>
#include <csignal>

namespace mrf::app {

namespace {

// Written by the handler: a lock-free atomic is safe to store to there.
std::atomic<int> requested{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_stop_signal(int signal) {
  if (requested.exchange(signal) != 0) {
    // The second one: what the signal does by default, now.
    std::signal(signal, SIG_DFL);
    std::raise(signal);
  }
}

}  // namespace

void install_stop_handlers() {
  static const bool installed = [] {
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    return true;
  }();
  (void)installed;
}

int stop_requested() {
  return requested.load();
}

std::string signal_name(int signal) {
  if (signal == SIGTERM) return "SIGTERM";
  if (signal == SIGINT) return "SIGINT";
  return "signal " + std::to_string(signal);
}

}  // namespace mrf::app
