#pragma once
// What `mrfluid solve` reports about one solve: the JSON object of --json, and the short
// summary for a terminal. Forces and dipoles are converted to the case's unit system
// (io/units.hpp); mu_eff is dimensionless in both, and null in free space.
#include <iosfwd>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/io/config.hpp>
#include <nlohmann/json.hpp>

namespace mrf::app {

/// {"unknowns", "gmres_iterations", "residual", "converged", "mu_eff", "mu_eff_flux",
///  "forces", "forces_stress", "dipoles", "nodes_per_particle", "error_estimate", "times",
///  "units"}; docs/config.md describes each.
nlohmann::json solve_json(const io::Case& c, const bem::SolveResult& result);

/// Seconds by stage: {"discretize", "fmm_setup", "near_field", "preconditioner", "setup"
/// (the wall time of the four, the FMM plan built beside the near field), "gmres",
/// "matvec" and "block_solves" (parts of gmres), "observables", "total" (setup + gmres +
/// observables)}; of one solve or summed over many.
nlohmann::json solve_times_json(const bem::SolveTimes& t);

/// A few lines: the case, the solve's size and convergence, mu_eff, forces per particle
/// (the first 10).
void print_solve_summary(std::ostream& out, const io::Case& c, const bem::SolveResult& result);

}  // namespace mrf::app
