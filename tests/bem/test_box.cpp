// Particles in the seed's container with phi = H0 (Ly - y) on the walls (SPEC §1, §3.2):
// mu_eff by both formulas, symmetry, virtual work in the box, the dilute limit, and a
// square array approaching the Rayleigh-method value for infinite arrays.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/bem/solver.hpp>
#include <numbers>

using namespace mrf::bem;
using std::numbers::pi;

TEST_CASE("empty box: mu_eff = 1 exactly, the wall flux to the accuracy asked") {
  for (double acc : {1e-4, 1e-8}) {
    const Problem p{.domain = Domain::box, .Lx = 20, .Ly = 10, .H0 = 2};
    const auto r = Solver(p, {.accuracy = acc, .threads = 2}).solve();
    CHECK(*r.mu_eff == 1.0);
    CHECK(*r.mu_eff_flux == doctest::Approx(1.0).epsilon(acc));
  }
}

TEST_CASE("a centred disk feels no force; the two mu_eff formulas agree") {
  const Problem p{.domain = Domain::box,
                  .Lx = 12,
                  .Ly = 8,
                  .H0 = 1,
                  .particles = {{.x = 6, .y = 4, .radius = 1, .mu_r = 2000}}};
  const auto r = Solver(p, {.accuracy = 1e-8, .threads = 2}).solve();
  for (int c = 0; c < 2; ++c) CHECK(std::abs(r.forces[0][c]) < 1e-8);
  CHECK(*r.mu_eff > 1.05);
  CHECK(*r.mu_eff_flux == doctest::Approx(*r.mu_eff).epsilon(1e-7));
  // The seed's panels keep the symmetry too: the walls carry only the particles' image
  // field (solver.cpp, rhs()), not the wall data, so no panel rule breaks it. (Once they
  // carried the wall data, and the force fell as O(h^2); now it is 3e-12, 4e-15 and
  // 5e-16 at 64, 128 and 256 panels, round-off, and an order measured on it was noise.)
  for (int n : {64, 128, 256}) {
    const auto q = Solver(p, {.discretization = Discretization::panel,
                              .nodes_per_particle = n,
                              .accuracy = 1e-8,
                              .threads = 2})
                       .solve();
    CAPTURE(n);
    for (int c = 0; c < 2; ++c) CHECK(std::abs(q.forces[0][c]) < 1e-8);
    CHECK(*q.mu_eff_flux == doctest::Approx(*q.mu_eff).epsilon(1e-5));
    CHECK(*q.mu_eff == doctest::Approx(*r.mu_eff).epsilon(2e-5));
  }
}

TEST_CASE("box virtual work: F = 1/2 H0^2 |Omega0| d mu_eff / dX (SPEC §3.3)") {
  const Problem p{.domain = Domain::box,
                  .Lx = 10,
                  .Ly = 8,
                  .H0 = 1,
                  .particles = {{.x = 4.0, .y = 3.0, .radius = 1, .mu_r = 50},
                                {.x = 4.6, .y = 5.2, .radius = 1, .mu_r = 50},
                                {.x = 7.5, .y = 1.3, .radius = 1, .mu_r = 50}}};
  const SolverOptions opt{.accuracy = 1e-9, .threads = 2};
  const auto r = Solver(p, opt).solve();
  const double h = 2e-3;
  for (int k : {1, 2})
    for (int c = 0; c < 2; ++c) {
      auto mu = [&](double d) {
        auto q = p;
        (c ? q.particles[k].y : q.particles[k].x) += d;
        return *Solver(q, opt).solve().mu_eff;
      };
      const double F = 0.5 * p.area() * (mu(h) - mu(-h)) / (2 * h);
      CAPTURE(k);
      CAPTURE(c);
      CHECK(r.forces[k][c] == doctest::Approx(F).epsilon(1e-5).scale(1.0));
      CHECK(r.forces_stress[k][c] == doctest::Approx(r.forces[k][c]).epsilon(1e-8).scale(1.0));
    }
}

