// The fits of SPEC §5 (dynamics/relaxation_fit.hpp) on synthetic data with known
// parameters: exact data are recovered to rounding, noisy data within a few of the reported
// standard errors, and the standard errors are the true spread of the estimates (a Monte
// Carlo over noise draws) and scale with the noise.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <mrfluid/dynamics/relaxation_fit.hpp>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

namespace {

using mrf::dynamics::FitParameter;

// Standard normal draws by Box–Muller from mt19937_64, whose sequence the standard fixes,
// so the noise is the same with every library (std::normal_distribution's is not).
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    const double u1 = (double(rng_() >> 11) + 0.5) * 0x1p-53;
    const double u2 = double(rng_() >> 11) * 0x1p-53;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
  }

 private:
  std::mt19937_64 rng_;
};

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[i] = a + (b - a) * i / (n - 1);
  return x;
}

// The seed's 10 % sample (SPEC §6): mu_eff rises by A = 0.25 from C = 1.26 with t1 = 25 ms,
// sampled as a run of 0.09 s would be.
constexpr double kA = 0.25, kT1 = 0.025, kC = 1.26;
double mu_eff(double t) {
  return kA * (1 - std::exp(-t / kT1)) + kC;
}

std::vector<double> noisy(const std::vector<double>& t, double (*f)(double), double sigma,
                          std::uint64_t seed) {
  Noise noise(seed);
  std::vector<double> y;
  for (double ti : t) y.push_back(f(ti) + sigma * noise());
  return y;
}

// |estimate − truth| within k reported standard errors.
void check_within(const FitParameter& p, double truth, double k) {
  CAPTURE(p.value);
  CAPTURE(p.std_error);
  CAPTURE(truth);
  CHECK(p.std_error > 0);
  CHECK(std::abs(p.value - truth) < k * p.std_error);
}

double sample_std(const std::vector<double>& v) {
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  double ss = 0;
  for (double e : v) ss += (e - mean) * (e - mean);
  return std::sqrt(ss / double(v.size() - 1));
}

}  // namespace

TEST_CASE("saturation: exact data are recovered to rounding") {
  const auto t = linspace(1e-3, 0.09, 60);
  std::vector<double> y;
  for (double ti : t) y.push_back(mu_eff(ti));
  const auto fit = mrf::dynamics::fit_saturation(t, y);
  CHECK(fit.stats.converged);
  CHECK(fit.stats.points == 60);
  CHECK(fit.A.value == doctest::Approx(kA).epsilon(1e-8));
  CHECK(fit.t1.value == doctest::Approx(kT1).epsilon(1e-8));
  CHECK(fit.C.value == doctest::Approx(kC).epsilon(1e-8));
  CHECK(fit.stats.rss < 1e-20);
}

TEST_CASE("the starting values find t1 far from the data's time span") {
  // Nearly linear data (t1 ten times the span) and data relaxed in the first few percent.
  for (double t1 : {1.0, 0.1, 0.002}) {
    CAPTURE(t1);
    const auto t = linspace(0.0, 0.09, 80);
    std::vector<double> mu, e;
    for (double ti : t) {
      mu.push_back(0.5 * (1 - std::exp(-ti / t1)) + 2.0);
      e.push_back(3.0 * std::exp(-ti / t1) + 0.1);
    }
    const auto saturation = mrf::dynamics::fit_saturation(t, mu);
    const auto decay = mrf::dynamics::fit_decay(t, e);
    CHECK(saturation.stats.converged);
    CHECK(decay.stats.converged);
    CHECK(saturation.t1.value == doctest::Approx(t1).epsilon(1e-6));
    CHECK(decay.t1.value == doctest::Approx(t1).epsilon(1e-6));
    CHECK(decay.A.value == doctest::Approx(3.0).epsilon(1e-6));
  }
}

