#include <oneapi/tbb/parallel_for.h>

#include <Eigen/OrderingMethods>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <mrfluid/bem/disjoint_sets.hpp>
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

// The programme by a primal-dual interior point method (Mehrotra's predictor-corrector,
// Nocedal & Wright, Numerical Optimization, 2nd ed., section 16.6) with slacks s = J u + a
// >= 0 and multipliers lambda >= 0, u = u0 + J^T lambda at the optimum. Each Newton step
// solves (I + J^T D J) du = r, D = lambda / s: positive definite however degenerate the
// rows are, where the active set's J_A J_A^T is singular on a jammed cluster (more
// contacts than freedoms) and its multipliers are not unique. Only particles some row
// touches are unknowns. False if it did not converge; u then holds no answer.
bool interior_point(std::span<const ContactRow> rows, std::span<const Vec2> u0, std::span<Vec2> u,
                    double tol, int& newton_steps) {
  const std::size_t m = rows.size();
  // Unknowns: the touched particles, 2 each, numbered in the fill-reducing order of the
  // particles' contact graph, so that the factorisation needs no permutation of its own.
  std::vector<int> var(u0.size(), -1);
  std::vector<std::size_t> particle;
  for (const auto& r : rows)
    for (const std::size_t k : {r.k, r.l})
      if (k != ContactRow::wall && var[k] < 0) var[k] = int(particle.size()), particle.push_back(k);
  {
    const int np = int(particle.size());
    std::vector<Eigen::Triplet<double>> edges;
    edges.reserve(std::size_t(np) + 2 * m);
    for (int j = 0; j < np; ++j) edges.emplace_back(j, j, 1.0);
    for (const auto& r : rows)
      if (r.l != ContactRow::wall)
        edges.emplace_back(var[r.k], var[r.l], 1.0), edges.emplace_back(var[r.l], var[r.k], 1.0);
    Eigen::SparseMatrix<double> graph(np, np);
    graph.setFromTriplets(edges.begin(), edges.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;
    Eigen::AMDOrdering<int>()(graph, order);  // order.indices()[new] = old
    std::vector<std::size_t> by_order(particle.size());
    for (int j = 0; j < np; ++j)
      by_order[std::size_t(j)] = particle[std::size_t(order.indices()[j])];
    particle = std::move(by_order);
    for (int j = 0; j < np; ++j) var[particle[std::size_t(j)]] = j;
  }
  std::vector<std::array<int, 2>> at(m);  // the row's unknowns (k, l; -1 for a wall)
  for (std::size_t i = 0; i < m; ++i)
    at[i] = {var[rows[i].k], rows[i].l == ContactRow::wall ? -1 : var[rows[i].l]};
  const int n = 2 * int(particle.size());
  Eigen::VectorXd x0(n), x(n);
  for (std::size_t j = 0; j < particle.size(); ++j)
    x0[int(2 * j)] = u0[particle[j]][0], x0[int(2 * j + 1)] = u0[particle[j]][1];
  auto J = [&](const Eigen::VectorXd& v, std::size_t i) {  // J_i v
    const auto [k, l] = at[i];
    const auto& nn = rows[i].n;
    double d = -(nn[0] * v[2 * k] + nn[1] * v[2 * k + 1]);
    if (l >= 0) d += nn[0] * v[2 * l] + nn[1] * v[2 * l + 1];
    return d;
  };
  auto add_JT = [&](Eigen::VectorXd& v, std::size_t i, double y) {  // v += J_i^T y
    const auto [k, l] = at[i];
    const auto& nn = rows[i].n;
    v[2 * k] -= y * nn[0], v[2 * k + 1] -= y * nn[1];
    if (l >= 0) v[2 * l] += y * nn[0], v[2 * l + 1] += y * nn[1];
  };
  // H = I + sum_i D_i J_i^T J_i, its upper triangle. The pattern is fixed: built and
  // analysed once, then each Newton step writes its values into the same slots (building
  // it from triplets every step was a fifth of the method's time on the seed's 30 % case).
  // Row i adds D_i n_a n_b at (2k + a, 2k + b) and (2l + a, 2l + b), and -D_i n_a n_b at
  // (2k + a, 2l + b); slots[i] holds where, in the order of `entries` below.
  Eigen::SparseMatrix<double> H(n, n);
  std::vector<std::array<int, 10>> slots(m);
  std::vector<int> diagonal(static_cast<std::size_t>(n));
  struct Entry {
    int a, b;     // components of n
    bool k_side;  // the (k, k) block, else (l, l)
    bool cross;   // the (k, l) block
  };
  static constexpr std::array<Entry, 10> entries{{{0, 0, true, false},
                                                  {0, 1, true, false},
                                                  {1, 1, true, false},
                                                  {0, 0, false, false},
                                                  {0, 1, false, false},
                                                  {1, 1, false, false},
                                                  {0, 0, false, true},
                                                  {0, 1, false, true},
                                                  {1, 0, false, true},
                                                  {1, 1, false, true}}};
  auto position = [&](std::size_t i, const Entry& e) -> std::array<int, 2> {
    const auto [k, l] = at[i];
    const int r = e.cross ? 2 * k + e.a : 2 * (e.k_side ? k : l) + e.a;
    const int c = e.cross ? 2 * l + e.b : 2 * (e.k_side ? k : l) + e.b;
    return {std::min(r, c), std::max(r, c)};
  };
  auto used = [&](std::size_t i, const Entry& e) { return e.k_side || at[i][1] >= 0; };
  {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(std::size_t(n) + 10 * m);
    for (int j = 0; j < n; ++j) t.emplace_back(j, j, 0.0);
    for (std::size_t i = 0; i < m; ++i)
      for (const Entry& e : entries)
        if (used(i, e)) t.emplace_back(position(i, e)[0], position(i, e)[1], 0.0);
    H.setFromTriplets(t.begin(), t.end());
    H.makeCompressed();
    auto slot_of = [&](int r, int c) {  // column-major: rows r of column c, sorted
      const int* begin = H.innerIndexPtr() + H.outerIndexPtr()[c];
      const int* end = H.innerIndexPtr() + H.outerIndexPtr()[c + 1];
      return int(std::lower_bound(begin, end, r) - H.innerIndexPtr());
    };
    for (int j = 0; j < n; ++j) diagonal[std::size_t(j)] = slot_of(j, j);
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t q = 0; q < entries.size(); ++q)
        slots[i][q] = used(i, entries[q])
                          ? slot_of(position(i, entries[q])[0], position(i, entries[q])[1])
                          : -1;
  }
  auto assemble = [&](const std::vector<double>& D) {
    double* value = H.valuePtr();
    std::fill(value, value + H.nonZeros(), 0.0);
    for (const int d : diagonal) value[d] = 1.0;
    for (std::size_t i = 0; i < m; ++i) {
      const auto& nn = rows[i].n;
      for (std::size_t q = 0; q < entries.size(); ++q) {
        if (slots[i][q] < 0) continue;
        const Entry& e = entries[q];
        const double w = D[i] * nn[std::size_t(e.a)] * nn[std::size_t(e.b)];
        value[slots[i][q]] += e.cross ? -w : w;
      }
    }
  };

  double scale = 0;
  for (int j = 0; j < n; ++j) scale = std::max(scale, std::abs(x0[j]));
  for (const auto& r : rows) scale = std::max(scale, std::abs(r.a));
  if (!(scale > 0)) scale = 1;
  // Start from u0, every slack and multiplier well inside.
  x = x0;
  std::vector<double> s(m), lam(m), D(m), rp(m), w(m), ds(m), dl(m), ds_aff(m), dl_aff(m);
  for (std::size_t i = 0; i < m; ++i)
    s[i] = std::max(J(x, i) + rows[i].a, 0.0) + scale, lam[i] = scale;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>>
      ldlt;
  Eigen::VectorXd rd(n), rhs(n), r1(n), dx(n), dx_aff(n);
  for (int it = 0; it < 100; ++it) {
    // Residuals: r_d = u - u0 - J^T lambda, r_p = J u + a - s; the duality measure mu.
    rd = x - x0;
    double mu = 0, rp_max = 0;
    for (std::size_t i = 0; i < m; ++i) {
      add_JT(rd, i, -lam[i]);
      rp[i] = J(x, i) + rows[i].a - s[i];
      rp_max = std::max(rp_max, std::abs(rp[i]));
      mu += s[i] * lam[i];
    }
    mu /= double(m);
    // Done when the rows hold (J u + a = s + r_p >= -|r_p|) and the duality measure is
    // 1e-12 of the scale squared: the objective is then within m mu of its least, 1e-11
    // to 5e-11 of itself on the seed's 30 % case. A hundredfold further, the D of rows at
    // their bound pass 1e14 and the factorisation fails.
    if (rp_max <= 0.1 * tol && rd.lpNorm<Eigen::Infinity>() <= 1e-9 * scale &&
        mu <= 1e-12 * scale * scale)
      break;
    if (it == 99) return false;
    ++newton_steps;
    for (std::size_t i = 0; i < m; ++i) D[i] = lam[i] / s[i];
    assemble(D);
    if (it == 0) ldlt.analyzePattern(H);
    ldlt.factorize(H);
    if (ldlt.info() != Eigen::Success) return false;
    // One Newton step for a complementarity target w (s_i lambda_i -> s_i lambda_i + w_i):
    // (I + J^T D J) du = -r_d + J^T (w / s - D r_p), then dlambda and ds.
    auto newton = [&](const std::vector<double>& target, Eigen::VectorXd& du,
                      std::vector<double>& dlam, std::vector<double>& dsl) {
      rhs = -rd;
      for (std::size_t i = 0; i < m; ++i) add_JT(rhs, i, target[i] / s[i] - D[i] * rp[i]);
      du = ldlt.solve(rhs);
      for (std::size_t i = 0; i < m; ++i) dlam[i] = D[i] * (-rp[i] - J(du, i)) + target[i] / s[i];
      // H's entries reach 1e12 on rows at their bound, where the identity's 1 keeps only
      // a few digits: so the first equation, du - J^T dlambda = -r_d, is refined against
      // its own residual, formed without H (each pass gains the digits the factorisation
      // has; without it r_d grew back from 1e-12 to 1e-8 of the scale as mu fell), until
      // that residual is 1e-12 of the scale, a thousandth of what the stopping test asks
      // of r_d (down to 1e-15, most steps took all three passes for nothing).
      for (int refine = 0; refine < 3; ++refine) {
        r1 = du + rd;
        for (std::size_t i = 0; i < m; ++i) add_JT(r1, i, -dlam[i]);
        if (r1.lpNorm<Eigen::Infinity>() <= 1e-12 * scale) break;
        const Eigen::VectorXd c = ldlt.solve(-r1);
        du += c;
        for (std::size_t i = 0; i < m; ++i) dlam[i] -= D[i] * J(c, i);
      }
      for (std::size_t i = 0; i < m; ++i) dsl[i] = (target[i] - s[i] * dlam[i]) / lam[i];
    };
    auto longest = [&](const std::vector<double>& dsl, const std::vector<double>& dlam) {
      double alpha = 1;
      for (std::size_t i = 0; i < m; ++i) {
        if (dsl[i] < 0) alpha = std::min(alpha, -s[i] / dsl[i]);
        if (dlam[i] < 0) alpha = std::min(alpha, -lam[i] / dlam[i]);
      }
      return alpha;
    };
    // Predictor: the affine step (target -s lambda); its progress sets the centring.
    for (std::size_t i = 0; i < m; ++i) w[i] = -s[i] * lam[i];
    newton(w, dx_aff, dl_aff, ds_aff);
    const double a_aff = longest(ds_aff, dl_aff);
    double mu_aff = 0;
    for (std::size_t i = 0; i < m; ++i)
      mu_aff += (s[i] + a_aff * ds_aff[i]) * (lam[i] + a_aff * dl_aff[i]);
    mu_aff /= double(m);
    const double sigma = std::pow(mu_aff / mu, 3);
    // Corrector: centred, with the affine step's second-order term.
    for (std::size_t i = 0; i < m; ++i) w[i] = sigma * mu - s[i] * lam[i] - ds_aff[i] * dl_aff[i];
    newton(w, dx, dl, ds);
    const double alpha = std::min(1.0, 0.995 * longest(ds, dl));
    x += alpha * dx;
    for (std::size_t i = 0; i < m; ++i) s[i] += alpha * ds[i], lam[i] += alpha * dl[i];
  }
  for (std::size_t j = 0; j < particle.size(); ++j)
    u[particle[j]] = {x[int(2 * j)], x[int(2 * j + 1)]};
  return true;
}

