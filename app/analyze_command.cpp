// mrfluid analyze DIR...: the fits of SPEC §5 for the output directories of `mrfluid run`,
// mu_eff(t) and E(t) per run and t1(phi) across runs, printed as a table, or as JSON on
// stdout (--json) or in a file (--out FILE). docs/analysis.md describes both.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "output_dir.hpp"
#include "run_analysis.hpp"

namespace mrf::app {

namespace {

struct AnalyzeArgs {
  AnalysisOptions runs;
  bool json = false;
  std::string out;
};

int run_analyze(const AnalyzeArgs& args) {
  const nlohmann::json analysis = args.runs.analyze();
  // Written only once whole, so a failure never leaves a partial object behind.
  if (!args.out.empty()) write_file_atomically(args.out, analysis.dump(2) + "\n");
  if (args.json)
    std::cout << analysis.dump() << '\n';
  else
    std::cout << analysis_table(analysis);
  return 0;
}

}  // namespace

void AnalysisOptions::add_to(CLI::App& command) {
  command.add_option("dirs", dirs, "output directories of mrfluid run")->required();
  command.add_option("--t-min", t_min,
                     "fit only the rows with t >= T, in each run's time unit (tau or s), to "
                     "leave out an initial transient");
}

nlohmann::json AnalysisOptions::analyze() const {
  return analyze_runs(std::vector<std::filesystem::path>(dirs.begin(), dirs.end()), t_min);
}

Command add_analyze_command(CLI::App& app) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* analyze = app.add_subcommand(
      "analyze",
      "Fit mu_eff(t) = A (1 - exp(-t/t1)) + C and E(t) = A exp(-t/t1) + C per run, and "
      "t1(phi) = A phi^-n + C across runs (SPEC §5), with standard errors");
  args->runs.add_to(*analyze);
  analyze->add_flag("--json", args->json,
                    "print the analysis as one JSON object instead of the table");
  analyze->add_option("--out,-o", args->out, "also write the analysis as JSON into FILE");
  return {analyze, [args] { return run_analyze(*args); }};
}

}  // namespace mrf::app
