#pragma once
// A checkpoint of `mrfluid run`: everything a killed run needs to continue exactly where
// it stood (DIR/checkpoint.h5, docs/output.md). The state of the integrator (step, time,
// rejected steps, the step-size controller's next dt, positions, the last solve's
// densities and the first-stage velocities of the next step, all bitwise), what the
// output files held at that moment (frames, rows) and the run's bookkeeping (merged
// configuration, wall time, work counters). Plain data in, plain data out: io knows
// nothing of the dynamics, the command converts its state.
//
//   mrf::io::Checkpoint c{.step = 40, .t = 1.5, ...};
//   mrf::io::write_checkpoint("out/checkpoint.h5", c);   // whole or not at all
//   mrf::io::Checkpoint back = mrf::io::read_checkpoint("out/checkpoint.h5");
#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace mrf::io {

struct Checkpoint {
  using Vec2 = std::array<double, 2>;

  // The integrator, in reduced units (SPEC §4.2).
  long step = 0;                  ///< accepted steps so far
  long rejected = 0;              ///< rejected steps so far
  double t = 0;                   ///< time reached
  double dt = 0;                  ///< the controller's next step
  bool complete = false;          ///< t reached t_end: nothing left to run
  std::vector<Vec2> positions;    ///< N centres
  std::vector<double> densities;  ///< the last solve's, the warm start of the next
  std::vector<Vec2> velocities;   ///< N: first stage of the next step (FSAL)
  /// What the integrator knows of the stiffness (dynamics::Stiffness; absent from
  /// checkpoints of mrfluid before 0.2: estimated afresh then).
  struct Stiffness {
    bool stabilized = false;  ///< stepping with RKC2
    double rho = 0;           ///< spectral radius bound, 1/tau
    long rho_step = -1, stiff_steps = 0, switched_step = 0;
    std::vector<Vec2> mode;           ///< empty or N: the last stiffness estimate's start vector
    double h_last = 0, err_last = 0;  ///< the last RKC2 step and its error estimate
  } stiffness;

  // The outputs and the run.
  long frames = 0;          ///< trajectory frames written up to `step`
  double wall_seconds = 0;  ///< of the run so far, every part of it
  std::string config;       ///< the merged configuration (config.toml)
  std::string case_file;    ///< the case file the run began from, absolute
  /// Named totals of the run so far (solves, GMRES iterations, seconds by stage) that
  /// the continued run adds to its own.
  std::map<std::string, double> counters;
};

/// Writes `c` to `file` through `file`.partial, fsynced and renamed into place (and the
/// directory fsynced), so `file` is always a whole checkpoint, this one or the one
/// before. Throws std::runtime_error naming the file.
void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c);

/// Reads a file that write_checkpoint wrote. Throws std::runtime_error naming the file if
/// it is missing, not a checkpoint, of another format version or inconsistent (N
/// velocities for N positions).
Checkpoint read_checkpoint(const std::filesystem::path& file);

}  // namespace mrf::io
