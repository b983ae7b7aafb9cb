#pragma once
// A case file: the TOML description of one simulation case (units, domain, field,
// particles, solver, dynamics, output), read into the bem::Problem, bem::SolverOptions and
// dynamics::DynamicsOptions it stands for. The keys, their units and defaults are in
// io/schema.hpp and docs/config.md. Values in SI are converted to the reduced units of
// SPEC §4.2 (lengths in R, field in H0, time in tau); the scales are kept so results can be
// converted back (io/units.hpp).
//
//   std::vector<std::string> sets = {"solver.accuracy=1e-4"};
//   mrf::io::Case c = mrf::io::load_case("case.toml", sets);   // throws ConfigError
//   auto result = mrf::bem::Solver(c.problem, c.solver).solve();
#include <filesystem>
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/io/config_error.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mrf::io {

/// What a case is loaded for: a key that only one command needs (dynamics.t_end) is
/// required only for it.
enum class Purpose { solve, run };

/// [output] of the case file: what `mrfluid run` writes (docs/output.md).
struct OutputOptions {
  int every = 1;      ///< a trajectory frame every this many accepted steps
  int dimension = 2;  ///< 2, or 3: z = 0 added to the trajectory's vectors
  /// A checkpoint every this many accepted steps or wall seconds, whichever comes first.
  int checkpoint_every_steps = 100;
  double checkpoint_seconds = 600;
};

struct Case {
  enum class Units { reduced, si };
  Units units = Units::reduced;
  double length_unit_m = 0;       ///< R in metres (si only): the particle radius
  double field_unit_A_per_m = 0;  ///< H0 in A/m (si only)
  double time_unit_s = 0;         ///< tau in seconds (si only; io::tau_seconds)
  bem::Problem problem;           ///< in reduced units (lengths / R, field / H0)
  bem::SolverOptions solver;      ///< threads and scheduler left at their defaults
  /// In reduced units (times / tau, lengths / R). t_end is 0 when the case gives none
  /// (allowed for Purpose::solve only).
  dynamics::DynamicsOptions dynamics;
  /// The material constants that give time and kinetic energy an SI scale. Read in si
  /// only; in reduced units they keep the schema's defaults and are not used.
  double reynolds = 0, viscosity_Pa_s = 0, particle_density_kg_m3 = 0;
  OutputOptions output;
  std::string source;  ///< the case file's name, for messages
  /// The merged configuration (file plus overrides, as given, no defaults filled in) as
  /// TOML text, for summaries and for recording with results; the same as JSON.
  std::string merged_config, merged_config_json;
  /// Keys given that do not apply (domain.size with a free domain), one message each.
  std::vector<std::string> warnings;
};

/// Reads and checks `file`; `overrides` are "section.key=value" strings (the mrfluid
/// command's --set) applied before any check. A positions file is looked up relative to
/// the case file's directory; particles.count places particles at random
/// (dynamics::random_placement). Ends with validate_case(). Throws ConfigError.
Case load_case(const std::filesystem::path& file, std::span<const std::string> overrides = {},
               Purpose purpose = Purpose::solve);

/// The same from text; `source_name` stands for the file in messages, and its directory
/// is where a relative particles.file is looked up.
Case parse_case(std::string_view toml_text, std::string_view source_name,
                std::span<const std::string> overrides = {}, Purpose purpose = Purpose::solve);

/// The geometric checks of bem::validate (overlaps, particles outside the box or touching
/// a wall), rethrown as ConfigError naming the case file. For a Case changed after loading.
void validate_case(const Case& c);

}  // namespace mrf::io