TEST_CASE("dilute limit: one disk in a growing box approaches Maxwell Garnett") {
  double last = 1;
  for (double L : {20.0, 40.0, 80.0}) {
    const Problem p{.domain = Domain::box,
                    .Lx = L,
                    .Ly = L,
                    .H0 = 1,
                    .particles = {{.x = L / 2, .y = L / 2, .radius = 1, .mu_r = 2000}}};
    const auto r = Solver(p, {.accuracy = 1e-8, .threads = 2}).solve();
    const double lambda = p.particles[0].contrast(), a = pi / (L * L);
    const double mg = (1 + lambda * a) / (1 - lambda * a);
    // The induced dipole tends to the free-space -2 lambda pi R^2 H0 as the walls recede.
    const double rel = std::abs(*r.mu_eff - mg) / (mg - 1);
    CAPTURE(L);
    CHECK(rel < last);
    CHECK(rel < 20 / (L * L) * 4);  // walls at distance L/2: image corrections ~ (R / (L/2))^2
    CHECK(*r.mu_eff_flux == doctest::Approx(*r.mu_eff).epsilon(1e-7));
    last = rel;
  }
}

TEST_CASE("square arrays approach the Rayleigh-method value as the columns grow") {
  // Perrins, McKenzie & McPhedran (1979), square array of cylinders, area fraction f:
  // eps = 1 - 2f / (T + f - 0.305827 f^4 T / (T^2 - 1.402958 f^8) - 0.013362 f^8),
  // T = (1 + mu_r) / (1 - mu_r) = -1/lambda. Dirichlet side walls are not the periodic
  // cell's Neumann ones: the box value converges to it from one side, as 1/columns.
  const double mu_r = 10, lambda = (mu_r - 1) / (mu_r + 1), f = 0.3;
  const double T = -1 / lambda;
  const double rayleigh =
      1 - 2 * f /
              (T + f - 0.305827 * std::pow(f, 4) * T / (T * T - 1.402958 * std::pow(f, 8)) -
               0.013362 * std::pow(f, 8));
  const double s = std::sqrt(pi / f);  // cell side for unit radius
  double last_gap = 1e9;
  for (int n : {2, 4, 8}) {
    Problem p{.domain = Domain::box, .Lx = n * s, .Ly = n * s, .H0 = 1};
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        p.particles.push_back({.x = (i + 0.5) * s, .y = (j + 0.5) * s, .radius = 1, .mu_r = mu_r});
    const auto r = Solver(p, {.accuracy = 1e-6, .threads = 2}).solve();
    const double gap = *r.mu_eff - rayleigh;
    CAPTURE(n);
    CAPTURE(*r.mu_eff);
    CAPTURE(rayleigh);
    CHECK(std::abs(gap) < last_gap);
    CHECK(*r.mu_eff_flux == doctest::Approx(*r.mu_eff).epsilon(1e-5));
    if (n == 8) CHECK(std::abs(gap) / (rayleigh - 1) < 0.1);
    last_gap = std::abs(gap);
  }
}

namespace {

// Random sequential placement, gaps >= 0.04 R to each other and the walls.
Problem random_box(int count, double Lx, double Ly, unsigned seed) {
  Problem p{.domain = Domain::box, .Lx = Lx, .Ly = Ly, .H0 = 1};
  unsigned s = seed;
  auto uniform = [&] {
    s = s * 1664525u + 1013904223u;
    return (s >> 8) / double(1 << 24);
  };
  while (int(p.particles.size()) < count) {
    const double x = 1.04 + uniform() * (Lx - 2.08), y = 1.04 + uniform() * (Ly - 2.08);
    bool ok = true;
    for (const auto& q : p.particles) ok = ok && std::hypot(q.x - x, q.y - y) >= 2.04;
    if (ok) p.particles.push_back({.x = x, .y = y, .radius = 1, .mu_r = 2000});
  }
  return p;
}

}  // namespace

