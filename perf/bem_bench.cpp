// Benchmark of one boundary-integral solve (issue 3): random particles in the seed's
// container (SPEC §6), mu_r = 2000, minimum gap 0.04 R. Reports unknowns, GMRES
// iterations, seconds per solve and per iteration, and that iteration's cost in FMM
// evaluations of the same points measured in the same run. JSON on stdout.
//
//   build/bin/bem_bench --count 1024 --accuracy 1e-4 --threads 2 --repeat 3
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/engine/memory.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <nlohmann/json.hpp>
#include <random>

namespace {

using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// Random sequential addition with gaps >= gap to every other particle and the walls.
mrf::bem::Problem random_box(int count, double gap, unsigned seed, double mu_r,
                             double fraction = 0) {
  mrf::bem::Problem p{.domain = mrf::bem::Domain::box, .Lx = 158.0, .Ly = 66.67, .H0 = 1};
  if (fraction > 0) {  // the seed's aspect ratio, scaled to this area fraction
    const double s = std::sqrt(count * M_PI / (fraction * p.Lx * p.Ly));
    p.Lx *= s, p.Ly *= s;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(1 + gap, p.Lx - 1 - gap), uy(1 + gap, p.Ly - 1 - gap);
  for (long tries = 0; int(p.particles.size()) < count; ++tries) {
    if (tries > 10000000) throw std::runtime_error("could not place the particles");
    const double x = ux(rng), y = uy(rng);
    bool ok = true;
    for (const auto& q : p.particles)
      if (std::hypot(q.x - x, q.y - y) < 2 + gap) {
        ok = false;
        break;
      }
    if (ok) p.particles.push_back({.x = x, .y = y, .radius = 1, .mu_r = mu_r});
  }
  return p;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  mrf::engine::keep_freed_memory();  // engine/memory.hpp
  CLI::App app{"mrfluid boundary-integral solve benchmark"};
  int count = 170, threads = 1, repeat = 3;
  double accuracy = 1e-4, gap = 0.04, mu_r = 2000;
  unsigned seed = 1;
  double tolerance = 0, cluster_gap = 0, fraction = 0, resolution = 1;
  bool reference = false, solve_only = false, no_mean_completion = false, no_cross_checks = false,
       no_relax = false, no_circle_series = false;
  std::string disc = "fourier", positions;
  int cluster_size = 8, nodes = 0;
  std::size_t cluster_unknowns = 256;
  app.add_option("--count", count, "particles");
  app.add_option("--accuracy", accuracy, "target force accuracy");
  app.add_option("--threads", threads, "worker threads");
  app.add_option("--repeat", repeat, "solves (median reported)");
  app.add_option("--gap", gap, "minimum gap in radii");
  app.add_option("--mu-r", mu_r, "relative permeability");
  app.add_option("--seed", seed, "placement seed");
  app.add_option("--discretization", disc, "fourier | panel");
  app.add_option("--nodes", nodes,
                 "nodes (panels) per particle, the same on every particle (0: chosen from "
                 "the accuracy and each particle's gap; panel: 64)");
  app.add_option("--resolution", resolution,
                 "multiplies every particle's nodes (2: twice the resolution)");
  app.add_option(
      "--cluster-gap", cluster_gap,
      "preconditioner clusters within this gap, R (0: none, the default; 0.25 joins pairs)");
  app.add_option("--fraction", fraction,
                 "area fraction: the box, of the seed's aspect ratio, scaled to it (0: the "
                 "seed's box, whatever the count)");
  app.add_option("--cluster-size", cluster_size, "largest preconditioner cluster, particles");
  app.add_option("--cluster-unknowns", cluster_unknowns,
                 "largest preconditioner cluster, unknowns");
  app.add_option("--positions", positions,
                 "centres in R (x,y per line) in the seed's box instead of a random placement, "
                 "e.g. a clustered state from a run");
  app.add_option("--tolerance", tolerance, "GMRES tolerance (0: the solver's default)");
  app.add_flag("--no-cross-checks", no_cross_checks,
               "skip the second force and mu_eff formulas (stress, flux), as the time "
               "stepper's inner stages do");
  app.add_flag("--no-relax", no_relax,
               "every GMRES product at the full FMM accuracy (to measure what inexact GMRES "
               "saves)");
  app.add_flag("--no-mean-completion", no_mean_completion,
               "solve without the mean-mode completion (to measure what it saves)");
  app.add_flag("--no-circle-series", no_circle_series,
               "the particles' near field as point sums plus the near matrix's corrections "
               "(the path before 2026-12-25), not each circle's series in the FMM");
  app.add_flag("--reference", reference,
               "also solve at accuracy/1000 (fourier) and report the force error against it");
  app.add_flag("--solve-only", solve_only,
               "skip the FMM evaluations the ratios are measured against, to profile the "
               "solve alone (the ratios are then null)");
  CLI11_PARSE(app, argc, argv);

  auto problem = random_box(positions.empty() ? count : 0, gap, seed, mu_r, fraction);
  if (!positions.empty()) {
    for (const auto& c : mrf::io::read_positions(positions))
      problem.particles.push_back({.x = c[0], .y = c[1], .radius = 1, .mu_r = mu_r});
    count = int(problem.particles.size());
  }
  const auto sched = std::make_shared<mrf::engine::Scheduler>(threads);
  std::vector<double> setup, solve, fmm_eval, fmm_eval_loose;
  mrf::bem::SolveResult last;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = clock_type::now();
    mrf::bem::Solver solver(problem, {.discretization = mrf::bem::parse_discretization(disc),
                                      .nodes_per_particle = nodes,
                                      .resolution = resolution,
                                      .accuracy = accuracy,
                                      .tolerance = tolerance,
                                      .cluster_gap = cluster_gap,
                                      .cluster_size = cluster_size,
                                      .cluster_unknowns = cluster_unknowns,
                                      .mean_completion = !no_mean_completion,
                                      .relax_products = !no_relax,
                                      .circle_series = !no_circle_series,
                                      .cross_checks = !no_cross_checks,
                                      .scheduler = sched});
    setup.push_back(since(t0));
    t0 = clock_type::now();
    last = solver.solve();
    solve.push_back(since(t0));
    if (solve_only) continue;
    // One FMM evaluation of the same points (potential and gradient of charges
    // everywhere) at the accuracy of the solver's exact products, for the ratio; and,
    // for comparison with tables before 2026-12-17, at 0.01 accuracy, the solver's FMM
    // accuracy when the GMRES tolerance was accuracy / 10 (the tolerance has since
    // tightened with the number of particles, and with it the solver's FMM).
    const auto z = solver.nodes();
    std::vector<double> x(z.size()), y(z.size()), q(z.size(), 1.0), u(z.size());
    std::vector<std::complex<double>> g(z.size());
    for (std::size_t i = 0; i < z.size(); ++i) x[i] = z[i][0], y[i] = z[i][1];
    auto time_fmm = [&](double eps) {
      mrf::FmmEvaluator fmm(sched, {x, y}, {}, {.eps = eps});
      fmm.evaluate({.charge = q}, u, g);  // warm
      const auto t1 = clock_type::now();
      for (int k = 0; k < 3; ++k) fmm.evaluate({.charge = q}, u, g);
      return since(t1) / 3;
    };
    fmm_eval.push_back(time_fmm(last.fmm_accuracy));
    fmm_eval_loose.push_back(time_fmm(std::clamp(0.01 * accuracy, 1e-14, 1e-3)));
  }
  const double t_solve = median(solve), t_fmm = solve_only ? NAN : median(fmm_eval),
               t_fmm_loose = solve_only ? NAN : median(fmm_eval_loose);
  int nmin = 1 << 30, nmax = 0;
  std::size_t particle_unknowns = 0;
  for (int n : last.nodes_per_particle)
    nmin = std::min(nmin, n), nmax = std::max(nmax, n), particle_unknowns += std::size_t(n);
  nlohmann::json j{
      {"count", count},
      {"area_fraction", count * M_PI / (problem.Lx * problem.Ly)},
      {"accuracy", accuracy},
      {"discretization", disc},
      {"threads", threads},
      {"unknowns", last.unknowns},
      {"wall_unknowns", last.unknowns - particle_unknowns},
      {"nodes_per_particle_min", nmin},
      {"nodes_per_particle_max", nmax},
      {"gmres_iterations", last.gmres_iterations},
      {"operator_products", last.operator_products},
      {"relax_products", !no_relax},
      {"circle_series", !no_circle_series},
      {"mean_fmm_terms", last.mean_fmm_terms},
      {"cluster_gap", cluster_gap},
      {"resolution", resolution},
      {"cluster_size", cluster_size},
      {"cluster_unknowns", cluster_unknowns},
      {"positions", positions},
      {"mean_completion", !no_mean_completion},
      {"cross_checks", !no_cross_checks},
      {"clusters", last.clusters},
      {"largest_cluster", last.largest_cluster},
      {"residual", last.residual},
      {"mu_eff", *last.mu_eff},
      {"mu_eff_flux", last.mu_eff_flux ? nlohmann::json(*last.mu_eff_flux) : nlohmann::json()},
      {"error_estimate", last.error_estimate},
      {"setup_seconds", median(setup)},
      {"solve_seconds", t_solve},
      {"seconds_per_iteration", last.times.matvec / std::max(1, last.gmres_iterations)},
      {"fmm_accuracy", last.fmm_accuracy},
      {"fmm_evaluation_seconds", t_fmm},
      {"solve_in_fmm_evaluations", (median(setup) + t_solve) / t_fmm},
      {"fmm_evaluation_seconds_at_0.01_accuracy", t_fmm_loose},
      {"solve_in_fmm_evaluations_at_0.01_accuracy", (median(setup) + t_solve) / t_fmm_loose},
      {"iteration_in_fmm_evaluations",
       last.times.matvec / std::max(1, last.gmres_iterations) / t_fmm},
      {"times",
       {{"discretize", last.times.discretize},
        {"fmm_setup", last.times.fmm_setup},
        {"near_field", last.times.near_field},
        {"preconditioner", last.times.preconditioner},
        {"setup", last.times.setup},
        {"gmres", last.times.gmres},
        {"matvec", last.times.matvec},
        {"block_solves", last.times.block_solves},
        {"observables", last.times.observables}}}};
  if (reference) {
    // Force error: max_k |F_k - F_ref_k| / max_k |F_ref_k|, the reference a Fourier solve
    // at a thousandth of the accuracy, its near field the other way (point sums and
    // corrections), so that it checks the circles' series too.
    const auto ref =
        mrf::bem::Solver(problem,
                         {.accuracy = accuracy * 1e-3, .circle_series = false, .scheduler = sched})
            .solve();
    double num = 0, den = 0;
    for (std::size_t k = 0; k < ref.forces.size(); ++k) {
      num = std::max(num, std::hypot(last.forces[k][0] - ref.forces[k][0],
                                     last.forces[k][1] - ref.forces[k][1]));
      den = std::max(den, std::hypot(ref.forces[k][0], ref.forces[k][1]));
    }
    j["force_error"] = num / den;
    j["mu_eff_error"] = std::abs(*last.mu_eff - *ref.mu_eff);
  }
  std::cout << j.dump() << std::endl;
}
