#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <mrfluid/dynamics/contact_projection.hpp>
#include <vector>

namespace mrf::dynamics {
namespace {

using bem::Vec2;

// n . (u_l - u_k) + a: the row's slack, negative where it is violated.
double slack(const ContactRow& r, std::span<const Vec2> u) {
  double dx = -u[r.k][0], dy = -u[r.k][1];
  if (r.l != ContactRow::wall) dx += u[r.l][0], dy += u[r.l][1];
  return r.n[0] * dx + r.n[1] * dy + r.a;
}

// u += J_i^T dl: the row's multiplier pushes k back and l forward along n.
void push(const ContactRow& r, double dl, std::span<Vec2> u) {
  u[r.k][0] -= dl * r.n[0], u[r.k][1] -= dl * r.n[1];
  if (r.l != ContactRow::wall) u[r.l][0] += dl * r.n[0], u[r.l][1] += dl * r.n[1];
}

double row_norm2(const ContactRow& r) {
  return r.l == ContactRow::wall ? 1.0 : 2.0;
}

double worst_violation(std::span<const ContactRow> rows, std::span<const Vec2> u) {
  double worst = -std::numeric_limits<double>::infinity();
  for (const auto& r : rows) worst = std::max(worst, -slack(r, u));
  return worst;
}

}  // namespace

double project_on_contacts(std::span<const ContactRow> rows, std::span<Vec2> u, double tolerance) {
  const std::size_t m = rows.size(), N = u.size();
  if (m == 0) return -std::numeric_limits<double>::infinity();
  const std::vector<Vec2> u0(u.begin(), u.end());
  double scale = 0;
  for (const auto& x : u0) scale = std::max({scale, std::abs(x[0]), std::abs(x[1])});
  for (const auto& r : rows) scale = std::max(scale, std::abs(r.a));
  const double tol = tolerance > 0 ? tolerance : 1e-12 * scale;

  // Projected Gauss-Seidel on the multipliers: each row in turn gets the multiplier that
  // makes it hold given the others, never negative (a contact pushes, it does not pull).
  std::vector<double> lambda(m, 0.0);
  auto sweep = [&] {
    double worst = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const double s = slack(rows[i], u);
      worst = std::max(worst, -s);
      const double next = std::max(0.0, lambda[i] - s / row_norm2(rows[i]));
      if (next != lambda[i]) push(rows[i], next - lambda[i], u), lambda[i] = next;
    }
    return worst;
  };
  // A sweep measures each row before its own update, which later rows can undo: done
  // when the rows also hold after it.
  auto swept_to_tolerance = [&] { return sweep() <= tol && worst_violation(rows, u) <= tol; };
  for (int s = 0; s < 50; ++s)
    if (swept_to_tolerance()) return worst_violation(rows, u);
  // Where the Newton steps below fail, the sweeps go on from here: their multipliers are
  // never negative and each sweep brings them nearer the optimum.
  const std::vector<double> lambda_swept = lambda;
  const std::vector<Vec2> u_swept(u.begin(), u.end());
  // With no row's allowance negative, u = 0 is feasible: the nearest u is no further
  // from u0 than u0 is from 0.
  bool zero_feasible = true;
  for (const auto& r : rows) zero_feasible = zero_feasible && r.a >= 0;
  double bound = 0;
  for (const auto& x : u0) bound += x[0] * x[0] + x[1] * x[1];

  // Primal-dual active set (Hintermueller, Ito & Kunisch 2002) from the sweeps'
  // multipliers: the active rows hold with equality, the others carry no multiplier. On
  // the degenerate programmes of jammed clusters the sets can cycle once feasible, so
  // the first feasible iterate ends it, unless it is implausibly far (below).
  std::vector<int> active(m, 0), next_active(m, 0);
  std::vector<std::vector<std::pair<std::size_t, Vec2>>> at(N);  // active rows per particle
  for (int it = 0; it < 30; ++it) {
    for (std::size_t i = 0; i < m; ++i)
      next_active[i] = lambda[i] - slack(rows[i], u) / row_norm2(rows[i]) > 0;
    if (it > 0 && next_active == active) break;
    active = next_active;
    std::vector<std::size_t> index(m, m), rows_of;
    for (std::size_t i = 0; i < m; ++i)
      if (active[i]) index[i] = rows_of.size(), rows_of.push_back(i);
    const int na = int(rows_of.size());
    for (auto& a : at) a.clear();
    for (int a = 0; a < na; ++a) {
      const ContactRow& r = rows[rows_of[std::size_t(a)]];
      at[r.k].push_back({std::size_t(a), {-r.n[0], -r.n[1]}});
      if (r.l != ContactRow::wall) at[r.l].push_back({std::size_t(a), r.n});
    }
    // G_AA = J_A J_A^T couples rows that share a particle. A jammed cluster has more
    // contacts than degrees of freedom, so G_AA is singular: a ridge eps makes it
    // factorable, and refinement against G_AA itself takes the ridge's error out
    // (proximal-point steps; the error in G's range shrinks by eps / (sigma + eps) each).
    constexpr double eps = 1e-9;
    std::vector<Eigen::Triplet<double>> g;
    for (const auto& rs : at)
      for (const auto& [a, ja] : rs)
        for (const auto& [b, jb] : rs)
          g.emplace_back(int(a), int(b), ja[0] * jb[0] + ja[1] * jb[1]);
    Eigen::SparseMatrix<double> G(na, na), ridge(na, na);
    G.setFromTriplets(g.begin(), g.end());
    ridge.setIdentity();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(G + eps * ridge);
    if (ldlt.info() != Eigen::Success) break;
    Eigen::VectorXd rhs(na);
    for (int a = 0; a < na; ++a) rhs[a] = -slack(rows[rows_of[std::size_t(a)]], u0);
    Eigen::VectorXd la = ldlt.solve(rhs);
    for (int refine = 0; refine < 4; ++refine) la += ldlt.solve(rhs - G * la);
    std::copy(u0.begin(), u0.end(), u.begin());
    for (std::size_t i = 0; i < m; ++i) {
      lambda[i] = index[i] < m ? la[int(index[i])] : 0.0;
      if (lambda[i] != 0) push(rows[i], lambda[i], u);
    }
    const double worst = worst_violation(rows, u);
    if (worst > tol) continue;
    // Feasible. On a degenerate set the multipliers are not unique and may pull a little
    // at the nearest u; but on a set of more rows than the cluster has freedoms, with
    // allowances that disagree, the ridge makes multipliers of 1e10 either sign, whose
    // pushes can send a particle off at 1e8 while every row holds (the seed's 10 % case
    // at 22.9 tau: 1105 speculative rows, f0 of 6.7e7 R / tau). Such a u is further from
    // u0 than a feasible u = 0 would be.
    double distance = 0;
    for (std::size_t k = 0; k < N; ++k)
      distance += std::pow(u[k][0] - u0[k][0], 2) + std::pow(u[k][1] - u0[k][1], 2);
    if (!zero_feasible || distance <= bound * (1 + 1e-12)) return worst;
  }
  // No Newton step ended it: sweep on from the sweeps' own multipliers (those of the
  // Newton steps can be far off), as long as it takes.
  std::copy(u_swept.begin(), u_swept.end(), u.begin());
  lambda = lambda_swept;
  for (int s = 0; s < 100000; ++s)
    if (swept_to_tolerance()) break;
  return worst_violation(rows, u);
}

}  // namespace mrf::dynamics
