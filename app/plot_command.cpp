// mrfluid plot DIR...: the figures of the seed (microstructure snapshots, mu_eff(t), E(t),
// t1 against the area fraction) for the output directories of `mrfluid run`. The fits come
// from the same analysis as `mrfluid analyze` (written into FIGDIR/analysis.json); the
// drawing is app/mrfluid_plot.py, run by a Python with h5py and matplotlib
// (docs/analysis.md).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mrfluid/io/config_error.hpp>
#include <sstream>
#include <stdexcept>

#include "command.hpp"
#include "output_dir.hpp"
#include "run_analysis.hpp"

extern char** environ;

namespace mrf::app {

namespace {

namespace fs = std::filesystem;

struct PlotArgs {
  AnalysisOptions runs;
  std::string out = "figures";
  std::string formats = "png,svg";
  std::vector<double> times;
};

// Runs argv[0] (looked up in PATH) and waits for it; quiet sends its output to /dev/null.
// Returns the exit status, or -1 if it could not be started or did not exit normally.
int run_program(const std::vector<std::string>& args, bool quiet) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int failed = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (failed) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

// A Python that imports h5py and matplotlib: $MRFLUID_PYTHON if set (and then only it),
// else the one CMake found at build time, /usr/bin/python3 (Debian's python3-h5py and
// python3-matplotlib are for it), python3 in PATH.
std::string find_python() {
  std::vector<std::string> candidates;
  if (const char* chosen = std::getenv("MRFLUID_PYTHON"); chosen && *chosen)
    candidates = {chosen};
  else
    candidates = {MRFLUID_PLOT_PYTHON, "/usr/bin/python3", "python3"};
  for (const std::string& python : candidates)
    if (!python.empty() && run_program({python, "-c", "import h5py, matplotlib"}, true) == 0)
      return python;
  std::string tried;
  for (const std::string& python : candidates)
    if (!python.empty()) tried += (tried.empty() ? "" : ", ") + python;
  throw std::runtime_error(
      "mrfluid plot needs a Python with h5py and matplotlib (Debian: python3-h5py, "
      "python3-matplotlib); none of " +
      tried + " imports them (MRFLUID_PYTHON names another)");
}

// mrfluid_plot.py: installed in ../share/mrfluid beside bin/, else in the source tree.
fs::path find_script() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  std::vector<fs::path> candidates;
  if (!error)
    candidates.push_back(exe.parent_path().parent_path() / "share/mrfluid/mrfluid_plot.py");
  candidates.emplace_back(MRFLUID_PLOT_SCRIPT);
  for (const fs::path& script : candidates)
    if (fs::is_regular_file(script)) return script;
  throw std::runtime_error("mrfluid_plot.py not found (looked in " + candidates.front().string() +
                           (candidates.size() > 1 ? " and " + candidates.back().string() : "") +
                           ")");
}

void check_formats(const std::string& formats) {
  std::istringstream list(formats);
  std::string format;
  int count = 0;
  while (std::getline(list, format, ','))
    if (format != "png" && format != "svg" && format != "pdf")
      throw io::ConfigError("mrfluid plot: --format " + formats + ": '" + format +
                            "' is not one of png, svg, pdf");
    else
      ++count;
  if (count == 0) throw io::ConfigError("mrfluid plot: --format is empty; give png, svg or pdf");
}

int run_plot(const PlotArgs& args) {
  check_formats(args.formats);
  plot_analysis(args.runs.analyze(), args.out, args.formats, args.times);
  return 0;
}

}  // namespace

void plot_analysis(const nlohmann::json& analysis, const fs::path& out, const std::string& formats,
                   const std::vector<double>& times, const fs::path& study) {
  const std::string python = find_python();
  const fs::path script = find_script();
  fs::create_directories(out);
  const fs::path analysis_file = out / "analysis.json";
  write_file_atomically(analysis_file, analysis.dump(2) + "\n");
  std::vector<std::string> command = {
      python,  script.string(), "--analysis", analysis_file.string(),
      "--out", out.string(),    "--format",   formats};
  if (!times.empty()) {
    std::string list;
    for (double t : times) {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g", t);
      list += (list.empty() ? "" : ",") + std::string(buffer);
    }
    command.insert(command.end(), {"--times", list});
  }
  if (!study.empty()) command.insert(command.end(), {"--study", study.string()});
  const int status = run_program(command, false);
  if (status != 0)
    throw std::runtime_error(script.string() + " failed (exit status " + std::to_string(status) +
                             "; its message is above)");
}

Command add_plot_command(CLI::App& app) {
  auto args = std::make_shared<PlotArgs>();
  CLI::App* plot = app.add_subcommand(
      "plot",
      "Draw the seed's figures for runs: snapshots coloured by cluster, mu_eff(t) and E(t) "
      "with their fits, t1 against the area fraction (needs python3-h5py, python3-matplotlib)");
  args->runs.add_to(*plot);
  plot->add_option("--out,-o", args->out, "directory for the figures and analysis.json")
      ->capture_default_str();
  plot->add_option("--format", args->formats, "comma-separated: png, svg, pdf")
      ->capture_default_str();
  plot->add_option("--times", args->times,
                   "snapshot times in each run's time unit, comma-separated (default: the "
                   "first, middle and last frame)")
      ->delimiter(',');
  return {plot, [args] { return run_plot(*args); }};
}

}  // namespace mrf::app
