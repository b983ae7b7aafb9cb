#pragma once
// A case file: the TOML description of one simulation case (units, domain, field,
// particles, solver), read into the bem::Problem and bem::SolverOptions it stands for.
// The keys, their units and defaults are in io/schema.hpp and docs/config.md. Values in SI
// are converted to the reduced units of SPEC §4.2 (lengths in R, field in H0); the scales
// are kept so results can be converted back (io/units.hpp).
//
//   std::vector<std::string> sets = {"solver.accuracy=1e-4"};
//   mrf::io::Case c = mrf::io::load_case("case.toml", sets);   // throws ConfigError
//   auto result = mrf::bem::Solver(c.problem, c.solver).solve();
#include <filesystem>
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/io/config_error.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mrf::io {

struct Case {
  enum class Units { reduced, si };
  Units units = Units::reduced;
  double length_unit_m = 0;       ///< R in metres (si only): the particle radius
  double field_unit_A_per_m = 0;  ///< H0 in A/m (si only)
  bem::Problem problem;           ///< in reduced units (lengths / R, field / H0)
  bem::SolverOptions solver;      ///< threads and scheduler left at their defaults
  std::string source;             ///< the case file's name, for messages
  /// The merged configuration (file plus overrides, as given, no defaults filled in) as
  /// TOML text, for summaries and for recording with results.
  std::string merged_config;
  /// Keys given that do not apply (domain.size with a free domain), one message each.
  std::vector<std::string> warnings;
};

/// Reads and checks `file`; `overrides` are "section.key=value" strings (the mrfluid
/// command's --set) applied before any check. A positions file is looked up relative to
/// the case file's directory. Ends with validate_case(). Throws ConfigError.
Case load_case(const std::filesystem::path& file, std::span<const std::string> overrides = {});

/// The same from text; `source_name` stands for the file in messages, and its directory
/// is where a relative particles.file is looked up.
Case parse_case(std::string_view toml_text, std::string_view source_name,
                std::span<const std::string> overrides = {});

/// The geometric checks of bem::validate (overlaps, particles outside the box or touching
/// a wall), rethrown as ConfigError naming the case file. For a Case changed after loading.
void validate_case(const Case& c);

}  // namespace mrf::io