// One connected programme (its rows share no particle with any other's): u0 is u on
// entry, for all particles; only the rows' particles change.
void project_component(std::span<const ContactRow> rows, std::span<const Vec2> u0,
                       std::span<Vec2> u, double tol, ProjectionStats& st) {
  const std::size_t m = rows.size();
  std::vector<std::size_t> touched;
  for (const auto& r : rows)
    for (const std::size_t k : {r.k, r.l})
      if (k != ContactRow::wall) touched.push_back(k);
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());

  // Projected Gauss-Seidel on the multipliers: each row in turn gets the multiplier that
  // makes it hold given the others, never negative (a contact pushes, it does not pull).
  std::vector<double> lambda(m, 0.0);
  auto sweep = [&] {
    ++st.sweeps;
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
    if (swept_to_tolerance()) return;
  // Where the interior point fails, the sweeps go on from here: their multipliers are
  // never negative and each sweep brings them nearer the optimum.
  const std::vector<double> lambda_swept = lambda;
  std::vector<Vec2> u_swept(touched.size());
  for (std::size_t j = 0; j < touched.size(); ++j) u_swept[j] = u[touched[j]];
  // With no row's allowance negative, u = 0 is feasible: the nearest u is no further
  // from u0 than u0 is from 0 (a check on what round-off may have done).
  bool zero_feasible = true;
  for (const auto& r : rows) zero_feasible = zero_feasible && r.a >= 0;
  double bound = 0;
  for (const std::size_t k : touched) bound += u0[k][0] * u0[k][0] + u0[k][1] * u0[k][1];
  if (interior_point(rows, u0, u, tol, st.newton_steps)) {
    const double worst = worst_violation(rows, u);
    double distance = 0;
    for (const std::size_t k : touched)
      distance += std::pow(u[k][0] - u0[k][0], 2) + std::pow(u[k][1] - u0[k][1], 2);
    if (worst <= tol && (!zero_feasible || distance <= bound * (1 + 1e-12))) {
      st.interior_point = true;
      return;
    }
  }
  // Round-off kept the interior point from the tolerance: sweep on from the sweeps' own
  // multipliers, as long as it takes.
  st.fallback = true;
  for (std::size_t j = 0; j < touched.size(); ++j) u[touched[j]] = u_swept[j];
  lambda = lambda_swept;
  for (int s = 0; s < 100000; ++s)
    if (swept_to_tolerance()) break;
}

}  // namespace

