// mrfluid study STUDY.toml --out DIR: the seed's whole numerical experiment (SPEC §6) in one
// command. Every (case, seed) of the study file, and every value of its [vary] key, is one
// run in DIR/<case>[-<name>]-s<seed>/, with the files of `mrfluid run`; all runs go at the same
// time on one engine::Scheduler, so that independent runs interleave on the cores. A second
// invocation continues the runs that were cut short and skips the finished ones. Then the fits per
// run, the spread over seeds, the power laws across area fractions (study.hpp), study.json,
// study.md and the figures. docs/seed-study.md.
#include <spdlog/logger.h>
#include <spdlog/sinks/basic_file_sink.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <mrfluid/io/logging.hpp>
#include <mrfluid/io/study_file.hpp>
#include <mrfluid/io/units.hpp>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "output_dir.hpp"
#include "progress.hpp"
#include "run_analysis.hpp"
#include "run_loop.hpp"
#include "stop_request.hpp"
#include "study.hpp"

namespace mrf::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct StudyArgs {
  std::string file, out;
  std::vector<std::string> overrides;  // --set, after the study's own
  std::vector<std::string> only;       // --only: the runs (or cases) to start or continue
  int threads = 0;
  bool quick = false, force = false, figures = true, check = false;
};

// One (case, seed) of the study and what this invocation does with its directory.
struct StudyRun {
  // skip: finished already; hold: not finished, and left as it is (--only).
  enum class Action { start, resume, skip, hold };
  std::string name;   // <case stem>[-<variant tag>]-s<seed>: the directory's name
  std::string stem;   // the case's
  std::string group;  // <case stem>[-<variant tag>]: the runs that differ only in the seed
  fs::path dir;
  io::Case c;
  Action action = Action::start;
  bool replace = false;  // start over what the directory holds (--force)
  std::optional<SavedRun> saved;

  // Written by the run's thread, read by the progress lines.
  std::atomic<double> t{0};
  std::atomic<long> steps{0};
  std::atomic<bool> finished{false};
  std::string error;  // why it failed; empty if it did not
  bool config_error = false;
  bool stopped = false;  // by a signal, with a checkpoint (stop_request.hpp)
  dynamics::Observables last;
};

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

// [quick] scale: particles.count times scale in a box of sqrt(scale) times the size, so the
// area fraction stays (up to the rounding of the count).
std::vector<std::string> scaled(const io::StudyPlan& plan, const io::StudyCase& sc,
                                const std::vector<std::string>& sets) {
  const io::Case full = io::load_case(sc.file, sets, io::Purpose::run);
  const bem::Problem& p = full.problem;
  if (p.domain != bem::Domain::box)
    throw io::ConfigError(plan.where_scale + ": quick.scale needs a box (domain.kind = \"box\")");
  const long count = std::lround(double(p.particles.size()) * plan.scale);
  if (count < 1)
    throw io::ConfigError(plan.where_scale + ": quick.scale = " + std::to_string(plan.scale) +
                          " leaves no particle of " + std::to_string(p.particles.size()));
  const double side = std::sqrt(plan.scale) * io::length_unit(full);
  return {"particles.count=" + std::to_string(count),
          "domain.size=[" + number(p.Lx * side) + ", " + number(p.Ly * side) + "]"};
}

