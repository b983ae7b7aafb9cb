// The hard-sphere projections (SPEC §4.3, contact_projection.hpp): the nearest velocities
// or displacements that violate no contact, checked by the optimality conditions of the
// quadratic programme, on the jammed clusters where Gauss-Seidel alone stalls.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <mrfluid/dynamics/contact_projection.hpp>
#include <mrfluid/dynamics/forces.hpp>
#include <random>

using namespace mrf;
using dynamics::ContactRow;
using dynamics::Vec2;

namespace {

double slack(const ContactRow& r, const std::vector<Vec2>& u) {
  double dx = -u[r.k][0], dy = -u[r.k][1];
  if (r.l != ContactRow::wall) dx += u[r.l][0], dy += u[r.l][1];
  return r.n[0] * dx + r.n[1] * dy + r.a;
}

// A triangular packing of `rows_y` rows of `per_row` particles, surfaces `gap` apart and
// the lowest row `gap` above the wall y = 0: more contacts than degrees of freedom.
bem::Problem packing(int rows_y, int per_row, double gap) {
  bem::Problem p{
      .domain = bem::Domain::box, .Lx = 4.0 * per_row + 10, .Ly = 4.0 * rows_y + 10, .H0 = 1};
  const double d = 2 + gap;
  for (int j = 0; j < rows_y; ++j)
    for (int i = 0; i < per_row; ++i)
      p.particles.push_back({.x = 5 + d * i + (j % 2) * d / 2,
                             .y = 1 + gap + j * d * std::sqrt(3.0) / 2,
                             .radius = 1,
                             .mu_r = 2000});
  return p;
}

// Every row holds, and particles no row touches are left as they were.
void check_feasible(const std::vector<ContactRow>& rows, const std::vector<Vec2>& u0,
                    const std::vector<Vec2>& u, double tol) {
  for (const auto& r : rows) CHECK(slack(r, u) >= -tol);
  std::vector<int> touched(u.size(), 0);
  for (const auto& r : rows) {
    touched[r.k] = 1;
    if (r.l != ContactRow::wall) touched[r.l] = 1;
  }
  for (std::size_t k = 0; k < u.size(); ++k)
    if (!touched[k]) CHECK((u[k][0] == u0[k][0] && u[k][1] == u0[k][1]));
}

// A step's speculative rows on a packing at gap_min 0.04 R: every pair within `reach`,
// those not touching allowed to approach at (gap - gap_min) / h; the bottom wall's too.
std::vector<ContactRow> speculative_rows(const bem::Problem& p, double reach, double h) {
  const double gap_min = 0.04;
  std::vector<ContactRow> rows;
  for (const auto& c : bem::close_pairs(p, reach)) {
    const double dx = p.particles[c.l].x - p.particles[c.k].x;
    const double dy = p.particles[c.l].y - p.particles[c.k].y;
    const double d = std::hypot(dx, dy);
    rows.push_back({.k = c.k,
                    .l = c.l,
                    .n = {dx / d, dy / d},
                    .a = c.gap < 0.045 ? 0.0 : (c.gap - gap_min) / h});
  }
  for (std::size_t k = 0; k < p.particles.size(); ++k)
    if (p.particles[k].y - 1 < 0.05) rows.push_back({.k = k, .n = {0, -1}, .a = 0});
  return rows;
}

}  // namespace

TEST_CASE("one approaching pair: each particle loses half the approach") {
  std::vector<ContactRow> rows{{.k = 0, .l = 1, .n = {1, 0}, .a = 0}};
  std::vector<Vec2> u{{1.0, 0.5}, {-1.0, 0.25}};
  dynamics::project_on_contacts(rows, u);
  CHECK(u[0][0] == doctest::Approx(0.0));
  CHECK(u[1][0] == doctest::Approx(0.0));
  CHECK(u[0][1] == 0.5);  // sliding is free
  CHECK(u[1][1] == 0.25);
  // A separating pair is left alone; an allowed approach speed is granted exactly.
  std::vector<Vec2> w{{-1.0, 0}, {1.0, 0}};
  CHECK(dynamics::project_on_contacts(rows, w) <= 0);
  CHECK(w[0][0] == -1.0);
  rows[0].a = 0.5;
  std::vector<Vec2> v{{1.0, 0}, {-1.0, 0}};
  dynamics::project_on_contacts(rows, v);
  CHECK(v[1][0] - v[0][0] == doctest::Approx(-0.5));
}

