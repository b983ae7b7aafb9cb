#include <algorithm>
#include <cmath>
#include <limits>
#include <mrfluid/bem/cell_grid.hpp>
#include <mrfluid/bem/problem.hpp>
#include <sstream>
#include <stdexcept>

namespace mrf::bem {
namespace {

std::string where(std::size_t k, const Particle& p) {
  std::ostringstream s;
  s << "particle " << k << " at (" << p.x << ", " << p.y << ")";
  return s.str();
}

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument(what);
}

std::vector<std::complex<double>> centres(const Problem& problem) {
  std::vector<std::complex<double>> c;
  c.reserve(problem.particles.size());
  for (const auto& p : problem.particles) c.emplace_back(p.x, p.y);
  return c;
}

double max_radius(const Problem& problem) {
  double r = 0;
  for (const auto& p : problem.particles) r = std::max(r, p.radius);
  return r;
}

// Calls f(k, l, gap) for every pair k < l whose surfaces are closer than `reach`.
template <class F>
void for_each_close_pair(const Problem& problem, double reach, F&& f) {
  const auto c = centres(problem);
  const double rmax = max_radius(problem);
  const CellGrid grid(c, 2 * rmax + reach);
  for (std::size_t k = 0; k < c.size(); ++k) {
    const auto& pk = problem.particles[k];
    grid.for_each_within(c[k], pk.radius + rmax + reach, [&](std::uint32_t l) {
      if (l <= k) return;
      const auto& pl = problem.particles[l];
      const double gap = std::abs(c[l] - c[k]) - pk.radius - pl.radius;
      if (gap < reach) f(k, std::size_t(l), gap);
    });
  }
}

double wall_gap(const Problem& problem, const Particle& p) {
  if (problem.domain != Domain::box) return std::numeric_limits<double>::infinity();
  return std::min(
      {p.x - p.radius, problem.Lx - p.x - p.radius, p.y - p.radius, problem.Ly - p.y - p.radius});
}

}  // namespace

void validate(const Problem& problem) {
  if (!std::isfinite(problem.H0)) fail("field H0 is not finite");
  if (problem.domain == Domain::box) {
    if (!(std::isfinite(problem.Lx) && std::isfinite(problem.Ly)) || problem.Lx <= 0 ||
        problem.Ly <= 0) {
      std::ostringstream s;
      s << "box size [" << problem.Lx << ", " << problem.Ly << "] must be two positive numbers";
      fail(s.str());
    }
  }
  for (std::size_t k = 0; k < problem.particles.size(); ++k) {
    const auto& p = problem.particles[k];
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) fail(where(k, p) + ": position is not finite");
    if (!(p.radius > 0) || !std::isfinite(p.radius))
      fail(where(k, p) + ": radius " + std::to_string(p.radius) + " must be positive");
    if (!(p.mu_r > 0) || !std::isfinite(p.mu_r))
      fail(where(k, p) + ": mu_r " + std::to_string(p.mu_r) + " must be positive");
    if (problem.domain == Domain::box) {
      const double g = wall_gap(problem, p);
      if (!(g > 0)) {
        std::ostringstream s;
        s << where(k, p) << ": " << (g < -p.radius ? "outside the box" : "touches a wall")
          << " (gap to the nearest wall " << g << ", box [0, " << problem.Lx << "] x [0, "
          << problem.Ly << "])";
        fail(s.str());
      }
    }
  }
  for_each_close_pair(problem, 0.0, [&](std::size_t k, std::size_t l, double gap) {
    std::ostringstream s;
    s << where(k, problem.particles[k]) << " and " << where(l, problem.particles[l])
      << (gap < 0 ? " overlap" : " touch") << " (surface gap " << gap << ")";
    fail(s.str());
  });
}

std::vector<ClosePair> close_pairs(const Problem& problem, double reach) {
  std::vector<ClosePair> pairs;
  for_each_close_pair(problem, reach, [&](std::size_t k, std::size_t l, double g) {
    pairs.push_back({k, l, g});
  });
  return pairs;
}

std::vector<double> surface_gaps(const Problem& problem) {
  const std::size_t n = problem.particles.size();
  std::vector<double> gap(n);
  for (std::size_t k = 0; k < n; ++k) gap[k] = wall_gap(problem, problem.particles[k]);
  if (n < 2) return gap;
  const auto c = centres(problem);
  const double rmax = max_radius(problem);
  // Each particle's neighbours within `reach`; those that found nothing nearer than it
  // (isolated ones, in a dilute box) search again four times as far, alone: every
  // particle searching again for a few was most of the cost (1.5 ms for 1024 particles,
  // on the time stepper's serial path several times a solve).
  std::vector<std::size_t> open(n);
  for (std::size_t k = 0; k < n; ++k) open[k] = k;
  double reach = 0.5 * rmax;
  for (int round = 0; !open.empty(); ++round, reach *= 4) {
    const CellGrid grid(c, 2 * rmax + reach);
    std::vector<std::size_t> still;
    for (const std::size_t k : open) {
      double best = gap[k];
      grid.for_each_within(c[k], problem.particles[k].radius + rmax + reach, [&](std::uint32_t l) {
        if (l == k) return;
        // The pair's gap as every other search computes it, the lower index first.
        const std::size_t lo = std::min<std::size_t>(k, l), hi = std::max<std::size_t>(k, l);
        const double g =
            std::abs(c[hi] - c[lo]) - problem.particles[lo].radius - problem.particles[hi].radius;
        if (g < reach) best = std::min(best, g);
      });
      if (best < reach || round == 63)
        gap[k] = best;
      else
        still.push_back(k);
    }
    open.swap(still);
  }
  return gap;
}

}  // namespace mrf::bem
