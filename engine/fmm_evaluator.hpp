#pragma once
// The 2D Laplace fast multipole method as a task graph: build once per geometry,
// evaluate many times with new strengths (GMRES calls it tens of times per geometry).
//
// Computes at every target z (the sources themselves by default, a source's own term
// left out, or separate target points)
//   u(z) = Re sum_j [ c_j log(z - w_j) + d_j / (z - w_j) ],   grad u = conj(F'(z)),
// to a requested relative accuracy eps (1e-14 .. 1e-2), with results in the caller's
// order. The passes P2M, M2M, M2L, L2L, L2P and P2P run as nodes of one task graph over
// groups of cells, so the near field overlaps the far field. Results do not depend on
// the number of threads (bitwise).
//
//   std::vector<double> x = ..., y = ..., q = ...;
//   mrf::FmmEvaluator fmm({x, y}, {.eps = 1e-6, .threads = 2});
//   std::vector<double> u(x.size());
//   std::vector<std::complex<double>> g(x.size());
//   fmm.evaluate({.charge = q}, u, g);
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <mrfluid/engine/scheduler.hpp>
#include <mrfluid/engine/task_graph.hpp>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <mrfluid/fmm/parameters.hpp>
#include <mrfluid/fmm/tree.hpp>
#include <mrfluid/fmm/types.hpp>
#include <span>
#include <string>
#include <vector>

namespace mrf {

struct FmmOptions {
  double eps = 1e-6;       ///< target accuracy, relative to the largest value
  int threads = 0;         ///< 0: all cores (ignored when a scheduler is given)
  int order = 0;           ///< expansion terms; 0: chosen from eps
  int leaf_size = 0;       ///< 0: chosen from eps
  double theta = 0;        ///< acceptance parameter; 0: chosen from eps
  int cells_per_task = 0;  ///< task granularity; 0: the measured default
};

/// Sources that sample a density on circles (a particle's nodes in a boundary-integral
/// solve). Circle k holds the caller's sources [begin[k], begin[k+1]): an even number n of
/// them, equally spaced on the circle of centre (x[k], y[k]) and radius radius[k], with
/// equal weights, carrying charges only, the samples of a trigonometric polynomial of
/// degree n/2 (the interpolant). Outside the circle its field is then exactly the
/// nodes' own multipole cut at n/2, the last term halved (bem/layer_weights.hpp). So a
/// circle near a target is evaluated by that series (fmm::m2p), cut where the target is
/// far enough, instead of node by node: the interpolant's exact integral, with no near
/// correction left to add. A circle's own nodes get nothing from it; the caller adds its
/// principal value. zone[k] is the distance from the centre within which the nodes
/// taken as points are not accurate enough: no M2L takes the circle's cell for targets
/// that close (fmm::SourceGroups).
struct FmmCircles {
  std::span<const std::uint32_t> begin;  ///< circles + 1 offsets, ascending
  std::span<const double> x, y, radius, zone;
  std::size_t size() const { return begin.empty() ? 0 : begin.size() - 1; }
};

/// Seconds spent building the plan (or, after move_points, updating it), by stage.
struct FmmSetupTimes {
  double tree = 0, lists = 0, graph = 0;
  double total() const { return tree + lists + graph; }
};

class FmmEvaluator {
 public:
  /// Targets are the sources themselves (self-interaction left out).
  explicit FmmEvaluator(fmm::PointsView sources, FmmOptions options = {});
  /// Separate targets.
  FmmEvaluator(fmm::PointsView sources, fmm::PointsView targets, FmmOptions options = {});
  /// On a shared scheduler; `targets` empty means self-interaction.
  FmmEvaluator(std::shared_ptr<engine::Scheduler> scheduler, fmm::PointsView sources,
               fmm::PointsView targets, FmmOptions options = {});
  /// Self-interaction of sources of which some lie on circles (FmmCircles): every
  /// evaluation must then declare the circles' sources as charges (strengths_at).
  struct OnCircles {};  ///< selects that constructor
  FmmEvaluator(OnCircles, std::shared_ptr<engine::Scheduler> scheduler, fmm::PointsView sources,
               const FmmCircles& circles, FmmOptions options = {});
  ~FmmEvaluator();
  FmmEvaluator(const FmmEvaluator&) = delete;
  FmmEvaluator& operator=(const FmmEvaluator&) = delete;

