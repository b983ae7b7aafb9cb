// GMRES on its own: a dense nonsymmetric system, exact and inexact products (the
// relaxation rule of gmres.hpp), and the fallback when an operator breaks the rule.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mrfluid/bem/gmres.hpp>
#include <random>

using namespace mrf::bem;

namespace {

// I + a random perturbation with a spread spectrum: tens of iterations to 1e-10.
struct DenseSystem {
  std::size_t n;
  std::vector<double> A, b;
  explicit DenseSystem(std::size_t size) : n(size), A(size * size), b(size) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> N(0, 1);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) A[i * n + j] = 0.5 * N(rng) / std::sqrt(double(n));
      A[i * n + i] += 1.0 + 0.5 * std::sin(double(i));
      b[i] = N(rng);
    }
  }
  void apply(std::span<const double> x, std::span<double> y) const {
    for (std::size_t i = 0; i < n; ++i) {
      double s = 0;
      for (std::size_t j = 0; j < n; ++j) s += A[i * n + j] * x[j];
      y[i] = s;
    }
  }
  double residual(std::span<const double> x) const {
    std::vector<double> r(n);
    apply(x, r);
    double rr = 0, bb = 0;
    for (std::size_t i = 0; i < n; ++i) rr += (b[i] - r[i]) * (b[i] - r[i]), bb += b[i] * b[i];
    return std::sqrt(rr / bb);
  }
};

// A product with a relative error of `error(slack)`, as an FMM evaluation has.
RelaxedMap noisy(const DenseSystem& s, std::function<double(double)> error) {
  auto rng = std::make_shared<std::mt19937_64>(11);
  return [&s, error, rng](std::span<const double> x, std::span<double> y, double slack) {
    s.apply(x, y);
    double ynorm = 0;
    for (double v : y) ynorm = std::max(ynorm, std::abs(v));
    std::uniform_real_distribution<double> U(-1, 1);
    for (double& v : y) v += error(slack) * ynorm * U(*rng);
  };
}

}  // namespace

TEST_CASE("gmres: exact products; a zero start costs no product") {
  const DenseSystem s(300);
  std::vector<double> x(s.n, 0.0);
  const auto r =
      gmres([&](auto in, auto out) { s.apply(in, out); }, {}, s.b, x, {.tolerance = 1e-10});
  REQUIRE(r.converged);
  CHECK(s.residual(x) <= 1e-10);
  CHECK(r.residual == doctest::Approx(s.residual(x)).epsilon(1e-3));
  CHECK(r.products == r.iterations + 1);  // the final residual, no initial one
  MESSAGE("iterations " << r.iterations);
  CHECK(r.iterations > 10);
}

TEST_CASE("gmres: relaxed products reach the tolerance in as many iterations") {
  const DenseSystem s(300);
  const double tol = 1e-10, eps = 0.1 * tol;  // the solver's rule: products to tol / 10
  auto error = [eps](double slack) { return std::min(eps * slack, 1e-2); };
  std::vector<double> xe(s.n, 0.0), xr(s.n, 0.0);
  const auto exact = gmres(noisy(s, error), {}, s.b, xe, {.tolerance = tol});
  const auto relaxed = gmres(noisy(s, error), {}, s.b, xr, {.tolerance = tol, .relax = true});
  MESSAGE("exact: " << exact.iterations << " iterations, residual " << exact.residual
                    << "; relaxed: " << relaxed.iterations << ", " << relaxed.residual << " ("
                    << relaxed.products << " products)");
  REQUIRE(exact.converged);
  REQUIRE(relaxed.converged);
  CHECK(s.residual(xr) <= 2 * tol);  // the reported residual had an error of eps itself
  CHECK(relaxed.iterations <= exact.iterations + 1);
  // The slack follows the residual: 1 at the start, about 1/r later, never below 1.
  REQUIRE(relaxed.slack.size() == std::size_t(relaxed.iterations));
  CHECK(relaxed.slack.front() == 1.0);
  for (std::size_t k = 1; k < relaxed.slack.size(); ++k) {
    CHECK(relaxed.slack[k] >= 1.0);
    CHECK(relaxed.slack[k] ==
          doctest::Approx(std::max(1.0, 1.0 / double((k + 1) * relaxed.history[k - 1]))));
  }
  CHECK(relaxed.slack.back() > 1e6 / relaxed.iterations);
  for (double sl : exact.slack) CHECK(sl == 1.0);
}

TEST_CASE("gmres: an operator that is worse than its slack allows still converges") {
  // Relaxed products with a fixed error of 1e-4, far above what slack asks near the
  // end: the first exact residual misses, relaxation stops, and restarts finish the job.
  const DenseSystem s(200);
  const double tol = 1e-9;
  auto error = [](double slack) { return slack > 1 ? 1e-4 : 1e-11; };
  std::vector<double> x(s.n, 0.0);
  const auto r = gmres(noisy(s, error), {}, s.b, x, {.tolerance = tol, .relax = true});
  CHECK(r.converged);
  CHECK(s.residual(x) <= 2 * tol);
  CHECK(r.slack.back() == 1.0);                                    // the last cycle ran exact
  CHECK(*std::max_element(r.slack.begin(), r.slack.end()) > 100);  // the first did not
  CHECK(r.products > r.iterations + 1);                            // a restart
}

TEST_CASE("orthogonalise: w loses V's span, h gets its coefficients, the norm is w's") {
  // Rows not a multiple of the kernels' 8 lanes nor of the 2048-row blocks; 1 to 13
  // columns (the four-column groups and the rest).
  const std::size_t n = 5003;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> N(0, 1);
  for (int k : {0, 2, 3, 4, 12}) {
    CAPTURE(k);
    std::vector<std::vector<double>> V;
    for (int i = 0; i <= k; ++i) {  // orthonormal by modified Gram-Schmidt, twice
      std::vector<double> v(n);
      for (auto& x : v) x = N(rng);
      for (int pass = 0; pass < 2; ++pass)
        for (const auto& u : V) {
          const double c = dot(u, v);
          for (std::size_t r = 0; r < n; ++r) v[r] -= c * u[r];
        }
      const double s = norm(v);
      for (auto& x : v) x /= s;
      V.push_back(v);
    }
    std::vector<double> w(n), expected_h(k + 1), h(k + 1, 0.0);
    for (auto& x : w) x = N(rng);
    for (int i = 0; i <= k; ++i) expected_h[i] = dot(V[i], w);
    const double before = norm(w);
    const double after = orthogonalise(V, k, w, h);
    for (int i = 0; i <= k; ++i) {
      CHECK(std::abs(dot(V[i], w)) <= 1e-14 * before);
      CHECK(std::abs(h[i] - expected_h[i]) <= 1e-13 * before);
    }
    CHECK(std::abs(after - norm(w)) <= 1e-14 * before);
    double lost = 0;  // Pythagoras: what left w is what h holds
    for (double x : h) lost += x * x;
    CHECK(std::abs(after * after + lost - before * before) <= 1e-12 * before * before);
  }
}
