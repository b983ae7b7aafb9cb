#pragma once
// A subcommand of the mrfluid command. Each lives in its own file (solve_command.cpp, and
// later run, analyze, plot, study) with one add_*_command function that registers its
// options on the top-level CLI and returns how to run it; main.cpp lists them all.
#include <filesystem>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace mrf::app {

struct Command {
  CLI::App* cli = nullptr;   ///< the subcommand, owned by the top-level app
  std::function<int()> run;  ///< runs it after parsing; returns the exit status
};

/// mrfluid solve CASE.toml [--json] [--threads N] [--set section.key=value ...]
Command add_solve_command(CLI::App& app);

/// mrfluid run CASE.toml --out DIR [--threads N] [--set section.key=value ...] [--force]
/// mrfluid run --check CASE.toml
Command add_run_command(CLI::App& app);

/// mrfluid analyze DIR... [--t-min T] [--json] [--out FILE]
Command add_analyze_command(CLI::App& app);

/// mrfluid plot DIR... [--out FIGDIR] [--format png,svg] [--times T,...] [--t-min T]
Command add_plot_command(CLI::App& app);

/// mrfluid study STUDY.toml --out DIR [--threads N] [--quick] [--set section.key=value ...]
Command add_study_command(CLI::App& app);

/// The figures of `mrfluid plot` for `analysis` (analyze_runs' JSON) in `out`, with the
/// analysis written beside them as analysis.json (plot_command.cpp; mrfluid study uses it,
/// and passes its study.json as `study` for the figure of a [vary] study's sweep).
/// Throws std::runtime_error when no Python with h5py and matplotlib is found or the
/// script fails.
void plot_analysis(const nlohmann::json& analysis, const std::filesystem::path& out,
                   const std::string& formats = "png,svg", const std::vector<double>& times = {},
                   const std::filesystem::path& study = {});

}  // namespace mrf::app
