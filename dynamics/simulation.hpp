#pragma once
// Overdamped particle dynamics of SPEC §4: dX_k/dt = F_mag,k + F_rep,k in reduced units
// (lengths R, forces mu0 H0^2 R, time tau = 4 pi eta_c / (mu0 H0^2 log(7.4/Re))), the
// magnetic forces from a full boundary-integral solve at every force evaluation, an
// adaptive embedded Runge-Kutta pair with error control, and the hard-sphere rule that no
// gap falls below gap_min after an accepted step (SPEC §4.3, docs/dynamics.md).
//
//   mrf::dynamics::Simulation sim(problem, {.accuracy = 1e-4}, {.t_end = 100});
//   sim.run([](const auto& s, const mrf::dynamics::Observables& o) { /* output */ });
#include <functional>
#include <memory>
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/dynamics/contact_projection.hpp>
#include <span>
#include <vector>

namespace mrf::dynamics {

/// The time integrator (docs/dynamics.md, "Integrators").
enum class Integrator {
  /// Bogacki-Shampine while its steps are limited by accuracy; Runge-Kutta-Chebyshev 2
  /// (dynamics/rkc.hpp) once they are held at its stability limit by stiff modes (chains
  /// along the field), for as long as that is cheaper per unit time.
  adaptive,
  /// Bogacki-Shampine 3(2): third order, three solves a step, stable to h |lambda| < 2.5.
  bogacki_shampine,
  /// Runge-Kutta-Chebyshev 2 throughout, stages chosen from the stiffness.
  rkc2,
};

/// How a step's error estimate is taken over the particles, in R.
enum class ErrorNorm {
  /// The largest particle's: every particle's displacement error within the tolerance.
  max,
  /// The root mean square over the particles (as CVODE's and Hairer's codes weigh
  /// components): a few particles may err by more, while the configuration as a whole
  /// keeps to the tolerance, but none by more than DynamicsOptions::error_cap times it. In
  /// the seed's 30 % case a few dozen particles sliding in clusters hold the max norm's
  /// steps; docs/dynamics.md.
  rms,
};

struct DynamicsOptions {
  Integrator integrator = Integrator::adaptive;
  ErrorNorm error_norm = ErrorNorm::max;
  double t_end = 100;       ///< reduced time (tau)
  double gap_min = 0.04;    ///< hard-sphere gap, in R (particle-particle and wall)
  double tolerance = 1e-3;  ///< local error per step, in R (in error_norm over particles)
  /// With the rms norm, no particle's error above error_cap x tolerance either (>= 1; 1 is
  /// the max norm). Without a cap the rms norm lets a few particles in a dense cluster err
  /// by tolerance x sqrt(M / few): in the seed's 30 % case at 2.2 tau a dozen of them
  /// zig-zagged from step to step at Bogacki-Shampine's stability limit, and mu_eff lagged
  /// the resolved run's by 14 % of its rise over 0.4 tau (docs/dynamics.md).
  double error_cap = 3;
  /// The loosest force accuracy Bogacki-Shampine's two inner stages may be solved to (0:
  /// the solver's accuracy; otherwise at least it). An inner stage's force error moves the
  /// step's end by h b_i times it and its error estimate by h e_i times it, so each step's
  /// stages take a GMRES tolerance looser than the solver's by the ratio of the velocity
  /// resolution the step needs (tolerance / h) to the solve's error (accuracy times the
  /// largest raw speed), times a margin, between 1 and stage_accuracy / accuracy. Nodes and
  /// FMM plan stay the step's; the step's end, which the next step starts from and the
  /// observables read, keeps the solver's accuracy. Not RKC2's stages: each starts the
  /// next, and looser ones doubled a late window's iterations (docs/dynamics.md).
  double stage_accuracy = 0;
  /// Pairs (and particles and walls) closer than gap_min + contact_margin count as touching
  /// and may not close in (docs/dynamics.md, "The hard-sphere rule"); 0: a tenth of the
  /// tolerance, at most a tenth of gap_min (contact_gap in forces.hpp). Set it to hold the
  /// contacts fixed while the tolerance varies: with the default, a pressed cluster's
  /// trajectory changes with the tolerance through the margin itself.
  double contact_margin = 0;
  double dt_max = 1.0;     ///< largest step, tau
  double dt_initial = 0;   ///< first step; 0: from the initial speeds
  double repulsion_A = 1;  ///< SPEC §4.1, force unit mu0 H0^2 R
  double repulsion_beta = 40;
  long max_steps = 10000000;
};

/// What is measured after every accepted step (SPEC §5, issue 4), reduced units.
struct Observables {
  long step = 0;                       ///< accepted steps so far
  long rejected = 0;                   ///< rejected steps so far
  double t = 0, dt = 0;                ///< time reached and the step that reached it
  double mu_eff = 1, mu_eff_flux = 1;  ///< box only (1 in free space)
  /// 1/2 Vbar^2 with Vbar = mean |X(t) - X(t - dt)| / dt: multiply by the particle mass
  /// per unit length rho_p pi R^2 and (R/tau)^2 for SI (SPEC §5).
  double kinetic_energy = 0;
  double min_gap = 0;        ///< smallest surface gap, particles and walls, R
  double lyapunov = 0;       ///< L = W - U_rep (SPEC §4.4)
  int gmres_iterations = 0;  ///< of the accepted state's solve
  double gmres_residual = 0;
  double wall_seconds = 0;  ///< since the start of the run
  int clusters = 0;         ///< of particles within gap_min + 0.05 R (singletons count)
  double mean_cluster = 0, largest_cluster = 0;
  double bond_orientation = 0;  ///< mean cos^2 of bonds against the field (1: all along)
};

/// What the integrator knows of the stiffness; a checkpoint carries it, so that a resumed
/// run takes the same steps.
struct Stiffness {
  bool stabilized = false;      ///< stepping with RKC2 (else Bogacki-Shampine)
  double rho = 0;               ///< bound on the stable part's spectral radius, 1/tau
  long rho_step = -1;           ///< the step it was estimated at (-1: none yet)
  long stiff_steps = 0;         ///< Bogacki-Shampine steps in a row at its stability limit
  long switched_step = 0;       ///< the step RKC2 took over at
  std::vector<bem::Vec2> mode;  ///< the last estimate's Ritz vector (or stiff stage difference)
  /// The last accepted RKC2 step and its error estimate (0: none since the hand-over),
  /// for the predictive step-size controller.
  double h_last = 0, err_last = 0;
};

/// The state a checkpoint needs to continue exactly (with the configuration).
struct State {
  double t = 0, dt = 0;
  long step = 0, rejected = 0;
  std::vector<bem::Vec2> positions;
  std::vector<double> densities;      ///< last solve's, for the warm start
  std::vector<bem::Vec2> velocities;  ///< at the state (first stage of the next step)
  Stiffness stiffness;
};

class Simulation {
 public:
  Simulation(const bem::Problem& initial, bem::SolverOptions solver, DynamicsOptions options);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Takes one accepted step (retrying rejected ones) and returns its observables.
  const Observables& step();
  bool done() const;
  /// Steps until t_end, calling on_step after every accepted step.
  void run(const std::function<void(const Simulation&, const Observables&)>& on_step = {});

