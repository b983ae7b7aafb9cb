#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>

#include <chrono>
#include <cmath>
#include <mrfluid/bem/discretization.hpp>
#include <mrfluid/bem/gmres.hpp>
#include <mrfluid/bem/near_field.hpp>
#include <mrfluid/bem/preconditioner.hpp>
#include <mrfluid/bem/solver.hpp>
#include <mrfluid/engine/fmm_evaluator.hpp>
#include <numbers>
#include <optional>
#include <stdexcept>

namespace mrf::bem {

std::string to_string(Discretization d) {
  return d == Discretization::panel ? "panel" : "fourier";
}

Discretization parse_discretization(const std::string& name) {
  if (name == "fourier") return Discretization::fourier;
  if (name == "panel") return Discretization::panel;
  throw std::invalid_argument("unknown discretization \"" + name +
                              "\" (expected \"fourier\" or \"panel\")");
}

namespace {

using clock = std::chrono::steady_clock;
double seconds_since(clock::time_point t0) {
  return std::chrono::duration<double>(clock::now() - t0).count();
}
constexpr double inv_2pi = 0.5 / std::numbers::pi;

// Whether `plan` (lent by a nearby configuration's solver) can move to `points`: as
// many nodes, the same tree parameters and scheduler, expansions of at least the order
// `eps` asks for (evaluations cut them to it), and every node within `shift` of where
// the plan holds it. Nodes that jumped (a particle's resolution changed, so every
// later node's index shifted) would leave a tree of wide cells behind them.
bool can_move(const FmmEvaluator* plan, fmm::PointsView points, double eps,
              const std::shared_ptr<engine::Scheduler>& scheduler, double shift,
              const FmmCircles& circles) {
  if (!plan || !(shift >= 0) || plan->scheduler() != scheduler || !plan->tree().self ||
      plan->n_sources() != points.size() || plan->tree().groups.size() != circles.size())
    return false;
  // The same circles, node for node (a particle whose resolution changed moves the rest).
  const fmm::Quadtree& tree = plan->tree();
  for (std::size_t k = 0; k < circles.size(); ++k) {
    const fmm::TreeGroup& G = tree.groups[k];
    if (std::uint32_t(G.src_end - G.src_begin) != circles.begin[k + 1] - circles.begin[k] ||
        std::uint32_t(tree.src_index[std::size_t(G.src_begin)]) != circles.begin[k])
      return false;
  }
  const fmm::Parameters a = plan->parameters(), b = fmm::parameters_for(eps);
  if (a.order < b.order || a.leaf_size != b.leaf_size || a.theta != b.theta) return false;
  const fmm::Quadtree& t = plan->tree();
  const double s2 = shift * shift;
  for (std::size_t i = 0; i < t.n_src(); ++i) {
    const auto j = static_cast<std::size_t>(t.src_index[i]);
    const double dx = t.src_x[i] - points.x[j], dy = t.src_y[i] - points.y[j];
    if (dx * dx + dy * dy > s2) return false;
  }
  return true;
}

double mean_radius(const Problem& p) {
  double r = 0;
  for (const auto& q : p.particles) r += q.radius;
  return p.particles.empty() ? 1.0 : r / double(p.particles.size());
}

}  // namespace

struct Solver::Impl {
  Problem problem;
  SolverOptions options;
  std::shared_ptr<engine::Scheduler> scheduler;
  BoundaryMesh mesh;
  std::vector<double> x, y;          // node coordinates, for the FMM
  std::vector<Vec2> nodes, normals;  // the same, for the public accessors
  std::shared_ptr<FmmEvaluator> fmm;
  bool moved_fmm = false, kept_lists = false;
  // The particles as circles of the FMM (SolverOptions::circle_series): each circle's
  // nodes, centre, radius and the zone where its nodes as points are not accurate.
  bool circles_in_fmm = false;
  std::vector<std::uint32_t> circle_begin;
  std::vector<double> circle_x, circle_y, circle_r, circle_zone;
  FmmCircles fmm_circles() const {
    return {circle_begin, circle_x, circle_y, circle_r, circle_zone};
  }
  void set_up_circles();
  std::optional<CellGrid> node_grid;  // over mesh.z, for both near searches
  NearLists near;
  NearMatrix near_matrix;
  std::vector<double> near_part;  // near_matrix times the matvec's input
  std::shared_ptr<const ClusterPreconditioner> preconditioner;
  double eps_fmm = 1e-8, eps_near = 1e-10, tolerance = 1e-7;
  std::vector<double> density;
  // Workspace of one FMM evaluation.
  std::vector<double> charge, pot;
  std::vector<complex> dipole, grad;
  SolveTimes setup;
  double matvec_seconds = 0;
  long matvec_terms = 0, matvecs = 0;        // expansion terms summed over the products
  const double* field_of_density = nullptr;  // the workspace holds the field of density

