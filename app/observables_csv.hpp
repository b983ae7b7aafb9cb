#pragma once
// observables.csv of `mrfluid run`: one row per accepted step of the dynamics, in the
// case's unit system (times in s and lengths in m when si), flushed row by row so that
// the file is complete up to the last step after a crash. The header is the first line;
// the columns and their units are in docs/output.md and in summary.json.
#include <filesystem>
#include <fstream>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/config.hpp>
#include <string_view>
#include <utility>
#include <vector>

namespace mrf::app {

/// The header line, without its newline.
inline constexpr std::string_view kObservablesHeader =
    "step,t,dt,mu_eff,mu_eff_flux,kinetic_energy,min_gap,lyapunov,gmres_iterations,"
    "gmres_residual,rejected,clusters,mean_cluster,largest_cluster,bond_orientation,"
    "wall_seconds";

/// (column, unit) for every column of the header, in the case's unit system: "tau" or
/// "s" for t, "R" or "m" for min_gap, "1" for a pure number, ... (for summary.json).
std::vector<std::pair<std::string_view, std::string_view>> observables_units(const io::Case& c);

class ObservablesCsv {
 public:
  /// Creates `file` (replacing one) and writes the header. Throws std::runtime_error.
  ObservablesCsv(const std::filesystem::path& file, const io::Case& c);

  /// The file of a run continued from a checkpoint at `last_step` (mrfluid run --resume):
  /// keeps the header and the rows of steps 1 ... last_step, drops the rows written after
  /// the checkpoint (and a row a crash cut short), and appends after them. Throws
  /// io::ConfigError naming the file if rows up to last_step are missing.
  static ObservablesCsv resume(const std::filesystem::path& file, const io::Case& c,
                               long last_step);

  /// One row; mu_eff and mu_eff_flux are left empty in free space, where they do not
  /// exist. Throws std::runtime_error if the write fails.
  void append(const dynamics::Observables& o);

  const std::filesystem::path& path() const { return file_; }

 private:
  ObservablesCsv(const std::filesystem::path& file, const io::Case& c, std::ios::openmode mode);

  std::filesystem::path file_;
  std::ofstream out_;
  bool box_;
  double time_, length_, energy_, kinetic_energy_;  // units of the case (io/units.hpp)
};

}  // namespace mrf::app
