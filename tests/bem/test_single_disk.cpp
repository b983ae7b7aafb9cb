// One disk in a uniform field, free space (SPEC §3.2): every quantity has a closed form.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/bem/solver.hpp>
#include <numbers>

using namespace mrf::bem;
using std::numbers::pi;

TEST_CASE("single disk in free space: densities, fields, force and dipole in closed form") {
  for (auto disc : {Discretization::fourier, Discretization::panel}) {
    for (double mu_r : {10.0, 2000.0}) {
      CAPTURE(to_string(disc));
      CAPTURE(mu_r);
      const double R = 1.7, H0 = 0.8;
      const Particle p{.x = 0.4, .y = -1.1, .radius = R, .mu_r = mu_r};
      const double lambda = p.contrast();
      Problem problem{.domain = Domain::free_space, .H0 = H0, .particles = {p}};
      const bool panel = disc == Discretization::panel;
      Solver solver(problem, {.discretization = disc,
                              .nodes_per_particle = panel ? 256 : 0,
                              .accuracy = 1e-10,
                              .threads = 2});
      const auto r = solver.solve();
      CHECK(r.converged);
      // Both are exact here: a single circle's own K' only sees the mean (SPEC §2.1),
      // whatever the interpolant, so the solve is exact up to GMRES and rounding.
      const double tol = 1e-9;
      // eta = -2 lambda H0 sin(theta): the own K' of a circle only sees the mean.
      const auto eta = solver.densities();
      const auto z = solver.nodes();
      double err = 0, mean = 0;
      for (std::size_t i = 0; i < eta.size(); ++i) {
        const double s = (z[i][1] - p.y) / std::hypot(z[i][0] - p.x, z[i][1] - p.y);
        err = std::max(err, std::abs(eta[i] + 2 * lambda * H0 * s));
        mean += eta[i] * solver.weights()[i];
      }
      CHECK(err < tol * 2 * H0 * 10);
      CHECK(std::abs(mean) < 1e-12);
      CHECK(r.dipoles[0][0] == doctest::Approx(0).scale(1).epsilon(tol * R * R * H0));
      CHECK(r.dipoles[0][1] == doctest::Approx(-2 * lambda * pi * R * R * H0).epsilon(tol * 5));
      for (int c = 0; c < 2; ++c) {
        CHECK(std::abs(r.forces[0][c]) < tol * H0 * H0 * R);
        CHECK(std::abs(r.forces_stress[0][c]) < tol * H0 * H0 * R * 10);
      }
      // Interior field 2/(mu_r + 1) H0 = (1 - lambda) H0 along y; outside, the applied
      // potential plus a line dipole, S eta = -(m . (z - X)) / (2 pi r^2).
      const std::vector<Vec2> pts = {{p.x, p.y},
                                     {p.x + 0.5 * R, p.y - 0.3 * R},
                                     {p.x + 0.9 * R, p.y},
                                     {p.x + 3 * R, p.y + 2 * R},
                                     {p.x - 1.05 * R, p.y + 0.2 * R}};
      const auto f = solver.field(pts);
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const double dx = pts[i][0] - p.x, dy = pts[i][1] - p.y, r2 = dx * dx + dy * dy;
        CAPTURE(i);
        if (r2 < R * R) {
          CHECK(f.H[i][0] == doctest::Approx(0).scale(1).epsilon(tol * 10));
          CHECK(f.H[i][1] == doctest::Approx((1 - lambda) * H0).epsilon(1e-7));
        } else {
          const double m = -2 * lambda * pi * R * R * H0;
          const double phi = -H0 * pts[i][1] - m * dy / (2 * pi * r2);
          CHECK(f.potential[i] == doctest::Approx(phi).epsilon(tol * 10));
        }
      }
    }
  }
}
