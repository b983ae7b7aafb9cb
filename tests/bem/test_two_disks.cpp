// Two disks along and across the field, free space (SPEC §3.1, §3.3): signs, the two
// force formulas against each other, virtual work, and the convergence of both
// discretizations measured from successive refinements.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/solver.hpp>
#include <numbers>
#include <vector>

using namespace mrf::bem;

namespace {

Problem pair(double gap, double mu_r, bool along) {
  Particle a{.x = 0.1, .y = -0.2, .radius = 1, .mu_r = mu_r}, b = a;
  (along ? b.y : b.x) += 2 + gap;
  return {.domain = Domain::free_space, .H0 = 1, .particles = {a, b}};
}

double force_on_second(const Problem& p, Discretization d, int n, bool along, double acc = 1e-12) {
  Solver s(p, {.discretization = d, .nodes_per_particle = n, .accuracy = acc, .threads = 2});
  const auto r = s.solve();
  REQUIRE(r.converged);
  return r.forces[1][along ? 1 : 0];
}

}  // namespace

TEST_CASE("two disks: attraction along the field, repulsion across; formulas agree") {
  for (double mu_r : {10.0, 2000.0})
    for (double gap : {1.0, 0.1, 0.04, 0.01})
      for (bool along : {true, false}) {
        CAPTURE(mu_r);
        CAPTURE(gap);
        CAPTURE(along);
        const auto p = pair(gap, mu_r, along);
        Solver s(p, {.accuracy = 1e-8, .threads = 2});
        const auto r = s.solve();
        REQUIRE(r.converged);
        const int c = along ? 1 : 0;
        // Second disk sits at +y (along) or +x (across) of the first.
        if (along)
          CHECK(r.forces[1][c] < 0);
        else
          CHECK(r.forces[1][c] > 0);
        for (int k = 0; k < 2; ++k)
          for (int i = 0; i < 2; ++i)
            CHECK(r.forces_stress[k][i] ==
                  doctest::Approx(r.forces[k][i]).epsilon(1e-6).scale(std::abs(r.forces[1][c])));
        // Newton's third law and zero-mean densities.
        CHECK(r.forces[0][c] == doctest::Approx(-r.forces[1][c]).epsilon(1e-7));
        for (int k = 0; k < 2; ++k) {
          double q = 0, scale = 0;
          for (auto i = s.particle_begin(k); i < s.particle_end(k); ++i)
            q += s.weights()[i] * s.densities()[i],
                scale += s.weights()[i] * std::abs(s.densities()[i]);
          CHECK(std::abs(q) < 1e-8 * scale);
        }
        CHECK(r.error_estimate < 1e-8);
      }
}

TEST_CASE("two disks at 4% gap, mu_r = 2000: the auto resolution meets its accuracy") {
  for (bool along : {true, false}) {
    const auto p = pair(0.04, 2000, along);
    const double ref = force_on_second(p, Discretization::fourier, 320, along, 1e-13);
    for (double acc : {1e-4, 1e-6, 1e-8}) {
      Solver s(p, {.accuracy = acc, .threads = 2});
      const auto r = s.solve();
      CAPTURE(acc);
      CAPTURE(r.nodes_per_particle[0]);
      CHECK(std::abs(r.forces[1][along ? 1 : 0] - ref) < acc * std::abs(ref));
      if (acc == 1e-6) CHECK(r.nodes_per_particle[0] <= 128);  // the goal
    }
  }
}

