#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/preconditioner.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/dynamics/simulation.hpp>
#include <stdexcept>

namespace mrf::dynamics {
namespace {

using clock_type = std::chrono::steady_clock;

// One evaluation of the right-hand side dX/dt = F_mag + F_rep (SPEC §4.2) with the
// hard-sphere projection, at one configuration.
struct Evaluation {
  bool ok = false;          // false: the configuration is not admissible (overlap, wall)
  std::vector<Vec2> v;      // projected on the contacts it was evaluated with
  std::vector<Vec2> v_raw;  // F_mag + F_rep before the projection
  bem::SolveResult solve;
  std::vector<double> densities;  // on this configuration's nodes (checkpoints)
  bem::DensityField field;        // the same, to warm-start solves on other nodes
  std::shared_ptr<const bem::ClusterPreconditioner> preconditioner;  // to lend
  double U_rep = 0;
};

// Bogacki-Shampine 3(2) (1989): third order, embedded second order, first same as last.
constexpr double b1 = 2.0 / 9, b2 = 1.0 / 3, b3 = 4.0 / 9;
constexpr double e1 = -5.0 / 72, e2 = 1.0 / 12, e3 = 1.0 / 9, e4 = -1.0 / 8;

bem::Problem moved(const bem::Problem& p, double h,
                   std::initializer_list<std::pair<double, const std::vector<Vec2>*>> terms) {
  bem::Problem q = p;
  for (std::size_t k = 0; k < q.particles.size(); ++k)
    for (const auto& [c, v] : terms) {
      q.particles[k].x += h * c * (*v)[k][0];
      q.particles[k].y += h * c * (*v)[k][1];
    }
  return q;
}

}  // namespace

struct Simulation::Impl {
  bem::Problem problem;
  bem::SolverOptions solver;
  DynamicsOptions opt;
  Repulsion rep;
  double t = 0, dt = 0;
  long step = 0, rejected = 0;
  Evaluation current;  // at `problem`
  Observables obs;
  ChainStatistics chains;
  clock_type::time_point start = clock_type::now();
  mutable Work work;

  // Pairs this close count as touching for the velocity projection: a step can land a
  // little above gap_min, and such a pair must not be allowed to close in further. The
  // margin follows the step tolerance but stays below a tenth of gap_min, so that a
  // loose tolerance (a fixed-step run) does not freeze pairs far apart.
  double contact() const {
    return opt.gap_min + std::max(1e-9, std::min(0.1 * opt.tolerance, 0.1 * opt.gap_min));
  }

  // The contacts of the step's start hold for all its stages, so that the right-hand
  // side is smooth within a step (contacts switching between stages would make the
  // error estimate first order and the steps collapse); contacts made during the step are
  // resolved by the position projection at its end.
  Contacts contacts;

  // The right-hand side at `p`, GMRES started from the solution `from` (of a nearby
  // configuration). Inner stages (`accepted_candidate` false) skip the cross-check
  // formulas: only the end of a step reports mu_eff_flux and the stress forces. They
  // also keep the preconditioner blocks of the step's start where its clusters kept
  // their shape; a step's end factors its own, so that the next step's stages reuse the
  // same factorisations whether or not the run was resumed at that step.
  //
  // Within a step, a stage's guess is extrapolated linearly in time from the two stages
  // before it (`earlier`, `c`: bem::Solver::solve); across steps it is not, so that a
  // resumed run, which has only the last solution, starts every solve from what the
  // uninterrupted run did.
  Evaluation evaluate(const bem::Problem& p, const Evaluation& from, bool accepted_candidate,
                      const Evaluation* earlier = nullptr, double c = 0) const {
    Evaluation e;
    if (!(min_gap(p) > 0)) return e;
    try {
      bem::SolverOptions o = solver;
      o.cross_checks = accepted_candidate && solver.cross_checks;
      if (!accepted_candidate) o.reuse_preconditioner = current.preconditioner;
      bem::Solver s(p, o);
      e.solve = earlier ? s.solve(from.field, earlier->field, c) : s.solve(from.field);
      e.densities.assign(s.densities().begin(), s.densities().end());
      e.field = s.density_field();
      e.preconditioner = s.preconditioner();
      work.clusters_reused += long(e.solve.reused_clusters);
      work.clusters_factored += long(e.solve.clusters - e.solve.reused_clusters);
      const auto& st = e.solve.times;
      work.solve.discretize += st.discretize, work.solve.fmm_setup += st.fmm_setup;
      work.solve.near_field += st.near_field, work.solve.preconditioner += st.preconditioner;
      work.solve.gmres += st.gmres, work.solve.matvec += st.matvec;
      work.solve.block_solves += st.block_solves;
      work.solve.observables += st.observables;
      ++work.solves, work.gmres_iterations += e.solve.gmres_iterations;
    } catch (const std::invalid_argument&) {
      return e;  // a particle through a wall or another: not admissible
    }
    const auto t0 = clock_type::now();
    e.v = e.solve.forces;
    e.U_rep = add_repulsion(p, rep, e.v);
    e.v_raw = e.v;
    project_velocities(p, contacts, e.v);
    work.repulsion_and_projection += std::chrono::duration<double>(clock_type::now() - t0).count();
    e.ok = true;
    return e;
  }