TEST_CASE("many particles: the forces meet the accuracy asked, warm starts converge at once") {
  const auto p = random_box(40, 24, 16, 7);  // area fraction 0.33
  const auto ref = Solver(p, {.accuracy = 1e-9, .threads = 2}).solve();
  double fmax = 0;
  for (const auto& f : ref.forces) fmax = std::max(fmax, std::hypot(f[0], f[1]));
  for (double acc : {1e-3, 1e-4, 1e-6}) {
    Solver s(p, {.accuracy = acc, .threads = 2});
    const auto r = s.solve();
    double err = 0;
    for (std::size_t k = 0; k < r.forces.size(); ++k)
      err = std::max(
          err, std::hypot(r.forces[k][0] - ref.forces[k][0], r.forces[k][1] - ref.forces[k][1]));
    CAPTURE(acc);
    CAPTURE(r.gmres_iterations);
    CHECK(err < acc * fmax);
    CHECK(std::abs(*r.mu_eff - *ref.mu_eff) < acc);
    CHECK(std::abs(*r.mu_eff_flux - *ref.mu_eff) < acc);
    // Started from its own solution GMRES has nothing left to do; from a slightly moved
    // configuration's solution (the dynamics' case) it needs fewer iterations.
    const std::vector<double> x(s.densities().begin(), s.densities().end());
    CHECK(s.solve(x).gmres_iterations <= 1);
    auto q = p;
    for (auto& particle : q.particles) particle.x += 1e-5;
    Solver moved(q, {.accuracy = acc, .threads = 2});
    const auto cold = moved.solve();
    REQUIRE(cold.unknowns == x.size());  // a shift this small keeps the discretization
    const auto warm = moved.solve(x);
    CHECK(warm.gmres_iterations < cold.gmres_iterations);
    CHECK(warm.converged);
  }
}

TEST_CASE("the circles' series in the FMM against point sums and the near matrix") {
  // Two ways to the same exact integrals near the particles: each circle's series in the
  // FMM (the default) and the nodes as points corrected by the near matrix. Each is
  // checked against the other's solve at a thousandth of the accuracy.
  const auto p = random_box(40, 24, 16, 7);  // area fraction 0.33
  for (bool series : {true, false}) {
    CAPTURE(series);
    const auto ref = Solver(p, {.accuracy = 1e-9, .circle_series = !series, .threads = 2}).solve();
    double fmax = 0;
    for (const auto& f : ref.forces) fmax = std::max(fmax, std::hypot(f[0], f[1]));
    for (double acc : {1e-3, 1e-6}) {
      CAPTURE(acc);
      const auto r = Solver(p, {.accuracy = acc, .circle_series = series, .threads = 2}).solve();
      double err = 0;
      for (std::size_t k = 0; k < r.forces.size(); ++k)
        err = std::max(
            err, std::hypot(r.forces[k][0] - ref.forces[k][0], r.forces[k][1] - ref.forces[k][1]));
      CHECK(err < acc * fmax);
      CHECK(std::abs(*r.mu_eff - *ref.mu_eff) < acc);
      CHECK(std::abs(*r.mu_eff_flux - *ref.mu_eff) < acc);
      double sterr = 0;  // the stress formula of the forces, too (SPEC §3.1)
      for (std::size_t k = 0; k < r.forces.size(); ++k)
        sterr = std::max(sterr, std::hypot(r.forces_stress[k][0] - ref.forces[k][0],
                                           r.forces_stress[k][1] - ref.forces[k][1]));
      CHECK(sterr < acc * fmax);
    }
  }
}

