// The FMM against the direct sum: every distribution, eps 1e-3 .. 1e-13, charges,
// dipoles and both. Errors are max |fmm - direct| over all targets divided by the
// largest |direct| value (potential and gradient separately), and must be below eps.
#include <doctest/doctest.h>

#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <random>

#include "point_sets.hpp"

using namespace mrf;
using fmm::complex;

namespace {

struct Errors {
  double potential = 0, gradient = 0;
};

Errors compare(std::span<const double> u, std::span<const complex> g, std::span<const double> ur,
               std::span<const complex> gr) {
  double eu = 0, eg = 0, mu = 0, mg = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    eu = std::max(eu, std::abs(u[i] - ur[i]));
    eg = std::max(eg, std::abs(g[i] - gr[i]));
    mu = std::max(mu, std::abs(ur[i]));
    mg = std::max(mg, std::abs(gr[i]));
  }
  return {eu / mu, eg / mg};
}

struct Strengths {
  std::vector<double> q;
  std::vector<complex> d;
};

Strengths random_strengths(std::size_t n, int mode, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  Strengths s;
  if (mode != 1) {
    s.q.resize(n);
    for (auto& v : s.q) v = U(rng);
  }
  if (mode != 0) {
    s.d.resize(n);
    for (auto& v : s.d) v = {U(rng), U(rng)};
  }
  return s;
}

const char* mode_name(int m) {
  return m == 0 ? "charges" : m == 1 ? "dipoles" : "both";
}

// The boundary-integral pattern: charges on one set of points and dipoles on another,
// a band x < 0.3 standing for the walls (`band[i]`), random strengths.
struct BandSources {
  std::vector<double> q;
  std::vector<complex> d;
  std::vector<std::uint8_t> band;
};
BandSources band_sources(const testing::PointSet& p, unsigned seed) {
  const std::size_t n = p.size();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  BandSources s{std::vector<double>(n, 0.0), std::vector<complex>(n, 0.0),
                std::vector<std::uint8_t>(n, 0)};
  for (std::size_t i = 0; i < n; ++i) {
    if (p.x[i] < 0.3) {
      s.d[i] = {U(rng), U(rng)};
      s.band[i] = 1;
    } else {
      s.q[i] = U(rng);
    }
  }
  return s;
}

}  // namespace

TEST_CASE("fmm accuracy: below eps against the direct sum") {
  const std::size_t n = 3000;
  for (const char* dist : {"uniform", "circles", "clusters", "line", "elongated"}) {
    const auto p = testing::make_points(dist, n, 21);
    for (int mode = 0; mode < 3; ++mode) {
      const Strengths s = random_strengths(p.size(), mode, 5 + mode);
      std::vector<double> ur(p.size());
      std::vector<complex> gr(p.size());
      fmm::direct_sum({p.x, p.y}, {s.q, s.d}, {p.x, p.y}, ur, gr);
      for (double eps : {1e-3, 1e-6, 1e-10, 1e-13}) {
        FmmEvaluator f({p.x, p.y}, {.eps = eps, .threads = 2});
        std::vector<double> u(p.size());
        std::vector<complex> g(p.size());
        f.evaluate({s.q, s.d}, u, g);
        const Errors e = compare(u, g, ur, gr);
        const std::string dist_name = dist;
        CAPTURE(dist_name);
        const std::string mode_str = mode_name(mode);
        CAPTURE(mode_str);
        CAPTURE(eps);
        CAPTURE(f.parameters().order);
        CHECK(e.potential < eps);
        CHECK(e.gradient < eps);
      }
    }
  }
}

TEST_CASE("fmm accuracy: separate targets, inside and outside the sources' box") {
  const auto s = testing::make_points("circles", 2500, 2);
  auto t = testing::make_points("uniform", 1000, 3);
  for (auto& x : t.x) x = 40 * x - 10;
  for (auto& y : t.y) y = 40 * y - 10;
  const Strengths st = random_strengths(s.size(), 2, 8);
  std::vector<double> ur(t.size()), u(t.size());
  std::vector<complex> gr(t.size()), g(t.size());
  fmm::direct_sum({s.x, s.y}, {st.q, st.d}, {t.x, t.y}, ur, gr);
  for (double eps : {1e-4, 1e-8, 1e-12}) {
    FmmEvaluator f({s.x, s.y}, {t.x, t.y}, {.eps = eps, .threads = 2});
    f.evaluate({st.q, st.d}, u, g);
    const Errors e = compare(u, g, ur, gr);
    CAPTURE(eps);
    CHECK(e.potential < eps);
    CHECK(e.gradient < eps);
  }
}

