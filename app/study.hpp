#pragma once
// The results of `mrfluid study` (docs/seed-study.md): from the analysis of its runs
// (run_analysis.hpp, one fit of mu_eff(t) and E(t) per run, SPEC §5), per case the mean
// and spread of A, t1 and C over the seeds, and across cases the power laws
// t1 = A phi^(-n) + C (seed eq. 4.2) of the case means, weighted by their standard errors;
// beside them the seed's values of SPEC §6. As JSON (study.json) and Markdown (study.md).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mrf::app {

/// The runs of one case (and one value of the study's varied key): its name and the names
/// of its run directories (one per seed).
struct StudyGroup {
  std::string name;
  std::vector<std::string> runs;
  std::string case_name = {};  ///< the case file's stem
  std::string variant = {};    ///< the varied key's value (as TOML), empty if none varies
};

/// study.json: `analysis` is analyze_runs() of every run of the study; `groups` says which
/// runs belong to which case; `about` (study file, quick, overrides, vary, wall time, ...)
/// is copied in as is. Where the study varies a key (about["vary"]), the power laws across
/// area fractions are fitted per value (`power_law_by_value`; `power_law` is the first
/// value's) and `mu_eff_against` tables μ_eff at t_end per case against the values.
nlohmann::json study_results(const nlohmann::json& analysis, const std::vector<StudyGroup>& groups,
                             const nlohmann::json& about);

/// study.md: the tables of study_results, the seed's values beside ours.
std::string study_markdown(const nlohmann::json& results);

}  // namespace mrf::app
