// A host program embedding mrfluid (docs/embedding.md): a few iron disks placed at random
// in a box under a vertical field, one solve (forces, mu_eff), then a short run of the
// overdamped dynamics with a callback after every accepted step. Exits 0 only if the
// results are sane, so CI can run it as a test of the installed package.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <mrfluid/mrfluid.hpp>

namespace {

int fail(const char* what) {
  std::fprintf(stderr, "embed: FAILED: %s\n", what);
  return 1;
}

int run() {
  std::printf("mrfluid %.*s\n", int(mrf::version_string.size()), mrf::version_string.data());

  // The system, in reduced units (SPEC §4.2): lengths in particle radii, field in H0.
  constexpr double L = 24;
  mrf::bem::Problem problem{.domain = mrf::bem::Domain::box, .Lx = L, .Ly = L, .H0 = 1};
  problem.particles = mrf::dynamics::random_placement(L, L, /*count=*/8, /*radius=*/1,
                                                      /*mu_r=*/2000, /*gap=*/0.5, /*seed=*/7);

  // One pool of threads for the solve and the simulation alike.
  auto scheduler = std::make_shared<mrf::engine::Scheduler>(2);
  const mrf::bem::SolverOptions solver{.accuracy = 1e-4, .scheduler = scheduler};

  // One solve of the initial configuration.
  mrf::bem::Solver once(problem, solver);
  const mrf::bem::SolveResult result = once.solve();
  std::printf("solve: %zu unknowns, %d GMRES iterations, mu_eff = %.6f (flux: %.6f)\n",
              result.unknowns, result.gmres_iterations, *result.mu_eff, *result.mu_eff_flux);
  for (std::size_t k = 0; k < problem.particles.size(); ++k)
    std::printf("  particle %zu at (%6.2f, %6.2f): force (%+.3e, %+.3e)\n", k,
                problem.particles[k].x, problem.particles[k].y, result.forces[k][0],
                result.forces[k][1]);
  if (!result.converged) return fail("GMRES did not converge");
  if (!(*result.mu_eff > 1)) return fail("mu_eff of iron disks in oil should exceed 1");
  for (const auto& f : result.forces)
    if (!std::isfinite(f[0]) || !std::isfinite(f[1])) return fail("a force is not finite");

  // A short run: the callback sees every accepted step.
  mrf::dynamics::Simulation sim(problem, solver, {.t_end = 2.0});
  long calls = 0;
  sim.run([&](const mrf::dynamics::Simulation& s, const mrf::dynamics::Observables& o) {
    ++calls;
    std::printf("step %3ld  t = %.4f  dt = %.4f  mu_eff = %.6f  min gap = %.3f  x0 = %.4f\n",
                o.step, o.t, o.dt, o.mu_eff, o.min_gap, s.problem().particles[0].x);
  });

  const mrf::dynamics::Observables& end = sim.observables();
  if (calls == 0 || calls != end.step) return fail("the callback did not see every step");
  if (!sim.done() || std::abs(end.t - 2.0) > 1e-9) return fail("the run did not reach t_end");
  if (!(end.mu_eff > 1)) return fail("mu_eff after the run should exceed 1");
  double moved = 0;
  for (std::size_t k = 0; k < problem.particles.size(); ++k)
    moved = std::max(moved, std::hypot(sim.problem().particles[k].x - problem.particles[k].x,
                                       sim.problem().particles[k].y - problem.particles[k].y));
  if (!(moved > 0)) return fail("no particle moved");
  if (sim.magnetic_forces().size() != problem.particles.size()) return fail("forces missing");
  std::printf("ok: %ld steps to t = %.2f, mu_eff %.6f -> %.6f, largest displacement %.4f R\n",
              end.step, end.t, *result.mu_eff, end.mu_eff, moved);
  return 0;
}

}  // namespace

int main() {
  try {
    return run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embed: %s\n", e.what());
    return 1;
  }
}
