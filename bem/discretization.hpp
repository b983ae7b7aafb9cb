#pragma once
// The boundaries as elements carrying nodal densities (SPEC §2.4): every particle a
// circle with trapezoidal (Fourier) nodes, or a ring of constant-density arcs (the
// seed's panels, collocated at their midpoints);
// the container's walls straight Gauss-Legendre panels, graded towards the corners and
// refined where a particle comes near. Nodes are numbered particle by particle, then the
// walls; that numbering is the order of the unknowns.
#include <cstdint>
#include <mrfluid/bem/gauss_legendre.hpp>
#include <mrfluid/bem/layer_weights.hpp>
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/bem/solver.hpp>
#include <vector>

namespace mrf::bem {

struct Element {
  enum class Kind : std::uint8_t { circle, arc, segment } kind;
  Layer layer;           ///< single on particles, dipole on walls
  int owner;             ///< particle index, -1 for a wall
  std::uint32_t begin;   ///< first node
  std::uint32_t count;   ///< nodes
  complex c = 0;         ///< circle: centre
  double radius = 0;     ///< circle: radius
  double theta0 = 0;     ///< circle: angle of node 0; arc: start angle
  double theta1 = 0;     ///< arc: end angle
  complex a = 0, b = 0;  ///< segment: end points, counter-clockwise around its region
};

struct BoundaryMesh {
  std::vector<complex> z;        ///< node positions
  std::vector<complex> nu;       ///< unit outward normals (out of particle / container)
  std::vector<double> ds;        ///< quadrature weights
  std::vector<int> owner;        ///< particle index or -1
  std::vector<double> contrast;  ///< lambda of the node's particle, 0 on walls
  std::vector<Element> elements;
  std::vector<std::uint32_t> element_of_node;
  std::vector<std::size_t> particle_begin;  ///< nodes of particle k: [begin[k], begin[k+1])
  std::size_t particle_nodes = 0;           ///< wall nodes follow
  std::vector<int> nodes_per_particle;
  /// Gauss-Legendre rules by node count q (rules[q]), for the segments.
  std::vector<GaussLegendre> rules;
  double error_estimate = 0;

  std::size_t size() const { return z.size(); }
  const GaussLegendre& rule(const Element& e) const { return rules[e.count]; }
};

/// Densities on a particle decay in Fourier mode m like rho^m, with rho set by the gap
/// g (in radii) to the nearest neighbour: the image charges of two circles accumulate at
/// the foci of their bipolar coordinates, at radius rho = 1 + g/2 - sqrt(g + g^2/4).
double fourier_decay(double gap_in_radii);

BoundaryMesh discretize(const Problem& problem, const SolverOptions& options);

}  // namespace mrf::bem
