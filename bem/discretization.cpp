#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mrfluid/bem/discretization.hpp>
#include <numbers>
#include <stdexcept>

namespace mrf::bem {
namespace {

constexpr double pi = std::numbers::pi;
constexpr int wall_q = 16;  // Gauss-Legendre nodes per wall panel (fourier)

int round_up(int n, int multiple) {
  return (n + multiple - 1) / multiple * multiple;
}

// Trapezoidal nodes for a particle. The density's modes decay like rho^m; the forces,
// bilinear in the densities, converge like C rho^n with n the node count. C ~ 300 was
// measured for two disks at mu_r = 2000 (tests/bem/test_two_disks.cpp); 1000 is used.
constexpr double fourier_constant = 1000;

int fourier_nodes(double gap, double accuracy) {
  const double rho = fourier_decay(gap);
  if (!(rho > 0)) return 16;
  const double n = std::log(accuracy / fourier_constant) / std::log(rho);
  return std::clamp(round_up(int(std::ceil(n)), 8), 16, 4096);
}

struct Side {
  complex p0, p1;  // counter-clockwise around the container
};

// Distance from segment [a, b] to point p.
double segment_distance(complex a, complex b, complex p) {
  const complex d = b - a;
  const double t = std::clamp(((p - a) * std::conj(d)).real() / std::norm(d), 0.0, 1.0);
  return std::abs(a + t * d - p);
}

// Smallest allowed panel length over [a, b] given the particles: near a particle at
// surface distance d the wall density varies on the scale of the image foci,
// sqrt(2 d R + d^2) (SPEC §2.4: refine where particles come near).
template <class Allowed>
void refine_side(const Side& s, double max_len, double corner_len, const Allowed& allowed,
                 std::vector<std::pair<double, double>>& out) {
  const double len = std::abs(s.p1 - s.p0);
  const int m = std::max(1, int(std::ceil(len / max_len)));
  std::vector<std::pair<double, double>> stack;
  for (int i = m - 1; i >= 0; --i) stack.emplace_back(double(i) / m, double(i + 1) / m);
  while (!stack.empty()) {
    auto [t0, t1] = stack.back();
    stack.pop_back();
    const double plen = (t1 - t0) * len;
    const bool at_corner = t0 == 0.0 || t1 == 1.0;
    const complex a = s.p0 + t0 * (s.p1 - s.p0), b = s.p0 + t1 * (s.p1 - s.p0);
    const bool split = (at_corner && plen > corner_len) || plen > allowed(a, b);
    if (split && plen > 1e-14 * len) {
      const double tm = 0.5 * (t0 + t1);
      stack.emplace_back(tm, t1);
      stack.emplace_back(t0, tm);
    } else {
      out.emplace_back(t0, t1);
    }
  }
}

void add_node(BoundaryMesh& mesh, complex z, complex nu, double ds, int owner, double lambda,
              std::uint32_t element) {
  mesh.z.push_back(z);
  mesh.nu.push_back(nu);
  mesh.ds.push_back(ds);
  mesh.owner.push_back(owner);
  mesh.contrast.push_back(lambda);
  mesh.element_of_node.push_back(element);
}

void add_segment(BoundaryMesh& mesh, complex a, complex b, int q, Layer layer, int owner,
                 double lambda) {
  const auto& rule = mesh.rules[q];
  const complex h = 0.5 * (b - a), mid = 0.5 * (a + b);
  const complex nu = complex(0, -1) * h / std::abs(h);
  Element e{Element::Kind::segment, layer, owner, std::uint32_t(mesh.z.size()), std::uint32_t(q)};
  e.a = a, e.b = b;
  const auto id = std::uint32_t(mesh.elements.size());
  mesh.elements.push_back(e);
  for (int j = 0; j < q; ++j)
    add_node(mesh, mid + rule.t[j] * h, nu, std::abs(h) * rule.w[j], owner, lambda, id);
}

}  // namespace

double fourier_decay(double g) {
  if (!(g < std::numeric_limits<double>::infinity())) return 0;
  g = std::max(g, 0.0);
  return 1 + 0.5 * g - std::sqrt(g + 0.25 * g * g);
}

BoundaryMesh discretize(const Problem& problem, const SolverOptions& options) {
  BoundaryMesh mesh;
  const bool panel = options.discretization == Discretization::panel;
  const double accuracy = options.accuracy;
  mesh.rules.resize(wall_q + 1);
  mesh.rules[1] = gauss_legendre(1);
  mesh.rules[wall_q] = gauss_legendre(wall_q);

  const std::size_t M = problem.particles.size();
  const auto gaps = surface_gaps(problem);
  // Node counts first, so that the nodes can be written in place, particle by particle in
  // parallel (a solve's set-up runs this for every stage: 4.6 ms serial for the 30 % case's
  // 78 000 nodes, mostly sin/cos and the vectors' growth).
  mesh.particle_begin.assign(M + 1, 0);
  mesh.nodes_per_particle.resize(M);
  double err = 0, h_panel = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < M; ++k) {
    const auto& p = problem.particles[k];
    // A wall at distance g acts like an image at gap 2g; g is the cautious choice.
    const double gap = gaps[k] / p.radius;
    int n = options.nodes_per_particle;
    if (n <= 0) n = panel ? 64 : fourier_nodes(gap, accuracy);
    if (options.resolution != 1) n = int(std::ceil(n * options.resolution));
    if (n % 2) ++n;
    n = std::max(n, 8);
    mesh.nodes_per_particle[k] = n;
    mesh.particle_begin[k + 1] = mesh.particle_begin[k] + std::size_t(n);
    const double rho = fourier_decay(gap);
    err = std::max(err, panel ? std::pow(2 * pi / n, 2) : fourier_constant * std::pow(rho, n));
    if (panel) h_panel = std::min(h_panel, 2 * pi * p.radius / n);
  }
  const std::size_t np = mesh.particle_begin[M];
  // The unit vectors of each node count, shared by all particles with that count: node j
  // of n at angle 2 pi j / n (fourier), at the middle of arc j (panel).
  std::vector<std::vector<complex>> unit(1);
  for (int n : mesh.nodes_per_particle) {
    if (std::size_t(n) >= unit.size()) unit.resize(std::size_t(n) + 1);
    auto& u = unit[std::size_t(n)];
    if (!u.empty()) continue;
    u.resize(std::size_t(n));
    for (int j = 0; j < n; ++j)
      u[std::size_t(j)] = std::polar(1.0, 2 * pi * (j + (panel ? 0.5 : 0.0)) / n);
  }
  mesh.z.resize(np), mesh.nu.resize(np), mesh.ds.resize(np);
  mesh.owner.resize(np), mesh.contrast.resize(np), mesh.element_of_node.resize(np);
  // Elements: one circle per particle (fourier), or one arc per node (panel).
  const std::size_t first_element = mesh.elements.size();
  mesh.elements.resize(first_element + (panel ? np : M));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, M, 16), [&](const auto& r) {
    for (std::size_t k = r.begin(); k < r.end(); ++k) {
      const auto& p = problem.particles[k];
      const double lambda = p.contrast();
      const complex c(p.x, p.y);
      const int n = mesh.nodes_per_particle[k];
      const std::size_t b = mesh.particle_begin[k];
      const std::vector<complex>& u = unit[std::size_t(n)];
      const double ds = 2 * pi * p.radius / n;
      if (!panel) {
        Element e{Element::Kind::circle, Layer::single, int(k), std::uint32_t(b), std::uint32_t(n)};
        e.c = c, e.radius = p.radius, e.theta0 = 0;
        mesh.elements[first_element + k] = e;
      }
      for (int j = 0; j < n; ++j) {
        const std::size_t t = b + std::size_t(j);
        const auto id = std::uint32_t(first_element + (panel ? t : k));
        if (panel) {
          Element e{Element::Kind::arc, Layer::single, int(k), std::uint32_t(t), 1};
          e.c = c, e.radius = p.radius, e.theta0 = 2 * pi * j / n, e.theta1 = 2 * pi * (j + 1) / n;
          e.a = c + std::polar(p.radius, e.theta0), e.b = c + std::polar(p.radius, e.theta1);
          mesh.elements[id] = e;
        }
        mesh.z[t] = c + p.radius * u[std::size_t(j)];
        mesh.nu[t] = u[std::size_t(j)];
        mesh.ds[t] = ds;
        mesh.owner[t] = int(k);
        mesh.contrast[t] = lambda;
        mesh.element_of_node[t] = id;
      }
    }
  });
  mesh.particle_nodes = mesh.z.size();
  mesh.error_estimate = err;

  if (problem.domain == Domain::box) {
    const double Lx = problem.Lx, Ly = problem.Ly;
    const Side sides[4] = {
        {{0, 0}, {Lx, 0}}, {{Lx, 0}, {Lx, Ly}}, {{Lx, Ly}, {0, Ly}}, {{0, Ly}, {0, 0}}};
    const int q = panel ? 1 : wall_q;
    double max_len, corner_len, kappa;
    if (panel) {
      if (!std::isfinite(h_panel)) h_panel = 2 * pi / 64;
      max_len = 4 * h_panel;
      corner_len = h_panel / 16;
      kappa = h_panel / std::sqrt(2 * 0.04 + 0.04 * 0.04);  // h_panel at the seed's 4 % gap
    } else {
      // A q-point panel resolves a density analytic in the Bernstein ellipse rho_b to
      // ~rho_b^{-q}; a singularity at distance s from a panel of length L sits on the
      // ellipse with (rho_b - 1/rho_b)/2 = 2 s / L.
      const double eps = std::max(1e-2 * accuracy, 1e-15);
      const double rho_b = std::pow(eps, -1.0 / q);
      kappa = 4 / (rho_b - 1 / rho_b);
      max_len = std::min(8.0, 0.5 * std::min(Lx, Ly));
      // No grading towards the corners. The wall density may hold an r^(2/3) singularity
      // there, but the unknowns carry only what the particles add (the wall data are
      // homogeneous) and that part is weak: 170 and 341 particles, three of them 0.04 R
      // from both walls of a corner, kept their force errors (corner particles included),
      // mu_eff and iterations at 1e-3 and 1e-4 without it, and at 1e-6 before (perf/RESULTS.md,
      // "The corners ungraded"); the eps^0.75 grading it replaces was 16 % of the 5 % case's
      // unknowns. Panels near a corner are still refined for the particles near them.
      corner_len = max_len;
    }
    const double min_len = panel ? h_panel : 0;
    // A particle at surface distance d allows panels of at least kappa d, and no panel
    // is longer than max_len: only the particles within max_len / kappa of a side can
    // split its panels (O(M) per side instead of O(M) per candidate panel). The four
    // sides are refined side by side (serial, this was 1 % of a late-phase window of the
    // 30 % case on 2 threads), their panels then added in order.
    std::vector<std::pair<double, double>> pieces[4];
    tbb::parallel_for(0, 4, [&](int side) {
      const Side& s = sides[side];
      std::vector<const Particle*> near_side;
      const complex along = (s.p1 - s.p0) / std::abs(s.p1 - s.p0);
      for (const auto& p : problem.particles) {
        const double to_line = std::abs(((complex(p.x, p.y) - s.p0) * std::conj(along)).imag());
        if (kappa * (to_line - p.radius) < max_len) near_side.push_back(&p);
      }
      auto allowed = [&](complex a, complex b) {
        double best = std::numeric_limits<double>::infinity();
        for (const Particle* p : near_side) {
          const double d = std::max(segment_distance(a, b, {p->x, p->y}) - p->radius, 0.0);
          best = std::min(best, kappa * std::sqrt(2 * d * p->radius + d * d));
        }
        return std::max(best, min_len);
      };
      refine_side(s, max_len, corner_len, allowed, pieces[side]);
    });
    for (int side = 0; side < 4; ++side) {
      const Side& s = sides[side];
      for (auto [t0, t1] : pieces[side])
        add_segment(mesh, s.p0 + t0 * (s.p1 - s.p0), s.p0 + t1 * (s.p1 - s.p0), q, Layer::dipole,
                    -1, 0.0);
    }
  }
  return mesh;
}

}  // namespace mrf::bem