TEST_CASE("fourier converges exponentially, the seed's panels at least as O(N^-2)") {
  // The gaps and contrasts, each with its own refinement range.
  for (double mu_r : {10.0, 2000.0})
    for (double gap : {1.0, 0.1, 0.04, 0.01}) {
      CAPTURE(mu_r);
      CAPTURE(gap);
      const auto p = pair(gap, mu_r, true);
      const double ref = force_on_second(p, Discretization::fourier, 384, true, 1e-13);
      // Fourier: each `step` more nodes cut the error by at least the predicted
      // rho^step / 2 (rho from the bipolar foci), until rounding. Wide gaps converge in
      // a few nodes, so they are refined in smaller steps to be measured at all.
      const double rho = fourier_decay(gap);
      const int step = std::clamp(8 * int(std::log(1e-4) / std::log(rho) / 8), 8, 16);
      std::vector<double> err;
      for (int n = step; n <= 160; n += step)
        err.push_back(std::abs(force_on_second(p, Discretization::fourier, n, true) - ref));
      int checked = 0;
      for (std::size_t i = 1; i < err.size(); ++i)
        if (err[i - 1] > 1e-10 * std::abs(ref)) {
          CAPTURE(i);
          CHECK(err[i] < 2 * std::pow(rho, step) * err[i - 1] + 1e-12 * std::abs(ref));
          ++checked;
        }
      CHECK(checked >= 3);
      // Panels: the order measured between successive doublings, in the asymptotic
      // range, which starts once a panel is no wider than a third of the gap (below
      // about a tenth of it the force can even have the wrong sign; perf/RESULTS.md).
      int n0 = 8;
      while (2 * std::numbers::pi / n0 > gap / 3) n0 *= 2;
      std::vector<double> perr;
      for (int n : {n0, 2 * n0, 4 * n0})
        perr.push_back(std::abs(force_on_second(p, Discretization::panel, n, true) - ref));
      CHECK(perr[0] < 1e-2 * std::abs(ref));  // the range really is asymptotic
      for (std::size_t i = 1; i < perr.size(); ++i) {
        if (perr[i - 1] < 1e-11 * std::abs(ref)) break;  // converged to rounding
        const double order = std::log2(perr[i - 1] / std::max(perr[i], 1e-300));
        CAPTURE(order);
        CHECK(order >= 2);
      }
    }
}

TEST_CASE("virtual work: the force is the derivative of the co-energy (SPEC §3.3)") {
  // Free space: F_k = -1/2 mu0 H0 d(sum_j m_jy)/dX_k, by central differences.
  for (bool along : {true, false}) {
    const auto p = pair(0.3, 100, along);
    const SolverOptions opt{.accuracy = 1e-11, .threads = 2};
    const auto r = Solver(p, opt).solve();
    const double h = 1e-3;
    for (int c = 0; c < 2; ++c) {
      auto shifted = [&](double d) {
        auto q = p;
        (c ? q.particles[1].y : q.particles[1].x) += d;
        const auto rq = Solver(q, opt).solve();
        return rq.dipoles[0][1] + rq.dipoles[1][1];
      };
      const double dm = (shifted(h) - shifted(-h)) / (2 * h);
      const double Fvw = -0.5 * dm;
      CAPTURE(along);
      CAPTURE(c);
      CHECK(r.forces[1][c] ==
            doctest::Approx(Fvw).epsilon(1e-5).scale(std::abs(r.forces[1][along ? 1 : 0])));
    }
  }
}

TEST_CASE("cluster preconditioner: a chain within one block converges at once, same answer") {
  Problem p{.domain = Domain::free_space, .H0 = 1};
  for (int i = 0; i < 8; ++i)
    p.particles.push_back({.x = 0.013 * i, .y = i * 2.04, .radius = 1, .mu_r = 2000});
  const auto plain = Solver(p, {.accuracy = 1e-8, .threads = 2}).solve();  // off by default
  // Eight particles at this accuracy have more unknowns than the default cap.
  const auto pre =
      Solver(p, {.accuracy = 1e-8, .cluster_gap = 0.25, .cluster_unknowns = 1 << 20, .threads = 2})
          .solve();
  const auto capped = Solver(p, {.accuracy = 1e-8, .cluster_gap = 0.25, .threads = 2}).solve();
  CHECK(capped.clusters >= 2);
  CHECK(capped.largest_cluster < 8);
  CHECK(capped.gmres_iterations < plain.gmres_iterations);
  CHECK(pre.clusters == 1);
  CHECK(pre.largest_cluster == 8);
  CHECK(plain.clusters == 0);
  CHECK(pre.gmres_iterations <= 2);
  CHECK(plain.gmres_iterations > 10);
  double fmax = 0;
  for (const auto& f : plain.forces) fmax = std::max(fmax, std::hypot(f[0], f[1]));
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    for (int c = 0; c < 2; ++c) {
      CHECK(std::abs(pre.forces[k][c] - plain.forces[k][c]) < 1e-8 * fmax);
      CHECK(std::abs(capped.forces[k][c] - plain.forces[k][c]) < 1e-8 * fmax);
    }
}