  double energy(const Evaluation& e) const {
    // Co-energy W (SPEC §3.3): 1/2 mu_eff H0^2 |Omega0| in the box, -1/2 H0 sum m_y free.
    if (problem.domain == bem::Domain::box)
      return 0.5 * *e.solve.mu_eff * problem.H0 * problem.H0 * problem.area();
    double my = 0;
    for (const auto& m : e.solve.dipoles) my += m[1];
    return -0.5 * problem.H0 * my;
  }

  void observe(double h, const bem::Problem& before) {
    obs.step = step, obs.rejected = rejected, obs.t = t, obs.dt = h;
    obs.mu_eff = current.solve.mu_eff.value_or(1.0);
    obs.mu_eff_flux = current.solve.mu_eff_flux.value_or(1.0);
    double vbar = 0;
    const std::size_t M = problem.particles.size();
    for (std::size_t k = 0; k < M && h > 0; ++k)
      vbar += std::hypot(problem.particles[k].x - before.particles[k].x,
                         problem.particles[k].y - before.particles[k].y) /
              h;
    vbar = M ? vbar / M : 0;
    obs.kinetic_energy = 0.5 * vbar * vbar;
    obs.min_gap = min_gap(problem);
    obs.lyapunov = energy(current) - current.U_rep;
    obs.gmres_iterations = current.solve.gmres_iterations;
    obs.gmres_residual = current.solve.residual;
    obs.wall_seconds = std::chrono::duration<double>(clock_type::now() - start).count();
    chains = chain_statistics(problem, opt.gap_min + 0.05);
    obs.clusters = chains.clusters;
    obs.mean_cluster = chains.mean_size;
    obs.largest_cluster = chains.largest;
    obs.bond_orientation = chains.bond_orientation;
  }
};

Simulation::Simulation(const bem::Problem& initial, bem::SolverOptions solver,
                       DynamicsOptions options)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  if (!(options.t_end > 0)) throw std::invalid_argument("dynamics t_end must be positive");
  if (!(options.gap_min > 0)) throw std::invalid_argument("dynamics gap_min must be positive");
  if (!(options.tolerance > 0)) throw std::invalid_argument("dynamics tolerance must be positive");
  if (!(options.dt_max > 0)) throw std::invalid_argument("dynamics dt_max must be positive");
  bem::validate(initial);
  if (!solver.scheduler) solver.scheduler = std::make_shared<engine::Scheduler>(solver.threads);
  m.problem = initial;
  m.solver = solver;
  m.opt = options;
  m.rep = {options.repulsion_A, options.repulsion_beta};
  // Start admissible: push particles closer than gap_min apart (a random placement or a
  // file may put them anywhere above contact).
  project_positions(m.problem, options.gap_min);
  m.contacts = find_contacts(m.problem, options.gap_min, m.contact(), 0, {});
  m.current = m.evaluate(m.problem, {}, true);
  if (!m.current.ok) throw std::invalid_argument("initial configuration is not admissible");
  double vmax = 0;
  for (const auto& v : m.current.v) vmax = std::max(vmax, std::hypot(v[0], v[1]));
  m.dt = options.dt_initial > 0
             ? options.dt_initial
             : std::min(options.dt_max, 0.5 * options.tolerance / std::max(vmax, 1e-12));
  m.observe(0, m.problem);
}

