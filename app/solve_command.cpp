// mrfluid solve: one magnetostatic solve of a case file (SPEC §2-3), reported as one JSON
// object (--json) or a short summary.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "case_options.hpp"
#include "command.hpp"
#include "solve_report.hpp"

namespace mrf::app {

namespace {

struct SolveArgs {
  CaseOptions case_options;
  bool json = false;
};

int run_solve(const SolveArgs& args) {
  const io::Case c = args.case_options.load();
  bem::SolverOptions options = c.solver;
  options.threads = args.case_options.threads;

  std::optional<bem::Solver> solver;
  try {
    solver.emplace(c.problem, options);
  } catch (const std::invalid_argument& e) {
    // The solver rejects what validate_case let through (or options): still the case's fault.
    throw io::ConfigError(c.source + ": " + e.what());
  }
  const bem::SolveResult result = solver->solve();
  if (!result.converged)
    std::cerr << "mrfluid: warning: GMRES did not converge in " << result.gmres_iterations
              << " iterations (residual " << result.residual << ")\n";

  // The whole output is formatted before anything is written, so an error can never leave
  // half a JSON object on stdout.
  std::string text;
  if (args.json) {
    text = solve_json(c, result).dump() + '\n';
  } else {
    std::ostringstream summary;
    print_solve_summary(summary, c, result);
    text = summary.str();
  }
  std::cout << text << std::flush;
  return 0;
}

}  // namespace

Command add_solve_command(CLI::App& app) {
  auto args = std::make_shared<SolveArgs>();
  CLI::App* solve = app.add_subcommand(
      "solve", "Solve the magnetostatic problem of a case once: forces, dipoles, mu_eff");
  args->case_options.add_to(*solve);
  solve->add_flag("--json", args->json, "print one JSON object on stdout");
  return {solve, [args] { return run_solve(*args); }};
}

}  // namespace mrf::app
