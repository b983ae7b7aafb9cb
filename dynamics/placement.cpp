#include <cmath>
#include <cstdio>
#include <mrfluid/dynamics/simulation.hpp>
#include <random>
#include <stdexcept>
#include <string>

namespace mrf::dynamics {

std::vector<bem::Particle> random_placement(double Lx, double Ly, int count, double radius,
                                            double mu_r, double gap, unsigned long seed) {
  if (count < 0) throw std::invalid_argument("particle count must be >= 0");
  std::vector<bem::Particle> out;
  const double lo = radius + gap;
  if (count == 0) return out;
  const auto gap_in_radii = [&] {
    char text[32];
    std::snprintf(text, sizeof text, "%g R", gap / radius);
    return std::string(text);
  };
  if (Lx <= 2 * lo || Ly <= 2 * lo) throw std::invalid_argument("box too small for one particle");
  // Oler's inequality (1961) bounds how many points at mutual distances >= h a convex
  // region K holds: 2 |K| / (sqrt(3) h^2) + perimeter(K) / (2 h) + 1. With K the centres'
  // rectangle it refuses at once a count no packing could hold, which random sequential
  // addition (jamming near 55 % of the packing's density) would otherwise try to place
  // for minutes before giving up.
  const double h = 2 * radius + gap, kx = Lx - 2 * lo, ky = Ly - 2 * lo;
  const double most = 2 * kx * ky / (std::sqrt(3.0) * h * h) + (kx + ky) / h + 1;
  if (count > most)
    throw std::invalid_argument(
        "cannot place " + std::to_string(count) + " particles with gaps >= " + gap_in_radii() +
        ": no packing holds more than " + std::to_string(static_cast<long>(most)) + " in this box");
  // Random sequential addition on a grid of cells of side 2R + gap, so that each trial
  // looks at its 3 x 3 cells only; the generator is std::mt19937_64 (same sequence on
  // every platform) and the uniform map is written out, not std::uniform_real_distribution
  // (whose algorithm the standard leaves open).
  std::mt19937_64 rng(seed);
  auto uniform = [&](double a, double b) {
    return a + (b - a) * (double(rng() >> 11) * 0x1.0p-53);
  };
  const int nx = int(Lx / h) + 1, ny = int(Ly / h) + 1;
  std::vector<std::vector<int>> cell(std::size_t(nx) * ny);
  const long max_tries = 2000L * count + 100000;
  for (long tries = 0; int(out.size()) < count; ++tries) {
    if (tries > max_tries)
      throw std::invalid_argument("could not place " + std::to_string(count) +
                                  " particles with gaps >= " + gap_in_radii() + " (placed " +
                                  std::to_string(out.size()) + ")");
    const double x = uniform(lo, Lx - lo), y = uniform(lo, Ly - lo);
    const int cx = std::min(nx - 1, int(x / h)), cy = std::min(ny - 1, int(y / h));
    bool ok = true;
    for (int j = std::max(0, cy - 1); ok && j <= std::min(ny - 1, cy + 1); ++j)
      for (int i = std::max(0, cx - 1); ok && i <= std::min(nx - 1, cx + 1); ++i)
        for (int q : cell[std::size_t(j) * nx + i])
          if (std::hypot(out[q].x - x, out[q].y - y) < h) {
            ok = false;
            break;
          }
    if (!ok) continue;
    cell[std::size_t(cy) * nx + cx].push_back(int(out.size()));
    out.push_back({.x = x, .y = y, .radius = radius, .mu_r = mu_r});
  }
  return out;
}

}  // namespace mrf::dynamics
