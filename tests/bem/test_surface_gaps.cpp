// surface_gaps (bem/problem.hpp): each particle's nearest surface, a neighbour's or a
// wall's, against a search over every pair, bitwise, in dense, dilute and mixed-radius
// configurations (the search widens for isolated particles alone).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <mrfluid/bem/problem.hpp>
#include <random>

using namespace mrf::bem;

namespace {

// The gap of every pair as surface_gaps defines it (lower index first), and the walls'.
std::vector<double> all_pairs(const Problem& p) {
  const std::size_t n = p.particles.size();
  std::vector<double> gap(n, std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < n; ++k) {
    const Particle& a = p.particles[k];
    if (p.domain == Domain::box)
      gap[k] =
          std::min({a.x - a.radius, p.Lx - a.x - a.radius, a.y - a.radius, p.Ly - a.y - a.radius});
    for (std::size_t l = 0; l < n; ++l) {
      if (l == k) continue;
      const std::size_t lo = std::min(k, l), hi = std::max(k, l);
      const Particle &P = p.particles[lo], &Q = p.particles[hi];
      const double g = std::abs(std::complex<double>(Q.x, Q.y) - std::complex<double>(P.x, P.y)) -
                       P.radius - Q.radius;
      gap[k] = std::min(gap[k], g);
    }
  }
  return gap;
}

// count particles of radii in [rmin, rmax], gaps >= 0.04 to each other and the walls.
Problem placed(Domain domain, double L, int count, double rmin, double rmax, unsigned seed) {
  Problem p{.domain = domain, .Lx = L, .Ly = 0.5 * L, .H0 = 1};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  while (int(p.particles.size()) < count) {
    const double r = rmin + (rmax - rmin) * u(rng);
    const double x = r + 0.04 + u(rng) * (p.Lx - 2 * r - 0.08);
    const double y = r + 0.04 + u(rng) * (p.Ly - 2 * r - 0.08);
    bool ok = true;
    for (const auto& q : p.particles)
      ok = ok && std::hypot(q.x - x, q.y - y) >= q.radius + r + 0.04;
    if (ok) p.particles.push_back({.x = x, .y = y, .radius = r, .mu_r = 2000});
  }
  return p;
}

}  // namespace

TEST_CASE("surface_gaps: each particle's nearest surface, as a search over every pair") {
  struct Case {
    const char* what;
    Problem p;
  };
  const Case cases[] = {
      {"dense, 30 %", placed(Domain::box, 60, 170, 1, 1, 1)},
      {"dilute, 1 %: most search far", placed(Domain::box, 120, 23, 1, 1, 2)},
      {"mixed radii", placed(Domain::box, 60, 120, 0.3, 2.5, 3)},
      {"free space, far apart", placed(Domain::free_space, 400, 12, 0.5, 1.5, 4)},
  };
  for (const auto& c : cases) {
    CAPTURE(c.what);
    const auto want = all_pairs(c.p);
    const auto got = surface_gaps(c.p);
    REQUIRE(got.size() == want.size());
    for (std::size_t k = 0; k < got.size(); ++k) {
      CAPTURE(k);
      CHECK(got[k] == want[k]);
    }
  }
  // One particle: its wall gap; in free space, none.
  const Problem one{.domain = Domain::box,
                    .Lx = 10,
                    .Ly = 6,
                    .H0 = 1,
                    .particles = {{.x = 3, .y = 2.5, .radius = 1, .mu_r = 2}}};
  CHECK(surface_gaps(one)[0] == 1.5);
  Problem alone = one;
  alone.domain = Domain::free_space;
  CHECK(std::isinf(surface_gaps(alone)[0]));
}
