#pragma once
// The analysis of finished (or interrupted) runs, shared by `mrfluid analyze`, `mrfluid
// plot` and summary.json: read a run's observables.csv back, fit mu_eff(t) and E(t) of
// SPEC §5 per run, and t1(phi) across runs (dynamics/relaxation_fit.hpp), as JSON and as a
// table. docs/analysis.md describes the fields.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace mrf::app {

/// The options that select and cut the runs, shared by `mrfluid analyze` and `plot`: the
/// run directories and --t-min.
struct AnalysisOptions {
  std::vector<std::string> dirs;
  double t_min = 0;
  /// Adds the positional DIR... and --t-min to `command`; *this must outlive the parse.
  void add_to(CLI::App& command);
  /// analyze_runs of the directories.
  nlohmann::json analyze() const;
};

/// The columns of observables.csv that SPEC §5 fits, in the run's units (docs/output.md).
struct ObservableSeries {
  std::vector<double> t, mu_eff, kinetic_energy;
  bool has_mu_eff = false;  ///< false in free space, where the column is empty
};

/// Reads observables.csv; throws std::runtime_error naming file and line for a missing
/// column, a short row or a field that is not a number.
ObservableSeries read_observables(const std::filesystem::path& csv);

/// {"mu_eff": fit, "kinetic_energy": fit} of the rows with t >= t_min; a fit that cannot
/// be made (too few points, free space) is {"model": ..., "error": why}. `time_unit` and
/// `energy_unit` label the parameters.
nlohmann::json relaxation_fits(const ObservableSeries& s, double t_min,
                               const std::string& time_unit, const std::string& energy_unit);

/// The analysis of run directories (each with config.toml and observables.csv): per run
/// its area fraction and both fits, and the power laws t1(phi) across runs. Throws
/// io::ConfigError for a directory that is not a run's or a bad config.toml,
/// std::runtime_error for a garbled observables.csv. Fits that fail are reported in the
/// JSON and, as warnings, on stderr.
nlohmann::json analyze_runs(const std::vector<std::filesystem::path>& dirs, double t_min);

/// t1 ≈ A phi^(−n) without an offset (a line in log–log) as JSON: {"model", "A", "n",
/// "points", "rss", "status", "weighted"}, or {"model", "error"} where it cannot be fitted.
/// Weighted by `sigma` when every run or case has one (> 0), as the law with C is.
nlohmann::json power_law_without_offset(const std::vector<double>& phi,
                                        const std::vector<double>& t1,
                                        const std::vector<double>& sigma,
                                        const std::string& time_unit);

/// The human-readable table of analyze_runs' result.
std::string analysis_table(const nlohmann::json& analysis);

}  // namespace mrf::app
