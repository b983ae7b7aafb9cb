#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/preconditioner.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <mrfluid/dynamics/rkc.hpp>
#include <mrfluid/dynamics/simulation.hpp>
#include <mrfluid/dynamics/stiffness_estimate.hpp>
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
  std::shared_ptr<FmmEvaluator> fmm_plan;                            // to lend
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

std::vector<Vec2> centres(const bem::Problem& p) {
  std::vector<Vec2> y(p.particles.size());
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = {p.particles[k].x, p.particles[k].y};
  return y;
}

// |f_b - f_a| / |y_b - y_a| over all particles, for two stages close in time: their
// difference is ruled by the Jacobian's stiffest modes excited (Hairer & Wanner, IV.2),
// a stiffness estimate at no cost.
double stage_stiffness(const std::vector<Vec2>& f_a, const std::vector<Vec2>& f_b,
                       const std::vector<Vec2>& y_a, const std::vector<Vec2>& y_b) {
  double df = 0, dy = 0;
  for (std::size_t k = 0; k < f_a.size(); ++k)
    for (int d = 0; d < 2; ++d) {
      df += std::pow(f_b[k][d] - f_a[k][d], 2);
      dy += std::pow(y_b[k][d] - y_a[k][d], 2);
    }
  return dy > 0 ? std::sqrt(df / dy) : 0;
}

// A step's error estimate over the particles (DynamicsOptions::error_norm and error_cap),
// from each particle's displacement error e_k (R), which `each` (if given) collects.
class ErrorEstimate {
 public:
  ErrorEstimate(ErrorNorm norm, double cap, std::vector<double>* each)
      : norm_(norm), cap_(cap), each_(each) {}
  void add(double ex, double ey) {
    const double e = std::hypot(ex, ey);
    largest_ = std::max(largest_, e);
    squares_ += ex * ex + ey * ey, ++count_;
    if (each_) each_->push_back(e);
  }
  double value() const {
    if (norm_ == ErrorNorm::max || count_ == 0) return largest_;
    return std::max(std::sqrt(squares_ / double(count_)), largest_ / cap_);
  }