double project_on_contacts(std::span<const ContactRow> rows, std::span<Vec2> u, double tolerance,
                           ProjectionStats* stats) {
  ProjectionStats local;
  ProjectionStats& st = stats ? *stats : local;
  st = {};
  const std::size_t m = rows.size();
  if (m == 0) return -std::numeric_limits<double>::infinity();
  const std::vector<Vec2> u0(u.begin(), u.end());
  double scale = 0;
  for (const auto& x : u0) scale = std::max({scale, std::abs(x[0]), std::abs(x[1])});
  for (const auto& r : rows) scale = std::max(scale, std::abs(r.a));
  const double tol = tolerance > 0 ? tolerance : 1e-12 * scale;

  // The programme splits into the contact graph's connected components, which share no
  // particle: each is solved on its own, and side by side. Most are a few particles that
  // the sweeps settle at once; only the few jammed clusters need the interior point, on
  // their own rows (until 2026-12-24 one slow cluster sent every row of the projection
  // through it, 94 % of the projections in the seed's 30 % case).
  bem::DisjointSets sets(u.size());
  for (const auto& r : rows)
    if (r.l != ContactRow::wall) sets.join(r.k, r.l);
  // Components numbered in the order of their first row, their rows in the given order:
  // the same programmes whatever the threads.
  std::vector<std::size_t> component(u.size(), m);
  std::vector<std::size_t> count;
  for (const auto& r : rows) {
    const std::size_t c = sets.find(r.k);
    if (component[c] == m) component[c] = count.size(), count.push_back(0);
    ++count[component[c]];
  }
  if (count.size() == 1) {
    project_component(rows, u0, u, tol, st);
    return worst_violation(rows, u);
  }
  std::vector<std::size_t> offset(count.size() + 1, 0);
  for (std::size_t c = 0; c < count.size(); ++c) offset[c + 1] = offset[c] + count[c];
  std::vector<ContactRow> grouped(m);
  std::vector<std::size_t> fill(offset.begin(), offset.end() - 1);
  for (const auto& r : rows) grouped[fill[component[sets.find(r.k)]]++] = r;
  std::vector<ProjectionStats> each(count.size());
  // The largest first, so that the jammed cluster does not start last.
  std::vector<std::size_t> by_size(count.size());
  for (std::size_t c = 0; c < by_size.size(); ++c) by_size[c] = c;
  std::stable_sort(by_size.begin(), by_size.end(),
                   [&](std::size_t x, std::size_t y) { return count[x] > count[y]; });
  tbb::parallel_for(std::size_t{0}, by_size.size(), [&](std::size_t i) {
    const std::size_t c = by_size[i];
    project_component({grouped.data() + offset[c], count[c]}, u0, u, tol, each[c]);
  });
  for (const auto& e : each) {
    st.sweeps += e.sweeps, st.newton_steps += e.newton_steps;
    st.interior_point = st.interior_point || e.interior_point;
    st.fallback = st.fallback || e.fallback;
  }
  return worst_violation(rows, u);
}

}  // namespace mrf::dynamics