TEST_CASE("fmm: one plan, many strengths (the GMRES pattern)") {
  const auto p = testing::make_points("clusters", 2000, 4);
  FmmEvaluator f({p.x, p.y}, {.eps = 1e-8, .threads = 2});
  std::vector<double> u(p.size()), ur(p.size());
  std::vector<complex> g(p.size()), gr(p.size());
  for (int k = 0; k < 4; ++k) {
    const Strengths s = random_strengths(p.size(), k % 3, 100 + k);
    f.evaluate({s.q, s.d}, u, g);
    fmm::direct_sum({p.x, p.y}, {s.q, s.d}, {p.x, p.y}, ur, gr);
    const Errors e = compare(u, g, ur, gr);
    CHECK(e.potential < 1e-8);
    CHECK(e.gradient < 1e-8);
  }
}

TEST_CASE("fmm: a looser evaluation on a tight plan (inexact Krylov's products)") {
  // One plan at 1e-12; each evaluation asks for less and gets it with fewer terms, and
  // what it asks for is still below the error; asking for more than the plan gives the
  // plan's result exactly.
  for (const char* dist : {"circles", "clusters"}) {
    const auto p = testing::make_points(dist, 3000, 12);
    const Strengths s = random_strengths(p.size(), 2, 13);
    std::vector<double> ur(p.size()), u(p.size()), u_plan(p.size());
    std::vector<complex> gr(p.size()), g(p.size()), g_plan(p.size());
    fmm::direct_sum({p.x, p.y}, {s.q, s.d}, {p.x, p.y}, ur, gr);
    FmmEvaluator f({p.x, p.y}, {.eps = 1e-12, .threads = 2});
    f.evaluate({s.q, s.d}, u_plan, g_plan);
    CHECK(f.last_order() == f.parameters().order);
    int previous = f.parameters().order;
    for (double eps : {1e-9, 1e-6, 1e-3, 1e-2}) {
      f.evaluate({s.q, s.d}, u, g, eps);
      const Errors e = compare(u, g, ur, gr);
      const std::string dist_name = dist;
      CAPTURE(dist_name);
      CAPTURE(eps);
      CAPTURE(f.last_order());
      CHECK(f.last_order() < previous);
      CHECK(f.last_order() == f.order_for(eps));
      CHECK(e.potential < eps);
      CHECK(e.gradient < eps);
      previous = f.last_order();
    }
    f.evaluate({s.q, s.d}, u, g, 1e-14);
    CHECK(u == u_plan);
    CHECK(g == g_plan);
  }
}