// The case of one run: the study's overrides, its variant's, the quick scale, the seed,
// then --set.
io::Case run_case(const io::StudyPlan& plan, const io::StudyCase& sc,
                  const io::StudyVariant& variant, long seed,
                  const std::vector<std::string>& command_line) {
  try {
    std::vector<std::string> sets = plan.overrides;
    if (!variant.override.empty()) sets.push_back(variant.override);
    sets.insert(sets.end(), command_line.begin(), command_line.end());
    if (plan.scale != 1) {
      const auto more = scaled(plan, sc, sets);
      sets.insert(sets.end() - long(command_line.size()), more.begin(), more.end());
    }
    sets.insert(sets.end() - long(command_line.size()), "particles.seed=" + std::to_string(seed));
    io::Case c = io::load_case(sc.file, sets, io::Purpose::run);
    if (c.problem.particles.empty()) throw io::ConfigError(c.source + ": no particles to simulate");
    return c;
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(sc.where + ": case " + sc.file.string() + ": " + e.what());
  }
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

bool same_text(const fs::path& file, const std::string& text) {
  std::error_code error;
  return fs::exists(file, error) && read_text(file) == text;
}

// What to do with a run's directory; throws io::ConfigError where it holds something that
// only --force may replace.
void plan_directory(StudyRun& r, bool force) {
  std::error_code error;
  if (!fs::exists(r.dir, error) || fs::is_empty(r.dir, error)) return;  // start
  const auto refuse = [&](const std::string& why) {
    if (!force)
      throw io::ConfigError(r.dir.string() + ": " + why +
                            "; --force replaces it, or give another --out");
    r.replace = true;
  };
  if (!fs::exists(r.dir / "checkpoint.h5", error)) {
    // Killed between creating its files and its first checkpoint: nothing to lose.
    if (same_text(r.dir / "config.toml", r.c.merged_config + "\n"))
      r.replace = true;
    else
      refuse("not empty and not a run this study can continue (no checkpoint.h5)");
    return;
  }
  std::optional<SavedRun> saved;
  try {
    saved = read_saved_run(r.dir);
  } catch (const io::ConfigError& e) {
    refuse(std::string("cannot be continued (") + e.what() + ")");
    return;
  }
  if (saved->checkpoint.config != r.c.merged_config) {
    refuse(
        "holds a run of another configuration (the case file, the study's overrides, "
        "--quick or --set changed)");
    return;
  }
  r.action = saved->complete ? StudyRun::Action::skip : StudyRun::Action::resume;
  r.saved = std::move(saved);
}

// A run's own log, DIR/<run>/mrfluid.log, without stderr: the study's lines go there.
std::shared_ptr<spdlog::logger> run_logger(const fs::path& file) {
  auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string());
  sink->set_pattern("[%Y-%m-%d %T.%e] [%l] %v");
  auto logger = std::make_shared<spdlog::logger>("mrfluid", std::move(sink));
  logger->flush_on(spdlog::level::trace);
  return logger;
}

// The body of a run's thread: never throws, says how it went in `r`.
void execute(StudyRun& r, const std::shared_ptr<engine::Scheduler>& scheduler, int threads,
             const std::function<void()>& done) {
  std::shared_ptr<spdlog::logger> log;
  try {
    auto run = r.action == StudyRun::Action::resume
                   ? prepare_resumed_run(std::move(*r.saved), r.dir, scheduler, threads)
                   : prepare_new_run(r.c, r.dir, r.replace, scheduler, threads);
    log = run_logger(r.dir / "mrfluid.log");
    const double time = io::time_unit(r.c);
    Clock::time_point last_line = Clock::now();
    RunHooks hooks;
    hooks.step = [&](const dynamics::Observables& o) {
      r.t = o.t * time;
      r.steps = o.step;
      if (seconds_since(last_line) < 10) return;
      log->info("t = {:.4g} {}, step {} ({} rejected), dt = {:.3g}, mu_eff = {:.6g}", o.t * time,
                io::unit_names(r.c).time, o.step, o.rejected, o.dt * time, o.mu_eff);
      last_line = Clock::now();
    };
    r.last = simulate(*run, *log, hooks);
  } catch (const RunStopped& e) {
    r.stopped = true;
    r.error = e.what();
  } catch (const std::exception& e) {
    r.error = e.what();
    r.config_error = dynamic_cast<const io::ConfigError*>(&e) != nullptr;
    if (log) log->error("{}", r.error);
  }
  r.finished = true;
  done();
}

// "3/15 runs done; seed-05-s1 0.031/0.09 s, ..." for the runs still going.
std::string combined_line(const std::vector<std::unique_ptr<StudyRun>>& runs, double wall) {
  std::size_t done = 0, held = 0;
  std::string going;
  for (const auto& r : runs) {
    if (r->action == StudyRun::Action::hold) {
      ++held;
      continue;
    }
    if (r->finished || r->action == StudyRun::Action::skip) {
      ++done;
      continue;
    }
    char buffer[128];
    std::snprintf(buffer, sizeof buffer, "%s%s %.3g/%.3g %s", going.empty() ? "" : ", ",
                  r->name.c_str(), r->t.load(), r->c.dynamics.t_end * io::time_unit(r->c),
                  io::unit_names(r->c).time.data());
    going += buffer;
  }
  return std::to_string(done) + "/" + std::to_string(runs.size() - held) + " runs done after " +
         human_duration(wall) + (going.empty() ? "" : "; t = " + going);
}