  bool has_walls() const { return mesh.size() > mesh.particle_nodes; }

  // The matvec reads the gradient on the particles and the potential on the walls (SPEC
  // §2.2); the flux form of mu_eff reads both on the walls and nothing on the particles
  // (§3.2).
  void fmm_outputs(bool flux) {
    const std::size_t np = mesh.particle_nodes, n = mesh.size();
    std::vector<std::uint8_t> want(n, flux ? 0 : FmmEvaluator::gradient_output);
    const std::uint8_t wall =
        FmmEvaluator::potential_output | (flux ? FmmEvaluator::gradient_output : 0);
    std::fill(want.begin() + std::ptrdiff_t(np), want.end(), wall);
    fmm->outputs_at(want);
    // Single layers on the particles, double layers on the walls (far_field).
    std::vector<std::uint8_t> kinds(n, FmmEvaluator::charge_source);
    std::fill(kinds.begin() + std::ptrdiff_t(np), kinds.end(), FmmEvaluator::dipole_source);
    fmm->strengths_at(kinds);
  }

  // FMM strengths of the densities u (SPEC §2.3): a single layer is a charge
  // ds eta / 2 pi, a double layer a dipole -nu ds xi / 2 pi.
  // `slack` >= 1 loosens the FMM's accuracy for this evaluation (gmres.hpp).
  void far_field(std::span<const double> u, bool singles = true, bool dipoles = true,
                 double slack = 1) {
    const std::size_t np = mesh.particle_nodes, n = mesh.size();
    for (std::size_t i = 0; i < np; ++i) charge[i] = inv_2pi * mesh.ds[i] * u[i];
    for (std::size_t i = np; i < n; ++i) dipole[i] = -inv_2pi * mesh.ds[i] * mesh.nu[i] * u[i];
    fmm::StrengthsView s;
    if (np && singles) s.charge = charge;
    if (has_walls() && dipoles) s.dipole = dipole;
    // At this solve's own accuracy even when the plan was lent by a tighter solve (a
    // step's start lending to inner stages of a looser stage_accuracy).
    fmm->evaluate(s, pot, grad, eps_fmm * std::max(slack, 1.0));
  }