TEST_CASE("saturation with noise: within a few standard errors, which scale with the noise") {
  const auto t = linspace(3e-4, 0.09, 300);
  const double sigma = 2e-3;
  const auto fit = mrf::dynamics::fit_saturation(t, noisy(t, mu_eff, sigma, 7));
  REQUIRE(fit.stats.converged);
  check_within(fit.A, kA, 4);
  check_within(fit.t1, kT1, 4);
  check_within(fit.C, kC, 4);
  // s² = RSS / (n − 3) estimates the noise variance.
  CHECK(fit.stats.rss / (300 - 3) == doctest::Approx(sigma * sigma).epsilon(0.2));

  // The same draws ten times larger: errors ten times larger (not the same, as without
  // s², nor sqrt(10) times, as with s in place of s²).
  const auto loud = mrf::dynamics::fit_saturation(t, noisy(t, mu_eff, 10 * sigma, 7));
  REQUIRE(loud.stats.converged);
  CHECK(loud.t1.std_error / fit.t1.std_error == doctest::Approx(10).epsilon(0.15));
  CHECK(loud.A.std_error / fit.A.std_error == doctest::Approx(10).epsilon(0.15));
  CHECK(loud.C.std_error / fit.C.std_error == doctest::Approx(10).epsilon(0.15));
  check_within(loud.t1, kT1, 4);
}

TEST_CASE("the standard errors are the spread of the estimates over noise draws") {
  const auto t = linspace(3e-4, 0.09, 120);
  const double sigma = 5e-3;
  std::vector<double> A, t1, C;
  double reported_A = 0, reported_t1 = 0, reported_C = 0;
  const int draws = 200;
  for (int k = 0; k < draws; ++k) {
    const auto fit = mrf::dynamics::fit_saturation(t, noisy(t, mu_eff, sigma, 1000 + k));
    REQUIRE(fit.stats.converged);
    A.push_back(fit.A.value), t1.push_back(fit.t1.value), C.push_back(fit.C.value);
    reported_A += fit.A.std_error / draws;
    reported_t1 += fit.t1.std_error / draws;
    reported_C += fit.C.std_error / draws;
  }
  // 200 draws know a standard deviation to about 5 %.
  CHECK(sample_std(A) == doctest::Approx(reported_A).epsilon(0.15));
  CHECK(sample_std(t1) == doctest::Approx(reported_t1).epsilon(0.15));
  CHECK(sample_std(C) == doctest::Approx(reported_C).epsilon(0.15));
}

TEST_CASE("decay at SI scales: E in J/m, t in s") {
  // Energies of order 1e-18 J/m and times of ms: the fit must not depend on the units.
  const auto t = linspace(1e-4, 0.09, 200);
  auto energy = [](double ti) { return 4e-18 * std::exp(-ti / 0.012) + 3e-20; };
  Noise noise(11);
  std::vector<double> e;
  for (double ti : t) e.push_back(energy(ti) + 2e-20 * noise());
  const auto fit = mrf::dynamics::fit_decay(t, e);
  REQUIRE(fit.stats.converged);
  check_within(fit.A, 4e-18, 4);
  check_within(fit.t1, 0.012, 4);
  check_within(fit.C, 3e-20, 4);
  CHECK(fit.t1.std_error < 0.05 * 0.012);
}

TEST_CASE("power law across area fractions") {
  // The seed's law from mu_eff (SPEC §6): A = 0.0037, n = 0.95, C = -0.01.
  const std::vector<double> phi = {0.05, 0.075, 0.1, 0.125, 0.15, 0.2, 0.25, 0.3};
  auto law = [](double p) { return 0.0037 * std::pow(p, -0.95) - 0.01; };
  std::vector<double> exact, measured;
  Noise noise(3);
  for (double p : phi) {
    exact.push_back(law(p));
    measured.push_back(law(p) + 2e-4 * noise());
  }
  const auto fit = mrf::dynamics::fit_power_law(phi, exact);
  CHECK(fit.stats.converged);
  CHECK(fit.A.value == doctest::Approx(0.0037).epsilon(1e-6));
  CHECK(fit.n.value == doctest::Approx(0.95).epsilon(1e-6));
  CHECK(fit.C.value == doctest::Approx(-0.01).epsilon(1e-6));

  const auto noisy_fit = mrf::dynamics::fit_power_law(phi, measured);
  REQUIRE(noisy_fit.stats.converged);
  check_within(noisy_fit.A, 0.0037, 4);
  check_within(noisy_fit.n, 0.95, 4);
  check_within(noisy_fit.C, -0.01, 4);

  // Three fractions fix the three parameters with no degree of freedom left to estimate
  // the noise: values, but no standard errors.
  const std::vector<double> three_phi = {0.05, 0.15, 0.3};
  const std::vector<double> three = {law(0.05), law(0.15), law(0.3)};
  const auto exact3 = mrf::dynamics::fit_power_law(three_phi, three);
  CHECK(exact3.n.value == doctest::Approx(0.95).epsilon(1e-6));
  CHECK(std::isnan(exact3.n.std_error));
}

