// Warm starts across discretizations (bem/density_field.hpp): the densities of one solve
// carried onto other nodes. Trigonometric interpolation is exact for band-limited
// densities, the walls' linear interpolation second order, the same nodes bitwise; and
// a solve started from a nearby configuration's field converges in fewer iterations to
// the same answer.
#include <doctest/doctest.h>

#include <cmath>
#include <mrfluid/bem/density_field.hpp>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/solver.hpp>
#include <numbers>
#include <vector>

using namespace mrf::bem;

namespace {

constexpr double pi = std::numbers::pi;

Problem box_of_three(double shift = 0) {
  Problem p{.domain = Domain::box, .Lx = 12, .Ly = 8, .H0 = 1};
  p.particles = {{.x = 4 + shift, .y = 4, .radius = 1, .mu_r = 50},
                 {.x = 6.2, .y = 4.3, .radius = 1, .mu_r = 50},
                 {.x = 8, .y = 2.1 - shift, .radius = 1, .mu_r = 50}};
  return p;
}

// A band-limited density on every circle (modes up to 5) and a smooth one on the walls.
double on_circle(double theta, std::size_t k) {
  return std::cos(3 * theta + double(k)) + 0.5 * std::sin(5 * theta) + 0.25 * double(k);
}
double on_wall(double x, double y, const Problem& p) {
  return std::cos(2 * pi * x / p.Lx) * std::cos(pi * y / p.Ly);
}

std::vector<double> sample(const BoundaryMesh& mesh, const Problem& p) {
  std::vector<double> u(mesh.size());
  for (std::size_t t = 0; t < mesh.size(); ++t) {
    const int k = mesh.owner[t];
    if (k >= 0)
      u[t] = on_circle(std::arg(mesh.z[t] - complex(p.particles[k].x, p.particles[k].y)),
                       std::size_t(k));
    else
      u[t] = on_wall(mesh.z[t].real(), mesh.z[t].imag(), p);
  }
  return u;
}

}  // namespace

TEST_CASE("density field: the same nodes come back bitwise") {
  const Problem p = box_of_three();
  const BoundaryMesh mesh = discretize(p, {.nodes_per_particle = 24, .accuracy = 1e-6});
  const auto u = sample(mesh, p);
  CHECK(resample(density_field(mesh, p, u), mesh, p) == u);
}

TEST_CASE("density field: circles exactly, walls to second order, on other nodes") {
  const Problem p = box_of_three();
  const BoundaryMesh from = discretize(p, {.nodes_per_particle = 16, .accuracy = 1e-3});
  const DensityField f = density_field(from, p, sample(from, p));
  for (int n : {24, 40}) {
    for (auto d : {Discretization::fourier, Discretization::panel}) {
      const BoundaryMesh to =
          discretize(p, {.discretization = d, .nodes_per_particle = n, .accuracy = 1e-8});
      const auto got = resample(f, to, p), want = sample(to, p);
      double particles = 0, walls = 0;
      for (std::size_t t = 0; t < to.size(); ++t)
        (to.owner[t] >= 0 ? particles : walls) =
            std::max(to.owner[t] >= 0 ? particles : walls, std::abs(got[t] - want[t]));
      CAPTURE(n);
      CHECK(particles < 1e-12);
      // Linear interpolation between the coarse wall nodes: h^2/8 max|u''|, h the
      // largest node spacing of the coarse walls (below 1 here) and |u''| <= (2 pi/12)^2
      // + (pi/8)^2 < 0.43.
      CHECK(walls < 0.43 / 8);
      CHECK(walls > 0);  // the nodes did move: the test exercises interpolation
    }
  }
  CHECK_THROWS_AS(resample(f, from, Problem{.domain = Domain::free_space, .H0 = 1}),
                  std::invalid_argument);
}

TEST_CASE("density field: a warm start from a nearby configuration saves iterations") {
  const SolverOptions o{.accuracy = 1e-8, .threads = 2};
  Solver before(box_of_three(), o);
  before.solve();
  Solver cold(box_of_three(0.05), o), warm(box_of_three(0.05), o);
  const SolveResult rc = cold.solve(), rw = warm.solve(before.density_field());
  REQUIRE(rc.converged);
  REQUIRE(rw.converged);
  MESSAGE("iterations cold " << rc.gmres_iterations << ", warm " << rw.gmres_iterations);
  CHECK(rw.gmres_iterations < rc.gmres_iterations);
  for (std::size_t k = 0; k < 3; ++k)
    for (int c : {0, 1}) CHECK(rw.forces[k][c] == doctest::Approx(rc.forces[k][c]).epsilon(1e-6));
}

TEST_CASE("density field: extrapolating two earlier solutions in time saves more") {
  // Configurations along a path shift = 0, 0.05, 0.10: the third solve starts from the
  // second alone, or from the second and first extrapolated (c = 1).
  const SolverOptions o{.accuracy = 1e-8, .threads = 2};
  Solver s0(box_of_three(), o), s1(box_of_three(0.05), o);
  s0.solve(), s1.solve();
  Solver warm(box_of_three(0.1), o), extrapolated(box_of_three(0.1), o);
  const SolveResult rw = warm.solve(s1.density_field());
  const SolveResult re = extrapolated.solve(s1.density_field(), s0.density_field(), 1.0);
  REQUIRE(rw.converged);
  REQUIRE(re.converged);
  MESSAGE("iterations warm " << rw.gmres_iterations << ", extrapolated " << re.gmres_iterations);
  CHECK(re.gmres_iterations < rw.gmres_iterations);
  for (std::size_t k = 0; k < 3; ++k)
    for (int c : {0, 1}) CHECK(re.forces[k][c] == doctest::Approx(rw.forces[k][c]).epsilon(1e-6));
}
