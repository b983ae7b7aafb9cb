#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <mrfluid/bem/disjoint_sets.hpp>
#include <mrfluid/dynamics/contact_projection.hpp>
#include <mrfluid/dynamics/forces.hpp>

namespace mrf::dynamics {
namespace {

using complex = std::complex<double>;

struct Wall {
  double gap;
  complex n;  // the wall's outward normal
};

// The four walls of the box as seen from particle p.
std::array<Wall, 4> walls(const bem::Problem& pr, const bem::Particle& p) {
  return {{{p.x - p.radius, {-1, 0}},
           {pr.Lx - p.x - p.radius, {1, 0}},
           {p.y - p.radius, {0, -1}},
           {pr.Ly - p.y - p.radius, {0, 1}}}};
}

Wall nearest_wall(const bem::Problem& pr, const bem::Particle& p) {
  const auto w = walls(pr, p);
  return *std::min_element(w.begin(), w.end(),
                           [](const Wall& a, const Wall& b) { return a.gap < b.gap; });
}

template <class F>
void for_each_wall_contact(const bem::Problem& pr, double reach, F&& f) {
  if (pr.domain != bem::Domain::box) return;
  for (std::size_t k = 0; k < pr.particles.size(); ++k)
    for (const auto& wall : walls(pr, pr.particles[k]))
      if (wall.gap < reach) f(k, wall);
}

complex centre(const bem::Particle& p) {
  return {p.x, p.y};
}

}  // namespace

double Repulsion::cutoff() const {
  return std::log(1e16) / beta;
}

double add_repulsion(const bem::Problem& p, const Repulsion& rep, std::span<Vec2> forces) {
  double U = 0;
  for (const auto& c : bem::close_pairs(p, rep.cutoff())) {
    const complex d = centre(p.particles[c.l]) - centre(p.particles[c.k]);
    const complex r = d / std::abs(d);
    const double e = rep.A * std::exp(-rep.beta * c.gap);
    forces[c.k][0] -= e * r.real(), forces[c.k][1] -= e * r.imag();
    forces[c.l][0] += e * r.real(), forces[c.l][1] += e * r.imag();
    U += e / rep.beta;
  }
  // Only the nearest wall acts (SPEC §4.1).
  if (p.domain == bem::Domain::box)
    for (std::size_t k = 0; k < p.particles.size(); ++k) {
      const Wall w = nearest_wall(p, p.particles[k]);
      if (w.gap >= rep.cutoff()) continue;
      const double e = rep.A * std::exp(-rep.beta * w.gap);
      forces[k][0] -= e * w.n.real(), forces[k][1] -= e * w.n.imag();
      U += e / rep.beta;
    }
  return U;
}

double min_gap(const bem::Problem& p) {
  const auto gaps = bem::surface_gaps(p);
  double g = std::numeric_limits<double>::infinity();
  for (double x : gaps) g = std::min(g, x);
  return g;
}

double contact_gap(double gap_min, double tolerance, double margin) {
  if (margin > 0) return gap_min + margin;
  return gap_min + std::max(1e-9, std::min(0.1 * tolerance, 0.1 * gap_min));
}

double largest_speed(std::span<const Vec2> v) {
  double vmax = 0;
  for (const auto& x : v) vmax = std::max(vmax, std::hypot(x[0], x[1]));
  return vmax;
}

Contacts find_contacts(const bem::Problem& p, double gap_min, double contact, double h,
                       std::span<const Vec2> v) {
  Contacts c;
  const double vmax = largest_speed(v);
  auto speed = [&](std::size_t k) { return v.empty() ? 0.0 : std::hypot(v[k][0], v[k][1]); };
  auto allow = [&](double gap) { return gap < contact || h <= 0 ? 0.0 : (gap - gap_min) / h; };
  // Twice the distance the particles' speeds cover in the step, for the stages' changes.
  for (const auto& q : bem::close_pairs(p, contact + 2 * h * vmax)) {
    if (q.gap >= contact && q.gap - contact >= 2 * h * (speed(q.k) + speed(q.l))) continue;
    c.pairs.emplace_back(q.k, q.l);
    c.pair_allow.push_back(allow(q.gap));
  }
  if (p.domain == bem::Domain::box)
    for (std::size_t k = 0; k < p.particles.size(); ++k) {
      const auto w = walls(p, p.particles[k]);
      for (int i = 0; i < 4; ++i)
        if (w[i].gap < contact + 2 * h * speed(k)) {
          c.walls.emplace_back(k, i);
          c.wall_allow.push_back(allow(w[i].gap));
        }
    }
  return c;
}

Contacts step_contacts(const bem::Problem& p, double gap_min, double contact, double h,
                       std::span<const Vec2> v_raw) {
  std::vector<Vec2> drift(v_raw.begin(), v_raw.end());
  project_velocities(p, find_contacts(p, gap_min, contact, 0, {}), drift);
  return find_contacts(p, gap_min, contact, h, drift);
}

void project_velocities(const bem::Problem& p, const Contacts& c, std::span<Vec2> v,
                        ProjectionTally* tally) {
  if (c.pairs.empty() && c.walls.empty()) return;
  std::vector<ContactRow> rows;
  rows.reserve(c.pairs.size() + c.walls.size());
  for (std::size_t i = 0; i < c.pairs.size(); ++i) {
    const auto [k, l] = c.pairs[i];
    const complex d = centre(p.particles[l]) - centre(p.particles[k]);
    const complex n = d / std::abs(d);
    rows.push_back({.k = k, .l = l, .n = {n.real(), n.imag()}, .a = c.pair_allow[i]});
  }
  for (std::size_t i = 0; i < c.walls.size(); ++i) {
    const auto [k, side] = c.walls[i];
    const complex n = walls(p, p.particles[k])[side].n;
    rows.push_back({.k = k, .n = {n.real(), n.imag()}, .a = c.wall_allow[i]});
  }
  ProjectionStats stats;
  project_on_contacts(rows, v, 0, &stats);
  if (tally) tally->add(stats);
}

double project_positions(bem::Problem& p, double gap_min, ProjectionTally* tally) {
  const std::size_t M = p.particles.size();
  // The target sits a little above gap_min, so that the new positions' round-off
  // (1e-14 at x ~ 100 R) cannot leave a gap below it.
  const double target = gap_min * (1 + 1e-10) + 1e-13, slack = 1e-11 * gap_min;
  std::vector<Vec2> total(M, {0, 0});
  for (int round = 0; round < 10; ++round) {
    double overlap = 0;
    for (const auto& c : bem::close_pairs(p, gap_min)) overlap = std::max(overlap, gap_min - c.gap);
    for_each_wall_contact(p, gap_min, [&](std::size_t, const Wall& w) {
      overlap = std::max(overlap, gap_min - w.gap);
    });
    if (overlap == 0) break;
    // The displacement u is the nearest one (contact_projection.hpp) that brings every
    // linearised gap to the target; the true gap |d + u_l - u_k| - 2 is never below its
    // linearisation, so the rows hold after the move. Pairs a little further apart join
    // as rows, since the pushes can close them; those the pushes carry further still
    // are caught by the next round.
    const double reach = target + 4 * overlap;
    std::vector<ContactRow> rows;
    for (const auto& c : bem::close_pairs(p, reach)) {
      const complex d = centre(p.particles[c.l]) - centre(p.particles[c.k]);
      const complex n = d / std::abs(d);
      rows.push_back({.k = c.k, .l = c.l, .n = {n.real(), n.imag()}, .a = c.gap - target});
    }
    for (std::size_t k = 0; k < M && p.domain == bem::Domain::box; ++k) {
      const auto w = walls(p, p.particles[k]);
      for (int i = 0; i < 4; ++i)
        if (w[i].gap < reach)
          rows.push_back({.k = k, .n = {w[i].n.real(), w[i].n.imag()}, .a = w[i].gap - target});
    }
    std::vector<Vec2> u(M, {0, 0});
    ProjectionStats stats;
    project_on_contacts(rows, u, slack, &stats);
    if (tally) tally->add(stats);
    for (std::size_t k = 0; k < M; ++k) {
      p.particles[k].x += u[k][0], p.particles[k].y += u[k][1];
      total[k][0] += u[k][0], total[k][1] += u[k][1];
    }
  }
  double moved = 0;
  for (const auto& t : total) moved = std::max(moved, std::hypot(t[0], t[1]));
  return moved;
}

ChainStatistics chain_statistics(const bem::Problem& p, double bond) {
  const std::size_t M = p.particles.size();
  ChainStatistics s;
  bem::DisjointSets sets(M);
  const auto pairs = bem::close_pairs(p, bond);
  double cos2 = 0;
  for (const auto& c : pairs) {
    sets.join(c.k, c.l);
    const complex d = centre(p.particles[c.l]) - centre(p.particles[c.k]);
    cos2 += std::norm(d.imag()) / std::norm(d);
  }
  s.bond_orientation = pairs.empty() ? 0 : cos2 / pairs.size();
  s.id.assign(M, -1);
  std::vector<int> size;
  for (std::size_t k = 0; k < M; ++k) {
    const std::size_t r = sets.find(k);
    if (s.id[r] < 0) s.id[r] = int(size.size()), size.push_back(0);
    s.id[k] = s.id[r];
    ++size[s.id[k]];
  }
  s.clusters = int(size.size());
  s.mean_size = M ? double(M) / size.size() : 0;
  s.largest = size.empty() ? 0 : *std::max_element(size.begin(), size.end());
  return s;
}

}  // namespace mrf::dynamics