  // The integral operators of SPEC §2.2.
  void matvec(std::span<const double> u, std::span<double> out, double slack = 1) {
    const auto t0 = clock::now();
    // The near corrections read only u, so they run beside the FMM's passes instead of
    // after them, and fill the cores those leave idle: 2-4 % off the products on 2
    // threads (perf/RESULTS.md, "The near corrections beside the FMM").
    near_part.resize(mesh.size());
    scheduler->execute([&] {
      tbb::parallel_invoke([&] { far_field(u, true, true, slack); },
                           [&] { near_matrix.product(u, near_part); });
    });
    matvec_terms += fmm->last_order();
    ++matvecs;
    field_of_density = u.data() == density.data() && slack == 1 ? density.data() : nullptr;
    // Particle by particle and over the walls' nodes in parallel: run after the passes on
    // one core, these sweeps left the other idle (each value is computed as it was).
    const std::size_t np = mesh.particle_nodes, n = mesh.size();
    scheduler->execute([&] {
      tbb::parallel_invoke(
          [&] {
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, problem.particles.size(), 32),
                              [&](const auto& r) {
                                for (std::size_t k = r.begin(); k < r.end(); ++k)
                                  particle_rows(k, u, out);
                              });
          },
          [&] {
            tbb::parallel_for(tbb::blocked_range<std::size_t>(np, n, 4096), [&](const auto& r) {
              for (std::size_t t = r.begin(); t < r.end(); ++t)
                out[t] = u[t] + 2 * (pot[t] + near_part[t]);
            });
          });
    });
    matvec_seconds += seconds_since(t0);
  }

  // Particle k's rows of the matvec: u - 2 lambda (n . grad + near), plus the mean
  // completion below.
  void particle_rows(std::size_t k, std::span<const double> u, std::span<double> out) const {
    const std::size_t b = mesh.particle_begin[k], e = mesh.particle_begin[k + 1];
    // With the circles in the FMM a particle's own nodes are not in its sums: on a circle
    // the normal derivative of the single layer is (1 / 4 pi R) times its integral at
    // every node (SPEC §2.1, K' of a circle is half the mean).
    double own = 0;
    if (circles_in_fmm) {
      for (std::size_t t = b; t < e; ++t) own += mesh.ds[t] * u[t];
      own /= 4 * std::numbers::pi * circle_r[k];
    }
    for (std::size_t t = b; t < e; ++t)
      out[t] = u[t] - 2 * mesh.contrast[t] *
                          ((std::conj(mesh.nu[t]) * grad[t]).real() + near_part[t] + own);
    if (options.mean_completion) add_mean_completion(k, u, out);
  }

  // A particle's own K' maps its mean (net charge) to half of it, so the mean mode of
  // particle k has the eigenvalue 1 - lambda_k (5e-4 at mu_r = 2000): M near-zero
  // eigenvalues for GMRES to resolve, while the exact densities have zero mean (no
  // source inside a particle, SPEC §2.1) and so does the right-hand side. Adding
  // lambda_k times the mean back moves those eigenvalues to 1 and leaves every zero-mean
  // density, the solution among them, as it was (the interior Neumann problem's
  // rank-one completion, one per particle).
  void add_mean_completion(std::size_t k, std::span<const double> u, std::span<double> out) const {
    const std::size_t b = mesh.particle_begin[k], e = mesh.particle_begin[k + 1];
    double mean = 0, length = 0;
    for (std::size_t t = b; t < e; ++t) mean += mesh.ds[t] * u[t], length += mesh.ds[t];
    if (length > 0) mean /= length;
    for (std::size_t t = b; t < e; ++t) out[t] += mesh.contrast[t] * mean;
  }

  // The unknowns carry only what the particles add to the applied potential
  // phi_0 = -H0 y (free space) or f = H0 (Ly - y) (box, SPEC §1): f is harmonic with the
  // wall data itself, so phi = phi_0 + sum S eta + D xi leaves the walls homogeneous data
  // and every particle the free-space right-hand side 2 lambda d phi_0/dn (SPEC §2.2).
  // The wall density is then the particles' image field alone, and GMRES's relative
  // residual measures the particles' equations rather than the large wall data.
  std::vector<double> rhs() const {
    std::vector<double> b(mesh.size(), 0.0);
    for (std::size_t t = 0; t < mesh.particle_nodes; ++t)
      b[t] = -2 * mesh.contrast[t] * problem.H0 * mesh.nu[t].imag();
    return b;
  }

  complex applied_gradient() const { return complex(0, -problem.H0); }
  double applied_potential(double at_y) const {
    return problem.H0 * ((problem.domain == Domain::box ? problem.Ly : 0.0) - at_y);
  }

  void observables(SolveResult& r);
};

void Solver::Impl::set_up_circles() {
  const std::size_t M = problem.particles.size();
  circles_in_fmm = options.circle_series && options.discretization == Discretization::fourier &&
                   !(options.cluster_gap > 0) && M > 0;
  for (std::size_t k = 0; k < M && circles_in_fmm; ++k) {
    const std::size_t b = mesh.particle_begin[k], e = mesh.particle_begin[k + 1];
    const Element& el = mesh.elements[mesh.element_of_node[b]];
    circles_in_fmm = el.kind == Element::Kind::circle && el.begin == b && el.count == e - b &&
                     el.count % 2 == 0 && el.count >= 2;
  }
  circle_begin.clear(), circle_x.clear(), circle_y.clear(), circle_r.clear(), circle_zone.clear();
  if (!circles_in_fmm) return;
  // The zone of the observables' wider near field: outside it the nodes as points are as
  // accurate as the point sums the near matrix left uncorrected before.
  const double eps_zone = std::pow(eps_near, 1.5);
  for (std::size_t k = 0; k < M; ++k) {
    const Element& el = mesh.elements[mesh.element_of_node[mesh.particle_begin[k]]];
    circle_begin.push_back(std::uint32_t(mesh.particle_begin[k]));
    circle_x.push_back(el.c.real()), circle_y.push_back(el.c.imag());
    circle_r.push_back(el.radius);
    circle_zone.push_back(near_reach(el, eps_zone));
  }
  circle_begin.push_back(std::uint32_t(mesh.particle_begin[M]));
}