Simulation::~Simulation() = default;

bool Simulation::done() const {
  const auto& m = *impl_;
  return m.t >= m.opt.t_end * (1 - 1e-12) || m.step >= m.opt.max_steps;
}

const Observables& Simulation::step() {
  auto& m = *impl_;
  const DynamicsOptions& o = m.opt;
  const double floor = 1e-12 * o.t_end;
  bool rejected_this_step = false;
  auto timed = [&](auto&& f) {  // the contact work outside the solves, for the time split
    const auto t0 = clock_type::now();
    f();
    m.work.repulsion_and_projection +=
        std::chrono::duration<double>(clock_type::now() - t0).count();
  };
  while (true) {
    const double h = std::min(m.dt, o.t_end - m.t);
    std::vector<Vec2> k1 = m.current.v_raw;
    timed([&] {
      // Every stage of this attempt sees the contacts of this step length.
      // (Speculative contacts judged from the raw speeds made 48 562 rows for 1024
      // particles in the 30 % case at 1.68 tau, and its projection minutes to factor.)
      m.contacts = step_contacts(m.problem, o.gap_min, m.contact(), h, m.current.v_raw);
      project_velocities(m.problem, m.contacts, k1);
    });
    auto reject = [&](double factor, long& cause) {
      ++m.rejected, ++cause;
      rejected_this_step = true;
      m.dt = h * factor;
      if (m.dt < floor)
        throw std::runtime_error("time step fell below " + std::to_string(floor) +
                                 " at t = " + std::to_string(m.t));
    };
    // Each stage starts GMRES from the one before it, the nearest configuration solved.
    const Evaluation s2 = m.evaluate(moved(m.problem, h, {{0.5, &k1}}), m.current, false);
    if (!s2.ok) {
      reject(0.25, m.work.rejected_inadmissible);
      continue;
    }
    // Stages at h/2, 3h/4 and h: from (0, h/2) to 3h/4 is c = 1/2, from (h/2, 3h/4) to
    // h is c = 1.
    const Evaluation s3 =
        m.evaluate(moved(m.problem, h, {{0.75, &s2.v}}), s2, false, &m.current, 0.5);
    if (!s3.ok) {
      reject(0.25, m.work.rejected_inadmissible);
      continue;
    }
    bem::Problem next = moved(m.problem, h, {{b1, &k1}, {b2, &s2.v}, {b3, &s3.v}});
    // The hard-sphere rule after the step (SPEC §4.3): a pair that closed in during the
    // step is put back at gap_min, as a hard-sphere collision would stop it; an overshoot
    // of more than half the gap means the step was too long to trust the stages.
    if (min_gap(next) < o.gap_min) {
      double push = 0;
      timed([&] { push = project_positions(next, o.gap_min); });
      // A projection that has not converged (a large cluster pressed together: the
      // seed's 30 % case left a gap of 0.0378 R at gap_min 0.04 R) does not count.
      if (push > std::max(o.tolerance, 0.5 * o.gap_min) || min_gap(next) < o.gap_min * (1 - 1e-9)) {
        reject(0.5, m.work.rejected_overshoot);
        continue;
      }
    }
    Evaluation s4 = m.evaluate(next, s3, true, &s2, 1.0);
    if (!s4.ok) {
      reject(0.25, m.work.rejected_inadmissible);
      continue;
    }
    double err = 0;
    for (std::size_t k = 0; k < next.particles.size(); ++k) {
      const double ex = h * (e1 * k1[k][0] + e2 * s2.v[k][0] + e3 * s3.v[k][0] + e4 * s4.v[k][0]);
      const double ey = h * (e1 * k1[k][1] + e2 * s2.v[k][1] + e3 * s3.v[k][1] + e4 * s4.v[k][1]);
      err = std::max(err, std::hypot(ex, ey));
    }
    const double factor = err > 0 ? 0.9 * std::cbrt(o.tolerance / err) : 5.0;
    if (err > o.tolerance) {
      reject(std::clamp(factor, 0.2, 0.9), m.work.rejected_error);
      continue;
    }
    const bem::Problem before = m.problem;
    m.problem = std::move(next);
    m.current = std::move(s4);
    m.t += h;
    ++m.step;
    // No growth right after a rejection (Hairer, Norsett & Wanner, II.4): growing again
    // at once made every other attempt fail in runs with a chain against a wall (170
    // particles to 6 tau: 340 -> 286 solves for the same trajectory).
    m.dt = std::min(o.dt_max, h * std::clamp(factor, 0.2, rejected_this_step ? 1.0 : 5.0));
    m.contacts = find_contacts(m.problem, o.gap_min, m.contact(), 0, {});
    m.observe(h, before);
    return m.obs;
  }
}