TEST_CASE("cluster preconditioner: blocks of a cluster that kept its shape are reused") {
  Problem p{.domain = Domain::free_space, .H0 = 1};
  for (int i = 0; i < 4; ++i)
    p.particles.push_back({.x = 0.013 * i, .y = i * 2.04, .radius = 1, .mu_r = 2000});
  p.particles.push_back({.x = 10, .y = 0, .radius = 1, .mu_r = 2000});
  p.particles.push_back({.x = 10.3, .y = 2.05, .radius = 1, .mu_r = 2000});
  const SolverOptions opt{
      .accuracy = 1e-8, .cluster_gap = 0.25, .cluster_unknowns = 1 << 20, .threads = 2};
  Solver first(p, opt);
  const auto r0 = first.solve();
  REQUIRE(r0.clusters == 2);
  // The chain translated as a whole, the pair sheared by more than reuse_shift.
  Problem q = p;
  for (int i = 0; i < 4; ++i) q.particles[i].x += 0.3, q.particles[i].y -= 0.2;
  q.particles[5].x += 0.1;
  SolverOptions lend = opt;
  lend.reuse_preconditioner = first.preconditioner();
  const auto reused = Solver(q, lend).solve();
  const auto fresh = Solver(q, opt).solve();
  CHECK(reused.reused_clusters == 1);
  CHECK(fresh.reused_clusters == 0);
  // The chain's block is the same matrix up to round-off: the iterations do not change.
  CHECK(reused.gmres_iterations == fresh.gmres_iterations);
  lend.cluster_reuse_shift = -1;
  CHECK(Solver(q, lend).solve().reused_clusters == 0);
  double fmax = 0;
  for (const auto& f : fresh.forces) fmax = std::max(fmax, std::hypot(f[0], f[1]));
  for (std::size_t k = 0; k < q.particles.size(); ++k)
    for (int c = 0; c < 2; ++c)
      CHECK(std::abs(reused.forces[k][c] - fresh.forces[k][c]) < 1e-8 * fmax);
}

TEST_CASE("two disks at 4% gap: twice the resolution doubles the nodes and squares the error") {
  // The forces converge like C rho^n in the nodes n (discretization.cpp), so doubling n
  // at a fixed accuracy takes the relative error e to about e^2 / C: far below e.
  for (bool along : {true, false}) {
    CAPTURE(along);
    const auto p = pair(0.04, 2000, along);
    const double ref = force_on_second(p, Discretization::fourier, 320, along, 1e-13);
    const double acc = 1e-3;
    double error[2] = {0, 0};
    int nodes[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
      // The GMRES tolerance and the FMM accuracy stay at acc's; only the nodes change.
      Solver s(p, {.resolution = 1.0 + i, .accuracy = acc, .tolerance = 1e-12, .threads = 2});
      const auto r = s.solve();
      REQUIRE(r.converged);
      error[i] = std::abs(r.forces[1][along ? 1 : 0] - ref) / std::abs(ref);
      nodes[i] = r.nodes_per_particle[0];
    }
    CAPTURE(error[0]);
    CAPTURE(error[1]);
    CHECK(nodes[1] == 2 * nodes[0]);
    CHECK(error[0] < acc);
    CHECK(error[1] < 1e-3 * error[0]);
  }
}

TEST_CASE("the solver refuses a resolution that is not a number > 0") {
  const auto p = pair(0.5, 10, true);
  for (double bad : {0.0, -1.0, std::nan("")}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(Solver(p, {.resolution = bad}), std::invalid_argument);
  }
}