TEST_CASE("a jammed packing pressed onto a wall stops exactly, and only where it must") {
  // 7 x 12 particles in contact with each other and the bottom wall, pushed down and
  // sideways at random: every contact is active or nearly so, and the rows are redundant
  // (about 3 contacts per particle, 2 degrees of freedom).
  const auto p = packing(7, 12, 0.04);
  const auto contacts = dynamics::find_contacts(p, 0.04, 0.041, 0, {});
  REQUIRE(contacts.pairs.size() > 2 * p.particles.size());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> side(-0.3, 0.3);
  std::vector<Vec2> v0(p.particles.size());
  for (auto& v : v0) v = {side(rng), -1.0 + side(rng)};
  auto v = v0;
  dynamics::project_velocities(p, contacts, v);
  // Rows as project_velocities builds them, to check the result against.
  std::vector<ContactRow> rows;
  for (const auto& [k, l] : contacts.pairs) {
    const double dx = p.particles[l].x - p.particles[k].x, dy = p.particles[l].y - p.particles[k].y;
    const double d = std::hypot(dx, dy);
    rows.push_back({.k = k, .l = l, .n = {dx / d, dy / d}, .a = 0});
  }
  for (const auto& [k, side_index] : contacts.walls) {
    REQUIRE(side_index == 2);  // the bottom wall only
    rows.push_back({.k = k, .n = {0, -1}, .a = 0});
  }
  check_feasible(rows, v0, v, 1e-12);
  // Pressed flat onto the wall, the packing cannot move down, and it cannot move at all
  // but sideways: the bottom row's vertical speeds are zero to round-off.
  for (std::size_t k = 0; k < 12; ++k) CHECK(std::abs(v[k][1]) < 1e-12);
  // The projection is the nearest feasible velocity: moving along the wall as a rigid
  // body (u = v + (c, 0)) is feasible, so no such shift brings v closer to v0.
  double mean_dx = 0;
  for (std::size_t k = 0; k < v.size(); ++k) mean_dx += v0[k][0] - v[k][0];
  mean_dx /= double(v.size());
  CHECK(std::abs(mean_dx) < 1e-10);
}

TEST_CASE("a long chain pushed into a wall: positions put back at gap_min") {
  // 40 particles on a vertical line overlapping each other and the wall by 0.01 R: a
  // Gauss-Seidel push travels one contact per sweep and halves on the way.
  bem::Problem p{.domain = bem::Domain::box, .Lx = 20, .Ly = 200, .H0 = 1};
  const double gap_min = 0.04;
  for (int i = 0; i < 40; ++i)
    p.particles.push_back({.x = 10, .y = 1 + 0.03 + i * 2.03, .radius = 1, .mu_r = 2000});
  const double moved = dynamics::project_positions(p, gap_min);
  CHECK(dynamics::min_gap(p) >= gap_min * (1 - 1e-12));
  CHECK(dynamics::min_gap(p) <= gap_min * (1 + 1e-9));
  // The nearest admissible chain stands on the wall at gap_min, every gap gap_min: the
  // top particle moved by the sum of the overlaps, 40 x 0.01 R.
  CHECK(moved == doctest::Approx(40 * 0.01).epsilon(1e-6));
  for (int i = 0; i < 40; ++i)
    CHECK(p.particles[std::size_t(i)].y == doctest::Approx(1 + 0.04 + i * 2.04));
}