// The runs to do, all at once: one thread each, their parallel work on one scheduler.
// Returns when every run has ended; reports progress in `log`.
void run_all(std::vector<std::unique_ptr<StudyRun>>& runs, int threads, io::CommandLog& log) {
  install_stop_handlers();
  const auto scheduler = std::make_shared<engine::Scheduler>(threads);
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<std::jthread> workers;
  const Clock::time_point start = Clock::now();
  for (auto& r : runs) {
    if (r->action == StudyRun::Action::skip || r->action == StudyRun::Action::hold) continue;
    log.log().info(
        "{}: {} {}", r->name,
        r->action == StudyRun::Action::resume ? "continuing from its checkpoint in" : "starting in",
        r->dir.string());
    workers.emplace_back([&, run = r.get()] {
      execute(*run, scheduler, threads, [&] {
        std::lock_guard lock(mutex);
        changed.notify_all();
      });
    });
  }
  std::vector<bool> reported(runs.size(), false);
  Clock::time_point last_line = start, last_status = start;
  std::unique_lock lock(mutex);
  for (;;) {
    changed.wait_for(lock, std::chrono::milliseconds(500));
    bool all = true;
    for (std::size_t i = 0; i < runs.size(); ++i) {
      StudyRun& r = *runs[i];
      if (r.action == StudyRun::Action::skip || r.action == StudyRun::Action::hold) continue;
      if (!r.finished) {
        all = false;
        continue;
      }
      if (reported[i]) continue;
      reported[i] = true;
      if (r.stopped)
        log.log().warn("{}: {}", r.name, r.error);
      else if (r.error.empty())
        log.log().info("{} done: t = {:.4g} {}, {} steps ({} rejected), mu_eff = {:.6g}, {}",
                       r.name, r.last.t * io::time_unit(r.c), io::unit_names(r.c).time, r.last.step,
                       r.last.rejected, r.last.mu_eff, human_duration(r.last.wall_seconds));
      else
        log.log().error("{} failed: {}", r.name, r.error);
    }
    if (all) break;
    const double wall = seconds_since(start);
    if (log.terminal() && seconds_since(last_status) >= 1) {
      log.status(combined_line(runs, wall));
      last_status = Clock::now();
    }
    if (seconds_since(last_line) >= 10) {
      if (log.terminal())
        log.to_file(combined_line(runs, wall));
      else
        log.log().info("{}", combined_line(runs, wall));
      last_line = Clock::now();
    }
  }
  log.end_status();
  lock.unlock();
  workers.clear();  // joins
}

// The study directory may hold an earlier invocation's study, nothing else.
void check_study_directory(const fs::path& out, const std::vector<std::unique_ptr<StudyRun>>& runs,
                           bool force) {
  std::error_code error;
  if (force || !fs::exists(out, error)) return;
  if (!fs::is_directory(out, error))
    throw io::ConfigError(out.string() + ": exists and is not a directory");
  if (fs::is_empty(out, error) || fs::exists(out / "study.json", error)) return;
  for (const auto& r : runs)
    if (fs::exists(r->dir, error)) return;
  throw io::ConfigError(out.string() +
                        ": not empty and not this study's directory (no study.json, no run of "
                        "it); --force writes into it, or give another --out");
}

// --only: the runs named (<case>[-<tag>]-s<seed>), those of the cases named (<case>, every
// variant) or of a case's variant (<case>-<tag>) are started or continued; every other run
// not yet finished is held, left as it is and out of the tables. Throws io::ConfigError on
// a name that is none of these.
void select_runs(std::vector<std::unique_ptr<StudyRun>>& runs,
                 const std::vector<std::string>& only) {
  const auto matches = [](const StudyRun& r, const std::string& name) {
    return r.name == name || r.stem == name || r.group == name;
  };
  const auto named = [&](const StudyRun& r) {
    return std::any_of(only.begin(), only.end(),
                       [&](const std::string& name) { return matches(r, name); });
  };
  for (const std::string& name : only) {
    const bool known =
        std::any_of(runs.begin(), runs.end(), [&](const auto& r) { return matches(*r, name); });
    if (!known) {
      std::string names;
      for (const auto& r : runs) names += (names.empty() ? "" : ", ") + r->name;
      throw io::ConfigError("mrfluid study: --only " + name +
                            ": not a run or case of this study (its runs: " + names + ")");
    }
  }
  for (auto& r : runs)
    if (!named(*r) && r->action != StudyRun::Action::skip) r->action = StudyRun::Action::hold;
}

// "5 cases x 3 values of dynamics.gap_min x 1 seeds": the study's runs, for the log and --check.
std::string plan_shape(const io::StudyPlan& plan) {
  std::string shape = std::to_string(plan.cases.size()) + " cases x ";
  if (!plan.vary_key.empty())
    shape += std::to_string(plan.variants.size()) + " values of " + plan.vary_key + " x ";
  return shape + std::to_string(plan.seeds.size()) + " seeds";
}