Solver::Solver(const Problem& problem, SolverOptions options) : impl_(std::make_unique<Impl>()) {
  validate(problem);
  if (!(options.accuracy > 0 && options.accuracy < 1))
    throw std::invalid_argument("solver accuracy must be in (0, 1)");
  if (!(options.resolution > 0 && std::isfinite(options.resolution)))
    throw std::invalid_argument("solver resolution must be a number > 0");
  if (options.tolerance < 0 || options.tolerance >= 1)
    throw std::invalid_argument("solver tolerance must be in (0, 1), or 0 for the default");
  auto& m = *impl_;
  m.problem = problem;
  m.options = options;
  m.scheduler =
      options.scheduler ? options.scheduler : std::make_shared<engine::Scheduler>(options.threads);
  m.tolerance = gmres_tolerance(options, problem.particles.size());
  m.eps_fmm = std::clamp(0.1 * std::min(m.tolerance, options.accuracy), 1e-14, 1e-3);
  m.eps_near = std::clamp(1e-2 * std::min(m.tolerance, options.accuracy), 1e-15, 1e-4);
  const auto start = clock::now();
  double near_search = 0;
  m.scheduler->execute([&] {
    auto t0 = clock::now();
    m.mesh = discretize(problem, options);
    const std::size_t n = m.mesh.size();
    m.x.resize(n), m.y.resize(n), m.nodes.resize(n), m.normals.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        m.x[i] = m.mesh.z[i].real(), m.y[i] = m.mesh.z[i].imag();
        m.nodes[i] = {m.x[i], m.y[i]};
        m.normals[i] = {m.mesh.nu[i].real(), m.mesh.nu[i].imag()};
      }
    });
    m.charge.assign(n, 0.0), m.pot.assign(n, 0.0);
    m.dipole.assign(n, 0.0), m.grad.assign(n, 0.0);
    m.set_up_circles();
    m.setup.discretize = seconds_since(t0);
    // The FMM plan and the near field depend on the nodes alone, not on each other: built
    // side by side, the near field's parallel loops fill the cores where the tree and
    // the task graph are serial.
    tbb::parallel_invoke(
        [&] {
          const auto t1 = clock::now();
          const fmm::PointsView points{m.x, m.y};
          const FmmCircles circles = m.fmm_circles();
          if (can_move(options.reuse_fmm.get(), points, m.eps_fmm, m.scheduler,
                       options.fmm_reuse_shift * mean_radius(problem), circles)) {
            m.fmm = options.reuse_fmm;
            m.moved_fmm = true;
            m.kept_lists =
                m.circles_in_fmm ? m.fmm->move_points(points, circles) : m.fmm->move_points(points);
          } else if (m.circles_in_fmm) {
            m.fmm = std::make_shared<FmmEvaluator>(FmmEvaluator::OnCircles{}, m.scheduler, points,
                                                   circles, FmmOptions{.eps = m.eps_fmm});
          } else {
            m.fmm = std::make_shared<FmmEvaluator>(m.scheduler, points, fmm::PointsView{},
                                                   FmmOptions{.eps = m.eps_fmm});
          }
          m.fmm_outputs(false);
          m.setup.fmm_setup = seconds_since(t1);
        },
        [&] {
          auto t1 = clock::now();
          m.node_grid.emplace(m.mesh.z, near_cell(m.mesh, m.eps_near));
          m.near = find_near(m.mesh, m.mesh.z, m.eps_near, true, &*m.node_grid, m.circles_in_fmm);
          near_search = seconds_since(t1);
          t1 = clock::now();
          m.near_matrix = assemble_near_matrix(m.mesh, m.near);
          m.setup.near_field = seconds_since(t1);
        });
    m.setup.discretize += near_search;
    t0 = clock::now();
    if (options.cluster_gap > 0 && m.mesh.particle_nodes)
      m.preconditioner = std::make_shared<const ClusterPreconditioner>(
          problem, m.mesh, m.near_matrix,
          ClusterOptions{.gap = options.cluster_gap,
                         .max_particles = options.cluster_size,
                         .max_unknowns = options.cluster_unknowns,
                         .reuse_shift = options.cluster_reuse_shift},
          options.cluster_reuse_shift >= 0 ? options.reuse_preconditioner.get() : nullptr);
    m.options.reuse_preconditioner = nullptr;  // lent for the factorisations only
    m.options.reuse_fmm = nullptr;             // now m.fmm, or not taken
    m.setup.preconditioner = seconds_since(t0);
  });
  m.setup.setup = seconds_since(start);
}

