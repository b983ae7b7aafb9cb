// The RKC2 scheme (dynamics/rkc.hpp) on ODEs with known solutions: its stability
// polynomial stays within [-1, 1] on [-beta, 0] and leaves it within 1.2 beta, beta grows as
// s^2, the stage times end at 1, and the order measured on a smooth problem is 2, also
// with stiff components far outside any classical method's stability interval; with more
// damping, the stiff modes inside the interval are damped more.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/dynamics/rkc.hpp>
#include <vector>

namespace {

using mrf::dynamics::rkc2;
using mrf::dynamics::RkcScheme;

// One RKC step of y' = f(t, y) for a system, as the simulation takes it.
template <class F>
std::vector<double> step(const RkcScheme& r, F&& f, double t, const std::vector<double>& y0,
                         double h) {
  const std::size_t n = y0.size();
  const std::vector<double> f0 = f(t, y0);
  std::vector<double> y_jm2 = y0, y_jm1(n), y_j(n);
  for (std::size_t i = 0; i < n; ++i) y_jm1[i] = y0[i] + r.stages[0].mu_tilde * h * f0[i];
  for (int j = 2; j <= r.s; ++j) {
    const auto& st = r.stages[j - 1];
    const std::vector<double> fj = f(t + r.stages[j - 2].c * h, y_jm1);
    for (std::size_t i = 0; i < n; ++i)
      y_j[i] = (1 - st.mu - st.nu) * y0[i] + st.mu * y_jm1[i] + st.nu * y_jm2[i] +
               st.mu_tilde * h * fj[i] + st.gamma_tilde * h * f0[i];
    std::swap(y_jm2, y_jm1), std::swap(y_jm1, y_j);
  }
  return y_jm1;
}

double amplification(const RkcScheme& r, double z) {  // R(z): one step of y' = lambda y, h = 1
  return step(
      r, [z](double, const std::vector<double>& y) { return std::vector<double>{z * y[0]}; }, 0,
      {1.0}, 1.0)[0];
}

}  // namespace

TEST_CASE("RKC2: stable on [-beta, 0], beta ~ 0.65 s^2, unstable beyond; stage times end at 1") {
  for (int s : {2, 3, 5, 8, 13, 21, 40}) {
    CAPTURE(s);
    const RkcScheme r = rkc2(s);
    CHECK(r.stages.back().c == doctest::Approx(1).epsilon(1e-12));
    CHECK(r.beta / (s * s - 1.0) == doctest::Approx(0.65).epsilon(0.03));
    double worst = 0;
    for (int i = 0; i <= 2000; ++i)
      worst = std::max(worst, std::abs(amplification(r, -r.beta * i / 2000)));
    CHECK(worst <= 1 + 1e-9);
    CHECK(std::abs(amplification(r, -1.2 * r.beta)) > 1.0);  // the bound is within 19 %
    // Second order: R(z) = 1 + z + z^2/2 + O(z^3).
    const double z = 1e-3;
    CHECK(std::abs(amplification(r, z) - (1 + z + z * z / 2)) < 10 * z * z * z);
  }
  CHECK(mrf::dynamics::rkc2_stages(0) == 2);
  for (double hr : {1.0, 10.0, 100.0, 1000.0}) {
    const int s = mrf::dynamics::rkc2_stages(hr);
    CHECK(rkc2(s).beta >= hr);
    if (s > 2) CHECK(rkc2(s - 1).beta < hr);
  }
}

