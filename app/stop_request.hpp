#pragma once
// SIGINT and SIGTERM (Ctrl-C, `kill`, a batch scheduler's notice before its kill) ask the
// runs of this process to stop at their next accepted step, each with a checkpoint of that
// step, so that `mrfluid run --resume DIR` or the same `mrfluid study` again loses
// nothing. A second signal ends the process at once, as the signal would have without
// these handlers (the last checkpoint then is the one written before it).
#include <stdexcept>
#include <string>

namespace mrf::app {

/// Installs the handlers (once; later calls do nothing).
void install_stop_handlers();

/// The signal that asked for the stop, 0 while none has.
int stop_requested();

/// "SIGTERM", "SIGINT" or "signal N".
std::string signal_name(int signal);

/// Thrown by a run that stopped on request after writing its checkpoint.
class RunStopped : public std::runtime_error {
 public:
  RunStopped(int signal, long step, const std::string& what)
      : std::runtime_error(what), signal_(signal), step_(step) {}
  int signal() const { return signal_; }
  long step() const { return step_; }  ///< of the checkpoint written

 private:
  int signal_;
  long step_;
};

}  // namespace mrf::app
