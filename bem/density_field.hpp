#pragma once
// The densities of a solve as functions on the boundaries, free of the nodes they were
// solved on: around each particle its equispaced nodal values, along the walls the
// values at positions on the container's perimeter. A time stepper's next solve has
// other nodes (the resolution follows the gaps, the walls are refined near particles),
// and resample() carries the last solution onto them as GMRES's starting guess:
// trigonometric interpolation on each circle (exact for the band-limited densities its
// nodes resolve), linear interpolation along the walls. Particles are matched by index,
// in their own frame: a translated particle takes its density with it.
#include <mrfluid/bem/problem.hpp>
#include <span>
#include <vector>

namespace mrf::bem {

struct BoundaryMesh;

struct DensityField {
  /// Node j of particle k lies at angle theta0 + 2 pi j / n around its centre.
  struct Circle {
    double theta0 = 0;
    std::vector<double> values;
  };
  std::vector<Circle> particles;
  /// Wall nodes by perimeter coordinate (increasing), counter-clockwise from (0, 0).
  std::vector<double> wall_s, wall_values;

  bool empty() const { return particles.empty() && wall_s.empty(); }
};

/// The field of `density` (one value per node of `mesh`, in unknown order).
DensityField density_field(const BoundaryMesh& mesh, const Problem& problem,
                           std::span<const double> density);

/// `field` at the nodes of `mesh` (a discretization of `problem`, with as many particles
/// as the field; std::invalid_argument otherwise). A particle with the same nodes gets
/// its values back bitwise.
std::vector<double> resample(const DensityField& field, const BoundaryMesh& mesh,
                             const Problem& problem);

}  // namespace mrf::bem