TEST_CASE("a step's speculative contacts follow the motion the touching contacts allow") {
  // A jammed packing whose raw velocities pull every particle hard towards its centre
  // (the contact pulls of a chained cluster, tens of R per tau), and one free particle
  // falling onto it from 1 R above. Only the free particle is going anywhere.
  auto p = packing(7, 12, 0.04);
  double cx = 0, cy = 0;
  for (const auto& q : p.particles) cx += q.x, cy += q.y;
  cx /= double(p.particles.size()), cy /= double(p.particles.size());
  std::vector<Vec2> v_raw;
  for (const auto& q : p.particles) {
    const double d = std::max(1e-9, std::hypot(cx - q.x, cy - q.y));
    v_raw.push_back({50 * (cx - q.x) / d, 50 * (cy - q.y) / d});
  }
  const auto& top = p.particles[6 * 12 + 5];
  p.Ly += 4;
  p.particles.push_back({.x = top.x, .y = top.y + 3, .radius = 1, .mu_r = 2000});
  v_raw.push_back({0, -30});
  const std::size_t falling = p.particles.size() - 1, below = 6 * 12 + 5;
  const double gap_min = 0.04, contact = 0.041, h = 0.05;

  const auto touching = dynamics::find_contacts(p, gap_min, contact, 0, {});
  const auto raw = dynamics::find_contacts(p, gap_min, contact, h, v_raw);
  const auto step = dynamics::step_contacts(p, gap_min, contact, h, v_raw);
  const std::size_t n_touching = touching.pairs.size() + touching.walls.size();
  const std::size_t n_raw = raw.pairs.size() + raw.walls.size();
  const std::size_t n_step = step.pairs.size() + step.walls.size();
  MESSAGE("contact rows: touching " << n_touching << ", speculative from raw speeds " << n_raw
                                    << ", from the projected ones " << n_step);
  // Judged from the raw speeds, pairs up to 2 h (50 + 50) = 10 R apart become rows.
  CHECK(n_raw > 4 * n_step);
  // From the projected speeds: the touching contacts, and beyond them only rows of the
  // falling particle, which 2 h 30 = 3 R can bring to the top row.
  CHECK(step.walls.size() == touching.walls.size());
  std::size_t extra = 0;
  for (const auto& [k, l] : step.pairs)
    if (k == falling || l == falling)
      ++extra;
    else
      CHECK(std::find(touching.pairs.begin(), touching.pairs.end(), std::pair{k, l}) !=
            touching.pairs.end());
  CHECK(extra >= 1);
  CHECK(extra <= 8);
  // The falling particle may still close its gap to gap_min within the step, no further.
  bool found = false;
  for (std::size_t i = 0; i < step.pairs.size(); ++i) {
    const auto [k, l] = step.pairs[i];
    if (std::min(k, l) != below || std::max(k, l) != falling) continue;
    found = true;
    CHECK(step.pair_allow[i] == doctest::Approx((1.0 - gap_min) / h));
  }
  CHECK(found);
}

TEST_CASE("speculative rows reaching far across a jammed packing: the nearest velocities") {
  // A long step's speculative rows join pairs many radii apart, each allowed to approach
  // at (gap - gap_min) / h: far more rows than freedoms, with allowances that disagree.
  // The Newton steps then met singular sets whose multipliers reached 1e10 of either
  // sign, and the sweeps that followed from them left rows violated by 1e2-1e5 and
  // speeds of 1e4-1e5 (the seed's 10 % case at 22.9 tau: 6.7e7 R / tau).
  for (const auto& [reach, seed] : {std::pair{6.0, 1}, {8.0, 3}}) {
    CAPTURE(reach);
    const auto p = packing(seed == 3 ? 6 : 10, seed == 3 ? 20 : 10, 0.04);
    const auto rows = speculative_rows(p, reach, 0.4);
    REQUIRE(rows.size() > 8 * p.particles.size());
    std::mt19937 rng{unsigned(seed)};
    std::normal_distribution<double> g(0, 1);
    std::vector<Vec2> v0(p.particles.size());
    for (auto& v : v0) v = {100 * g(rng), 100 * g(rng) - 200};
    auto v = v0;
    const double worst = dynamics::project_on_contacts(rows, v);
    double scale = 0, moved = 0, from_zero = 0;
    for (std::size_t k = 0; k < v.size(); ++k) {
      scale = std::max({scale, std::abs(v0[k][0]), std::abs(v0[k][1])});
      moved += std::pow(v[k][0] - v0[k][0], 2) + std::pow(v[k][1] - v0[k][1], 2);
      from_zero += v0[k][0] * v0[k][0] + v0[k][1] * v0[k][1];
    }
    CHECK(worst <= 1e-12 * scale);
    for (const auto& r : rows) CHECK(slack(r, v) >= -1e-12 * scale);
    // Every allowance is >= 0, so standing still is feasible: the nearest velocities
    // are no further from v0 than that.
    CHECK(moved <= from_zero * (1 + 1e-12));
  }
}

