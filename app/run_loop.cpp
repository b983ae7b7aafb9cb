// The run loop of docs/output.md: outputs first, then the checkpoint that says how far they
// go, so a kill at any moment leaves a directory that --resume continues exactly.
#include "run_loop.hpp"

#include <spdlog/logger.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <mrfluid/engine/serial_worker.hpp>
#include <mrfluid/io/units.hpp>
#include <optional>
#include <sstream>

#include "output_dir.hpp"
#include "progress.hpp"
#include "run_summary.hpp"
#include "stop_request.hpp"
#include "trajectory.hpp"

namespace mrf::app {

namespace {

namespace fs = std::filesystem;

// The H5MD author: the user running mrfluid, as the environment names them.
std::string author() {
  for (const char* name : {"USER", "LOGNAME"})
    if (const char* v = std::getenv(name); v && *v) return v;
  return "unknown";
}

// The simulation of a case, its initial state solved: a failure of the dynamics to take
// what the config let through is still the case's fault.
std::unique_ptr<dynamics::Simulation> make_simulation(
    const io::Case& c, std::shared_ptr<engine::Scheduler> scheduler) {
  bem::SolverOptions solver = c.solver;
  solver.scheduler = std::move(scheduler);
  try {
    return std::make_unique<dynamics::Simulation>(c.problem, solver, c.dynamics);
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(c.source + ": " + e.what());
  }
}

std::string read_whole(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw io::ConfigError(file.string() + ": cannot read it");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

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

SavedRun read_saved_run(const fs::path& dir) {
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
  const bool complete = saved.complete && fs::exists(dir / "summary.json", error);
  return {std::move(saved), std::move(c), complete};
}

std::unique_ptr<PreparedRun> prepare_new_run(const io::Case& c, const fs::path& dir, bool force,
                                             std::shared_ptr<engine::Scheduler> scheduler,
                                             int threads) {
  auto run = std::make_unique<PreparedRun>();
  run->dir = dir;
  run->c = c;
  run->threads = threads;
  run->sim = make_simulation(c, std::move(scheduler));  // solves the initial state
  prepare_output_directory(dir, force);
  write_file_atomically(dir / "config.toml", c.merged_config + "\n");
  run->case_file = fs::absolute(c.source).lexically_normal().string();
  run->csv.emplace(dir / "observables.csv", c);
  run->trajectory.emplace(
      io::H5mdWriter::create(dir / "trajectory.h5", trajectory_header(c, author())));
  return run;
}

std::unique_ptr<PreparedRun> prepare_resumed_run(SavedRun saved, const fs::path& dir,
                                                 std::shared_ptr<engine::Scheduler> scheduler,
                                                 int threads) {
  const io::Checkpoint& checkpoint = saved.checkpoint;
  auto run = std::make_unique<PreparedRun>();
  run->dir = dir;
  run->c = std::move(saved.c);
  run->threads = threads;
  const io::Case& c = run->c;
  run->sim = make_simulation(c, std::move(scheduler));
  try {
    if (!run->sim->restore(saved_state(checkpoint)))
      run->resume_warning =
          (dir / "checkpoint.h5").string() +
          ": its densities are not on the nodes this version discretizes its positions to (a "
          "checkpoint of another engine version); continuing from its positions, time and "
          "step size with a fresh solve, so the rest of the run matches an uninterrupted one "
          "only to the solver's accuracy";
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError((dir / "checkpoint.h5").string() + ": " + e.what());
  }
  run->case_file = checkpoint.case_file;
  run->before = {checkpoint.frames, checkpoint.wall_seconds, checkpoint.counters};
  run->csv.emplace(ObservablesCsv::resume(dir / "observables.csv", c, checkpoint.step));
  io::H5mdWriter& trajectory = run->trajectory.emplace(io::H5mdWriter::open(dir / "trajectory.h5"));
  const std::string h5 = trajectory.path().string();
  if (trajectory.particles() != checkpoint.positions.size() ||
      trajectory.dimension() != c.output.dimension)
    throw io::ConfigError(h5 + ": " + std::to_string(trajectory.particles()) + " particles in " +
                          std::to_string(trajectory.dimension()) + "D, the checkpoint " +
                          std::to_string(checkpoint.positions.size()) + " in " +
                          std::to_string(c.output.dimension) + "D");
  trajectory.truncate_after(checkpoint.step);
  if (long(trajectory.frames()) != checkpoint.frames)
    throw io::ConfigError(h5 + ": " + std::to_string(trajectory.frames()) + " frames up to step " +
                          std::to_string(checkpoint.step) + ", the checkpoint counted " +
                          std::to_string(checkpoint.frames));
  if (c.problem.domain == bem::Domain::box &&
      long(trajectory.observable_rows("mu_eff")) != checkpoint.step)
    throw io::ConfigError(h5 + ": " + std::to_string(trajectory.observable_rows("mu_eff")) +
                          " values of mu_eff up to step " + std::to_string(checkpoint.step));
  fs::remove(dir / "summary.json");  // written again at the end; until then: not finished
  return run;
}

dynamics::Observables simulate(PreparedRun& run, spdlog::logger& log, const RunHooks& hooks) {
  const fs::path& dir = run.dir;
  const io::Case& c = run.c;
  dynamics::Simulation& sim = *run.sim;
  const auto names = io::unit_names(c);
  const double time = io::time_unit(c);
  const bool box = c.problem.domain == bem::Domain::box;
  RunRecord record;
  record.threads = run.threads;
  record.started = utc_now();
  record.observables_csv = dir / "observables.csv";  // read back for summary.json's fits
  log.info("mrfluid {} run: {}", MRFLUID_VERSION, describe(c));
  log.info("output in {}", dir.string());
  if (!run.resume_warning.empty()) log.warn("{}", run.resume_warning);

  ObservablesCsv& csv = *run.csv;
  io::H5mdWriter& trajectory = *run.trajectory;
  const RunTotals& before = run.before;
  // Observables as the whole run counts them: wall time from the run's first start.
  auto whole_run = [&](dynamics::Observables o) {
    o.wall_seconds += before.wall_seconds;
    return o;
  };
  using Clock = std::chrono::steady_clock;
  long checkpoint_step = sim.observables().step;
  Clock::time_point checkpoint_time = Clock::now();
  long frames = long(trajectory.frames());  // as the file will hold them once written
  // The checkpoint of the state now, copied in the solver's thread ...
  auto checkpoint_of_now = [&] {
    const RunTotals now{frames, whole_run(sim.observables()).wall_seconds,
                        work_counters(add_work(sim.work(), before.counters))};
    checkpoint_step = sim.observables().step;
    checkpoint_time = Clock::now();
    return make_checkpoint(sim, now, c.merged_config, run.case_file);
  };
  // ... and written after the outputs it counts: a kill at any moment leaves a
  // checkpoint whose outputs are all there (docs/output.md).
  auto write_checkpoint = [&](const io::Checkpoint& checkpoint) {
    trajectory.flush();
    sync_file(csv.path());
    sync_file(trajectory.path());
    write_sidecar(trajectory);
    io::write_checkpoint(dir / "checkpoint.h5", checkpoint);
  };
  // A new run's trajectory is empty; a resumed one holds at least the initial frame, also
  // when its checkpoint is still the one of step 0 (a study killed before some of its runs
  // took a step: that test once found the initial frame twice).
  if (trajectory.frames() == 0) {
    append_frame(trajectory, c, sim);  // the initial state, step 0
    ++frames;
    write_checkpoint(checkpoint_of_now());
  } else {
    write_sidecar(trajectory);  // the frames after the checkpoint are gone
    log.info("continuing from step {}, t = {:.6g} {}", checkpoint_step, sim.observables().t * time,
             names.time);
  }

  // Output never holds up the solver: each accepted step's observables, frame and
  // checkpoint are copied here and written in order on the output thread
  // (engine/serial_worker.hpp), while the next step is solved. A write that fails stops
  // the run at its next step, with what was written before it intact.
  engine::SerialWorker output;
  // A stop asked for by a signal (stop_request.hpp) takes this step's checkpoint and ends
  // the run once its outputs are written.
  try {
    sim.run([&](const dynamics::Simulation& s, const dynamics::Observables& raw) {
      const dynamics::Observables o = whole_run(raw);
      // The last state always; before the checkpoint that follows, so that no frame can
      // come after the checkpoint of the end.
      std::optional<Frame> frame;
      if (o.step % c.output.every == 0 || s.done()) frame = frame_of(c, s), ++frames;
      const double since = std::chrono::duration<double>(Clock::now() - checkpoint_time).count();
      std::optional<io::Checkpoint> checkpoint;
      const bool stop = stop_requested() != 0 && !s.done();
      if (stop || o.step - checkpoint_step >= c.output.checkpoint_every_steps ||
          since >= c.output.checkpoint_seconds)
        checkpoint = checkpoint_of_now();
      output.post([&, o, frame = std::move(frame), checkpoint = std::move(checkpoint)] {
        csv.append(o);
        if (box) trajectory.append_observable("mu_eff", o.step, o.t * time, o.mu_eff);
        if (frame)
          append_frame(trajectory, *frame);  // flushes the observable too
        else
          trajectory.flush();  // every step on disk: a crash keeps all but the step it hit
        if (checkpoint) write_checkpoint(*checkpoint);
      });
      hooks.step(o);
      if (stop) throw RunStopped(stop_requested(), o.step, "stopped");
    });
  } catch (const RunStopped& stopped) {
    output.drain();  // the checkpoint of the step it stopped at is on disk
    trajectory.close();
    const std::string what = fmt::format(
        "stopped by {} at step {}, t = {:.6g} {}, with a checkpoint of that step",
        signal_name(stopped.signal()), stopped.step(), sim.observables().t * time, names.time);
    log.warn("{}", what);
    throw RunStopped(stopped.signal(), stopped.step(), what);
  }
  output.drain();
  const dynamics::Observables last = whole_run(sim.observables());
  if (trajectory.last_frame_step() != last.step) append_frame(trajectory, c, sim), ++frames;
  record.frames = trajectory.frames();
  // Complete: a --resume of this directory has nothing left to do.
  write_checkpoint(checkpoint_of_now());
  trajectory.close();
  hooks.finish(last);

  record.wall_seconds = last.wall_seconds;
  record.finished = utc_now();
  const Work work = add_work(sim.work(), before.counters);
  write_file_atomically(dir / "summary.json", run_summary(c, last, work, record).dump(2) + "\n");
  log.info("done: {} steps accepted, {} rejected, {} frames, {}", last.step, last.rejected,
           record.frames, human_duration(last.wall_seconds));
  return last;
}

}  // namespace mrf::app