 private:
  ErrorNorm norm_;
  double cap_;
  std::vector<double>* each_;
  double largest_ = 0, squares_ = 0;
  std::size_t count_ = 0;
};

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
  std::function<void(const AttemptReport&)> attempt_hook;

  double contact() const { return contact_gap(opt.gap_min, opt.tolerance, opt.contact_margin); }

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
  //
  // `stage_factor` > 1 loosens the GMRES tolerance by that factor (inner_stage_factor).
  Evaluation evaluate(const bem::Problem& p, const Evaluation& from, bool accepted_candidate,
                      const Evaluation* earlier = nullptr, double c = 0,
                      double stage_factor = 1) const {
    Evaluation e;
    if (!(min_gap(p) > 0)) return e;
    try {
      bem::SolverOptions o = solver;
      o.cross_checks = accepted_candidate && solver.cross_checks;
      if (stage_factor > 1)
        o.tolerance = bem::gmres_tolerance(solver, p.particles.size()) * stage_factor;
      if (!accepted_candidate) {
        o.reuse_preconditioner = current.preconditioner;
        o.reuse_fmm = current.fmm_plan;
      }
      bem::Solver s(p, o);
      e.solve = earlier ? s.solve(from.field, earlier->field, c) : s.solve(from.field);
      e.densities.assign(s.densities().begin(), s.densities().end());
      e.field = s.density_field();
      e.preconditioner = s.preconditioner();
      if (accepted_candidate) e.fmm_plan = s.fmm_plan();
      work.fmm_plans_moved += e.solve.moved_fmm_plan;
      work.fmm_lists_kept += e.solve.kept_fmm_lists;
      work.clusters_reused += long(e.solve.reused_clusters);
      work.clusters_factored += long(e.solve.clusters - e.solve.reused_clusters);
      const auto& st = e.solve.times;
      work.solve.discretize += st.discretize, work.solve.fmm_setup += st.fmm_setup;
      work.solve.near_field += st.near_field, work.solve.preconditioner += st.preconditioner;
      work.solve.setup += st.setup;
      work.solve.gmres += st.gmres, work.solve.matvec += st.matvec;
      work.solve.block_solves += st.block_solves;
      work.solve.observables += st.observables;
      ++work.solves, work.gmres_iterations += e.solve.gmres_iterations;
    } catch (const std::invalid_argument&) {
      return e;  // a particle through a wall or another: not admissible
    }
    timed([&] {
      e.v = e.solve.forces;
      e.U_rep = add_repulsion(p, rep, e.v);
      e.v_raw = e.v;
      project_velocities(p, contacts, e.v, &work.contacts);
    });
    e.ok = true;
    return e;
  }

  // The contact work outside the solves, for the time split, on the solver's threads
  // (the projection solves its clusters side by side).
  template <class F>
  void timed(F&& f) const {
    const auto t0 = clock_type::now();
    solver.scheduler->execute(f);
    work.repulsion_and_projection += std::chrono::duration<double>(clock_type::now() - t0).count();
  }

  // One attempt at a step: either rejected (`cause`, and the factor for the next h) or
  // the state at its end with its evaluation and the controller's factor for the next h.
  struct Attempt {
    long* cause = nullptr;
    double factor = 1;
    bem::Problem next;
    Evaluation end;
    double err = 0;                       ///< the error estimate, R
    double stiffness = 0;                 ///< stage_stiffness of the last two stages
    double beta = 0;                      ///< RKC2: the scheme's stability interval
    std::vector<Vec2> stiff_direction;    ///< f(y1) - f(Y3), which the stiffest modes rule
    std::vector<double> particle_errors;  ///< for attempt_hook only
  };
  Attempt rejected_by(long& cause, double factor) const {
    Attempt a;
    a.cause = &cause, a.factor = factor;
    return a;
  }

  // The end of every attempt: the hard-sphere rule on positions (SPEC §4.3), then the
  // evaluation there, started from `from` (extrapolated with `earlier`, `c`). A pair that
  // closed in during the step is put back at gap_min, as a hard-sphere collision would
  // stop it; an overshoot of more than half the gap means the step was too long to trust
  // the stages.
  Attempt end_of_step(bem::Problem next, const Evaluation& from, const Evaluation* earlier,
                      double c) const {
    if (min_gap(next) < opt.gap_min) {
      double push = 0;
      timed([&] { push = project_positions(next, opt.gap_min, &work.contacts); });
      // A projection that has not converged (a large cluster pressed together: the
      // seed's 30 % case left a gap of 0.0378 R at gap_min 0.04 R) does not count.
      if (push > std::max(opt.tolerance, 0.5 * opt.gap_min) ||
          min_gap(next) < opt.gap_min * (1 - 1e-9))
        return rejected_by(work.rejected_overshoot, 0.5);
    }
    Attempt a;
    a.end = evaluate(next, from, true, earlier, c);
    if (!a.end.ok) return rejected_by(work.rejected_inadmissible, 0.25);
    a.next = std::move(next);
    return a;
  }

  // The controller's verdict on an attempt's error estimate `err` (R) for a method whose
  // local error is O(h^3): rejected above the tolerance, else the factor for the next h.
  Attempt judged(Attempt a, double err) const {
    const double factor = err > 0 ? 0.9 * std::cbrt(opt.tolerance / err) : 5.0;
    if (err > opt.tolerance) {
      Attempt r = rejected_by(work.rejected_error, std::clamp(factor, 0.2, 0.9));
      r.stiffness = a.stiffness, r.beta = a.beta;
      r.particle_errors = std::move(a.particle_errors);
      a = std::move(r);
    } else {
      a.factor = factor;
    }
    a.err = err;
    return a;
  }

  // How much looser than the solver's Bogacki-Shampine's inner stages of a step of length
  // h may be solved (DynamicsOptions::stage_accuracy). A stage's force error moves the
  // step's end by h b_i and its error estimate by h e_i times it, so a stage needs its
  // velocities to within about tolerance / h; the solve's error is about accuracy times
  // the largest raw speed V (the accuracy is relative to the largest force). The factor
  // is their ratio times stage_margin, between 1 and stage_accuracy / accuracy. V is
  // mostly the pulls of pressed chains, which the projection removes, so the ratio alone
  // is pessimistic: in the seed's 30 % case a fixed factor of 10 took a third of the
  // iterations off the dense phase's steps of 0.006-0.02 tau but made the later steps of
  // 0.02-0.05 tau fail more often (97 solves for 71); this margin keeps both windows at
  // or below their solves (perf/RESULTS.md, "The inner stages' accuracy").
  static constexpr double stage_margin = 10;
  double inner_stage_factor(double h) const {
    const double most = opt.stage_accuracy / solver.accuracy;
    if (!(most > 1)) return 1;
    const double V = largest_speed(current.v_raw);
    if (!(V > 0)) return most;
    return std::clamp(stage_margin * opt.tolerance / (h * solver.accuracy * V), 1.0, most);
  }

  Attempt attempt_bogacki_shampine(double h, const std::vector<Vec2>& k1) const {
    const double loose = inner_stage_factor(h);
    // Each stage starts GMRES from the one before it, the nearest configuration solved.
    const Evaluation s2 =
        evaluate(moved(problem, h, {{0.5, &k1}}), current, false, nullptr, 0, loose);
    if (!s2.ok) return rejected_by(work.rejected_inadmissible, 0.25);
    // Stages at h/2, 3h/4 and h: from (0, h/2) to 3h/4 is c = 1/2, from (h/2, 3h/4) to
    // h is c = 1.
    const bem::Problem y3 = moved(problem, h, {{0.75, &s2.v}});
    const Evaluation s3 = evaluate(y3, s2, false, &current, 0.5, loose);
    if (!s3.ok) return rejected_by(work.rejected_inadmissible, 0.25);
    Attempt a = end_of_step(moved(problem, h, {{b1, &k1}, {b2, &s2.v}, {b3, &s3.v}}), s3, &s2, 1.0);
    if (a.cause) return a;
    const auto& k4 = a.end.v;
    ErrorEstimate err(opt.error_norm, opt.error_cap, attempt_hook ? &a.particle_errors : nullptr);
    for (std::size_t k = 0; k < k1.size(); ++k)
      err.add(h * (e1 * k1[k][0] + e2 * s2.v[k][0] + e3 * s3.v[k][0] + e4 * k4[k][0]),
              h * (e1 * k1[k][1] + e2 * s2.v[k][1] + e3 * s3.v[k][1] + e4 * k4[k][1]));
    // The last two stages are a quarter step apart.
    a.stiffness = stage_stiffness(s3.v, k4, centres(y3), centres(a.next));
    a.stiff_direction.resize(k1.size());
    for (std::size_t k = 0; k < k1.size(); ++k)
      a.stiff_direction[k] = {k4[k][0] - s3.v[k][0], k4[k][1] - s3.v[k][1]};
    return judged(std::move(a), err.value());
  }

  // RKC2 with s stages (dynamics/rkc.hpp). Each stage's solve starts from the stage
  // before it, extrapolated in the stages' times c_j from the two before.
  Attempt attempt_rkc2(double h, const std::vector<Vec2>& f0, int s) const {
    const RkcScheme scheme = rkc2(s, rkc_damping);
    const std::size_t M = problem.particles.size();
    const std::vector<Vec2> y0 = centres(problem);
    std::vector<Vec2> y_jm2(M), y_jm1(M), y_j(M);
    const double mt1 = scheme.stages[0].mu_tilde;
    for (std::size_t k = 0; k < M; ++k)
      y_jm1[k] = {y0[k][0] + mt1 * h * f0[k][0], y0[k][1] + mt1 * h * f0[k][1]};
    y_jm2 = y0;
    auto at = [&](const std::vector<Vec2>& y) {
      bem::Problem q = problem;
      for (std::size_t k = 0; k < M; ++k) q.particles[k].x = y[k][0], q.particles[k].y = y[k][1];
      return q;
    };
    // The solve at Y_{j-1} starts from the one at Y_{j-2}, extrapolated from Y_{j-3}.
    auto c_of = [&](int i) { return i == 0 ? 0.0 : scheme.stages[i - 1].c; };
    std::array<Evaluation, 3> ring;
    const Evaluation* from = &current;
    const Evaluation* earlier = nullptr;
    auto extrapolation = [&](int i) {  // for the solve at Y_i
      return earlier ? (c_of(i) - c_of(i - 1)) / (c_of(i - 1) - c_of(i - 2)) : 0.0;
    };
    for (int j = 2; j <= s; ++j) {
      Evaluation& e = ring[j % 3];
      e = evaluate(at(y_jm1), *from, false, earlier, extrapolation(j - 1));
      if (!e.ok) return rejected_by(work.rejected_inadmissible, 0.25);
      const RkcStage& st = scheme.stages[j - 1];
      for (std::size_t k = 0; k < M; ++k)
        for (int d = 0; d < 2; ++d)
          y_j[k][d] = (1 - st.mu - st.nu) * y0[k][d] + st.mu * y_jm1[k][d] + st.nu * y_jm2[k][d] +
                      st.mu_tilde * h * e.v[k][d] + st.gamma_tilde * h * f0[k][d];
      std::swap(y_jm2, y_jm1), std::swap(y_jm1, y_j);
      earlier = from, from = &e;
    }
    // y_jm1 is now Y_s.
    const double c = extrapolation(s);
    Attempt a = end_of_step(at(y_jm1), *from, earlier, c);
    if (a.cause) return a;
    // As for Bogacki-Shampine: the last two stages' difference measures the stiffest
    // mode the step excited, which a linear estimate on finite differences of 0.01 R can
    // miss (a 6-particle chain: the power iteration of 2026-12-21 found 14 / tau, RKC2 was
    // held at 22 / tau).
    a.stiffness = stage_stiffness(from->v, a.end.v, y_jm2, y_jm1);
    a.beta = scheme.beta;
    ErrorEstimate err(opt.error_norm, opt.error_cap, attempt_hook ? &a.particle_errors : nullptr);
    for (std::size_t k = 0; k < M; ++k)
      err.add(rkc2_error(y0[k][0], y_jm1[k][0], h, f0[k][0], a.end.v[k][0]),
              rkc2_error(y0[k][1], y_jm1[k][1], h, f0[k][1], a.end.v[k][1]));
    return judged(std::move(a), err.value());
  }

  Stiffness stiff;
  static constexpr long rho_every = 25;      // steps between estimates (Sommeijer et al.)
  static constexpr double rho_margin = 1.2;  // on every estimate
  static constexpr int max_estimate_solves = 12;
  static constexpr int max_stages = 64;  // beta = 2.2e3 at rkc_damping: longer steps are cut
  // RKC2's damping (dynamics/rkc.hpp): more than Sommeijer et al.'s 2/13. Late in a run the
  // steps are held by the error estimates of a few particles in contact, moving at
  // 0.02 R/tau: stiff modes near their quasi-static positions, which the standard
  // polynomial (|R| up to 0.95 across its interval) leaves nearly undamped from step to
  // step. perf/RESULTS.md, "RKC2's damping".
  static constexpr double rkc_damping = 2.0;
  static constexpr double bs3_limit = 2.5;  // Bogacki-Shampine's interval: [-2.51, 0]
  static constexpr long stiff_steps_to_switch = 5;

  // Whether this attempt takes RKC2, and its step h (which may change): Bogacki-Shampine
  // steps held at its stability limit for a few steps in a row hand over to RKC2, which
  // hands back when Bogacki-Shampine would be cheaper per unit time by a fifth. Its
  // accuracy-limited steps are taken as twice RKC2's, whose error estimates came out 4-14
  // times larger at equal h (the seed's 10 % case).
  bool stabilized_step(double& h, const std::vector<Vec2>& f0) {
    if (opt.integrator == Integrator::bogacki_shampine) return false;
    if (opt.integrator == Integrator::adaptive && !stiff.stabilized) {
      if (stiff.stiff_steps < stiff_steps_to_switch) return false;
      // The first estimate no lower than what held Bogacki-Shampine's steps.
      stiff.stabilized = true, stiff.stiff_steps = 0, stiff.switched_step = step;
      estimate_rho(f0, stiff.rho);
    }
    stiff.stabilized = true;
    if (stiff.rho_step < 0 || step - stiff.rho_step >= rho_every) estimate_rho(f0, 0);
    h = std::min(h, rkc2(max_stages, rkc_damping).beta / stiff.rho);
    // Not back before rho_every steps: the first RKC2 steps are short while they damp
    // the zig-zag that Bogacki-Shampine left at its stability limit (+-0.017 R in the
    // seed's 10 % case at 142 tau), then grow ~1.3-fold a step.
    if (opt.integrator == Integrator::adaptive && step - stiff.switched_step >= rho_every) {
      const double cost_rkc2 = rkc2_stages(h * stiff.rho, rkc_damping) / h;
      const double cost_bs3 = 3 / std::min(2 * h, bs3_limit / stiff.rho);
      if (cost_bs3 < 0.8 * cost_rkc2) {
        stiff.stabilized = false;
        h = std::min({2 * h, 0.9 * bs3_limit / stiff.rho, opt.t_end - t});
        return false;
      }
    }
    return true;
  }

  // RKC2's last two stages showed a mode near or beyond its interval's end (h times their
  // stage_stiffness at 0.7 beta or more): raise the bound to it.
  // - Accepted: held near the end by a mode stiffer than the estimate. Far beyond the end
  //   (1.2 beta) the ratio is a contact switching between stages, not a mode: that would
  //   have grown and been rejected.
  // - Rejected for its error: a stiffness the estimate missed (a chain formed since), so
  //   more stages rather than ever shorter steps (a cascade of rejections in the seed's
  //   10 % case at 20 tau); at most 4-fold at a time, since a contact switching between
  //   stages also makes a large ratio.
  void raise_rho(double h, const Attempt& a, bool was_rejected) {
    if (!(a.beta > 0)) return;
    const double reach = h * a.stiffness / a.beta;
    if (reach < 0.7 || (!was_rejected && reach > 1.2)) return;
    const double raised = std::max(stiff.rho, rho_margin * a.stiffness);
    stiff.rho = was_rejected ? std::min(4 * stiff.rho, raised) : raised;
  }

  // The spectral radius of the projected right-hand side's Jacobian at the step's start
  // (its stable part: eigenvalues of negative real part), from a few Arnoldi steps on
  // finite differences, each one solve, started from the last estimate's mode, with a
  // margin of rho_margin (Sommeijer et al. 1997), and no lower than `floor`. The
  // displacement is 0.01 R at most: large against the solves' noise (accuracy x |F|, F up
  // to a few hundred in chains), small against gap_min; halved where it is inadmissible.
  // A positive eigenvalue (a pair about to close, whose approach speeds up as the gap
  // shrinks) limits accuracy, not stability, and is left to the error control.
  void estimate_rho(const std::vector<Vec2>& f0, double floor) {
    const std::size_t M = problem.particles.size();
    const std::vector<Vec2>& from = stiff.mode.size() == M ? stiff.mode : f0;
    std::vector<double> from_mode(2 * M);
    for (std::size_t k = 0; k < M; ++k)
      from_mode[2 * k] = from[k][0], from_mode[2 * k + 1] = from[k][1];
    double delta = 1e-2;
    const JacobianProduct product = [&](std::span<const double> v, std::span<double> out) {
      double vmax = 0;
      for (std::size_t k = 0; k < M; ++k) vmax = std::max(vmax, std::hypot(v[2 * k], v[2 * k + 1]));
      if (!(vmax > 0)) return false;
      for (int attempt = 0; attempt < 4; ++attempt, delta /= 2) {
        const double s = delta / vmax;
        std::vector<Vec2> d(M);
        for (std::size_t k = 0; k < M; ++k) d[k] = {s * v[2 * k], s * v[2 * k + 1]};
        const Evaluation e = evaluate(moved(problem, 1, {{1, &d}}), current, false);
        if (!e.ok) continue;
        ++work.stiffness_solves;
        for (std::size_t k = 0; k < M; ++k)
          for (int c = 0; c < 2; ++c) out[2 * k + c] = (e.v[k][c] - f0[k][c]) / s;
        return true;
      }
      return false;
    };
    const StiffnessEstimate est = arnoldi_stiffness(product, from_mode, max_estimate_solves, 0.05);
    stiff.rho = std::max({rho_margin * est.stable, floor, 1e-9});
    if (est.mode.size() == 2 * M) {
      stiff.mode.resize(M);
      for (std::size_t k = 0; k < M; ++k) stiff.mode[k] = {est.mode[2 * k], est.mode[2 * k + 1]};
    }
    stiff.rho_step = step;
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
  if (!(options.error_cap >= 1))
    throw std::invalid_argument("dynamics error_cap must be at least 1");
  if (options.stage_accuracy != 0 &&
      !(options.stage_accuracy >= solver.accuracy && options.stage_accuracy < 1))
    throw std::invalid_argument("dynamics stage_accuracy must be 0 or in [solver accuracy, 1)");
  bem::validate(initial);
  if (!solver.scheduler) solver.scheduler = std::make_shared<engine::Scheduler>(solver.threads);
  m.problem = initial;
  m.solver = solver;
  m.opt = options;
  m.rep = {options.repulsion_A, options.repulsion_beta};
  // Start admissible: push particles closer than gap_min apart (a random placement or a
  // file may put them anywhere above contact).
  m.timed([&] { project_positions(m.problem, options.gap_min, &m.work.contacts); });
  m.contacts = find_contacts(m.problem, options.gap_min, m.contact(), 0, {});
  m.current = m.evaluate(m.problem, {}, true);
  if (!m.current.ok) throw std::invalid_argument("initial configuration is not admissible");
  const double vmax = largest_speed(m.current.v);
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
  while (true) {
    double h = std::min(m.dt, o.t_end - m.t);
    std::vector<Vec2> k1;
    auto contacts_for = [&](double step_length) {
      m.timed([&] {
        // Every stage of this attempt sees the contacts of this step length.
        // (Speculative contacts judged from the raw speeds made 48 562 rows for 1024
        // particles in the 30 % case at 1.68 tau, and its projection minutes to factor.)
        m.contacts = step_contacts(m.problem, o.gap_min, m.contact(), step_length, m.current.v_raw);
        k1 = m.current.v_raw;
        project_velocities(m.problem, m.contacts, k1, &m.work.contacts);
      });
    };
    contacts_for(h);
    const double h_asked = h;
    const bool stabilized = m.stabilized_step(h, k1);
    if (h != h_asked) contacts_for(h);
    Impl::Attempt a = stabilized
                          ? m.attempt_rkc2(h, k1, rkc2_stages(h * m.stiff.rho, Impl::rkc_damping))
                          : m.attempt_bogacki_shampine(h, k1);
    if (m.attempt_hook)
      m.attempt_hook({m.t, h, stabilized, !a.cause, a.err, a.particle_errors, m.problem, k1});
    if (a.cause) {
      ++m.rejected, ++*a.cause;
      rejected_this_step = true;
      m.dt = h * a.factor;
      if (m.dt < floor)
        throw std::runtime_error("time step fell below " + std::to_string(floor) +
                                 " at t = " + std::to_string(m.t));
      if (stabilized && a.cause == &m.work.rejected_error) m.raise_rho(h, a, true);
      continue;
    }
    if (!stabilized && o.integrator == Integrator::adaptive) {
      // At its stability limit: the first stiffness estimate starts from the stiff mode.
      // The last two stages show the stiffest mode only in the steps that excite it: in
      // the seed's 30 % case at 57 tau (rho 160-260 / tau, steps of 0.013-0.02 tau) one
      // step in three, so that no five in a row ever handed over to RKC2, which went
      // 2.6 times as far per second there. So while a run of steps at the limit lasts,
      // its last stiffness counts too.
      const double seen = h * a.stiffness;
      const double remembered = m.stiff.stiff_steps > 0 ? h * m.stiff.rho / Impl::rho_margin : 0.0;
      const bool at_limit = std::max(seen, remembered) >= 0.8 * Impl::bs3_limit;
      m.stiff.stiff_steps = at_limit ? m.stiff.stiff_steps + 1 : 0;
      if (seen >= 0.8 * Impl::bs3_limit)
        m.stiff.mode = std::move(a.stiff_direction), m.stiff.rho = Impl::rho_margin * a.stiffness;
    }
    if (stabilized) {
      ++m.work.steps_stabilized;
      m.raise_rho(h, a, false);
    }
    const bem::Problem before = m.problem;
    m.problem = std::move(a.next);
    m.current = std::move(a.end);
    m.t += h;
    ++m.step;
    // No growth right after a rejection (Hairer, Norsett & Wanner, II.4): growing again
    // at once made every other attempt fail in runs with a chain against a wall (170
    // particles to 6 tau: 340 -> 286 solves for the same trajectory).
    double factor = a.factor;
    if (stabilized) {
      // RKC2's errors grow from step to step as a collision approaches (its error for
      // positive eigenvalues, a pair accelerating towards contact, is far above
      // Bogacki-Shampine's): each first attempt failed, 24 of 81 in the seed's 10 % case
      // from 20 tau. Gustafsson's predictive controller (Hairer & Wanner IV.8, as in
      // RADAU5 and Sommeijer et al.'s RKC) extrapolates that growth; the smaller step wins.
      if (m.stiff.err_last > 0 && a.err > 0)
        factor =
            std::min(factor, a.factor * (h / m.stiff.h_last) * std::cbrt(m.stiff.err_last / a.err));
      m.stiff.h_last = h, m.stiff.err_last = a.err;
    } else {
      m.stiff.h_last = m.stiff.err_last = 0;
    }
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

void Simulation::on_attempt(std::function<void(const AttemptReport&)> hook) {
  impl_->attempt_hook = std::move(hook);
}

const Simulation::Work& Simulation::work() const {
  return impl_->work;
}

State Simulation::state() const {
  const auto& m = *impl_;
  State s{m.t, m.dt, m.step, m.rejected, {}, m.current.densities, m.current.v_raw, m.stiff};
  for (const auto& p : m.problem.particles) s.positions.push_back({p.x, p.y});
  return s;
}

bool Simulation::restore(const State& s) {
  auto& m = *impl_;
  if (s.positions.size() != m.problem.particles.size())
    throw std::invalid_argument("restore: " + std::to_string(s.positions.size()) +
                                " positions for " + std::to_string(m.problem.particles.size()) +
                                " particles");
  for (std::size_t k = 0; k < s.positions.size(); ++k)
    m.problem.particles[k].x = s.positions[k][0], m.problem.particles[k].y = s.positions[k][1];
  m.t = s.t, m.dt = s.dt, m.step = s.step, m.rejected = s.rejected;
  m.stiff = s.stiffness;
  m.contacts = find_contacts(m.problem, m.opt.gap_min, m.contact(), 0, {});
  // The saved densities are on the nodes this configuration discretizes to (the same
  // positions and solver options give the same mesh): the solve starts from them exactly.
  // Another engine version may discretize the same configuration otherwise; its state is
  // then continued from a fresh solve.
  Evaluation saved;
  bool exact = true;
  if (!s.densities.empty()) {
    const bem::BoundaryMesh mesh = bem::discretize(m.problem, m.solver);
    if (s.densities.size() == mesh.size())
      saved.field = bem::density_field(mesh, m.problem, s.densities);
    else
      exact = false;
  }
  m.current = m.evaluate(m.problem, saved, true);
  if (!m.current.ok)
    throw std::invalid_argument("restore: the saved configuration is not admissible");
  // The saved first stage makes the continued run take exactly the steps the
  // uninterrupted one would have; the saved densities, not those of this re-solve (which
  // may differ within the GMRES tolerance), start the next solves from the same guess.
  if (exact && s.velocities.size() == m.current.v_raw.size()) m.current.v_raw = s.velocities;
  if (exact && !s.densities.empty()) {
    m.current.densities = s.densities;
    m.current.field = std::move(saved.field);
  }
  m.observe(0, m.problem);
  m.obs.dt = s.dt;
  return exact;
}

}  // namespace mrf::dynamics