Solver::~Solver() = default;

SolveResult Solver::solve(std::span<const double> warm_start) {
  auto& m = *impl_;
  SolveResult r;
  const std::size_t n = m.mesh.size();
  if (!warm_start.empty() && warm_start.size() != n)
    throw std::invalid_argument("warm start has " + std::to_string(warm_start.size()) +
                                " densities, the solver " + std::to_string(n));
  r.unknowns = n;
  r.fmm_accuracy = m.eps_fmm;
  r.nodes_per_particle = m.mesh.nodes_per_particle;
  r.error_estimate = m.mesh.error_estimate;
  if (m.preconditioner) {
    r.clusters = m.preconditioner->clusters();
    r.largest_cluster = m.preconditioner->largest_cluster();
    r.reused_clusters = m.preconditioner->reused();
  }
  r.moved_fmm_plan = m.moved_fmm;
  r.kept_fmm_lists = m.kept_lists;
  r.times = m.setup;
  m.scheduler->execute([&] {
    auto t0 = clock::now();
    m.matvec_seconds = 0;
    m.matvec_terms = m.matvecs = 0;
    const auto b = m.rhs();
    m.density.assign(n, 0.0);
    if (!warm_start.empty()) std::copy(warm_start.begin(), warm_start.end(), m.density.begin());
    LinearMap precondition;
    if (m.preconditioner && m.preconditioner->clusters())
      precondition = [&](auto in, auto out) {
        const auto t1 = clock::now();
        m.preconditioner->apply(in, out);
        r.times.block_solves += seconds_since(t1);
      };
    const auto res = gmres([&](std::span<const double> in, std::span<double> out,
                               double slack) { m.matvec(in, out, slack); },
                           precondition, b, m.density,
                           {.tolerance = m.tolerance,
                            .max_iterations = m.options.max_iterations,
                            .restart = m.options.restart,
                            .relax = m.options.relax_products});
    r.gmres_iterations = res.iterations;
    r.residual = res.residual;
    r.converged = res.converged;
    r.operator_products = res.products;
    if (m.matvecs) r.mean_fmm_terms = double(m.matvec_terms) / double(m.matvecs);
    r.times.gmres = seconds_since(t0);
    r.times.matvec = m.matvec_seconds;
    t0 = clock::now();
    m.observables(r);
    r.times.observables = seconds_since(t0);
  });
  return r;
}

void Solver::apply(std::span<const double> x, std::span<double> y) {
  auto& m = *impl_;
  if (x.size() != m.mesh.size() || y.size() != m.mesh.size())
    throw std::invalid_argument("Solver::apply: " + std::to_string(x.size()) + " and " +
                                std::to_string(y.size()) + " values for " +
                                std::to_string(m.mesh.size()) + " unknowns");
  m.scheduler->execute([&] { m.matvec(x, y); });
}

std::vector<double> Solver::right_hand_side() const {
  return impl_->rhs();
}

double gmres_tolerance(const SolverOptions& options, std::size_t particles) {
  // GMRES's residual is relative to the whole right-hand side, while the force on one
  // particle answers to the residual on that particle, which can hold all of it: the
  // accuracy per particle is accuracy / sqrt(M) overall. (At 1e-4 without the sqrt(M),
  // 1024 random particles had forces off by 1.7e-4.) Measured over random and chained
  // suspensions of 170-1024 particles at 1e-3..1e-6 (2026-12-24), the largest force error
  // is then 0.15-0.6 of the accuracy. A third of it (the default until 2026-12-24) kept
  // them to 0.05-0.17, for 23-25 % more GMRES iterations in the dynamics and the same
  // steps: perf/RESULTS.md.
  if (options.tolerance > 0) return options.tolerance;
  return std::max(1e-13, options.accuracy / std::sqrt(std::max<double>(1.0, double(particles))));
}

SolveResult Solver::solve(const DensityField& warm_start) {
  if (warm_start.empty()) return solve();
  const auto& m = *impl_;
  std::vector<double> guess;
  m.scheduler->execute([&] { guess = resample(warm_start, m.mesh, m.problem); });
  return solve(guess);
}

