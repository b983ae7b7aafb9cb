#pragma once
// The non-magnetic forces of SPEC §4.1 and the hard-sphere rule of §4.3, on plain
// arrays of positions (reduced units: lengths R, forces mu0 H0^2 R).
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/contact_projection.hpp>
#include <span>
#include <vector>

namespace mrf::dynamics {

using bem::Vec2;

struct Repulsion {
  double A = 1, beta = 40;
  /// Gap beyond which exp(-beta d) is below 1e-16 of A: pairs further apart are skipped.
  double cutoff() const;
};

/// F_rep,k = -A sum_l exp(-beta d_kl) r_kl - A exp(-beta d_wall) n_wall (SPEC §4.1), added
/// to `forces`; returns U_rep = (A / beta) [sum_{k<l} exp(-beta d_kl) + sum_k exp(-beta d_k^wall)]
/// (SPEC §4.4). Walls only for a box. O(N) with a cell list.
double add_repulsion(const bem::Problem& p, const Repulsion& rep, std::span<Vec2> forces);

/// The smallest surface gap, particle-particle or particle-wall (infinity if none).
double min_gap(const bem::Problem& p);

/// The largest |v_k| (0 if there are none).
double largest_speed(std::span<const Vec2> v);

/// Pairs of particles, and particles and walls (0..3: left, right, bottom, top), in contact.
/// Each contact may close in at most at its `allow` speed (0: touching).
struct Contacts {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<std::pair<std::size_t, int>> walls;
  std::vector<double> pair_allow, wall_allow;
};
/// The gap below which a pair (or a particle and a wall) counts as touching for the
/// velocity projection: a step can land a little above gap_min, and such a pair must not
/// close in further. The margin follows the step tolerance but stays below a tenth of
/// gap_min, so that a loose tolerance (a fixed-step run) does not freeze pairs far apart.
/// A margin > 0 is taken as it is (DynamicsOptions::contact_margin).
double contact_gap(double gap_min, double tolerance, double margin = 0);

/// Contacts for a step of length h from p: pairs (and walls) closer than `contact` may
/// not approach; those that their speeds `v` could bring together within the step may
/// approach at (gap - gap_min) / h, so that the step ends with them at gap_min instead of
/// through each other ("speculative" contacts: the step need not be cut to the moment of
/// contact). h = 0 gives the touching contacts only.
Contacts find_contacts(const bem::Problem& p, double gap_min, double contact, double h,
                       std::span<const Vec2> v);

/// The contacts for a step of length h from raw velocities (F_mag + F_rep): touching
/// pairs and walls, plus the speculative ones judged from the velocities with the
/// touching contacts projected out. In a jammed cluster the raw speeds are mostly
/// contact pulls that the projection removes; judged from them, every pair within
/// 2 h (v_k + v_l), tens of radii, would become a row.
Contacts step_contacts(const bem::Problem& p, double gap_min, double contact, double h,
                       std::span<const Vec2> v_raw);

/// Hard-sphere rule on velocities: the nearest velocities (contact_projection.hpp) at
/// which no contact closes in faster than it may, so particles in contact slide but do not
/// close in (SPEC §4.3). Normals are taken at p. The projection's work is added to `tally`
/// if given.
void project_velocities(const bem::Problem& p, const Contacts& contacts, std::span<Vec2> velocity,
                        ProjectionTally* tally = nullptr);

/// Hard-sphere rule on positions: the nearest displacement (contact_projection.hpp) that
/// puts every gap at gap_min or above, a few rounds for the gaps' curvature; returns the
/// largest displacement of a particle. The caller checks min_gap() afterwards.
double project_positions(bem::Problem& p, double gap_min, ProjectionTally* tally = nullptr);

/// Clusters of particles whose gaps are below `bond`: id per particle, and per-bond
/// orientation cos^2 against the field (y) averaged (0 if there are no bonds).
struct ChainStatistics {
  std::vector<int> id;
  int clusters = 0;
  double mean_size = 0, largest = 0, bond_orientation = 0;
};
ChainStatistics chain_statistics(const bem::Problem& p, double bond);

}  // namespace mrf::dynamics
