// mrfluid run: the dynamics of a case file (SPEC §4-5) from t = 0 to dynamics.t_end, with
// its observables, trajectory, log, checkpoints and summary written into an output
// directory (docs/output.md); mrfluid run --resume DIR continues such a run from its last
// checkpoint. Everything that can be checked is checked before the directory is touched,
// so a bad case or command line leaves nothing behind.
#include <spdlog/logger.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <mrfluid/io/checkpoint.hpp>
#include <mrfluid/io/h5md_writer.hpp>
#include <mrfluid/io/logging.hpp>
#include <mrfluid/io/units.hpp>
#include <optional>
#include <sstream>

#include "case_options.hpp"
#include "command.hpp"
#include "observables_csv.hpp"
#include "output_dir.hpp"
#include "progress.hpp"
#include "run_checkpoint.hpp"
#include "run_summary.hpp"
#include "trajectory.hpp"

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

std::string describe(const io::Case& c) {
  const auto names = io::unit_names(c);
  const double length = io::length_unit(c), time = io::time_unit(c);
  const bem::Problem& p = c.problem;
  std::ostringstream s;
  s << c.source << ": " << p.particles.size() << " particles, ";
  if (p.domain == bem::Domain::box)
    s << "box " << p.Lx * length << " x " << p.Ly * length << " " << names.length;
  else
    s << "free space";
  s << ", t_end = " << c.dynamics.t_end * time << " " << names.time;
  if (c.units == io::Case::Units::si) s << " (" << c.dynamics.t_end << " tau)";
  s << ", " << names.system << " units";
  return s.str();
}

// The H5MD author: the user running mrfluid, as the environment names them.
std::string author() {
  for (const char* name : {"USER", "LOGNAME"})
    if (const char* v = std::getenv(name); v && *v) return v;
  return "unknown";
}

// Where simulate() starts: t = 0 with new files, or a checkpoint with the files of the
// run it continues, already cut back to that checkpoint (mrfluid run --resume).
struct Start {
  std::optional<ObservablesCsv> csv;
  std::optional<io::H5mdWriter> trajectory;
  RunTotals before;       // what the earlier parts of the run did; zero for a new run
  std::string case_file;  // absolute, for the checkpoints
};

// The run proper, once the directory is ready; `log` writes into it.
int simulate(const RunArgs& args, const io::Case& c, dynamics::Simulation& sim, io::CommandLog& log,
             Start& start) {
  const fs::path dir = args.resume.empty() ? fs::path(args.out) : fs::path(args.resume);
  const auto names = io::unit_names(c);
  const double time = io::time_unit(c);
  const bool box = c.problem.domain == bem::Domain::box;
  RunRecord record;
  record.threads = args.case_options.threads;
  record.started = utc_now();
  record.observables_csv = dir / "observables.csv";  // read back for summary.json's fits
  log.log().info("mrfluid {} run: {}", MRFLUID_VERSION, describe(c));
  log.log().info("output in {}", dir.string());

  ObservablesCsv& csv = *start.csv;
  io::H5mdWriter& trajectory = *start.trajectory;
  const RunTotals& before = start.before;
  // Observables as the whole run counts them: wall time from the run's first start.
  auto whole_run = [&](dynamics::Observables o) {
    o.wall_seconds += before.wall_seconds;
    return o;
  };
  using Clock = std::chrono::steady_clock;
  long checkpoint_step = sim.observables().step;
  Clock::time_point checkpoint_time = Clock::now();
  // Outputs on disk first, then the checkpoint that says how far they go: a kill at any
  // moment leaves a checkpoint whose outputs are all there (docs/output.md).
  auto checkpoint = [&] {
    trajectory.flush();
    sync_file(csv.path());
    sync_file(trajectory.path());
    write_sidecar(trajectory);
    const RunTotals now{long(trajectory.frames()), whole_run(sim.observables()).wall_seconds,
                        work_counters(add_work(sim.work(), before.counters))};
    io::write_checkpoint(dir / "checkpoint.h5",
                         make_checkpoint(sim, now, c.merged_config, start.case_file));
    checkpoint_step = sim.observables().step;
    checkpoint_time = Clock::now();
  };
  if (sim.observables().step == 0) {
    append_frame(trajectory, c, sim);  // the initial state, step 0
    checkpoint();
  } else {
    write_sidecar(trajectory);  // the frames after the checkpoint are gone
    log.log().info("continuing from step {}, t = {:.6g} {}", checkpoint_step,
                   sim.observables().t * time, names.time);
  }

  Progress progress(log, c.dynamics.t_end, time, names.time);
  sim.run([&](const dynamics::Simulation& s, const dynamics::Observables& raw) {
    const dynamics::Observables o = whole_run(raw);
    csv.append(o);
    if (box) trajectory.append_observable("mu_eff", o.step, o.t * time, o.mu_eff);
    // The last state always; before the checkpoint that follows, so that no frame can
    // come after the checkpoint of the end.
    if (o.step % c.output.every == 0 || s.done()) {
      append_frame(trajectory, c, s);  // flushes the observable too
    } else {
      trajectory.flush();  // every step on disk: a crash keeps all but the step it hit
    }
    progress.update(o);
    const double since = std::chrono::duration<double>(Clock::now() - checkpoint_time).count();
    if (o.step - checkpoint_step >= c.output.checkpoint_every_steps ||
        since >= c.output.checkpoint_seconds)
      checkpoint();
  });
  const dynamics::Observables last = whole_run(sim.observables());
  if (trajectory.last_frame_step() != last.step) append_frame(trajectory, c, sim);
  record.frames = trajectory.frames();
  checkpoint();  // complete: a --resume of this directory has nothing left to do
  trajectory.close();
  progress.finish(last);

  record.wall_seconds = last.wall_seconds;
  record.finished = utc_now();
  const Work work = add_work(sim.work(), before.counters);
  write_file_atomically(dir / "summary.json", run_summary(c, last, work, record).dump(2) + "\n");
  log.log().info("done: {} steps accepted, {} rejected, {} frames, {}", last.step, last.rejected,
                 record.frames, human_duration(last.wall_seconds));
  return 0;
}