TEST_CASE("mean completion: no more iterations, the same forces, zero-mean densities") {
  const auto p = random_box(300, 60, 50, 3);  // area fraction 0.31
  const double acc = 1e-3;
  Solver with(p, {.accuracy = acc, .threads = 2});
  Solver without(p, {.accuracy = acc, .mean_completion = false, .threads = 2});
  const auto a = with.solve(), b = without.solve();
  REQUIRE(a.converged);
  REQUIRE(b.converged);
  MESSAGE("GMRES iterations with the completion " << a.gmres_iterations << ", without "
                                                  << b.gmres_iterations);
  // What the completion saves depends on the configuration: nothing here, and on 1024
  // random particles at 1e-3 (bem_bench, seeds 1-3) 22, 1 and 3 iterations, the 22 where
  // without it the relaxed products' errors in the mean modes (eigenvalue 5e-4) made
  // GMRES restart. It must never cost iterations.
  CHECK(a.gmres_iterations <= b.gmres_iterations);
  double fmax = 0, diff = 0;
  for (std::size_t k = 0; k < a.forces.size(); ++k) {
    fmax = std::max(fmax, std::hypot(b.forces[k][0], b.forces[k][1]));
    diff = std::max(diff,
                    std::hypot(a.forces[k][0] - b.forces[k][0], a.forces[k][1] - b.forces[k][1]));
  }
  CHECK(diff < acc * fmax);
  // The net charge of every particle (zero for the exact densities) is no larger with
  // the completion than without it, and at the level of the GMRES tolerance.
  auto net_charge = [&](const Solver& s) {
    double worst = 0, scale = 0;
    for (std::size_t k = 0; k < p.particles.size(); ++k) {
      double q = 0, qa = 0;
      for (std::size_t t = s.particle_begin(k); t < s.particle_end(k); ++t)
        q += s.weights()[t] * s.densities()[t], qa += s.weights()[t] * std::abs(s.densities()[t]);
      worst = std::max(worst, std::abs(q)), scale = std::max(scale, qa);
    }
    return worst / scale;
  };
  MESSAGE("largest net charge / largest |charge| with " << net_charge(with) << ", without "
                                                        << net_charge(without));
  CHECK(net_charge(with) <= net_charge(without));
  CHECK(net_charge(with) < acc / std::sqrt(300.0));
}

TEST_CASE("inexact GMRES: relaxed products, the same residual and forces, fewer terms") {
  const auto p = random_box(300, 60, 50, 3);  // area fraction 0.31
  const double acc = 1e-6;
  Solver relaxed(p, {.accuracy = acc, .threads = 2});
  Solver exact(p, {.accuracy = acc, .relax_products = false, .threads = 2});
  const auto a = relaxed.solve(), b = exact.solve();
  REQUIRE(a.converged);  // the exact residual b - A x, at the full FMM accuracy
  REQUIRE(b.converged);
  MESSAGE("iterations relaxed " << a.gmres_iterations << ", exact " << b.gmres_iterations
                                << "; expansion terms per product " << a.mean_fmm_terms
                                << " against " << b.mean_fmm_terms);
  CHECK(a.gmres_iterations <= b.gmres_iterations + 1);
  CHECK(a.mean_fmm_terms < 0.75 * b.mean_fmm_terms);
  double fmax = 0, diff = 0;
  for (std::size_t k = 0; k < a.forces.size(); ++k) {
    fmax = std::max(fmax, std::hypot(b.forces[k][0], b.forces[k][1]));
    diff = std::max(diff,
                    std::hypot(a.forces[k][0] - b.forces[k][0], a.forces[k][1] - b.forces[k][1]));
  }
  MESSAGE("largest force difference / largest force " << diff / fmax);
  CHECK(diff < 0.1 * acc * fmax);
  CHECK(std::abs(*a.mu_eff - *b.mu_eff) < 0.1 * acc);
  CHECK(std::abs(*a.mu_eff_flux - *b.mu_eff) < acc);
  // From a nearby solution the residual starts small, so every product is relaxed.
  auto q = p;
  for (auto& particle : q.particles) particle.x += 1e-4;
  Solver moved(q, {.accuracy = acc, .threads = 2});
  const auto warm = moved.solve(relaxed.density_field());
  REQUIRE(warm.converged);
  MESSAGE("warm: " << warm.gmres_iterations << " iterations, " << warm.mean_fmm_terms
                   << " terms per product");
  CHECK(warm.mean_fmm_terms < a.mean_fmm_terms);
}

