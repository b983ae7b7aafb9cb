#pragma once
// summary.json of `mrfluid run`, written once the run has finished: what was run (the
// merged configuration, versions), in which units, and how it went (steps, wall time,
// final observables). docs/output.md lists the fields.
#include <cstddef>
#include <filesystem>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/config.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace mrf::app {

/// What the run command counted beyond the simulation's observables.
struct RunRecord {
  std::size_t frames = 0;  ///< trajectory frames written
  int threads = 0;         ///< --threads (0: all cores)
  double wall_seconds = 0;
  std::string started, finished;  ///< UTC, ISO 8601
  /// The run's observables.csv, read back for the fits of SPEC §5 (`fits`); none if empty.
  std::filesystem::path observables_csv;
};

/// `work`: where the run's time went (solves, GMRES iterations, seconds by stage); `fits`:
/// mu_eff(t) and E(t) fitted as `mrfluid analyze` does (run_analysis.hpp).
nlohmann::json run_summary(const io::Case& c, const dynamics::Observables& last,
                           const dynamics::Simulation::Work& work, const RunRecord& record);

/// The current time, UTC, as "2024-05-01T12:00:00Z".
std::string utc_now();

}  // namespace mrf::app
