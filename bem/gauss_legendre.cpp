#include <cmath>
#include <mrfluid/bem/gauss_legendre.hpp>
#include <numbers>
#include <stdexcept>

namespace mrf::bem {

void legendre_values(double t, int n, double* p) {
  if (n <= 0) return;
  p[0] = 1;
  if (n > 1) p[1] = t;
  for (int k = 1; k + 1 < n; ++k) p[k + 1] = ((2 * k + 1) * t * p[k] - k * p[k - 1]) / (k + 1);
}

GaussLegendre gauss_legendre(int q) {
  if (q < 1) throw std::invalid_argument("gauss_legendre: q must be >= 1");
  GaussLegendre rule{std::vector<double>(q), std::vector<double>(q)};
  for (int i = 0; i < q; ++i) {
    // Chebyshev-like initial guess for the i-th root, then Newton on P_q.
    double t = -std::cos(std::numbers::pi * (i + 0.75) / (q + 0.5));
    double dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = t;
      for (int k = 1; k < q; ++k) {
        const double p2 = ((2 * k + 1) * t * p1 - k * p0) / (k + 1);
        p0 = p1;
        p1 = p2;
      }
      dp = q * (t * p1 - p0) / (t * t - 1);
      const double step = p1 / dp;
      t -= step;
      if (std::abs(step) < 1e-16) break;
    }
    rule.t[i] = t;
    rule.w[i] = 2 / ((1 - t * t) * dp * dp);
  }
  return rule;
}

}  // namespace mrf::bem