// --check: what the study would run, and with --out what it would do with each directory.
void print_plan(const io::StudyPlan& plan, const std::vector<std::unique_ptr<StudyRun>>& runs,
                bool directories) {
  std::cout << "ok: " << plan.source << (plan.quick ? " --quick" : "") << ": " << runs.size()
            << " runs (" << plan_shape(plan) << ")\n";
  for (const auto& r : runs) {
    std::cout << "  " << r->name << ": ";
    if (r->action == StudyRun::Action::hold) {
      std::cout << "held back (--only)\n";
      continue;
    }
    if (r->action == StudyRun::Action::skip) {
      std::cout << "finished\n";
      continue;
    }
    if (r->action == StudyRun::Action::resume)
      std::cout << "continue from t = " << r->saved->checkpoint.t * io::time_unit(r->c) << " "
                << io::unit_names(r->c).time << " (step " << r->saved->checkpoint.step << ")\n";
    else
      std::cout << (directories ? (r->replace ? "start over" : "start") : "to run") << "; "
                << describe(r->c) << '\n';
  }
}

// study.json's "vary": the key and, per value, its tag; null when nothing varies.
nlohmann::json vary_json(const io::StudyPlan& plan) {
  if (plan.vary_key.empty()) return nullptr;
  nlohmann::json values = nlohmann::json::array(), tags = nlohmann::json::array();
  for (const io::StudyVariant& v : plan.variants) values.push_back(v.value), tags.push_back(v.tag);
  return {{"key", plan.vary_key}, {"values", values}, {"tags", tags}};
}

int run_study(const StudyArgs& args) {
  for (const std::string& s : args.overrides)
    if (s.starts_with("particles.seed"))
      throw io::ConfigError("mrfluid study: --set " + s +
                            ": the seeds are the study file's (`seeds`)");
  const io::StudyPlan plan = io::load_study(args.file, args.quick);
  if (args.out.empty() && !args.check)
    throw io::ConfigError("mrfluid study: --out DIR is required (or --check)");
  const fs::path out = args.out;
  // Every case loaded and every directory checked before anything runs or is written.
  std::vector<std::unique_ptr<StudyRun>> runs;
  std::vector<StudyGroup> groups;
  std::set<std::string> names;
  for (const io::StudyCase& sc : plan.cases)
    for (const io::StudyVariant& v : plan.variants) {
      const std::string prefix = v.tag.empty() ? sc.stem : sc.stem + "-" + v.tag;
      StudyGroup& group = groups.emplace_back(StudyGroup{prefix, {}, sc.stem, v.value});
      for (long seed : plan.seeds) {
        auto r = std::make_unique<StudyRun>();
        r->name = prefix + "-s" + std::to_string(seed);
        r->stem = sc.stem;
        r->group = prefix;
        if (!names.insert(r->name).second)
          throw io::ConfigError(plan.source + ": two runs would be named " + r->name +
                                " (a case's name and a variant's tag run together)");
        r->dir = out / r->name;
        r->c = run_case(plan, sc, v, seed, args.overrides);
        if (seed == plan.seeds.front() && &v == &plan.variants.front())
          for (const std::string& warning : r->c.warnings)
            std::cerr << "mrfluid: warning: " << warning << '\n';
        group.runs.push_back(r->name);
        runs.push_back(std::move(r));
      }
    }
  if (!out.empty()) {
    check_study_directory(out, runs, args.force);
    for (auto& r : runs) plan_directory(*r, args.force);
  }
  if (!args.only.empty()) select_runs(runs, args.only);
  if (args.check) {
    print_plan(plan, runs, !out.empty());
    return 0;
  }

  fs::create_directories(out);
  io::CommandLog log(out / "study.log");
  std::size_t skipped = 0, held = 0;
  for (const auto& r : runs) {
    skipped += r->action == StudyRun::Action::skip;
    held += r->action == StudyRun::Action::hold;
  }
  log.log().info("mrfluid {} study {}{}: {}, {} to run, {} finished already{}", MRFLUID_VERSION,
                 plan.source, plan.quick ? " --quick" : "", plan_shape(plan),
                 runs.size() - skipped - held, skipped,
                 held ? ", " + std::to_string(held) + " held back (--only)" : std::string());
  const Clock::time_point start = Clock::now();
  run_all(runs, args.threads, log);
  if (const int signal = stop_requested()) {
    // Every run still going stopped at a step with its checkpoint: the same command
    // continues them. No tables: the study is not over.
    long stopped = 0;
    for (const auto& r : runs) stopped += r->stopped;
    log.log().warn(
        "mrfluid study stopped by {}: {} runs stopped with a checkpoint each; the same "
        "command continues them",
        signal_name(signal), stopped);
    return 128 + signal;
  }
  std::string failures;
  bool config_only = true;
  for (const auto& r : runs)
    if (!r->error.empty()) {
      failures += "\n  " + r->name + ": " + r->error;
      config_only = config_only && r->config_error;
    }
  if (!failures.empty()) {
    const std::string message = "mrfluid study: runs failed (their logs say more):" + failures;
    if (config_only) throw io::ConfigError(message);
    throw std::runtime_error(message);
  }

  // The tables cover every finished run: held ones are left out, and so is a case with
  // none finished (--only names at least one run, so some run is not held).
  std::vector<fs::path> dirs;
  for (const auto& r : runs)
    if (r->action != StudyRun::Action::hold) dirs.push_back(r->dir);
  for (StudyGroup& g : groups)
    std::erase_if(g.runs, [&](const std::string& name) {
      return std::any_of(runs.begin(), runs.end(), [&](const auto& r) {
        return r->name == name && r->action == StudyRun::Action::hold;
      });
    });
  std::erase_if(groups, [](const StudyGroup& g) { return g.runs.empty(); });
  nlohmann::json analysis = analyze_runs(dirs, 0);
  for (nlohmann::json& run : analysis["runs"]) {
    const auto summary =
        nlohmann::json::parse(read_text(fs::path(run["dir"].get<std::string>()) / "summary.json"));
    run["mu_eff_final"] = summary["final"]["mu_eff"];  // what the gap_min study reports
    run["wall_seconds"] = summary["wall_seconds"];     // of the whole run, all invocations
    // Where that time went (study.md's last table): the engine's own timers, summed over
    // the invocations as the wall time is.
    run["work"] = summary["work"];
    run["accepted"] = summary["accepted"], run["rejected"] = summary["rejected"];
  }
  const nlohmann::json about = {{"mrfluid_version", MRFLUID_VERSION},
                                {"study", plan.source},
                                {"quick", plan.quick},
                                {"seeds", plan.seeds},
                                {"overrides", plan.overrides},
                                {"vary", vary_json(plan)},
                                {"only", args.only},
                                {"runs_held", held},
                                {"command_line_overrides", args.overrides},
                                {"scale", plan.scale},
                                {"threads", engine::Scheduler(args.threads).threads()},
                                {"runs_started", runs.size() - skipped - held},
                                {"wall_seconds", seconds_since(start)}};
  const nlohmann::json results = study_results(analysis, groups, about);
  write_file_atomically(out / "study.json", results.dump(2) + "\n");
  write_file_atomically(out / "study.md", study_markdown(results));
  log.log().info("wrote {} and {}", (out / "study.json").string(), (out / "study.md").string());
  if (args.figures) {
    plot_analysis(analysis, out / "figures", "png,svg", {}, out / "study.json");
    log.log().info("figures in {}", (out / "figures").string());
  }
  return 0;
}

}  // namespace