TEST_CASE("power law weighted by the runs' standard errors") {
  // t1 known to 1 % at low fractions and to 0.01 % at high ones, as the runs' fits give
  // them (a fast relaxation is sampled by many more relaxation times).
  const std::vector<double> phi = {0.05, 0.1, 0.15, 0.2, 0.25, 0.3};
  auto law = [](double p) { return 0.0037 * std::pow(p, -0.95) - 0.01; };
  std::vector<double> t1, sigma;
  Noise noise(17);
  for (double p : phi) {
    sigma.push_back(law(p) * 0.01 * std::pow(0.05 / p, 2.5));
    t1.push_back(law(p) + sigma.back() * noise());
  }
  const auto fit = mrf::dynamics::fit_power_law(phi, t1, sigma);
  REQUIRE(fit.stats.converged);
  check_within(fit.A, 0.0037, 4);
  check_within(fit.n, 0.95, 4);
  check_within(fit.C, -0.01, 4);
  // chi² / (n − 3) estimates 1 when sigma is the noise: chi² of 3 degrees of freedom.
  CHECK(fit.stats.rss < 15);

  // Equal weights are no weights: the same fit and, the covariance being scaled by
  // chi² / (n − 3), the same standard errors whatever the common sigma.
  const std::vector<double> equal(phi.size(), 3e-3);
  const auto weighted = mrf::dynamics::fit_power_law(phi, t1, equal);
  const auto plain = mrf::dynamics::fit_power_law(phi, t1);
  CHECK(weighted.n.value == doctest::Approx(plain.n.value).epsilon(1e-7));
  CHECK(weighted.n.std_error == doctest::Approx(plain.n.std_error).epsilon(1e-6));
  CHECK(weighted.A.std_error == doctest::Approx(plain.A.std_error).epsilon(1e-6));
  // ... and a different fit from the weighted one.
  CHECK(std::abs(plain.n.value - fit.n.value) > 1e-6);

  const std::vector<double> zero = {1e-3, 0.0, 1e-3, 1e-3, 1e-3, 1e-3};
  CHECK_THROWS_WITH_AS(mrf::dynamics::fit_power_law(phi, t1, zero),
                       doctest::Contains("standard error 1"), std::invalid_argument);
  CHECK_THROWS_AS(mrf::dynamics::fit_power_law(phi, t1, std::span(sigma).first(2)),
                  std::invalid_argument);
}

