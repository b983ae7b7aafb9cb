#include "run_checkpoint.hpp"

#include <type_traits>

namespace mrf::app {

namespace {

// Every counter of Work, by name: one list for saving, reading back and adding up (a
// counter Work gains belongs here too, or a continued run forgets what came before).
template <class W, class F>
void each_counter(W& w, F&& f) {
  f("solves", w.solves);
  f("gmres_iterations", w.gmres_iterations);
  f("seconds.discretize", w.solve.discretize);
  f("seconds.fmm_setup", w.solve.fmm_setup);
  f("seconds.near_field", w.solve.near_field);
  f("seconds.preconditioner", w.solve.preconditioner);
  f("seconds.setup", w.solve.setup);
  f("seconds.gmres", w.solve.gmres);
  f("seconds.matvec", w.solve.matvec);
  f("seconds.block_solves", w.solve.block_solves);
  f("seconds.observables", w.solve.observables);
  f("seconds.repulsion_and_projection", w.repulsion_and_projection);
  f("rejected.error", w.rejected_error);
  f("rejected.inadmissible_stage", w.rejected_inadmissible);
  f("rejected.overshoot", w.rejected_overshoot);
  f("stiffness_solves", w.stiffness_solves);
  f("steps_stabilized", w.steps_stabilized);
  f("preconditioner_blocks.factored", w.clusters_factored);
  f("preconditioner_blocks.reused", w.clusters_reused);
  f("fmm_plans.moved", w.fmm_plans_moved);
  f("fmm_plans.lists_kept", w.fmm_lists_kept);
  f("contact_projections.projections", w.contacts.projections);
  f("contact_projections.sweeps", w.contacts.sweeps);
  f("contact_projections.interior_point", w.contacts.interior_point);
  f("contact_projections.newton_steps", w.contacts.newton_steps);
  f("contact_projections.fallbacks", w.contacts.fallbacks);
}

}  // namespace

std::map<std::string, double> work_counters(const Work& work) {
  std::map<std::string, double> counters;
  each_counter(work, [&](const char* name, const auto& v) { counters[name] = double(v); });
  return counters;
}

Work add_work(const Work& work, const std::map<std::string, double>& saved) {
  Work sum = work;
  each_counter(sum, [&](const char* name, auto& v) {
    if (const auto it = saved.find(name); it != saved.end())
      v += static_cast<std::remove_reference_t<decltype(v)>>(it->second);
  });
  return sum;
}

io::Checkpoint make_checkpoint(const dynamics::Simulation& sim, const RunTotals& totals,
                               const std::string& config, const std::string& case_file) {
  dynamics::State s = sim.state();
  io::Checkpoint c;
  c.step = s.step;
  c.rejected = s.rejected;
  c.t = s.t;
  c.dt = s.dt;
  c.complete = sim.done();
  c.positions = std::move(s.positions);
  c.densities = std::move(s.densities);
  c.velocities = std::move(s.velocities);
  c.stiffness = {s.stiffness.stabilized,  s.stiffness.rho,           s.stiffness.rho_step,
                 s.stiffness.stiff_steps, s.stiffness.switched_step, std::move(s.stiffness.mode),
                 s.stiffness.h_last,      s.stiffness.err_last};
  c.frames = totals.frames;
  c.wall_seconds = totals.wall_seconds;
  c.config = config;
  c.case_file = case_file;
  c.counters = totals.counters;
  return c;
}

dynamics::State saved_state(const io::Checkpoint& c) {
  dynamics::State s;
  s.t = c.t;
  s.dt = c.dt;
  s.step = c.step;
  s.rejected = c.rejected;
  s.positions = c.positions;
  s.densities = c.densities;
  s.velocities = c.velocities;
  s.stiffness = {c.stiffness.stabilized,  c.stiffness.rho,           c.stiffness.rho_step,
                 c.stiffness.stiff_steps, c.stiffness.switched_step, c.stiffness.mode,
                 c.stiffness.h_last,      c.stiffness.err_last};
  return s;
}

}  // namespace mrf::app
