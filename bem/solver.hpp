#pragma once
// The boundary-integral solve of one instant (SPEC §2-3): given the particles, find the
// single-layer densities eta_k on the particles and the double-layer density xi on the
// container walls with matrix-free GMRES, each matvec one FMM evaluation plus exact
// near-field corrections; then the forces (two formulas), induced dipoles and mu_eff
// (two formulas), and phi and H anywhere.
//
//   mrf::bem::Problem p{.domain = mrf::bem::Domain::free_space, .particles = {{0, 0}}};
//   mrf::bem::Solver solver(p, {.accuracy = 1e-8});
//   auto result = solver.solve();
//   // result.forces[k], result.dipoles[k], solver.field(points) ...
#include <array>
#include <memory>
#include <mrfluid/bem/density_field.hpp>
#include <mrfluid/bem/problem.hpp>
#include <mrfluid/engine/scheduler.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace mrf {
class FmmEvaluator;
}

namespace mrf::bem {

class ClusterPreconditioner;

enum class Discretization {
  /// High order: trapezoidal (Fourier) nodes on each circle, resolution per particle
  /// from its gap; 16-point Gauss-Legendre panels on the walls, graded at the corners.
  fourier,
  /// The seed's: straight panels with constant density, midpoint collocation, exact
  /// panel integrals in the near field (SPEC §2.4).
  panel,
};

/// "fourier" / "panel"; parse throws std::invalid_argument on anything else.
std::string to_string(Discretization d);
Discretization parse_discretization(const std::string& name);

struct SolverOptions {
  Discretization discretization = Discretization::fourier;
  /// Fixed nodes (or panels) per particle; 0: chosen per particle from `accuracy`
  /// (fourier) or 64 (panel).
  int nodes_per_particle = 0;
  /// Multiplies every particle's node (panel) count, fixed or chosen from `accuracy`: 2 is
  /// twice the resolution at the same FMM accuracy, GMRES tolerance and wall panels, the
  /// refinement a convergence check asks for. Must be > 0.
  double resolution = 1;
  /// Target relative accuracy of the forces; sets resolution, FMM accuracy and, when
  /// `tolerance` is 0, the GMRES tolerance.
  double accuracy = 1e-6;
  /// GMRES relative residual; 0: accuracy / sqrt(particles).
  double tolerance = 0;
  /// Block-Jacobi over clusters of particles closer than `cluster_gap` radii (at most
  /// `cluster_size` particles each); 0, the default, turns it off. 0.25 makes an
  /// isolated chain in one block converge at once, but in suspensions the blocks save
  /// about 2 iterations in 23 and cost more than that: off, 1024 random particles solve
  /// 5-7 % faster at 1e-4 and 1e-6, and dynamics runs 10-15 % (perf/RESULTS.md).
  double cluster_gap = 0;
  int cluster_size = 8;
  /// ... and at most this many unknowns per cluster (preconditioner.hpp): pairs at the
  /// resolutions of 4 % gaps.
  std::size_t cluster_unknowns = 256;
  /// The preconditioner of a nearby configuration (Solver::preconditioner()): clusters
  /// that kept their particles, nodes and shape keep its factorisation
  /// (preconditioner.hpp). The solution does not depend on it, only the iterations.
  std::shared_ptr<const ClusterPreconditioner> reuse_preconditioner = nullptr;
  /// How far (radii) a cluster's members may have moved relative to each other for its
  /// block to be reused; negative: never reuse.
  double cluster_reuse_shift = 0.05;
  /// The FMM plan of a nearby configuration (Solver::fmm_plan()), to move to this one's
  /// nodes instead of building a tree (FmmEvaluator::move_points): taken when it has as
  /// many nodes, the same FMM parameters and scheduler, and no node moved farther than
  /// `fmm_reuse_shift` radii from its place in it. The solver then owns it with the
  /// lender: the solver it came from must not solve again. Results differ from a new
  /// plan's within the FMM's accuracy, and not at all with the thread count.
  std::shared_ptr<FmmEvaluator> reuse_fmm = nullptr;
  /// Negative: never move a plan, always build one.
  double fmm_reuse_shift = 0.1;
  /// Move each particle's mean mode (eigenvalue 1 - lambda) to 1 by a rank-one
  /// completion that leaves zero-mean densities, the solution's, unchanged (solver.cpp);
  /// off only to measure what it saves.
  bool mean_completion = true;
  int max_iterations = 1000;
  int restart = 200;
  /// Inexact GMRES (gmres.hpp): once the residual has fallen to r, products run the FMM
  /// to accuracy eps / r, with fewer expansion terms on the same tree; the final
  /// residual and the observables use the full accuracy. Off only to measure it.
  bool relax_products = true;
  /// The particles' near field from each circle's exact series inside the FMM
  /// (FmmCircles): the interpolant's exact integral wherever another particle is close,
  /// so the near matrix keeps only the walls' corrections. Used with the Fourier
  /// discretization and no cluster preconditioner; false: the nodes as point sources
  /// plus the near matrix's corrections (the path before 2026-12-25), to compare.
  bool circle_series = true;
  /// Also compute the second, independent formulas of SPEC §3.1-3.2: forces_stress and
  /// mu_eff_flux. They cross-check a solve but cost an FMM evaluation and the wall
  /// quadrature (a fifth of a dynamics solve); a time stepper that needs only the forces
  /// at its inner stages turns them off there (then forces_stress is empty and
  /// mu_eff_flux unset).
  bool cross_checks = true;
  /// Worker threads; 0: all cores. Ignored when `scheduler` is given.
  int threads = 0;
  std::shared_ptr<engine::Scheduler> scheduler = nullptr;
};

/// The GMRES relative residual a solve of `particles` particles runs to: `tolerance`, or
/// accuracy / sqrt(particles) when it is 0 (docs/bem.md, "Tolerance").
double gmres_tolerance(const SolverOptions& options, std::size_t particles);

using Vec2 = std::array<double, 2>;

/// Seconds spent in the stages of one solve. The FMM plan is built beside the near
/// lists and the near field, so `setup`, the constructor's wall time, is less than the
/// sum of the first four.
struct SolveTimes {
  double discretize = 0;      ///< nodes, panels, neighbour search
  double fmm_setup = 0;       ///< tree, interaction lists, task graph
  double near_field = 0;      ///< assembly of the exact near-field corrections
  double preconditioner = 0;  ///< cluster blocks: assembly and factorisation
  double setup = 0;           ///< wall time of all of the above
  double gmres = 0;           ///< the iteration, matvecs included
  double matvec = 0;          ///< of which: FMM evaluations and near-field products
  double block_solves = 0;    ///< and of which: the preconditioner's block solves
  double observables = 0;     ///< forces, dipoles, mu_eff
  double total() const { return setup + gmres + observables; }
};

struct SolveResult {
  std::size_t unknowns = 0;
  int gmres_iterations = 0;
  double residual = 0;  ///< final relative residual ||b - Ax|| / ||b||
  bool converged = false;
  int operator_products = 0;  ///< matvecs of GMRES, exact residuals included
  double mean_fmm_terms = 0;  ///< expansion terms per matvec (relaxed ones use fewer)
  /// The FMM accuracy of the exact products (residuals, observables): 0.1 min(tolerance,
  /// accuracy); relaxed products use less.
  double fmm_accuracy = 0;
  /// SPEC §3.2: from the induced dipoles, and from the flux through the walls. Box only.
  std::optional<double> mu_eff, mu_eff_flux;
  std::vector<Vec2> forces;         ///< SPEC §3.1 charge formula, per particle
  std::vector<Vec2> forces_stress;  ///< SPEC §3.1 Maxwell stress on the fluid side
  std::vector<Vec2> dipoles;        ///< m_k = \oint (q - X_k) eta_k ds
  std::vector<int> nodes_per_particle;
  std::size_t clusters = 0;         ///< preconditioner blocks (two particles or more)
  std::size_t largest_cluster = 0;  ///< particles in the largest block
  std::size_t reused_clusters = 0;  ///< blocks factored for reuse_preconditioner, not anew
  /// The FMM plan was reuse_fmm moved here (its tree kept), and its lists still stood.
  bool moved_fmm_plan = false, kept_fmm_lists = false;
  /// A priori estimate of the relative discretization error of the forces (fourier:
  /// from the decay rate of the densities set by each particle's gap).
  double error_estimate = 0;
  SolveTimes times;
};

class Solver {
 public:
  /// Validates the problem, discretizes it and builds the FMM plan and the near-field
  /// corrections. Throws std::invalid_argument (see validate()).
  Solver(const Problem& problem, SolverOptions options = {});
  ~Solver();
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  /// Solves; `warm_start`, if given, holds densities of a previous solve (one per unknown,
  /// in the order of densities()) to start GMRES from.
  SolveResult solve(std::span<const double> warm_start = {});
  /// Solves from a previous solution on other nodes (resample(), density_field.hpp): how
  /// a time stepper warm-starts every solve although its resolution follows the gaps.
  SolveResult solve(const DensityField& warm_start);
  /// Solves from the linear extrapolation of two previous solutions,
  /// warm_start + c (warm_start - earlier), both resampled onto this solver's nodes: a
  /// time stepper's stage at t_new from solutions at t_a (warm_start) and t_b (earlier)
  /// takes c = (t_new - t_a) / (t_a - t_b), and starts GMRES an order in h closer.
  SolveResult solve(const DensityField& warm_start, const DensityField& earlier, double c);
  /// The densities after solve(), as a field that outlives this discretization.
  DensityField density_field() const;