TEST_CASE("power law without offset: a line in log-log, weighted by relative errors") {
  using mrf::dynamics::fit_power_law_without_offset;
  const std::vector<double> phi = {0.05, 0.1, 0.15, 0.2, 0.3};
  auto law = [](double p) { return 3.4e-4 * std::pow(p, -1.75); };
  std::vector<double> exact, measured, sigma;
  Noise noise(5);
  for (double p : phi) {
    exact.push_back(law(p));
    measured.push_back(law(p) * std::exp(0.05 * noise()));  // 5 % scatter
    sigma.push_back(0.05 * measured.back());
  }
  const auto fit = fit_power_law_without_offset(phi, exact);
  CHECK(fit.stats.converged);
  CHECK(fit.A.value == doctest::Approx(3.4e-4).epsilon(1e-12));
  CHECK(fit.n.value == doctest::Approx(1.75).epsilon(1e-12));
  CHECK(fit.C.value == 0);
  CHECK(fit.stats.rss < 1e-24);

  const auto noisy = fit_power_law_without_offset(phi, measured);
  check_within(noisy.A, 3.4e-4, 4);
  check_within(noisy.n, 1.75, 4);
  CHECK(noisy.n.std_error > 0.01);  // the scatter shows
  // Equal relative errors weigh every point alike: the same line, and chi² is the RSS
  // over 0.05².
  const auto weighted = fit_power_law_without_offset(phi, measured, sigma);
  CHECK(weighted.n.value == doctest::Approx(noisy.n.value).epsilon(1e-12));
  CHECK(weighted.stats.rss == doctest::Approx(noisy.stats.rss / (0.05 * 0.05)).epsilon(1e-9));
  CHECK(weighted.n.std_error == doctest::Approx(noisy.n.std_error).epsilon(1e-9));
  // One point known a hundred times better pulls the line through it.
  sigma[2] /= 100;
  const auto pulled = fit_power_law_without_offset(phi, measured, sigma);
  const double at = pulled.A.value * std::pow(phi[2], -pulled.n.value);
  CHECK(std::abs(at / measured[2] - 1) <
        std::abs(noisy.A.value * std::pow(phi[2], -noisy.n.value) / measured[2] - 1));

  // Two fractions: the line through them, no standard errors.
  const auto two = fit_power_law_without_offset(std::span(phi).first(2), std::span(exact).first(2));
  CHECK(two.n.value == doctest::Approx(1.75).epsilon(1e-12));
  CHECK(std::isnan(two.n.std_error));

  // Where the offset is real, the three-parameter fit finds it and the line's slope is
  // something else: the two answer different questions (docs/analysis.md).
  auto seed_law = [](double p) { return 0.0037 * std::pow(p, -0.95) - 0.01; };
  std::vector<double> seed_t1;
  for (double p : phi) seed_t1.push_back(seed_law(p));
  CHECK(mrf::dynamics::fit_power_law(phi, seed_t1).n.value == doctest::Approx(0.95).epsilon(1e-6));
  CHECK(fit_power_law_without_offset(phi, seed_t1).n.value > 1.5);

  CHECK_THROWS_WITH_AS(fit_power_law_without_offset(std::vector{0.1, 0.1}, std::vector{1.0, 2.0}),
                       doctest::Contains("1 distinct area fractions"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(fit_power_law_without_offset(std::vector{0.1, 0.2}, std::vector{1.0, -2.0}),
                       doctest::Contains("t1 1 = -2"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(fit_power_law_without_offset(std::vector{0.0, 0.2}, std::vector{1.0, 2.0}),
                       doctest::Contains("area fraction 0"), std::invalid_argument);
  CHECK_THROWS_WITH_AS(fit_power_law_without_offset(std::vector{0.1, 0.2}, std::vector{1.0, 2.0},
                                                    std::vector{1.0, 0.0}),
                       doctest::Contains("standard error 1"), std::invalid_argument);
}

TEST_CASE("data that do not determine the parameters are reported, not fitted") {
  const auto t = linspace(0.0, 1.0, 20);
  const std::vector<double> flat(20, 1.5);
  const auto fit = mrf::dynamics::fit_saturation(t, flat);
  CHECK_FALSE(fit.stats.converged);
  CHECK(fit.C.value == doctest::Approx(1.5));
  CHECK(std::isinf(fit.t1.std_error));
}

TEST_CASE("bad input is an error that says what is wrong") {
  using mrf::dynamics::fit_decay;
  using mrf::dynamics::fit_power_law;
  const std::vector<double> t = {0.0, 1.0, 2.0, 3.0};
  const std::vector<double> y = {1.0, 0.5, 0.25, 0.125};
  CHECK_THROWS_WITH_AS(fit_decay(std::span(t).first(2), std::span(y).first(2)),
                       doctest::Contains("2 distinct abscissae"), std::invalid_argument);
  const std::vector<double> repeated = {1.0, 1.0, 2.0, 2.0};
  CHECK_THROWS_WITH_AS(fit_decay(repeated, y), doctest::Contains("2 distinct"),
                       std::invalid_argument);
  CHECK_THROWS_WITH_AS(fit_decay(t, std::span(y).first(3)),
                       doctest::Contains("4 abscissae but 3 values"), std::invalid_argument);
  std::vector<double> bad = y;
  bad[2] = std::nan("");
  CHECK_THROWS_WITH_AS(fit_decay(t, bad), doctest::Contains("point 2 is not finite"),
                       std::invalid_argument);
  bad[2] = INFINITY;
  CHECK_THROWS_AS(fit_decay(t, bad), std::invalid_argument);
  const std::vector<double> phi = {0.1, 0.0, 0.2, 0.3};
  CHECK_THROWS_WITH_AS(fit_power_law(phi, y), doctest::Contains("area fraction 1"),
                       std::invalid_argument);
}