void Simulation::run(const std::function<void(const Simulation&, const Observables&)>& on_step) {
  while (!done()) {
    const auto& o = step();
    if (on_step) on_step(*this, o);
  }
}

const Observables& Simulation::observables() const {
  return impl_->obs;
}
const bem::Problem& Simulation::problem() const {
  return impl_->problem;
}
std::span<const bem::Vec2> Simulation::magnetic_forces() const {
  return impl_->current.solve.forces;
}
std::span<const bem::Vec2> Simulation::dipoles() const {
  return impl_->current.solve.dipoles;
}
std::span<const int> Simulation::cluster_id() const {
  return impl_->chains.id;
}

const Simulation::Work& Simulation::work() const {
  return impl_->work;
}

State Simulation::state() const {
  const auto& m = *impl_;
  State s{m.t, m.dt, m.step, m.rejected, {}, m.current.densities, m.current.v_raw};
  for (const auto& p : m.problem.particles) s.positions.push_back({p.x, p.y});
  return s;
}

void Simulation::restore(const State& s) {
  auto& m = *impl_;
  if (s.positions.size() != m.problem.particles.size())
    throw std::invalid_argument("restore: " + std::to_string(s.positions.size()) +
                                " positions for " + std::to_string(m.problem.particles.size()) +
                                " particles");
  for (std::size_t k = 0; k < s.positions.size(); ++k)
    m.problem.particles[k].x = s.positions[k][0], m.problem.particles[k].y = s.positions[k][1];
  m.t = s.t, m.dt = s.dt, m.step = s.step, m.rejected = s.rejected;
  m.contacts = find_contacts(m.problem, m.opt.gap_min, m.contact(), 0, {});
  // The saved densities are on the nodes this configuration discretizes to (the same
  // positions and solver options give the same mesh): the solve starts from them exactly.
  Evaluation saved;
  if (!s.densities.empty()) {
    const bem::BoundaryMesh mesh = bem::discretize(m.problem, m.solver);
    if (s.densities.size() != mesh.size())
      throw std::invalid_argument(
          "restore: " + std::to_string(s.densities.size()) + " saved densities for the " +
          std::to_string(mesh.size()) +
          " nodes of this configuration (were the solver options changed?)");
    saved.field = bem::density_field(mesh, m.problem, s.densities);
  }
  m.current = m.evaluate(m.problem, saved, true);
  if (!m.current.ok)
    throw std::invalid_argument("restore: the saved configuration is not admissible");
  // The saved first stage makes the continued run take exactly the steps the
  // uninterrupted one would have; the saved densities, not those of this re-solve (which
  // may differ within the GMRES tolerance), start the next solves from the same guess.
  if (s.velocities.size() == m.current.v_raw.size()) m.current.v_raw = s.velocities;
  if (!s.densities.empty()) {
    m.current.densities = s.densities;
    m.current.field = std::move(saved.field);
  }
  m.observe(0, m.problem);
  m.obs.dt = s.dt;
}

}  // namespace mrf::dynamics