Command add_study_command(CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* study = app.add_subcommand(
      "study",
      "Run every case x seed (x value of its [vary] key) of a study file at the same time on "
      "one scheduler (or continue them), then fit mu_eff(t) and E(t), the spread over seeds and "
      "t1 against the area fraction, writing study.json, study.md and figures/ into --out DIR");
  study->add_option("study", args->file, "study file (TOML; docs/config.md, \"Study files\")")
      ->required();
  study->add_option("--out,-o", args->out,
                    "the study's directory (runs in DIR/<case>[-<value's name>]-s<seed>); "
                    "required unless --check");
  study->add_flag("--check", args->check,
                  "check the study file and its cases (and --out, if given) without running; "
                  "prints each run and what would be done with it");
  study
      ->add_option("--set", args->overrides,
                   "override a key of every case: section.key=value (repeatable; after the "
                   "study file's own)")
      ->allow_extra_args(false);
  study
      ->add_option("--threads", args->threads,
                   "worker threads of the shared scheduler (0: all cores)")
      ->check(CLI::NonNegativeNumber);
  study
      ->add_option("--only", args->only,
                   "start or continue only these runs (<case>[-<name>]-s<seed>), cases "
                   "(<case>) or one value of a case (<case>-<name>); "
                   "the others not yet finished are left as they are and out of the tables "
                   "(repeatable, or comma-separated)")
      ->delimiter(',')
      ->allow_extra_args(false);
  study->add_flag("--quick", args->quick,
                  "the study file's [quick] variant: fewer particles, a short time");
  study->add_flag("--force", args->force,
                  "replace run directories that hold something else than this study's runs");
  study->add_flag("!--no-figures", args->figures, "skip the figures (no Python needed)");
  return {study, [args] { return run_study(*args); }};
}

}  // namespace mrf::app
