#pragma once
// The magnetostatic problem of one instant (SPEC §1): circular particles of given
// radius and permeability, either in the seed's rectangular container with Dirichlet
// data phi = H0 (Ly - y) on its walls, or in free space with phi -> -H0 y at infinity.
// Everything in reduced units (SPEC §4.2): lengths in particle radii R, field in H0,
// permeability relative to the carrier's mu0 = 1.
#include <string>
#include <vector>

namespace mrf::bem {

struct Particle {
  double x = 0, y = 0;  ///< centre
  double radius = 1;    ///< R_k
  double mu_r = 2000;   ///< mu_k / mu0
  /// Contrast lambda_k = (mu_k - mu0) / (mu_k + mu0) (SPEC §1).
  double contrast() const { return (mu_r - 1) / (mu_r + 1); }
};

enum class Domain { box, free_space };

struct Problem {
  Domain domain = Domain::box;
  double Lx = 0, Ly = 0;  ///< container [0, Lx] x [0, Ly]; box only
  double H0 = 1;          ///< applied field along +y
  std::vector<Particle> particles = {};

  /// Container area |Omega0| (box only).
  double area() const { return Lx * Ly; }
};

/// Throws std::invalid_argument with a message naming the offending particle (by index,
/// 0-based, and position) or parameter: non-finite values, radius <= 0, mu_r <= 0,
/// overlapping or touching particles, a particle outside the box or touching a wall, a
/// box of non-positive size, H0 not finite. O(N) with a cell list.
void validate(const Problem& problem);

/// Distance from particle k's surface to its nearest neighbour's surface or wall
/// (infinity if it has none), for every particle: the gaps that set the resolution.
std::vector<double> surface_gaps(const Problem& problem);

/// Every pair of particles whose surfaces are closer than `reach`: (k, l, gap), k < l,
/// ordered by k then l. O(N) with a cell list.
struct ClosePair {
  std::size_t k, l;
  double gap;
};
std::vector<ClosePair> close_pairs(const Problem& problem, double reach);

}  // namespace mrf::bem