TEST_CASE("GMRES iterations do not grow with the number of particles at a fixed area fraction") {
  // 64 and 512 random particles at phi = 0.3 in boxes of the seed's aspect ratio, one
  // GMRES tolerance for both (the default one tightens as 1/sqrt(M)). Measured with
  // bem_bench --fraction 0.3: 17 and 17 iterations here, and 21-24 for 170 ... 2048
  // particles at 1e-4 (docs/bem.md).
  auto iterations = [](int count) {
    const double area = count * pi / 0.3, aspect = 158.0 / 66.67;
    const auto p = random_box(count, std::sqrt(area * aspect), std::sqrt(area / aspect), 1);
    const auto r = Solver(p, {.accuracy = 1e-3, .tolerance = 1e-5, .threads = 2}).solve();
    REQUIRE(r.converged);
    return r.gmres_iterations;
  };
  const int small = iterations(64), large = iterations(512);
  MESSAGE("GMRES iterations: 64 particles " << small << ", 512 particles " << large);
  CHECK(large <= small + 2);
}

TEST_CASE("1 and 2 threads give the same solve, bitwise") {
  // Every reduction (FMM passes, dot products, Gram-Schmidt blocks, observables) is
  // blocked independently of the thread count, so the results are too.
  const auto p = random_box(60, 30, 20, 5);
  Solver one(p, {.accuracy = 1e-4, .threads = 1});
  Solver two(p, {.accuracy = 1e-4, .threads = 2});
  const auto a = one.solve(), b = two.solve();
  REQUIRE(a.unknowns == b.unknowns);
  CHECK(a.gmres_iterations == b.gmres_iterations);
  CHECK(a.residual == b.residual);
  CHECK(*a.mu_eff == *b.mu_eff);
  CHECK(*a.mu_eff_flux == *b.mu_eff_flux);
  std::size_t differ = 0;
  for (std::size_t t = 0; t < a.unknowns; ++t) differ += one.densities()[t] != two.densities()[t];
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    for (int i = 0; i < 2; ++i)
      differ +=
          (a.forces[k][i] != b.forces[k][i]) + (a.forces_stress[k][i] != b.forces_stress[k][i]);
  CHECK(differ == 0);
}

TEST_CASE("apply and right_hand_side are the system solve() solves: A x = b to its residual") {
  const Problem p{.domain = Domain::box,
                  .Lx = 16,
                  .Ly = 10,
                  .H0 = 1,
                  .particles = {{.x = 5, .y = 5, .radius = 1, .mu_r = 2000},
                                {.x = 7.1, .y = 5.3, .radius = 1, .mu_r = 2000},
                                {.x = 11, .y = 4, .radius = 1.5, .mu_r = 50}}};
  Solver s(p, {.accuracy = 1e-8, .threads = 2});
  const auto r = s.solve();
  const std::vector<double> b = s.right_hand_side();
  const std::span<const double> x = s.densities();
  REQUIRE(b.size() == x.size());
  std::vector<double> ax(x.size());
  s.apply(x, ax);
  double residual = 0, scale = 0;
  for (std::size_t t = 0; t < b.size(); ++t)
    residual += (b[t] - ax[t]) * (b[t] - ax[t]), scale += b[t] * b[t];
  CHECK(std::sqrt(residual / scale) == doctest::Approx(r.residual).epsilon(1e-3));
  CHECK(std::sqrt(residual / scale) < 1e-8);
  // A vector of another length is refused with its sizes named.
  std::vector<double> short_y(3);
  CHECK_THROWS_WITH_AS(s.apply(x, short_y), doctest::Contains("unknowns"), std::invalid_argument);
}