SolveResult Solver::solve(const DensityField& warm_start, const DensityField& earlier, double c) {
  if (earlier.empty() || c == 0) return solve(warm_start);
  const auto& m = *impl_;
  std::vector<double> guess, before;
  m.scheduler->execute([&] {
    tbb::parallel_invoke([&] { guess = resample(warm_start, m.mesh, m.problem); },
                         [&] { before = resample(earlier, m.mesh, m.problem); });
  });
  for (std::size_t i = 0; i < guess.size(); ++i) guess[i] += c * (guess[i] - before[i]);
  return solve(guess);
}

DensityField Solver::density_field() const {
  const auto& m = *impl_;
  if (m.density.size() != m.mesh.size())
    throw std::logic_error("Solver::density_field before solve()");
  return bem::density_field(m.mesh, m.problem, m.density);
}

void Solver::Impl::observables(SolveResult& r) {
  const std::size_t M = problem.particles.size(), np = mesh.particle_nodes, n = mesh.size();
  // GMRES ends on the residual of the final densities, so the workspace normally holds
  // their field already.
  if (field_of_density != density.data()) far_field(density);
  const bool flux = options.cross_checks && has_walls();
  // The particles' single layers alone, for the flux; the double layer's potential is the
  // difference. The whole field is kept apart only then (a copy of 2 MB in the 30 % case,
  // on the serial path of every solve, when it was made always).
  std::vector<double> pot_whole;
  std::vector<complex> grad_whole;
  if (flux && np) {
    pot_whole = pot, grad_whole = grad;
    fmm_outputs(true);
    far_field(density, true, false);
    fmm_outputs(false);
  }
  // pot and grad now hold the single layers' field where the flux is wanted.
  const std::vector<double>& pot_full = flux && np ? pot_whole : pot;
  const std::vector<complex>& grad_full = flux && np ? grad_whole : grad;

  // Gradients lose a digit or two more than potentials to the point rule near an
  // element: the observables get a wider near zone than the matvec, eps_near^1.5. The
  // matvec's own zone moved the forces by 1-2 % of the accuracy (1024 chained particles
  // at 1e-3, 1024 random at 1e-4); eps_near^1.5 by 1e-5 of it against the eps_near^2 used
  // before, for fewer near pairs to correct (perf/RESULTS.md).
  const NearLists near_obs =
      find_near(mesh, mesh.z, std::pow(eps_near, 1.5), true, &*node_grid, circles_in_fmm);
  // "Exact minus point sum" of element el at node t, applied to the densities (another
  // particle's circle seen from outside in closed form: correction_weights).
  auto correction = [&](const Element& el, std::size_t t, double* p, complex& g,
                        std::vector<double>& pw, std::vector<complex>& gw) {
    if (gw.size() < el.count) gw.resize(el.count), pw.resize(el.count);
    const std::span<const double> u(density.data() + el.begin, el.count);
    const int on = t >= el.begin && t < el.begin + el.count ? int(t - el.begin) : -1;
    double pe = 0;
    complex ge = 0;
    const std::span<double> pws = p ? std::span(pw.data(), el.count) : std::span<double>{};
    correction_weights(mesh, el, mesh.z[t], on, pws, {gw.data(), el.count});
    for (std::uint32_t j = 0; j < el.count; ++j) {
      ge += gw[j] * u[j];
      if (p) pe += pw[j] * u[j];
    }
    g += ge;
    if (p) *p += pe;
  };

  // Each circle's density as the series its closed-form corrections sum to
  // (circle_gradient_correction_sum): a particle node near another particle then costs a
  // polynomial in one variable instead of that circle's n weights and their sum (the
  // weights were 4 % of the 30 % case's dense phase, more of its late one).
  std::vector<CircleSeries> series(mesh.elements.size());
  tbb::parallel_for(std::size_t{0}, mesh.elements.size(), [&](std::size_t ei) {
    const Element& el = mesh.elements[ei];
    if (el.kind == Element::Kind::circle && el.count % 2 == 0 && el.count >= 2 && !circles_in_fmm)
      series[ei] = circle_series({density.data() + el.begin, el.count}, mesh.nu[el.begin]);
  });
  std::vector<complex> g_other(np), g_plus(np);
  const complex g0 = applied_gradient();
  // Particle nodes: the field of every source but the particle's own (SPEC §3.1), and
  // the one-sided field on the fluid side for the Maxwell stress.
  tbb::parallel_for(std::size_t{0}, M, [&](std::size_t k) {
    const std::size_t b = mesh.particle_begin[k], e = mesh.particle_begin[k + 1];
    const std::size_t nk = e - b;
    std::vector<double> pw(16);
    std::vector<complex> gw(std::max<std::size_t>(nk, 16)), own(nk, 0.0), own_points(nk);
    const std::span<const complex> own_nu(mesh.nu.data() + b, nk);
    const std::span<const double> own_eta(density.data() + b, nk);
    // The FMM's point sum of the particle's own nodes, to be removed: equispaced nodes
    // with equal weights in both discretizations, so in closed form. With the circles in
    // the FMM there is none.
    if (!circles_in_fmm) circle_point_self_sum(own_nu, own_eta, own_points);
    // Both discretizations put equispaced nodes on the circle (arc midpoints for the
    // panels), so the own principal-value field is the spectral one of the nodal values.
    const Element& first = mesh.elements[mesh.element_of_node[b]];
    if (options.cross_checks)
      circle_self_gradient(first.kind == Element::Kind::circle ? first.theta0 : std::arg(own_nu[0]),
                           own_eta, own);
    for (std::size_t t = b; t < e; ++t) {
      // Remove the FMM's point sum of the particle's own nodes ...
      complex g = grad_full[t] + g0 - own_points[t - b];
      // ... and replace the point sums of other near elements by exact integrals.
      for (auto ei : near_obs.of(t)) {
        const Element& el = mesh.elements[ei];
        if (el.owner == int(k)) continue;
        if (series[ei].n > 0 && std::norm(mesh.z[t] - el.c) > el.radius * el.radius)
          g += circle_gradient_correction_sum(series[ei], el.c, el.radius, mesh.z[t]);
        else
          correction(el, t, nullptr, g, pw, gw);
      }
      g_other[t] = g;
      g_plus[t] = g + own[t - b] + 0.5 * density[t] * mesh.nu[t];
    }
  });
  // Wall nodes, for the flux form of mu_eff (SPEC §3.2). The double layer's normal
  // derivative is hypersingular, and its point evaluation degrades next to the graded
  // corners; Green's identity for D xi, harmonic in Omega0, moves it onto a potential:
  //   \oint y d(D xi)/dn ds = \oint (D xi)^- n_y ds,  (D xi)^- = xi/2 + K xi,
  // while the particles' single layers keep their (smooth) normal derivative.
  std::vector<double> wall_flux(flux ? n : 0, 0.0);
  if (flux)
    tbb::parallel_for(np, n, [&](std::size_t t) {
      complex gS = np ? grad[t] : complex(0, 0), unused = 0;
      double KD = pot_full[t] - (np ? pot[t] : 0.0);
      std::vector<double> pw(16);
      std::vector<complex> gw(16);
      for (auto ei : near_obs.of(t)) {
        const Element& el = mesh.elements[ei];
        if (el.layer == Layer::single)
          correction(el, t, nullptr, gS, pw, gw);
        else
          correction(el, t, &KD, unused, pw, gw);
      }
      const double yt = mesh.z[t].imag(), ny = mesh.nu[t].imag();
      wall_flux[t] = yt * (std::conj(mesh.nu[t]) * gS).real() + ny * (0.5 * density[t] + KD);
    });
  field_of_density = nullptr;

  r.forces.assign(M, {0, 0}), r.dipoles.assign(M, {0, 0});
  if (options.cross_checks) r.forces_stress.assign(M, {0, 0});
  tbb::parallel_for(std::size_t{0}, M, [&](std::size_t k) {
    const complex X(problem.particles[k].x, problem.particles[k].y);
    complex F = 0, Fs = 0, m = 0;
    for (std::size_t t = mesh.particle_begin[k]; t < mesh.particle_begin[k + 1]; ++t) {
      const double w = mesh.ds[t], eta = density[t];
      F += w * eta * g_other[t];
      const complex H = -g_plus[t], nu = mesh.nu[t];
      const double Hn = (std::conj(nu) * H).real();
      Fs += w * (Hn * H - 0.5 * std::norm(H) * nu);  // T n, SPEC §3.1
      m += w * eta * (mesh.z[t] - X);
    }
    r.forces[k] = {F.real(), F.imag()};
    if (options.cross_checks) r.forces_stress[k] = {Fs.real(), Fs.imag()};
    r.dipoles[k] = {m.real(), m.imag()};
  });
  double my_sum = 0;  // in particle order, whatever the threads
  for (std::size_t k = 0; k < M; ++k) my_sum += r.dipoles[k][1];
  if (problem.domain == Domain::box) {
    const double scale = 1 / (problem.H0 * problem.area());
    r.mu_eff = 1 - my_sum * scale;  // SPEC §3.2, the dipole identity
    if (flux) {
      double particles_flux = 0;
      for (std::size_t t = np; t < n; ++t) particles_flux += mesh.ds[t] * wall_flux[t];
      // \oint y df/dn ds = -H0 |Omega0| gives the 1; the sum is the particles' share.
      r.mu_eff_flux = 1 - particles_flux * scale;
    }
  }
}

