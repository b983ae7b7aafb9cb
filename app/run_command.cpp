// mrfluid run: the dynamics of a case file (SPEC §4-5) from t = 0 to dynamics.t_end, with
// its observables, trajectory, log, checkpoints and summary written into an output
// directory (docs/output.md); mrfluid run --resume DIR continues such a run from its last
// checkpoint. Everything that can be checked is checked before the directory is touched,
// so a bad case or command line leaves nothing behind.
#include <spdlog/logger.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <mrfluid/io/logging.hpp>
#include <mrfluid/io/units.hpp>

#include "case_options.hpp"
#include "command.hpp"
#include "output_dir.hpp"
#include "progress.hpp"
#include "run_loop.hpp"
#include "stop_request.hpp"

namespace mrf::app {

namespace {

namespace fs = std::filesystem;

struct RunArgs {
  CaseOptions case_options;
  std::string out;
  std::string resume;  // DIR of a run to continue
  bool force = false;
  bool check = false;
};

// Runs `run` with the log in its directory, which says why the run stopped if it fails.
int simulate_logged(PreparedRun& run) {
  io::CommandLog log(run.dir / "mrfluid.log");
  try {
    const auto names = io::unit_names(run.c);
    const dynamics::Observables& start = run.sim->observables();  // a resumed run's state
    Progress progress(log, run.c.dynamics.t_end, io::time_unit(run.c), names.time, start.t,
                      start.step);
    simulate(run, log.log(),
             {.step = [&](const dynamics::Observables& o) { progress.update(o); },
              .finish = [&](const dynamics::Observables& o) { progress.finish(o); }});
    return 0;
  } catch (const RunStopped& stopped) {
    // Not an error: the run can go on from where it stopped. The shell's convention for
    // a process ended by a signal, 128 + its number, tells a script it did not finish.
    log.end_status();
    log.log().info("mrfluid run --resume {} continues it", run.dir.string());
    return 128 + stopped.signal();
  } catch (const std::exception& e) {
    // main() reports it on stderr; the log file must say why the run stopped too.
    log.end_status();
    log.to_file(std::string("error: ") + e.what());
    throw;
  }
}

int run_new(const RunArgs& args) {
  if (args.case_options.file.empty())
    throw io::ConfigError("mrfluid run: a case file is required (or --resume DIR)");
  const io::Case c = args.case_options.load(io::Purpose::run);
  if (c.problem.particles.empty()) throw io::ConfigError(c.source + ": no particles to simulate");
  if (!args.out.empty()) check_output_directory(args.out, args.force);
  if (args.check) {
    std::cout << "ok: " << describe(c) << '\n';
    return 0;
  }
  if (args.out.empty()) throw io::ConfigError("mrfluid run: --out DIR is required (or --check)");
  const int threads = args.case_options.threads;
  install_stop_handlers();  // a signal during the set-up stops the run at its first step
  auto run = prepare_new_run(c, args.out, args.force, std::make_shared<engine::Scheduler>(threads),
                             threads);
  return simulate_logged(*run);
}

// mrfluid run --resume DIR: everything is checked before a file of DIR changes, then the
// outputs are cut back to the checkpoint and the run goes on from it.
int run_resume(const RunArgs& args) {
  const fs::path dir = args.resume;
  SavedRun saved = read_saved_run(dir);
  if (saved.complete) {
    std::cout << dir.string() << ": the run is already complete (step " << saved.checkpoint.step
              << ", t = " << saved.checkpoint.t * io::time_unit(saved.c) << " "
              << io::unit_names(saved.c).time << "); nothing to resume\n";
    return 0;
  }
  const int threads = args.case_options.threads;
  install_stop_handlers();
  auto run = prepare_resumed_run(std::move(saved), dir,
                                 std::make_shared<engine::Scheduler>(threads), threads);
  return simulate_logged(*run);
}

int run_run(const RunArgs& args) {
  return args.resume.empty() ? run_new(args) : run_resume(args);
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand(
      "run",
      "Run the dynamics of a case to dynamics.t_end, writing observables.csv, trajectory.h5 "
      "(H5MD) with trajectory.xmf, checkpoint.h5, mrfluid.log and summary.json into --out DIR; "
      "or continue one with --resume DIR");
  args->case_options.add_to(*run);
  CLI::Option* case_file = run->get_option("case");
  case_file->required(false);  // not with --resume; run_new() asks for it
  CLI::Option* out =
      run->add_option("--out,-o", args->out, "output directory (must be absent or empty)");
  CLI::Option* force =
      run->add_flag("--force", args->force,
                    "write into a non-empty output directory, replacing an earlier run's files");
  CLI::Option* check =
      run->add_flag("--check", args->check,
                    "check the case (and --out, if given) without running; prints one line");
  run->add_option("--resume", args->resume,
                  "continue the run in DIR from its checkpoint to its dynamics.t_end, appending "
                  "to its files (the case is DIR/config.toml; --threads may change)")
      ->excludes(case_file)
      ->excludes(out)
      ->excludes(force)
      ->excludes(check)
      ->excludes(run->get_option("--set"));
  return {run, [args] { return run_run(*args); }};
}

}  // namespace mrf::app
