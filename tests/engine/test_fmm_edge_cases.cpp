// Defined behaviour at the edges: no points, one point, coincident points, bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <mrfluid/fmm/p2p.hpp>

using namespace mrf;
using fmm::complex;

TEST_CASE("fmm: no points") {
  std::vector<double> x, y;
  FmmEvaluator f({x, y});
  std::vector<double> u;
  std::vector<complex> g;
  f.evaluate({}, u, g);
  CHECK(f.n_sources() == 0);
  // No sources, some targets: all zero.
  std::vector<double> tx = {1, 2}, ty = {0, 0}, tu = {5, 5};
  std::vector<complex> tg = {1.0, 1.0};
  FmmEvaluator h({x, y}, {tx, ty});
  h.evaluate({}, tu, tg);
  CHECK(tu == std::vector<double>{0, 0});
  CHECK(tg == std::vector<complex>{0.0, 0.0});
}

TEST_CASE("fmm: one point has no self field; a separate target sees it exactly") {
  std::vector<double> x = {0.3}, y = {-0.2}, q = {2.0};
  std::vector<double> u(1, 7.0);
  std::vector<complex> g(1, 7.0);
  FmmEvaluator f({x, y});
  f.evaluate({.charge = q}, u, g);
  CHECK(u[0] == 0.0);
  CHECK(g[0] == complex(0.0));
  std::vector<double> tx = {1.3}, ty = {-0.2};
  FmmEvaluator h({x, y}, {tx, ty});
  h.evaluate({.charge = q}, u, g);
  CHECK(u[0] == doctest::Approx(0.0));  // 2 log 1
  CHECK(g[0].real() == doctest::Approx(2.0));
  CHECK(g[0].imag() == doctest::Approx(0.0));
}

TEST_CASE("fmm: coincident points do not interact, as in the direct sum") {
  std::vector<double> x, y, q;
  for (int i = 0; i < 200; ++i) {
    x.push_back(i % 2 ? 0.5 : 0.25 + 1e-3 * i);
    y.push_back(i % 2 ? 0.5 : 0.75);
    q.push_back(1.0 + i % 3);
  }
  std::vector<double> u(x.size()), ur(x.size());
  std::vector<complex> g(x.size()), gr(x.size());
  FmmEvaluator f({x, y}, {.eps = 1e-10, .leaf_size = 8});
  f.evaluate({.charge = q}, u, g);
  fmm::direct_sum({x, y}, {.charge = q}, {x, y}, ur, gr);
  double gmax = 0;
  for (auto v : gr) gmax = std::max(gmax, std::abs(v));
  for (std::size_t i = 0; i < x.size(); ++i) {
    REQUIRE(std::isfinite(u[i]));
    CHECK(std::abs(u[i] - ur[i]) < 1e-9 * 300);
    CHECK(std::abs(g[i] - gr[i]) < 1e-9 * gmax);
  }
}

TEST_CASE("fmm: bad input is rejected with a clear message") {
  std::vector<double> x = {0, 1, 2}, y = {0, 0, NAN};
  CHECK_THROWS_WITH_AS(FmmEvaluator({x, y}), doctest::Contains("source point 2"),
                       std::invalid_argument);
  y[2] = 0;
  FmmEvaluator f({x, y});
  std::vector<double> u(3), q = {1, NAN, 0}, q2 = {1, 2};
  std::vector<complex> g(3);
  CHECK_THROWS_WITH_AS(f.evaluate({.charge = q}, u, g), doctest::Contains("source 1"),
                       std::invalid_argument);
  // The first bad one in the caller's order, a NaN or an infinity, charge or dipole.
  std::vector<double> q3 = {1, 0, INFINITY}, q4 = {1, -INFINITY, NAN};
  CHECK_THROWS_WITH_AS(f.evaluate({.charge = q3}, u, g), doctest::Contains("source 2"),
                       std::invalid_argument);
  CHECK_THROWS_WITH_AS(f.evaluate({.charge = q4}, u, g), doctest::Contains("source 1"),
                       std::invalid_argument);
  std::vector<complex> d = {{0, 0}, {0, 0}, {0, NAN}};
  CHECK_THROWS_WITH_AS(f.evaluate({.charge = {}, .dipole = d}, u, g), doctest::Contains("source 2"),
                       std::invalid_argument);
  CHECK_THROWS_WITH_AS(f.evaluate({.charge = q2}, u, g), doctest::Contains("charge has 2"),
                       std::invalid_argument);
  CHECK_THROWS_AS(FmmEvaluator({x, y}, {.eps = -1.0}), std::invalid_argument);
  CHECK_THROWS_AS(FmmEvaluator({x, y}, {.eps = NAN}), std::invalid_argument);
}

TEST_CASE("fmm: work added after and alongside the evaluation") {
  std::vector<double> x, y, q;
  for (int i = 0; i < 5000; ++i) {
    x.push_back(std::sin(1.3 * i));
    y.push_back(std::cos(0.7 * i) * std::sin(0.1 * i));
    q.push_back(1.0 + (i % 5));
  }
  FmmEvaluator f({x, y}, {.eps = 1e-6, .threads = 2, .cells_per_task = 4});
  std::vector<double> u(x.size());
  std::vector<complex> g(x.size());
  std::vector<double> seen;
  int alongside = 0;
  const int after = f.add_after("copy results", [&] { seen = u; });
  f.add_alongside("independent", [&] { ++alongside; });
  // The after-task depends on every task that writes results.
  CHECK(f.graph().predecessors(after).size() > 0);
  for (int run = 1; run <= 2; ++run) {
    std::fill(u.begin(), u.end(), 0.0);
    f.evaluate({.charge = q}, u, g);
    CHECK(seen == u);
    CHECK(alongside == run);
  }
}