  /// Moves the points (the same ones, in the same order, as at construction) and keeps
  /// the plan's tree: its cells and their points stay, their radii follow the points
  /// (fmm::move_points). Returns true when the interaction lists still pass the
  /// acceptance rule, so that the lists and the task graph are kept as well; false when
  /// they had to be built anew on the moved tree. Either way the plan is at the new points
  /// and evaluations keep their accuracy. For points that moved little, a time stepper's
  /// stages: a tree whose points have drifted far from their cells holds wider cells
  /// than a new one and evaluates more slowly. Throws std::invalid_argument on other
  /// counts or non-finite coordinates.
  bool move_points(fmm::PointsView sources, fmm::PointsView targets = {});
  /// The same for a plan built on circles, which move with their sources (the same
  /// circles with the same counts).
  bool move_points(fmm::PointsView sources, const FmmCircles& circles);

  /// Potential and gradient (d_x u + i d_y u) at every target; either output may be
  /// empty if not wanted. Throws std::invalid_argument on sizes that do not match or
  /// non-finite strengths (naming the first).
  ///
  /// `eps`, if given and looser than the plan's, asks this evaluation for that accuracy
  /// only: the same tree and lists with fewer expansion terms (order_for(eps)), which is
  /// what an inexact Krylov method wants from its later products (gmres.hpp). The
  /// near field is exact either way, so the saving is the far field's.
  void evaluate(fmm::StrengthsView strengths, std::span<double> potential,
                std::span<fmm::complex> gradient, double eps = 0);
  /// The expansion terms an evaluation at accuracy eps uses (the plan's for eps = 0 or
  /// tighter), and the terms the last evaluation used.
  int order_for(double eps) const;
  int last_order() const { return last_order_; }

  /// What an evaluation computes at a target, as a bit mask (outputs_at()).
  static constexpr std::uint8_t potential_output = 1, gradient_output = 2;
  /// From now on only the outputs in wanted[i] (caller order, one mask per target; every
  /// target wants both until this is called): the near field skips the logarithms where
  /// no potential is wanted and the dipoles' second powers where no gradient is, and
  /// the outputs not wanted hold fmm::nan_potential (a quiet NaN, in both parts of a
  /// gradient). A boundary-integral matvec wants the potential on Dirichlet walls and
  /// only the gradient on the particles.
  void outputs_at(std::span<const std::uint8_t> wanted);
  /// outputs_at() with the gradient everywhere and the potential where wanted[i] != 0.
  void potential_only_at(std::span<const std::uint8_t> wanted);

  /// What a source may carry, as a bit mask (strengths_at()).
  static constexpr std::uint8_t charge_source = 1, dipole_source = 2;
  /// From now on source j carries only the strengths in kinds[j] (caller order, one mask
  /// per source; every source may carry both until this is called): evaluations read
  /// and check only those, take the others as zero whatever the arrays passed hold,
  /// and no longer scan the values for leaves without strengths. A boundary-integral
  /// matvec's charges are on the particles and its dipoles on the walls.
  void strengths_at(std::span<const std::uint8_t> kinds);

  /// Adds work to every evaluation's task graph: a task
  /// that runs once all results are written (force integration, output), or one that
  /// runs alongside the passes and shares the cores with them (boundary-element
  /// near-field assembly). Returns the task id in graph(); a graph built anew by
  /// move_points has the same tasks, under new ids.
  int add_after(std::string name, std::function<void()> fn);
  int add_alongside(std::string name, std::function<void()> fn);

  std::size_t n_sources() const;
  std::size_t n_targets() const;
  const fmm::Parameters& parameters() const;
  const std::shared_ptr<engine::Scheduler>& scheduler() const;
  const fmm::Quadtree& tree() const;
  const fmm::InteractionLists& lists() const;
  FmmSetupTimes setup_times() const;
  /// The task graph of one evaluation: dump it (dot()), trace it, read pass times.
  engine::TaskGraph& graph();

  struct Plan;

 private:
  void build_plan(fmm::PointsView sources, fmm::PointsView targets, const FmmCircles& circles,
                  const FmmOptions& options);
  void build_graph();
  bool move_plan(fmm::PointsView sources, fmm::PointsView targets, const FmmCircles& circles);
  int add_task(std::string name, bool after, std::function<void()> fn);
  std::unique_ptr<Plan> plan_;
  int last_order_ = 0;
};

}  // namespace mrf
