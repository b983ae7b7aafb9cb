#include "point_sets.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace mrf::testing {

PointSet make_points(const std::string& dist, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  PointSet p;
  p.x.reserve(n);
  p.y.reserve(n);
  auto push = [&](double x, double y) {
    p.x.push_back(x);
    p.y.push_back(y);
  };
  if (dist == "uniform") {
    for (std::size_t i = 0; i < n; ++i) push(U(rng), U(rng));
  } else if (dist == "circles") {
    // Non-overlapping circles of radius 1 with 64 points each at area fraction 0.3,
    // placed on a jittered lattice (random sequential placement is too slow at 0.3).
    const std::size_t per = 64;
    const std::size_t m = std::max<std::size_t>(1, (n + per - 1) / per);
    const double area = m * std::numbers::pi / 0.3;
    const double L = std::sqrt(area);
    const auto side = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(m))));
    const double pitch = L / side;  // >= 2 / sqrt(0.3 / pi) * ... > 2 at fraction 0.3
    const double slack = std::max(0.0, pitch - 2.0 - 0.04);
    std::size_t placed = 0;
    for (std::size_t a = 0; a < side && placed < m; ++a)
      for (std::size_t b = 0; b < side && placed < m; ++b, ++placed) {
        const double cx = (a + 0.5) * pitch + (U(rng) - 0.5) * slack;
        const double cy = (b + 0.5) * pitch + (U(rng) - 0.5) * slack;
        const double phase = U(rng) * 2 * std::numbers::pi;
        for (std::size_t k = 0; k < per && p.size() < n; ++k) {
          const double t = phase + 2 * std::numbers::pi * k / per;
          push(cx + std::cos(t), cy + std::sin(t));
        }
      }
  } else if (dist == "clusters") {
    // Tight Gaussian clusters of very different widths.
    const std::size_t nc = 16;
    std::normal_distribution<double> N(0.0, 1.0);
    std::vector<double> cx(nc), cy(nc), w(nc);
    for (std::size_t c = 0; c < nc; ++c) {
      cx[c] = U(rng);
      cy[c] = U(rng);
      w[c] = std::pow(10.0, -2.0 - 4.0 * U(rng));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t c = i % nc;
      push(cx[c] + w[c] * N(rng), cy[c] + w[c] * N(rng));
    }
  } else if (dist == "line") {
    for (std::size_t i = 0; i < n; ++i) {
      const double t = U(rng);
      push(t, 0.3 * t);
    }
  } else if (dist == "elongated") {
    for (std::size_t i = 0; i < n; ++i) push(1000.0 * U(rng), U(rng));
  } else {
    throw std::invalid_argument("unknown distribution '" + dist +
                                "' (uniform, circles, clusters, line, elongated)");
  }
  return p;
}

}  // namespace mrf::testing