  /// The discretized system A x = b that solve() hands to GMRES (SPEC §2.2, with each
  /// particle's mean completion), in the order of densities(): for iterations of one's own
  /// and for probes of its spectrum (perf/recycle_probe.cpp). apply() runs the FMM at full
  /// accuracy.
  void apply(std::span<const double> x, std::span<double> y);
  std::vector<double> right_hand_side() const;

  /// phi and H = -grad phi at arbitrary points (inside particles too), after solve().
  struct Field {
    std::vector<double> potential;
    std::vector<Vec2> H;
  };
  Field field(std::span<const Vec2> points) const;

  /// The unknowns after solve(): eta at every particle node, then xi at every wall node.
  std::span<const double> densities() const;
  /// Node positions, outward normals (unit) and quadrature weights, in unknown order;
  /// owner() is the particle index of a node, or -1 for a wall node.
  std::span<const Vec2> nodes() const;
  std::span<const Vec2> normals() const;
  std::span<const double> weights() const;
  std::span<const int> owner() const;
  /// The first unknown of particle k, and one past its last.
  std::size_t particle_begin(std::size_t k) const;
  std::size_t particle_end(std::size_t k) const;

  const Problem& problem() const;
  const SolverOptions& options() const;
  /// The cluster preconditioner (null when off), to lend to the next solve.
  std::shared_ptr<const ClusterPreconditioner> preconditioner() const;
  /// The FMM plan, to lend to the next solve (SolverOptions::reuse_fmm).
  std::shared_ptr<FmmEvaluator> fmm_plan() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// One-shot convenience.
SolveResult solve(const Problem& problem, SolverOptions options = {});

}  // namespace mrf::bem
