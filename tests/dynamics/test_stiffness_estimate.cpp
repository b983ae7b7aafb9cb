// The Arnoldi stiffness estimate (dynamics/stiffness_estimate.hpp) on matrices with known
// spectra: a cluster of stiff modes at the top, which a power iteration of the same
// products stalls below; a positive dominant eigenvalue beside the stable part; a
// non-normal matrix; an invariant start.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/dynamics/stiffness_estimate.hpp>
#include <random>
#include <vector>

namespace {

using mrf::dynamics::arnoldi_stiffness;
using mrf::dynamics::JacobianProduct;

// A dense n x n matrix Q diag(lambda) Q^T with a random orthogonal Q (Householder
// reflections of a fixed seed), or upper triangular with `coupling` above the diagonal.
struct Dense {
  std::size_t n;
  std::vector<double> a;
  JacobianProduct product(int* calls) const {
    return [this, calls](std::span<const double> v, std::span<double> out) {
      ++*calls;
      for (std::size_t i = 0; i < n; ++i) {
        double s = 0;
        for (std::size_t j = 0; j < n; ++j) s += a[i * n + j] * v[j];
        out[i] = s;
      }
      return true;
    };
  }
};

Dense symmetric(const std::vector<double>& lambda, unsigned seed) {
  const std::size_t n = lambda.size();
  Dense m{n, std::vector<double>(n * n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) m.a[i * n + i] = lambda[i];
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  for (int r = 0; r < 3; ++r) {  // A <- P A P, P = I - 2 u u^T
    std::vector<double> u(n);
    double uu = 0;
    for (double& x : u) x = g(rng), uu += x * x;
    for (double& x : u) x /= std::sqrt(uu);
    std::vector<double> au(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) au[i] += m.a[i * n + j] * u[j];
    double uau = 0;
    for (std::size_t i = 0; i < n; ++i) uau += u[i] * au[i];
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        m.a[i * n + j] += -2 * u[i] * au[j] - 2 * au[i] * u[j] + 4 * uau * u[i] * u[j];
  }
  return m;
}

std::vector<double> random_start(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> v(n);
  for (double& x : v) x = u(rng);
  return v;
}

// The spectrum of the seed's late 30 % case in miniature: the stiffest mode, 29 more
// spread over 0.78-0.95 of it, the rest below half.
std::vector<double> clustered_top(std::size_t n, double top) {
  std::vector<double> lambda(n);
  lambda[0] = -top;
  for (std::size_t i = 1; i < n; ++i)
    lambda[i] = i < 30 ? -top * (0.78 + 0.17 * double(i) / 29)
                       : -0.5 * top * double(i - 30) / double(n - 30);
  return lambda;
}

double power_iteration(const JacobianProduct& product, std::vector<double> u, int products) {
  std::vector<double> w(u.size());
  double lambda = 0;
  for (int it = 0; it < products; ++it) {
    double uu = 0, ww = 0;
    product(u, w);
    for (std::size_t i = 0; i < u.size(); ++i) uu += u[i] * u[i], ww += w[i] * w[i];
    lambda = std::sqrt(ww / uu);
    u = w;
  }
  return lambda;
}

}  // namespace

TEST_CASE(
    "a stiff cluster at the top: Arnoldi finds its end, a power iteration of as many products "
    "not") {
  const double top = 257;
  const Dense m = symmetric(clustered_top(200, top), 7);
  int calls = 0;
  const auto est = arnoldi_stiffness(m.product(&calls), random_start(200, 3), 12, 0.02);
  CHECK(est.products == calls);
  CHECK(est.products <= 12);
  // Ritz values of a symmetric matrix lie within its spectrum.
  CHECK(est.stable <= top * (1 + 1e-10));
  CHECK(est.stable >= 0.98 * top);
  CHECK(est.most_positive == 0);
  int power_calls = 0;
  const double power = power_iteration(m.product(&power_calls), random_start(200, 3), est.products);
  MESSAGE("Arnoldi " << est.stable << ", power iteration " << power << ", both in " << est.products
                     << " products");
  // The point of Krylov over power: its error a fifth of the power iteration's, or less.
  CHECK(top - est.stable < 0.2 * (top - power));
}

TEST_CASE("a positive dominant eigenvalue is reported apart from the stable part") {
  std::vector<double> lambda(100);
  for (std::size_t i = 0; i < lambda.size(); ++i) lambda[i] = -100.0 * double(i) / 99;
  lambda[5] = 300;  // a pair about to close
  const Dense m = symmetric(lambda, 11);
  int calls = 0;
  const auto est = arnoldi_stiffness(m.product(&calls), random_start(100, 5), 12, 0.02);
  CHECK(est.most_positive == doctest::Approx(300).epsilon(1e-6));
  CHECK(est.stable <= 100 * (1 + 1e-10));
  CHECK(est.stable >= 95);
}

TEST_CASE("a non-normal Jacobian: the stable eigenvalue of an upper triangular matrix") {
  const std::size_t n = 60;
  Dense m{n, std::vector<double>(n * n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) {
    m.a[i * n + i] = -1.0 - 99.0 * double(i) / double(n - 1);
    if (i + 1 < n) m.a[i * n + i + 1] = 5;  // a contact's one-sided coupling
  }
  int calls = 0;
  const auto est = arnoldi_stiffness(m.product(&calls), random_start(n, 9), 12, 0.02);
  CHECK(est.stable >= 0.9 * 100);
  CHECK(est.stable <= 1.3 * 100);
}

TEST_CASE("started on an eigenvector: one product, the exact eigenvalue and the vector back") {
  const std::size_t n = 50;
  std::vector<double> lambda(n);
  for (std::size_t i = 0; i < n; ++i) lambda[i] = -double(i + 1);
  Dense m{n, std::vector<double>(n * n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) m.a[i * n + i] = lambda[i];
  std::vector<double> e(n, 0.0);
  e[n - 1] = 2;
  int calls = 0;
  const auto est = arnoldi_stiffness(m.product(&calls), e, 12, 0.02);
  CHECK(calls == 1);
  CHECK(est.stable == doctest::Approx(double(n)));
  REQUIRE(est.mode.size() == n);
  CHECK(std::abs(est.mode[n - 1]) == doctest::Approx(1));
}

TEST_CASE("the mode of a well-separated stiffest eigenvalue is its eigenvector") {
  const std::size_t n = 80;
  std::vector<double> lambda(n);
  for (std::size_t i = 0; i < n; ++i) lambda[i] = -10.0 * double(i) / double(n - 1);
  lambda[17] = -200;
  Dense m{n, std::vector<double>(n * n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) m.a[i * n + i] = lambda[i];
  int calls = 0;
  const auto est = arnoldi_stiffness(m.product(&calls), random_start(n, 2), 12, 0.02);
  CHECK(est.stable == doctest::Approx(200).epsilon(1e-3));
  REQUIRE(est.mode.size() == n);
  CHECK(std::abs(est.mode[17]) > 0.999);
}

TEST_CASE("a failed product ends the iteration with what it has") {
  const Dense m = symmetric(clustered_top(100, 50), 4);
  int calls = 0;
  const auto inner = m.product(&calls);
  const JacobianProduct failing = [&](std::span<const double> v, std::span<double> out) {
    return calls < 3 && inner(v, out);
  };
  const auto est = arnoldi_stiffness(failing, random_start(100, 1), 12, 0.02);
  CHECK(est.products == 3);
  CHECK(est.stable > 0);
  CHECK(est.stable <= 50 * (1 + 1e-10));
}
