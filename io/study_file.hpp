#pragma once
// A study file: the TOML list of case files, random seeds and overrides that `mrfluid study`
// runs as one experiment (the seed's five area fractions times a few seeds, SPEC §6), with
// a [quick] variant that CI can afford, and optionally one key varied over a list of values
// (a sweep: gap_min, the field, the permeability), each value a run of every case and seed. Checked
// like a case file: unknown keys, types and ranges are ConfigErrors naming file:line:column and the
// key; every override is checked against the case schema (docs/config.md, "Study files").
//
//   mrf::io::StudyPlan plan = mrf::io::load_study("examples/seed-study.toml", quick);
//   for (auto& c : plan.cases) for (long seed : plan.seeds) run(c.file, plan.overrides, seed);
#include <filesystem>
#include <string>
#include <vector>

namespace mrf::io {

/// One case of the study: a case file and where the study file names it.
struct StudyCase {
  std::filesystem::path file;  ///< relative paths resolved against the study file's folder
  std::string where;           ///< "study.toml:3:10", for messages about this case
  std::string stem;            ///< the file name without .toml: the runs' directory prefix
};

/// One value of the study's [vary] key: the override it adds and the tag its runs carry.
struct StudyVariant {
  std::string value;     ///< as TOML ("3e-08", "\"panel\""); empty when nothing varies
  std::string tag;       ///< in the runs' names, <case>-<tag>-s<seed>; empty when nothing varies
  std::string override;  ///< "<key>=<value>"; empty when nothing varies
};

/// What `mrfluid study` runs: every case with every variant and every seed
/// (particles.seed), each with the same overrides and its variant's.
struct StudyPlan {
  std::string source;  ///< the study file, for messages
  std::vector<StudyCase> cases;
  std::vector<long> seeds;  ///< distinct, >= 0
  /// "section.key=value" as `--set` takes them: the study's `set`, then (quick) [quick]'s.
  std::vector<std::string> overrides;
  /// (quick) particles.count is multiplied by this and domain.size by its square root, so
  /// that every case keeps its area fraction with fewer particles; 1 otherwise.
  double scale = 1;
  std::string where_scale;  ///< where [quick] gives scale, for messages
  bool quick = false;
  /// [vary]'s key ("dynamics.gap_min"), or empty; then `variants` is one empty variant.
  std::string vary_key;
  std::vector<StudyVariant> variants{StudyVariant{}};
};

/// Reads and checks `file`; with `quick`, [quick]'s cases, seeds, scale and vary replace the
/// top-level ones where given and its `set` follows the top-level `set`. Throws ConfigError
/// (a missing case file included).
StudyPlan load_study(const std::filesystem::path& file, bool quick);

/// The same from text; `source_name` stands for the file (and its folder for the cases).
StudyPlan parse_study(std::string_view toml_text, std::string_view source_name, bool quick);

}  // namespace mrf::io