TEST_CASE("fmm: a plan moved with its points (a time stepper's stages)") {
  // Circles of 64 points, each moved rigidly by up to `shift` radii, as particles move
  // between the stages of a step: the plan follows them (move_points) and still meets
  // eps against the direct sum at the new points, whether its lists stood or not.
  const auto p = testing::make_points("circles", 6400, 21);
  const Strengths s = random_strengths(p.size(), 2, 22);
  std::vector<double> u(p.size()), ur(p.size()), u0(p.size());
  std::vector<complex> g(p.size()), gr(p.size()), g0(p.size());
  FmmEvaluator f({p.x, p.y}, {.eps = 1e-6, .threads = 2});
  f.evaluate({s.q, s.d}, u0, g0);
  // Not moved: the plan stays, with bitwise the same results.
  CHECK(f.move_points({p.x, p.y}));
  f.evaluate({s.q, s.d}, u, g);
  CHECK(u == u0);
  CHECK(g == g0);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> U(-1, 1);
  int kept = 0;
  for (double shift : {1e-3, 1e-2, 0.1, 1.0}) {
    auto q = p;
    for (std::size_t c = 0; c * 64 < q.size(); ++c) {
      const double dx = shift * U(rng), dy = shift * U(rng);
      for (std::size_t i = c * 64; i < std::min(q.size(), (c + 1) * 64); ++i)
        q.x[i] += dx, q.y[i] += dy;
    }
    const bool stood = f.move_points({q.x, q.y});
    kept += stood;
    f.evaluate({s.q, s.d}, u, g);
    fmm::direct_sum({q.x, q.y}, {s.q, s.d}, {q.x, q.y}, ur, gr);
    const Errors e = compare(u, g, ur, gr);
    CAPTURE(shift);
    CAPTURE(stood);
    CHECK(e.potential < 1e-6);
    CHECK(e.gradient < 1e-6);
  }
  // Moves of a whole radius break some acceptance: at least one rebuild of the lists.
  CHECK(kept < 4);
  // Separate targets move too.
  const auto t = testing::make_points("uniform", 1500, 24);
  FmmEvaluator h({p.x, p.y}, {t.x, t.y}, {.eps = 1e-6, .threads = 2});
  auto tq = t;
  for (auto& y : tq.y) y += 0.05;
  h.move_points({p.x, p.y}, {tq.x, tq.y});
  std::vector<double> ut(t.size()), utr(t.size());
  std::vector<complex> gt(t.size()), gtr(t.size());
  h.evaluate({s.q, s.d}, ut, gt);
  fmm::direct_sum({p.x, p.y}, {s.q, s.d}, {tq.x, tq.y}, utr, gtr);
  const Errors e = compare(ut, gt, utr, gtr);
  CHECK(e.potential < 1e-6);
  CHECK(e.gradient < 1e-6);
  CHECK_THROWS_AS(h.move_points({p.x, p.y}), std::invalid_argument);
}

TEST_CASE("fmm: 1 and 2 threads agree bitwise") {
  const auto p = testing::make_points("circles", 20000, 7);
  const Strengths s = random_strengths(p.size(), 2, 9);
  std::vector<double> u1(p.size()), u2(p.size());
  std::vector<complex> g1(p.size()), g2(p.size());
  FmmEvaluator f1({p.x, p.y}, {.eps = 1e-6, .threads = 1, .cells_per_task = 4});
  FmmEvaluator f2({p.x, p.y}, {.eps = 1e-6, .threads = 2, .cells_per_task = 4});
  f1.evaluate({s.q, s.d}, u1, g1);
  for (int run = 0; run < 3; ++run) {
    f2.evaluate({s.q, s.d}, u2, g2);
    CHECK(u1 == u2);
    CHECK(g1 == g2);
  }
}

TEST_CASE("fmm: potential at some targets only; mixed source leaves") {
  // The boundary-integral pattern: charges on one set of points, dipoles on another
  // (walls), the potential wanted on the second set only. Gradients everywhere and the
  // wanted potentials stay below eps; the others read NaN.
  const auto p = testing::make_points("clusters", 4000, 11);
  const std::size_t n = p.size();
  const auto [q, d, wanted] = band_sources(p, 12);  // the band's potential is read
  for (double eps : {1e-4, 1e-9}) {
    FmmEvaluator f({p.x, p.y}, {.eps = eps, .threads = 2});
    f.potential_only_at(wanted);
    std::vector<double> u(n), ur(n);
    std::vector<complex> g(n), gr(n);
    f.evaluate({q, d}, u, g);
    fmm::direct_sum({p.x, p.y}, {q, d}, {p.x, p.y}, ur, gr);
    double eu = 0, mu = 0;
    std::size_t nan_elsewhere = 0, others = 0;
    for (std::size_t i = 0; i < n; ++i) {
      mu = std::max(mu, std::abs(ur[i]));
      if (wanted[i])
        eu = std::max(eu, std::abs(u[i] - ur[i]));
      else
        ++others, nan_elsewhere += std::isnan(u[i]);
    }
    CAPTURE(eps);
    REQUIRE(others > 0);
    CHECK(eu / mu < eps);
    CHECK(nan_elsewhere == others);
    CHECK(compare(ur, g, ur, gr).gradient < eps);
  }
  FmmEvaluator f({p.x, p.y}, {.eps = 1e-6});
  CHECK_THROWS_WITH_AS(f.potential_only_at(std::vector<std::uint8_t>(3, 1)),
                       doctest::Contains("potential_only_at has 3 flags"), std::invalid_argument);
}

