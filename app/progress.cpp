#include "progress.hpp"

#include <spdlog/logger.h>

#include <cmath>
#include <cstdio>

namespace mrf::app {

namespace {

constexpr double kStatusSeconds = 0.2;  // terminal redraws at most this often
constexpr double kLineSeconds = 10;     // plain lines (log file, non-terminal stderr)

}  // namespace

std::string human_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buffer[64];
  const long s = std::lround(seconds);
  if (s < 60)
    std::snprintf(buffer, sizeof buffer, "%ld s", s);
  else if (s < 3600)
    std::snprintf(buffer, sizeof buffer, "%ld min %02ld s", s / 60, s % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%ld h %02ld min", s / 3600, (s % 3600) / 60);
  return buffer;
}

Progress::Progress(io::CommandLog& log, double t_end, double time_unit, std::string_view time_name,
                   double t_start, long step_start)
    : log_(log),
      t_end_(t_end),
      time_unit_(time_unit),
      t_start_(t_start),
      step_start_(step_start),
      time_name_(time_name),
      start_(Clock::now()),
      last_status_(start_),
      last_line_(start_) {}

double Progress::seconds_since(Clock::time_point t) const {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string Progress::line(const dynamics::Observables& o) const {
  const double wall = seconds_since(start_);
  // Cumulative rate of simulated time; no ETA before any time has passed.
  const double done = o.t - t_start_;
  const double eta = done > 0 ? (t_end_ - o.t) * wall / done : NAN;
  // What matters most first: a narrow terminal cuts the line at its width.
  char buffer[256];
  std::snprintf(buffer, sizeof buffer,
                "t = %.4g/%.4g %s (%.0f %%), ETA %s, step %ld (%ld rejected), dt = %.3g, "
                "%.3g steps/s, mu_eff = %.6g",
                o.t * time_unit_, t_end_ * time_unit_, time_name_.c_str(), 100 * o.t / t_end_,
                human_duration(eta).c_str(), o.step, o.rejected, o.dt * time_unit_,
                wall > 0 ? double(o.step - step_start_) / wall : 0.0, o.mu_eff);
  return buffer;
}

void Progress::update(const dynamics::Observables& o) {
  if (log_.terminal() && seconds_since(last_status_) >= kStatusSeconds) {
    log_.status(line(o));
    last_status_ = Clock::now();
  }
  if (seconds_since(last_line_) >= kLineSeconds) {
    // The terminal shows the status line already; elsewhere stderr gets the plain line.
    if (log_.terminal())
      log_.to_file(line(o));
    else
      log_.log().info("{}", line(o));
    last_line_ = Clock::now();
  }
}

void Progress::finish(const dynamics::Observables& o) {
  log_.end_status();
  log_.log().info("{}", line(o));
}

}  // namespace mrf::app
