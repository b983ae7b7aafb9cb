#pragma once
// Progress of `mrfluid run`: simulated time, steps, dt, steps per second, mu_eff and an
// ETA. The ETA comes from the cumulative rate of simulated time (simulated time so far
// over wall time so far): the last step's rate jumps about as dt adapts, the cumulative
// one settles. On a terminal the line is redrawn in place after every step (at most a few
// times a second); otherwise, and always in the log file, a plain line every ~10 s.
#include <chrono>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/logging.hpp>
#include <string>
#include <string_view>

namespace mrf::app {

class Progress {
 public:
  /// `t_end` in reduced units; times are shown multiplied by `time_unit` and labelled
  /// `time_name` ("tau" or "s"). The clock starts here, at simulated time `t_start` and
  /// step `step_start` (a resumed run's), so that rates and the ETA count only the time
  /// simulated since.
  Progress(io::CommandLog& log, double t_end, double time_unit, std::string_view time_name,
           double t_start = 0, long step_start = 0);

  void update(const dynamics::Observables& o);
  /// The last line, logged whatever the time since the one before.
  void finish(const dynamics::Observables& o);

  /// "t = 1.2/2 tau (60 %), ETA 12 s, step 40 (2 rejected), dt = 0.031, 3.1 steps/s,
  /// mu_eff = 1.0123" (dt in the unit of t)
  std::string line(const dynamics::Observables& o) const;

 private:
  using Clock = std::chrono::steady_clock;
  double seconds_since(Clock::time_point t) const;

  io::CommandLog& log_;
  double t_end_, time_unit_, t_start_;
  long step_start_;
  std::string time_name_;
  Clock::time_point start_, last_status_, last_line_;
};

/// "12 s", "3 min 05 s", "2 h 01 min": a duration in seconds for people.
std::string human_duration(double seconds);

}  // namespace mrf::app