TEST_CASE("RKC2 with more damping: a shorter interval, the stiff modes in it damped more") {
  for (double damping : {2.0, 4.0}) {
    for (int s : {3, 5, 8, 13, 21, 40}) {
      CAPTURE(damping);
      CAPTURE(s);
      const RkcScheme standard = rkc2(s), r = rkc2(s, damping);
      CHECK(r.stages.back().c == doctest::Approx(1).epsilon(1e-12));
      CHECK(r.beta < standard.beta);
      CHECK(r.beta > 0.6 * standard.beta);  // at most 1/sqrt(0.6) = 1.3 times the stages
      // Stable on [-beta, 0]; on [-beta, -beta/10] the standard polynomial reaches 0.95,
      // the damped one much less.
      double worst = 0, worst_inside = 0, standard_inside = 0;
      for (int i = 0; i <= 2000; ++i) {
        const double z = -r.beta * i / 2000;
        const double a = std::abs(amplification(r, z));
        worst = std::max(worst, a);
        if (i >= 200) {
          worst_inside = std::max(worst_inside, a);
          standard_inside = std::max(standard_inside, std::abs(amplification(standard, z)));
        }
      }
      CHECK(worst <= 1 + 1e-9);
      CHECK(standard_inside > 0.9);
      // (At 3 stages -beta/10 is -0.3 or so, where any second-order R is near e^z = 0.74.)
      if (s >= 5) CHECK(worst_inside < (damping < 3 ? 0.62 : 0.46));
      CHECK(std::abs(amplification(r, -1.5 * r.beta)) > 1.0);
      const double z = 1e-3;  // second order whatever the damping
      CHECK(std::abs(amplification(r, z) - (1 + z + z * z / 2)) < 10 * z * z * z);
    }
    for (double hr : {1.0, 10.0, 100.0, 1000.0}) {
      const int s = mrf::dynamics::rkc2_stages(hr, damping);
      CHECK(rkc2(s, damping).beta >= hr);
      if (s > 2) CHECK(rkc2(s - 1, damping).beta < hr);
    }
  }
  CHECK_THROWS(rkc2(5, 0.0));
}

TEST_CASE("RKC2 converges at order 2, with a stiff component (h lambda = -500) too") {
  // y1' = -y1 + cos t (smooth), y2' = -lambda (y2 - sin t) + cos t (stiff, y2 = sin t + e^{-lambda
  // t}).
  const double lambda = 5000;
  auto f = [&](double t, const std::vector<double>& y) {
    return std::vector<double>{-y[0] + std::cos(t), -lambda * (y[1] - std::sin(t)) + std::cos(t)};
  };
  auto exact = [&](double t) {
    // y1(0) = 1: y1 = (cos t + sin t)/2 + e^{-t}/2.
    return std::vector<double>{0.5 * (std::cos(t) + std::sin(t)) + 0.5 * std::exp(-t),
                               std::sin(t) + std::exp(-lambda * t)};
  };
  std::vector<double> errors;
  for (int n : {20, 40, 80, 160}) {
    const double h = 2.0 / n;
    const RkcScheme r = rkc2(mrf::dynamics::rkc2_stages(h * lambda));
    std::vector<double> y{1.0, 1.0};
    for (int i = 0; i < n; ++i) y = step(r, f, i * h, y, h);
    const auto e = exact(2.0);
    errors.push_back(std::max(std::abs(y[0] - e[0]), std::abs(y[1] - e[1])));
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double order = std::log2(errors[i - 1] / errors[i]);
    CAPTURE(i);
    CAPTURE(errors[i]);
    CHECK(order > 1.8);
    CHECK(order < 2.5);
  }
}

TEST_CASE("RKC2's error estimate is the local error to leading order") {
  // y' = -y: the local error of one step from y0 = 1 is R(-h) - e^{-h}, O(h^3).
  for (int s : {2, 5, 10}) {
    const RkcScheme r = rkc2(s);
    for (double h : {0.05, 0.1}) {
      const double y1 = amplification(r, -h);
      const double est = mrf::dynamics::rkc2_error(1, y1, h, -1, -y1);
      const double true_error = y1 - std::exp(-h);
      CAPTURE(s);
      CAPTURE(h);
      CHECK(std::abs(est) > 0.3 * std::abs(true_error));
      CHECK(std::abs(est) < 3 * std::abs(true_error));
    }
  }
}
