#pragma once
// The nearest motion that violates no contact: the quadratic programme behind the
// hard-sphere rule (SPEC §4.3), for velocities and for position corrections alike,
//
//   minimise 1/2 sum_k |u_k - u0_k|^2  subject to  n_i . (u_l - u_k) + a_i >= 0
//
// for every contact row i: a pair of particles k, l with the unit normal n_i from k to
// l, or a particle k and a wall (u_l = 0, n_i the wall's outward normal). For
// velocities a_i is the approach speed a contact is allowed; for positions it is the
// gap above gap_min, and u the displacement.
//
// Gauss-Seidel on the multipliers (Hildreth's method) solves most programmes in a few
// sweeps, but converges slowly through long, jammed clusters: 200 sweeps left a
// 16-particle cluster of the seed's 5 % case approaching. Newton steps on the active set
// fail there too, since a jammed cluster has more contacts than freedoms and the active
// rows' J_A J_A^T is singular (multipliers of 1e10 either sign in the seed's 30 % case,
// then 60 000 sweeps, 3-6 s a projection). So 50 sweeps are followed by a primal-dual
// interior point method, whose Newton systems (I + J^T D J) stay positive definite
// however degenerate the rows; the sweeps go on only if round-off stops it short.
// The programme's connected components (rows that share no particle) are solved apart
// and side by side: only the jammed clusters reach the interior point.
#include <cstddef>
#include <limits>
#include <mrfluid/bem/solver.hpp>
#include <span>

namespace mrf::dynamics {

struct ContactRow {
  static constexpr std::size_t wall = std::numeric_limits<std::size_t>::max();
  std::size_t k = 0, l = wall;  ///< particles; l = wall for a wall contact
  bem::Vec2 n{0, 0};            ///< unit normal from k towards l (or into the wall)
  double a = 0;                 ///< allowed approach (speed, or distance)
};

/// How a programme was solved, for tests and profiles: Gauss-Seidel sweeps (those before
/// the interior point and any after it) and the interior point's Newton steps, summed over
/// the programme's connected components, and whether its answer was the one returned for
/// any of them.
struct ProjectionStats {
  int sweeps = 0;
  int newton_steps = 0;
  bool interior_point = false;  ///< the interior point's answer was returned (a component)
  bool fallback = false;        ///< it stopped short, and the sweeps went on (a component)
};

/// ProjectionStats summed over the projections of a run (Simulation::Work, summary.json's
/// work.contact_projections): what the contacts cost when a profile shows them.
struct ProjectionTally {
  long projections = 0, sweeps = 0, interior_point = 0, newton_steps = 0, fallbacks = 0;
  void add(const ProjectionStats& s) {
    ++projections, sweeps += s.sweeps, newton_steps += s.newton_steps;
    interior_point += s.interior_point, fallbacks += s.fallback;
  }
};

/// Replaces u by the solution of the programme above, u0 being u on entry, every row
/// holding to within `tolerance` (0: 1e-12 of the largest |u0| or |a|). On the degenerate
/// programmes of jammed clusters it may stop at a feasible u a little off the nearest.
/// Returns the largest violation left, max_i -(n_i . (u_l - u_k) + a_i); above the
/// tolerance, the rows admit no solution to round-off (the caller rejects what it was
/// for).
double project_on_contacts(std::span<const ContactRow> rows, std::span<bem::Vec2> u,
                           double tolerance = 0, ProjectionStats* stats = nullptr);

}  // namespace mrf::dynamics