// The simulation of a case, its initial state solved: a failure of the dynamics to take
// what the config let through is still the case's fault.
std::unique_ptr<dynamics::Simulation> make_simulation(const io::Case& c, int threads) {
  bem::SolverOptions solver = c.solver;
  solver.threads = threads;
  try {
    return std::make_unique<dynamics::Simulation>(c.problem, solver, c.dynamics);
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(c.source + ": " + e.what());
  }
}

// Runs simulate() with the log in DIR, which says why the run stopped if it fails.
int simulate_logged(const RunArgs& args, const fs::path& dir, const io::Case& c,
                    dynamics::Simulation& sim, Start& start) {
  io::CommandLog log(dir / "mrfluid.log");
  try {
    return simulate(args, c, sim, log, start);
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

  const auto sim = make_simulation(c, args.case_options.threads);  // solves the initial state
  const fs::path dir = args.out;
  prepare_output_directory(dir, args.force);
  write_file_atomically(dir / "config.toml", c.merged_config + "\n");
  Start start;
  start.case_file = fs::absolute(c.source).lexically_normal().string();
  start.csv.emplace(dir / "observables.csv", c);
  start.trajectory.emplace(
      io::H5mdWriter::create(dir / "trajectory.h5", trajectory_header(c, author())));
  return simulate_logged(args, dir, c, *sim, start);
}

std::string read_whole(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw io::ConfigError(file.string() + ": cannot read it");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// mrfluid run --resume DIR: everything is checked before a file of DIR changes, then the
// outputs are cut back to the checkpoint and the run goes on from it.
int run_resume(const RunArgs& args) {
  const fs::path dir = args.resume;
  std::error_code error;
  if (!fs::is_directory(dir, error))
    throw io::ConfigError(dir.string() + ": no such output directory to resume");
  const fs::path checkpoint_file = dir / "checkpoint.h5";
  if (!fs::exists(checkpoint_file, error))
    throw io::ConfigError(checkpoint_file.string() +
                          ": no checkpoint, so nothing to resume (not the output directory "
                          "of mrfluid run, or of a run that stopped before its first step)");
  io::Checkpoint saved;
  try {
    saved = io::read_checkpoint(checkpoint_file);
  } catch (const std::runtime_error& e) {
    throw io::ConfigError(e.what());
  }
  const fs::path config_file = dir / "config.toml";
  if (read_whole(config_file) != saved.config + "\n")
    throw io::ConfigError(config_file.string() +
                          ": not the configuration checkpoint.h5 was written with; a run "
                          "continues only as it began");
  // Parsed as the case file it came from, so that a relative particles.file is found.
  io::Case c = io::parse_case(saved.config, saved.case_file, {}, io::Purpose::run);
  c.merged_config = saved.config;  // the checkpoints of the continued run compare the same
  if (c.problem.particles.size() != saved.positions.size())
    throw io::ConfigError(checkpoint_file.string() + ": " + std::to_string(saved.positions.size()) +
                          " particles, the case " + std::to_string(c.problem.particles.size()));
  if (saved.complete && fs::exists(dir / "summary.json", error)) {
    std::cout << dir.string() << ": the run is already complete (step " << saved.step
              << ", t = " << saved.t * io::time_unit(c) << " " << io::unit_names(c).time
              << "); nothing to resume\n";
    return 0;
  }

  const auto sim = make_simulation(c, args.case_options.threads);
  try {
    sim->restore(saved_state(saved));
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(checkpoint_file.string() + ": " + e.what());
  }
  Start start;
  start.case_file = saved.case_file;
  start.before = {saved.frames, saved.wall_seconds, saved.counters};
  start.csv.emplace(ObservablesCsv::resume(dir / "observables.csv", c, saved.step));
  io::H5mdWriter& trajectory =
      start.trajectory.emplace(io::H5mdWriter::open(dir / "trajectory.h5"));
  const std::string h5 = trajectory.path().string();
  if (trajectory.particles() != saved.positions.size() ||
      trajectory.dimension() != c.output.dimension)
    throw io::ConfigError(h5 + ": " + std::to_string(trajectory.particles()) + " particles in " +
                          std::to_string(trajectory.dimension()) + "D, the checkpoint " +
                          std::to_string(saved.positions.size()) + " in " +
                          std::to_string(c.output.dimension) + "D");
  trajectory.truncate_after(saved.step);
  if (long(trajectory.frames()) != saved.frames)
    throw io::ConfigError(h5 + ": " + std::to_string(trajectory.frames()) + " frames up to step " +
                          std::to_string(saved.step) + ", the checkpoint counted " +
                          std::to_string(saved.frames));
  if (c.problem.domain == bem::Domain::box &&
      long(trajectory.observable_rows("mu_eff")) != saved.step)
    throw io::ConfigError(h5 + ": " + std::to_string(trajectory.observable_rows("mu_eff")) +
                          " values of mu_eff up to step " + std::to_string(saved.step));
  fs::remove(dir / "summary.json");  // written again at the end; until then: not finished
  return simulate_logged(args, dir, c, *sim, start);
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
