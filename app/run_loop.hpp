#pragma once
// One run of a case in its output directory, shared by `mrfluid run` and `mrfluid study`:
// set up new (files created, initial state solved) or resumed (checkpoint read, outputs
// cut back to it), then simulate() runs the dynamics to dynamics.t_end with observables.csv,
// trajectory.h5 and .xmf, checkpoints and summary.json (docs/output.md). Setting up checks
// everything it can before a file changes. The simulation's parallel work runs on the
// scheduler it is given, so several runs can share one (mrfluid study).
#include <filesystem>
#include <functional>
#include <memory>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/engine/scheduler.hpp>
#include <mrfluid/io/checkpoint.hpp>
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/h5md_writer.hpp>
#include <optional>
#include <string>

#include "observables_csv.hpp"
#include "run_checkpoint.hpp"

namespace spdlog {
class logger;
}

namespace mrf::app {

/// A run ready to simulate: its case, simulation and open outputs.
struct PreparedRun {
  std::filesystem::path dir;
  io::Case c;
  std::unique_ptr<dynamics::Simulation> sim;
  std::optional<ObservablesCsv> csv;
  std::optional<io::H5mdWriter> trajectory;
  RunTotals before;       ///< what the earlier parts of the run did; zero for a new run
  std::string case_file;  ///< absolute, for the checkpoints
  int threads = 0;        ///< as asked for (0: all cores), for summary.json
  /// A resumed run whose checkpoint could not be continued exactly (its densities are
  /// on another discretization: a checkpoint of another engine version): logged as a
  /// warning when the run starts.
  std::string resume_warning;
};

/// What a run's directory says about it: its checkpoint and the case it was run with.
struct SavedRun {
  io::Checkpoint checkpoint;
  io::Case c;             ///< parsed from the checkpoint's config, as the run began
  bool complete = false;  ///< it reached t_end and wrote summary.json: nothing left to do
};

/// "case.toml: 170 particles, box 2.37e-4 x 1e-4 m, t_end = 0.09 s (141.8 tau), si units"
std::string describe(const io::Case& c);

/// Reads `dir`'s checkpoint.h5 and config.toml and checks they belong together; changes
/// nothing. Throws io::ConfigError naming the file.
SavedRun read_saved_run(const std::filesystem::path& dir);

/// A new run of `c` in `dir` (which check_output_directory allowed): solves the initial
/// state, then creates the directory and its files. Throws io::ConfigError where the
/// dynamics refuses the case.
std::unique_ptr<PreparedRun> prepare_new_run(const io::Case& c, const std::filesystem::path& dir,
                                             bool force,
                                             std::shared_ptr<engine::Scheduler> scheduler,
                                             int threads);

/// The run `saved` (from read_saved_run(dir), not complete) continued from its checkpoint:
/// its outputs checked against the checkpoint, then cut back to it. Throws io::ConfigError.
std::unique_ptr<PreparedRun> prepare_resumed_run(SavedRun saved, const std::filesystem::path& dir,
                                                 std::shared_ptr<engine::Scheduler> scheduler,
                                                 int threads);

/// What a caller sees of a running run: each accepted step (progress) and the end.
struct RunHooks {
  std::function<void(const dynamics::Observables&)> step = [](const dynamics::Observables&) {};
  std::function<void(const dynamics::Observables&)> finish = [](const dynamics::Observables&) {};
};

/// Runs `run` to dynamics.t_end, logging to `log`; ends with summary.json and a complete
/// checkpoint. Returns the last observables, of the whole run (wall time included).
dynamics::Observables simulate(PreparedRun& run, spdlog::logger& log, const RunHooks& hooks);

}  // namespace mrf::app
