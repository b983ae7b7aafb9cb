// mrfluid run: the dynamics of a case file (SPEC §4-5) from t = 0 to dynamics.t_end, with
// its observables, trajectory, log and summary written into an output directory
// (docs/output.md). Everything that can be checked is checked before the directory is
// touched, so a bad case or command line leaves nothing behind.
#include <spdlog/logger.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <memory>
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
#include "run_summary.hpp"
#include "trajectory.hpp"

namespace mrf::app {

namespace {

namespace fs = std::filesystem;

struct RunArgs {
  CaseOptions case_options;
  std::string out;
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

// The run proper, once the directory is ready; `log` writes into it.
int simulate(const RunArgs& args, const io::Case& c, dynamics::Simulation& sim,
             io::CommandLog& log) {
  const fs::path dir = args.out;
  const auto names = io::unit_names(c);
  const double time = io::time_unit(c);
  const bool box = c.problem.domain == bem::Domain::box;
  RunRecord record;
  record.threads = args.case_options.threads;
  record.started = utc_now();
  log.log().info("mrfluid {} run: {}", MRFLUID_VERSION, describe(c));
  log.log().info("output in {}", dir.string());

  ObservablesCsv csv(dir / "observables.csv", c);
  io::H5mdWriter trajectory =
      io::H5mdWriter::create(dir / "trajectory.h5", trajectory_header(c, author()));
  append_frame(trajectory, c, sim);  // the initial state, step 0
  long last_frame = 0;
  Progress progress(log, c.dynamics.t_end, time, names.time);
  sim.run([&](const dynamics::Simulation& s, const dynamics::Observables& o) {
    csv.append(o);
    if (box) trajectory.append_observable("mu_eff", o.step, o.t * time, o.mu_eff);
    if (o.step % c.output.every == 0) {
      append_frame(trajectory, c, s);  // flushes the observable too
      last_frame = o.step;
    } else {
      trajectory.flush();  // every step on disk: a crash keeps all but the step it hit
    }
    progress.update(o);
  });
  const dynamics::Observables& last = sim.observables();
  if (last_frame != last.step) append_frame(trajectory, c, sim);  // the last state, always
  record.frames = trajectory.frames();
  trajectory.close();
  progress.finish(last);

  record.wall_seconds = last.wall_seconds;
  record.finished = utc_now();
  write_file_atomically(dir / "summary.json",
                        run_summary(c, last, sim.work(), record).dump(2) + "\n");
  log.log().info("done: {} steps accepted, {} rejected, {} frames, {}", last.step, last.rejected,
                 record.frames, human_duration(last.wall_seconds));
  return 0;
}

int run_run(const RunArgs& args) {
  const io::Case c = args.case_options.load(io::Purpose::run);
  if (c.problem.particles.empty()) throw io::ConfigError(c.source + ": no particles to simulate");
  if (!args.out.empty()) check_output_directory(args.out, args.force);
  if (args.check) {
    std::cout << "ok: " << describe(c) << '\n';
    return 0;
  }
  if (args.out.empty()) throw io::ConfigError("mrfluid run: --out DIR is required (or --check)");

  bem::SolverOptions solver = c.solver;
  solver.threads = args.case_options.threads;
  std::optional<dynamics::Simulation> sim;
  try {
    sim.emplace(c.problem, solver, c.dynamics);  // solves the initial state
  } catch (const std::invalid_argument& e) {
    // The dynamics rejects what the config let through: still the case's fault.
    throw io::ConfigError(c.source + ": " + e.what());
  }

  const fs::path dir = args.out;
  prepare_output_directory(dir, args.force);
  write_file_atomically(dir / "config.toml", c.merged_config + "\n");
  io::CommandLog log(dir / "mrfluid.log");
  try {
    return simulate(args, c, *sim, log);
  } catch (const std::exception& e) {
    // main() reports it on stderr; the log file must say why the run stopped too.
    log.end_status();
    log.to_file(std::string("error: ") + e.what());
    throw;
  }
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* run =
      app.add_subcommand("run",
                         "Run the dynamics of a case to dynamics.t_end, writing observables.csv, "
                         "trajectory.h5 (H5MD), mrfluid.log and summary.json into --out DIR");
  args->case_options.add_to(*run);
  run->add_option("--out,-o", args->out, "output directory (must be absent or empty)");
  run->add_flag("--force", args->force,
                "write into a non-empty output directory, replacing an earlier run's files");
  run->add_flag("--check", args->check,
                "check the case (and --out, if given) without running; prints one line");
  return {run, [args] { return run_run(*args); }};
}

}  // namespace mrf::app