  const Observables& observables() const;  ///< of the current state
  const bem::Problem& problem() const;     ///< current positions
  std::span<const bem::Vec2> magnetic_forces() const;
  std::span<const bem::Vec2> dipoles() const;
  /// Cluster (chain) index of every particle, as in Observables::clusters.
  std::span<const int> cluster_id() const;

  /// Seconds spent in the solves so far, by stage (every stage evaluation counted), and the
  /// number of solves and GMRES iterations.
  struct Work {
    bem::SolveTimes solve;
    long solves = 0, gmres_iterations = 0;
    /// Seconds outside the solves: repulsion, contacts, projections.
    double repulsion_and_projection = 0;
    /// Rejected attempts by cause: the error estimate above the tolerance; a stage that
    /// put a particle through another or a wall; a step that overshot gap_min too far.
    long rejected_error = 0, rejected_inadmissible = 0, rejected_overshoot = 0;
    /// Solves of the stiffness estimates (counted in `solves` too), and accepted steps
    /// taken with RKC2.
    long stiffness_solves = 0, steps_stabilized = 0;
    /// Preconditioner blocks factored, and those reused from the step's start.
    long clusters_factored = 0, clusters_reused = 0;
    /// Solves that moved the FMM plan of the step's start (its tree) to their nodes instead
    /// of building one, and of those the ones whose interaction lists still stood.
    long fmm_plans_moved = 0, fmm_lists_kept = 0;
    /// The contact projections: velocities at every stage, positions at a step's end.
    ProjectionTally contacts;
  };
  const Work& work() const;

  /// One attempt at a step as the error control saw it, accepted or not: what holds the
  /// steps of a run, particle by particle (perf/dynamics_bench --attempts). The
  /// references hold only during the call.
  struct AttemptReport {
    double t = 0, h = 0;      ///< the step's start and length, tau
    bool stabilized = false;  ///< RKC2 (else Bogacki-Shampine)
    bool accepted = false;
    /// The estimate the controller judged (R, DynamicsOptions::error_norm); 0 and no
    /// particle errors for an attempt that ended before it (a stage not admissible, an
    /// overshoot).
    double error = 0;
    std::span<const double> particle_errors;  ///< each particle's displacement error, R
    const bem::Problem& start;                ///< the step's start
    std::span<const bem::Vec2> velocities;    ///< its first stage, contacts projected out
  };
  /// Calls `hook` after every attempt (empty: none, the default; collecting the particle
  /// errors costs one vector of M doubles an attempt).
  void on_attempt(std::function<void(const AttemptReport&)> hook);

  State state() const;
  /// Continues from a saved state (positions, time, step size, last densities). Returns
  /// whether the continuation is exact: false when the saved densities are not on the
  /// nodes this configuration discretizes to (a state of another engine version, whose
  /// discretization differed); the state's positions, time and step control are then
  /// taken and its densities and first stage are solved afresh, so the continued run is
  /// the uninterrupted one's only to the solver's accuracy.
  bool restore(const State& state);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Uniformly random, non-overlapping placement (random sequential addition) of `count`
/// particles in [0, Lx] x [0, Ly], gaps >= gap to each other and the walls, from `seed`.
/// Throws std::invalid_argument naming the count if they do not fit.
std::vector<bem::Particle> random_placement(double Lx, double Ly, int count, double radius,
                                            double mu_r, double gap, unsigned long seed);

}  // namespace mrf::dynamics
