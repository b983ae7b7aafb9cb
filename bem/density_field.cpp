#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mrfluid/bem/density_field.hpp>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/layer_weights.hpp>
#include <numbers>
#include <stdexcept>
#include <string>

namespace mrf::bem {
namespace {

constexpr double two_pi = 2 * std::numbers::pi;

// Perimeter coordinate of a wall node of the box [0, Lx] x [0, Ly], counter-clockwise
// from the origin; the side is the one the outward normal points out of.
double perimeter_coordinate(const Problem& p, complex z, complex nu) {
  if (nu.imag() < -0.5) return z.real();                        // bottom
  if (nu.real() > 0.5) return p.Lx + z.imag();                  // right
  if (nu.imag() > 0.5) return p.Lx + p.Ly + (p.Lx - z.real());  // top
  return 2 * p.Lx + p.Ly + (p.Ly - z.imag());                   // left
}

// The trigonometric interpolant of the circle's values (circle_coefficients) at `angles`.
void trigonometric_resample(const DensityField::Circle& from, std::span<const double> angles,
                            std::span<double> out) {
  const std::vector<complex> c = circle_coefficients(from.theta0, from.values);
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const complex step = std::polar(1.0, angles[i]);
    complex e = step;
    double u = c[0].real();
    for (std::size_t m = 1; m < c.size(); ++m, e *= step) u += 2 * (c[m] * e).real();
    out[i] = u;
  }
}

}  // namespace

DensityField density_field(const BoundaryMesh& mesh, const Problem& problem,
                           std::span<const double> density) {
  if (density.size() != mesh.size())
    throw std::invalid_argument("density_field: " + std::to_string(density.size()) +
                                " densities for " + std::to_string(mesh.size()) + " nodes");
  DensityField f;
  const std::size_t M = problem.particles.size();
  f.particles.resize(M);
  for (std::size_t k = 0; k < M; ++k) {
    const std::size_t b = mesh.particle_begin[k], e = mesh.particle_begin[k + 1];
    const complex c(problem.particles[k].x, problem.particles[k].y);
    f.particles[k].theta0 = e > b ? std::arg(mesh.z[b] - c) : 0.0;
    f.particles[k].values.assign(density.begin() + b, density.begin() + e);
  }
  std::vector<std::pair<double, double>> wall;
  for (std::size_t t = mesh.particle_nodes; t < mesh.size(); ++t)
    wall.emplace_back(perimeter_coordinate(problem, mesh.z[t], mesh.nu[t]), density[t]);
  std::sort(wall.begin(), wall.end());
  for (const auto& [s, u] : wall) f.wall_s.push_back(s), f.wall_values.push_back(u);
  return f;
}

std::vector<double> resample(const DensityField& field, const BoundaryMesh& mesh,
                             const Problem& problem) {
  const std::size_t M = problem.particles.size();
  if (field.particles.size() != M)
    throw std::invalid_argument("resample: a field of " + std::to_string(field.particles.size()) +
                                " particles for " + std::to_string(M));
  std::vector<double> u(mesh.size(), 0.0);
  // Particle by particle in parallel: a circle whose node count changed costs O(n^2),
  // and this ran on the time stepper's serial path twice a stage.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, M, 16), [&](const auto& r) {
    std::vector<double> angles;
    for (std::size_t k = r.begin(); k < r.end(); ++k) {
      const std::size_t b = mesh.particle_begin[k], e = mesh.particle_begin[k + 1];
      const DensityField::Circle& from = field.particles[k];
      const complex c(problem.particles[k].x, problem.particles[k].y);
      const double theta0 = e > b ? std::arg(mesh.z[b] - c) : 0.0;
      if (from.values.size() == e - b && theta0 == from.theta0) {
        std::copy(from.values.begin(), from.values.end(), u.begin() + b);
        continue;
      }
      if (from.values.empty()) continue;
      angles.resize(e - b);
      for (std::size_t t = b; t < e; ++t) angles[t - b] = std::arg(mesh.z[t] - c);
      trigonometric_resample(from, angles, {u.data() + b, e - b});
    }
  });
  const std::size_t nw = field.wall_s.size();
  if (nw == 0) return u;
  const double perimeter = 2 * (problem.Lx + problem.Ly);
  for (std::size_t t = mesh.particle_nodes; t < mesh.size(); ++t) {
    const double s = perimeter_coordinate(problem, mesh.z[t], mesh.nu[t]);
    const auto hi = std::lower_bound(field.wall_s.begin(), field.wall_s.end(), s);
    const std::size_t j = std::size_t(hi - field.wall_s.begin());
    if (j < nw && field.wall_s[j] == s) {
      u[t] = field.wall_values[j];
      continue;
    }
    // Neighbours around the closed perimeter.
    const std::size_t j1 = j % nw, j0 = (j + nw - 1) % nw;
    double s0 = field.wall_s[j0], s1 = field.wall_s[j1];
    if (j == 0) s0 -= perimeter;
    if (j == nw) s1 += perimeter;
    const double w = s1 > s0 ? (s - s0) / (s1 - s0) : 0.5;
    u[t] = (1 - w) * field.wall_values[j0] + w * field.wall_values[j1];
  }
  return u;
}

}  // namespace mrf::bem
