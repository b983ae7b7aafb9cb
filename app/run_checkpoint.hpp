#pragma once
// The checkpoints of `mrfluid run` (DIR/checkpoint.h5, docs/output.md): the simulation's
// state and the run's totals as the plain data of io::Checkpoint, and back. The dynamics
// does not know the file, io does not know the dynamics; this is where they meet.
#include <map>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/checkpoint.hpp>
#include <string>

namespace mrf::app {

using Work = dynamics::Simulation::Work;

/// Work as named counters ("solves", "seconds.gmres", ...), and the sum of `work` and
/// counters saved by an earlier part of the run (a missing name counts 0).
std::map<std::string, double> work_counters(const Work& work);
Work add_work(const Work& work, const std::map<std::string, double>& saved);

/// What the checkpoint of `sim`'s current state holds besides the state itself.
struct RunTotals {
  long frames = 0;                         ///< trajectory frames written so far
  double wall_seconds = 0;                 ///< of the whole run so far
  std::map<std::string, double> counters;  ///< work_counters of the whole run so far
};

io::Checkpoint make_checkpoint(const dynamics::Simulation& sim, const RunTotals& totals,
                               const std::string& config, const std::string& case_file);

/// The state saved in `c`, for Simulation::restore.
dynamics::State saved_state(const io::Checkpoint& c);

}  // namespace mrf::app