TEST_CASE("fmm: per-target outputs, potential only on one set and gradient only on another") {
  // The boundary-integral matvec: the gradient on the particles, the potential alone on
  // the walls. Targets of both kinds share leaves where the sets meet; each output wanted
  // stays below eps and each one not wanted reads NaN.
  const auto p = testing::make_points("clusters", 4000, 13);
  const std::size_t n = p.size();
  const auto [q, d, band] = band_sources(p, 14);
  std::vector<std::uint8_t> want(n);
  for (std::size_t i = 0; i < n; ++i)
    want[i] = i % 7 == 0 ? FmmEvaluator::potential_output | FmmEvaluator::gradient_output
              : band[i]  ? FmmEvaluator::potential_output
                         : FmmEvaluator::gradient_output;
  for (double eps : {1e-4, 1e-9}) {
    FmmEvaluator f({p.x, p.y}, {.eps = eps, .threads = 2});
    f.outputs_at(want);
    std::vector<double> u(n), ur(n);
    std::vector<complex> g(n), gr(n);
    f.evaluate({q, d}, u, g);
    fmm::direct_sum({p.x, p.y}, {q, d}, {p.x, p.y}, ur, gr);
    double eu = 0, eg = 0, mu = 0, mg = 0;
    std::size_t missing = 0, nan_u = 0, nan_g = 0, only_u = 0, only_g = 0;
    for (std::size_t i = 0; i < n; ++i) {
      mu = std::max(mu, std::abs(ur[i]));
      mg = std::max(mg, std::abs(gr[i]));
      if (want[i] & FmmEvaluator::potential_output)
        eu = std::max(eu, std::abs(u[i] - ur[i]));
      else
        ++only_g, nan_u += std::isnan(u[i]);
      if (want[i] & FmmEvaluator::gradient_output)
        eg = std::max(eg, std::abs(g[i] - gr[i]));
      else
        ++only_u, nan_g += std::isnan(g[i].real()) && std::isnan(g[i].imag());
      missing += !std::isfinite(u[i]) && (want[i] & FmmEvaluator::potential_output);
    }
    CAPTURE(eps);
    REQUIRE(only_u > 0);
    REQUIRE(only_g > 0);
    CHECK(missing == 0);
    CHECK(eu / mu < eps);
    CHECK(eg / mg < eps);
    CHECK(nan_u == only_g);
    CHECK(nan_g == only_u);
  }
  FmmEvaluator f({p.x, p.y}, {.eps = 1e-6});
  CHECK_THROWS_WITH_AS(f.outputs_at(std::vector<std::uint8_t>(3, 1)),
                       doctest::Contains("outputs_at has 3 masks"), std::invalid_argument);
}