TEST_CASE("a large cluster pulled together: the nearest velocities, as sweeps to the end give") {
  // Like the seed's 30 % case once its clusters span the box (6653-7414 rows on 1024
  // particles there): a packing whose velocities pull every particle towards the centre
  // at tens of R per tau, with a step's speculative rows reaching 3 R. The active rows
  // then outnumber the freedoms, so the active-set Newton steps met singular sets and
  // the projection fell back on some 60 000 sweeps (3-6 s).
  const auto p = packing(12, 16, 0.04);
  const auto rows = speculative_rows(p, 3, 0.05);
  REQUIRE(rows.size() > 5 * p.particles.size());
  double cx = 0, cy = 0;
  for (const auto& q : p.particles) cx += q.x, cy += q.y;
  cx /= double(p.particles.size()), cy /= double(p.particles.size());
  std::mt19937 rng{7};
  std::normal_distribution<double> g(0, 1);
  std::vector<Vec2> v0;
  for (const auto& q : p.particles) {
    const double d = std::max(1.0, std::hypot(cx - q.x, cy - q.y));
    v0.push_back({80 * (cx - q.x) / d + 20 * g(rng), 80 * (cy - q.y) / d + 20 * g(rng)});
  }
  auto v = v0;
  dynamics::ProjectionStats stats;
  const double worst = dynamics::project_on_contacts(rows, v, 0, &stats);
  double scale = 0;
  for (const auto& x : v0) scale = std::max({scale, std::abs(x[0]), std::abs(x[1])});
  for (const auto& r : rows) scale = std::max(scale, std::abs(r.a));
  CHECK(worst <= 1e-12 * scale);
  for (const auto& r : rows) CHECK(slack(r, v) >= -1e-12 * scale);
  // The answer is the interior point's own, in the 50 sweeps before it and some tens of
  // Newton steps (11-22 on the 30 % case's programmes), not the fallback sweeps', which
  // would also pass the checks below, slowly.
  MESSAGE("interior point: " << stats.newton_steps << " Newton steps after " << stats.sweeps
                             << " sweeps");
  CHECK(stats.interior_point);
  CHECK(stats.sweeps == 50);
  CHECK(stats.newton_steps <= 40);

  // The reference: Hildreth's sweeps, written out here, run until the rows hold to
  // 1e-13 of the scale after a sweep that changed no multiplier by more than that.
  std::vector<Vec2> w = v0;
  std::vector<double> lambda(rows.size(), 0.0);
  int sweeps = 0;
  for (double change = 1; change > 1e-13 * scale && sweeps < 400000; ++sweeps) {
    change = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      const double norm2 = r.l == ContactRow::wall ? 1 : 2;
      const double next = std::max(0.0, lambda[i] - slack(r, w) / norm2);
      const double dl = next - lambda[i];
      if (dl == 0) continue;
      change = std::max(change, std::abs(dl));
      w[r.k][0] -= dl * r.n[0], w[r.k][1] -= dl * r.n[1];
      if (r.l != ContactRow::wall) w[r.l][0] += dl * r.n[0], w[r.l][1] += dl * r.n[1];
      lambda[i] = next;
    }
  }
  MESSAGE(rows.size() << " rows on " << v.size() << " particles; the reference took " << sweeps
                      << " sweeps");
  REQUIRE(sweeps < 400000);
  // Both nearest: the objectives agree to 1e-10 of themselves, the velocities to 1e-6 of
  // the scale (the objective is flat along the optimum's degenerate directions).
  double f = 0, f_ref = 0, apart = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    f += std::pow(v[k][0] - v0[k][0], 2) + std::pow(v[k][1] - v0[k][1], 2);
    f_ref += std::pow(w[k][0] - v0[k][0], 2) + std::pow(w[k][1] - v0[k][1], 2);
    apart = std::max({apart, std::abs(v[k][0] - w[k][0]), std::abs(v[k][1] - w[k][1])});
  }
  CHECK(std::abs(f - f_ref) <= 1e-10 * f_ref);
  CHECK(apart <= 1e-6 * scale);
}

