#pragma once
// The state a probe (jacobian_probe, local_force_probe, w_step_probe) works on: a run's
// checkpoint, which carries its case (the box, the particles' radius and permeability,
// gap_min, the tolerance and the repulsion, reduced units); or a state of dynamics_bench
// --save-state, or a file of centres, both taken in the seed's box (158 x 66.67 R) at
// mu_r 2000 with the given gap_min and tolerance.
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/io/checkpoint.hpp>
#include <mrfluid/io/config.hpp>
#include <mrfluid/io/positions_file.hpp>
#include <stdexcept>
#include <string>

namespace mrf::perf {

struct ProbeState {
  bem::Problem problem;
  double gap_min = 0.04, tolerance = 0.003;  ///< R
  dynamics::Repulsion repulsion{};
  io::Checkpoint checkpoint;  ///< empty when read from positions
};

inline ProbeState read_probe_state(const std::string& checkpoint, const std::string& positions,
                                   double gap_min, double tolerance) {
  ProbeState s{.problem = {.domain = bem::Domain::box, .Lx = 158, .Ly = 200.0 / 3, .H0 = 1},
               .gap_min = gap_min,
               .tolerance = tolerance,
               .repulsion = {},
               .checkpoint = {}};
  if (!checkpoint.empty()) s.checkpoint = io::read_checkpoint(checkpoint);
  if (!checkpoint.empty() && !s.checkpoint.config.empty()) {
    const auto c = io::parse_case(s.checkpoint.config, checkpoint, {}, io::Purpose::run);
    s.problem = c.problem;
    s.gap_min = c.dynamics.gap_min, s.tolerance = c.dynamics.tolerance;
    s.repulsion = {c.dynamics.repulsion_A, c.dynamics.repulsion_beta};
    auto& particles = s.problem.particles;
    if (particles.size() != s.checkpoint.positions.size())
      throw std::invalid_argument(checkpoint +
                                  ": the checkpoint's case places another number of particles");
    for (std::size_t k = 0; k < particles.size(); ++k)
      particles[k].x = s.checkpoint.positions[k][0], particles[k].y = s.checkpoint.positions[k][1];
  } else if (!checkpoint.empty()) {
    // A state dynamics_bench --save-state wrote: no case of its own, the seed's box.
    for (const auto& c : s.checkpoint.positions)
      s.problem.particles.push_back({.x = c[0], .y = c[1], .radius = 1, .mu_r = 2000});
  } else {
    for (const auto& c : io::read_positions(positions))
      s.problem.particles.push_back({.x = c[0], .y = c[1], .radius = 1, .mu_r = 2000});
  }
  return s;
}

}  // namespace mrf::perf