TEST_CASE("fmm: declared source kinds, charges on one set and dipoles on another") {
  // strengths_at(): the values at the positions not declared are ignored, so garbage
  // there (here NaN) changes nothing; the results equal those of the full gather
  // bitwise, and those stay below eps against the direct sum. The outputs of a
  // boundary-integral matvec (the gradient alone off the band), so that the near field
  // reads its runs of sources in place, the runs found once per declaration. A NaN at
  // a declared position is still reported, by its caller index.
  const auto p = testing::make_points("clusters", 4000, 15);
  const std::size_t n = p.size();
  const auto [q, d, band] = band_sources(p, 16);
  std::vector<std::uint8_t> kinds(n), want(n);
  for (std::size_t i = 0; i < n; ++i) {
    kinds[i] = band[i] ? FmmEvaluator::dipole_source : FmmEvaluator::charge_source;
    want[i] = band[i] ? FmmEvaluator::potential_output : FmmEvaluator::gradient_output;
  }
  std::vector<double> q_garbage = q;
  std::vector<complex> d_garbage = d;
  for (std::size_t i = 0; i < n; ++i)
    if (band[i])
      q_garbage[i] = std::nan("");
    else
      d_garbage[i] = {std::nan(""), 1.0};
  // Bitwise equal where wanted; the largest error against the direct sum there.
  auto check = [&](const std::vector<double>& u, const std::vector<complex>& g,
                   const std::vector<double>& ud, const std::vector<complex>& gd,
                   std::span<const double> x, std::span<const double> y, double eps,
                   bool with_dipoles) {
    std::size_t differ = 0;
    for (std::size_t i = 0; i < n; ++i) differ += band[i] ? u[i] != ud[i] : g[i] != gd[i];
    CHECK(differ == 0);
    std::vector<double> ur(n);
    std::vector<complex> gr(n);
    fmm::direct_sum({x, y},
                    {q, with_dipoles ? std::span<const complex>(d) : std::span<const complex>{}},
                    {x, y}, ur, gr);
    double eu = 0, eg = 0, mu = 0, mg = 0;
    for (std::size_t i = 0; i < n; ++i) {
      mu = std::max(mu, std::abs(ur[i])), mg = std::max(mg, std::abs(gr[i]));
      if (band[i])
        eu = std::max(eu, std::abs(ud[i] - ur[i]));
      else
        eg = std::max(eg, std::abs(gd[i] - gr[i]));
    }
    CHECK(eu / mu < eps);
    CHECK(eg / mg < eps);
  };
  for (double eps : {1e-4, 1e-9}) {
    FmmEvaluator full({p.x, p.y}, {.eps = eps, .threads = 2});
    FmmEvaluator declared({p.x, p.y}, {.eps = eps, .threads = 2});
    full.outputs_at(want);
    declared.outputs_at(want);
    declared.strengths_at(kinds);
    std::vector<double> u(n), ud(n);
    std::vector<complex> g(n), gd(n);
    CAPTURE(eps);
    full.evaluate({q, d}, u, g);
    declared.evaluate({q_garbage, d_garbage}, ud, gd);
    check(u, g, ud, gd, p.x, p.y, eps, true);
    // Charges alone: the walls' leaves drop out of the near field.
    declared.evaluate({.charge = q_garbage}, ud, gd);
    full.evaluate({.charge = q}, u, g);
    check(u, g, ud, gd, p.x, p.y, eps, false);
    // Moved not at all (the lists stand) and far (they are built anew): the near runs
    // found for the declaration follow.
    for (double shift : {0.0, 0.2}) {
      std::vector<double> x = p.x, y = p.y;
      for (std::size_t i = 0; i < n; ++i) x[i] += shift * std::sin(40.0 * y[i]);
      full.move_points({x, y});
      CHECK(declared.move_points({x, y}) == (shift == 0));
      full.evaluate({q, d}, u, g);
      declared.evaluate({q_garbage, d_garbage}, ud, gd);
      CAPTURE(shift);
      check(u, g, ud, gd, x, y, eps, true);
    }
  }
  FmmEvaluator f({p.x, p.y}, {.eps = 1e-6});
  f.strengths_at(kinds);
  // The last charge made NaN: the garbage at undeclared positions before it in caller
  // order (the walls' charges, the particles' dipoles) is not what is reported.
  std::size_t bad_at = n - 1;
  while (band[bad_at]) --bad_at;
  REQUIRE(std::count(band.begin(), band.begin() + std::ptrdiff_t(bad_at), 1) > 0);
  std::vector<double> bad = q_garbage;
  bad[bad_at] = std::nan("");
  std::vector<double> u(n);
  std::vector<complex> g(n);
  const std::string message = "source " + std::to_string(bad_at) + " has a non-finite strength";
  CHECK_THROWS_WITH_AS(f.evaluate({bad, d_garbage}, u, g), doctest::Contains(message.c_str()),
                       std::invalid_argument);
  CHECK_THROWS_WITH_AS(f.strengths_at(std::vector<std::uint8_t>(3, 1)),
                       doctest::Contains("strengths_at has 3 masks"), std::invalid_argument);
}