Solver::Field Solver::field(std::span<const Vec2> points) const {
  const auto& m = *impl_;
  if (m.density.size() != m.mesh.size()) throw std::logic_error("Solver::field before solve()");
  Field f;
  const std::size_t np = points.size();
  f.potential.assign(np, 0.0), f.H.assign(np, {0, 0});
  if (np == 0) return f;
  m.scheduler->execute([&] {
    std::vector<double> px(np), py(np);
    std::vector<complex> pz(np);
    for (std::size_t i = 0; i < np; ++i)
      px[i] = points[i][0], py[i] = points[i][1], pz[i] = {px[i], py[i]};
    FmmEvaluator eval(m.scheduler, {m.x, m.y}, {px, py}, FmmOptions{.eps = m.eps_fmm});
    const std::size_t npn = m.mesh.particle_nodes, n = m.mesh.size();
    std::vector<double> charge(n, 0.0), pot(np);
    std::vector<complex> dipole(n, 0.0), grad(np);
    for (std::size_t i = 0; i < npn; ++i) charge[i] = inv_2pi * m.mesh.ds[i] * m.density[i];
    for (std::size_t i = npn; i < n; ++i)
      dipole[i] = -inv_2pi * m.mesh.ds[i] * m.mesh.nu[i] * m.density[i];
    fmm::StrengthsView s;
    if (npn) s.charge = charge;
    if (m.has_walls()) s.dipole = dipole;
    eval.evaluate(s, pot, grad);
    const NearLists near = find_near(m.mesh, pz, m.eps_near, false);
    const complex g0 = m.applied_gradient();
    tbb::parallel_for(std::size_t{0}, np, [&](std::size_t i) {
      std::vector<double> pw(16);
      std::vector<complex> gw(16);
      double u = pot[i];
      complex g = grad[i];
      for (auto ei : near.of(i)) {
        const Element& el = m.mesh.elements[ei];
        if (pw.size() < el.count) pw.resize(el.count), gw.resize(el.count);
        correction_weights(m.mesh, el, pz[i], -1, {pw.data(), el.count}, {gw.data(), el.count});
        for (std::uint32_t j = 0; j < el.count; ++j) {
          u += pw[j] * m.density[el.begin + j];
          g += gw[j] * m.density[el.begin + j];
        }
      }
      u += m.applied_potential(py[i]);
      g += g0;
      f.potential[i] = u;
      f.H[i] = {-g.real(), -g.imag()};
    });
  });
  return f;
}

std::span<const double> Solver::densities() const {
  return impl_->density;
}
std::span<const Vec2> Solver::nodes() const {
  return impl_->nodes;
}
std::span<const Vec2> Solver::normals() const {
  return impl_->normals;
}
std::span<const double> Solver::weights() const {
  return impl_->mesh.ds;
}
std::span<const int> Solver::owner() const {
  return impl_->mesh.owner;
}
std::size_t Solver::particle_begin(std::size_t k) const {
  return impl_->mesh.particle_begin.at(k);
}
std::size_t Solver::particle_end(std::size_t k) const {
  return impl_->mesh.particle_begin.at(k + 1);
}
const Problem& Solver::problem() const {
  return impl_->problem;
}
const SolverOptions& Solver::options() const {
  return impl_->options;
}
std::shared_ptr<const ClusterPreconditioner> Solver::preconditioner() const {
  return impl_->preconditioner;
}
std::shared_ptr<FmmEvaluator> Solver::fmm_plan() const {
  return impl_->fmm;
}

SolveResult solve(const Problem& problem, SolverOptions options) {
  Solver s(problem, std::move(options));
  return s.solve();
}

}  // namespace mrf::bem