TEST_CASE("separate clusters are separate programmes: each solved as if alone") {
  // The 7 x 12 packing pressed onto the wall (the interior point's case) and, far from
  // it, an approaching pair and a particle against the top wall: projected together or
  // each alone, every particle gets the same velocity, and the pair is not sent through
  // the interior point with the packing.
  auto p = packing(7, 12, 0.04);
  const std::size_t P = p.particles.size();
  const auto contacts = dynamics::find_contacts(p, 0.04, 0.041, 0, {});
  std::vector<ContactRow> packed;
  for (const auto& [k, l] : contacts.pairs) {
    const double dx = p.particles[l].x - p.particles[k].x, dy = p.particles[l].y - p.particles[k].y;
    const double d = std::hypot(dx, dy);
    packed.push_back({.k = k, .l = l, .n = {dx / d, dy / d}, .a = 0});
  }
  for (const auto& [k, side_index] : contacts.walls)
    packed.push_back({.k = k, .n = {0, -1}, .a = 0});
  const std::vector<ContactRow> pair{{.k = P, .l = P + 1, .n = {1, 0}, .a = 0.25}};
  const std::vector<ContactRow> wall{{.k = P + 2, .n = {0, 1}, .a = 0}};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> side(-0.3, 0.3);
  std::vector<Vec2> v0(P + 3);
  for (auto& v : v0) v = {side(rng), -1.0 + side(rng)};
  v0[P] = {1.0, 0.1}, v0[P + 1] = {-1.0, 0.2}, v0[P + 2] = {0.3, 2.0};
  const double tol = 1e-12 * 2;  // as each alone would take it from its largest |u0|
  std::vector<ContactRow> all = packed;
  all.insert(all.end(), pair.begin(), pair.end());
  all.insert(all.begin() + 10, wall.begin(), wall.end());  // components need not be contiguous
  auto together = v0;
  dynamics::ProjectionStats st;
  CHECK(dynamics::project_on_contacts(all, together, tol, &st) <= tol);
  CHECK(st.interior_point);
  auto alone = v0;
  dynamics::ProjectionStats st_packed, st_pair, st_wall;
  dynamics::project_on_contacts(packed, alone, tol, &st_packed);
  dynamics::project_on_contacts(pair, alone, tol, &st_pair);
  dynamics::project_on_contacts(wall, alone, tol, &st_wall);
  CHECK(st_packed.interior_point);
  CHECK(!st_pair.interior_point);
  CHECK(st.sweeps == st_packed.sweeps + st_pair.sweeps + st_wall.sweeps);
  CHECK(st.newton_steps == st_packed.newton_steps);
  for (std::size_t k = 0; k < v0.size(); ++k) {
    CHECK(together[k][0] == alone[k][0]);
    CHECK(together[k][1] == alone[k][1]);
  }
  // The pair closes in at its allowance, 0.25, each losing half the excess; the particle
  // at the top wall stops there.
  CHECK(together[P + 1][0] - together[P][0] == doctest::Approx(-0.25));
  CHECK(together[P][0] == doctest::Approx(1.0 - 0.875));
  CHECK(together[P + 2][1] == doctest::Approx(0.0).epsilon(1e-12));
  check_feasible(all, v0, together, tol);
}
