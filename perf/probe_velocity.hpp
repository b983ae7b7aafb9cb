#pragma once
// The right-hand side of the particle dynamics as the probes evaluate it (SPEC §4.2,
// reduced units, unit mobility): one global solve for F_mag, plus F_rep, and optionally
// the hard-sphere projection on a given set of contacts with the normals at the evaluated
// positions, as a step's stages see it (dynamics/simulation.cpp).
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <vector>

namespace mrf::perf {

struct ProbeVelocity {
  const bem::SolverOptions& solver;
  const dynamics::Repulsion& rep;
  const dynamics::Contacts* contacts = nullptr;  ///< projected on these when asked
  const bem::DensityField* warm = nullptr;       ///< warm start of every solve, if set
  long solves = 0;

  std::vector<bem::Vec2> operator()(const bem::Problem& p, bool project,
                                    bem::DensityField* field = nullptr) {
    bem::Solver s(p, solver);
    const auto r = warm ? s.solve(*warm) : s.solve();
    ++solves;
    std::vector<bem::Vec2> v = r.forces;
    dynamics::add_repulsion(p, rep, v);
    if (project) dynamics::project_velocities(p, *contacts, v);
    if (field) *field = s.density_field();
    return v;
  }
};

}  // namespace mrf::perf
