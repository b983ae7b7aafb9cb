#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mrfluid/bem/cell_grid.hpp>
#include <mrfluid/bem/near_field.hpp>
#include <numbers>
#include <optional>

namespace mrf::bem {
namespace {

// Node count below which a segment's point rule is the seed's midpoint rule, whose
// error decays only algebraically: its near zone is a fixed number of panel lengths.
constexpr double midpoint_rho = 8;

double segment_rho_crit(int q, double eps) {
  // A q-point Gauss rule errs by ~rho^{-2q} for a target on the Bernstein ellipse rho.
  return q == 1 ? midpoint_rho : std::pow(eps, -1.0 / (2 * q));
}

struct Zone {
  complex centre;
  double reach;
};

Zone zone(const Element& e, double eps) {
  if (e.kind == Element::Kind::circle) {
    // The trapezoidal rule on n nodes errs by ~(R / r)^n outside, (r / R)^n inside.
    const double delta = e.radius * std::expm1(std::log(1 / eps) / e.count);
    return {e.c, e.radius + delta};
  }
  const double rho = segment_rho_crit(int(e.count), eps);
  return {0.5 * (e.a + e.b), 0.25 * std::abs(e.b - e.a) * (rho + 1 / rho)};
}

// Whether the point rule of element e errs by more than eps at z; set up once per
// element, asked once per candidate target.
struct NearTest {
  const Element& e;
  double inner2 = 0, outer2 = 0, rho_crit = 0;
  NearTest(const Element& el, double eps) : e(el) {
    if (e.kind == Element::Kind::circle) {
      // R e^-L < r < R e^L, squared: no square root or exponential per candidate.
      const double L2 = 2 * std::log(1 / eps) / e.count, R2 = e.radius * e.radius;
      inner2 = R2 * std::exp(-L2), outer2 = R2 * std::exp(L2);
    } else {
      rho_crit = segment_rho_crit(int(e.count), eps);
    }
  }
  bool operator()(complex z) const {
    if (e.kind == Element::Kind::circle) {
      const double r2 = std::norm(z - e.c);
      return r2 < outer2 && r2 > inner2;
    }
    return bernstein_rho((z - 0.5 * (e.a + e.b)) / (0.5 * (e.b - e.a))) < rho_crit;
  }
};

std::span<const complex> node_span(const std::vector<complex>& v, const Element& e) {
  return {v.data() + e.begin, e.count};
}

}  // namespace

double near_cell(const BoundaryMesh& mesh, double eps) {
  double cell = 0;
  for (const auto& e : mesh.elements) cell = std::max(cell, std::min(zone(e, eps).reach, 2.0));
  return cell > 0 ? cell : 1.0;
}

double near_reach(const Element& e, double eps) {
  return zone(e, eps).reach;
}

NearLists find_near(const BoundaryMesh& mesh, std::span<const complex> targets, double eps,
                    bool targets_are_nodes, const CellGrid* given, bool without_circles) {
  const std::size_t ne = mesh.elements.size(), nt = targets.size();
  // Each element's hits are ordered by element in the lists below, whatever order the
  // grid finds them in, so any grid over the targets gives the same lists.
  std::optional<CellGrid> built;
  if (!given) built.emplace(targets, near_cell(mesh, eps));
  const CellGrid& grid = given ? *given : *built;
  std::vector<std::vector<std::uint32_t>> hits(ne);
  tbb::parallel_for(std::size_t{0}, ne, [&](std::size_t i) {
    const Element& e = mesh.elements[i];
    if (without_circles && e.kind == Element::Kind::circle) return;
    const Zone zn = zone(e, eps);
    const NearTest is_near(e, eps);
    // A straight double layer has no potential on its own line (the kernel nu.(z - w)
    // vanishes there, principal value included), and the potential is all that the wall
    // rows and the wall flux read of a wall element at a wall node: those pairs, most of
    // a wall's near list, are left out.
    const bool flat_dipole =
        targets_are_nodes && e.kind == Element::Kind::segment && e.layer == Layer::dipole;
    auto on_line = [&](std::uint32_t t) {
      if (!flat_dipole || t < mesh.particle_nodes) return false;
      const complex d = e.b - e.a;
      return std::abs(((targets[t] - e.a) * std::conj(d)).imag()) <= 1e-12 * std::norm(d);
    };
    std::vector<std::uint8_t> own_listed(targets_are_nodes ? e.count : 0, 0);
    grid.for_each_within(zn.centre, zn.reach, [&](std::uint32_t t) {
      const bool own = targets_are_nodes && t >= e.begin && t < e.begin + e.count;
      if (own) own_listed[t - e.begin] = 1;
      if ((own || is_near(targets[t])) && !on_line(t)) hits[i].push_back(t);
    });
    // Own nodes are always listed, even if the zone test missed one.
    for (std::uint32_t j = 0; j < own_listed.size(); ++j)
      if (!own_listed[j] && !on_line(e.begin + j)) hits[i].push_back(e.begin + j);
  });
  NearLists lists;
  lists.offset.assign(nt + 1, 0);
  for (const auto& h : hits)
    for (auto t : h) ++lists.offset[t + 1];
  for (std::size_t t = 0; t < nt; ++t) lists.offset[t + 1] += lists.offset[t];
  lists.element.resize(lists.offset[nt]);
  std::vector<std::uint32_t> fill(lists.offset.begin(), lists.offset.end() - 1);
  for (std::size_t i = 0; i < ne; ++i)  // elements ascending within each target
    for (auto t : hits[i]) lists.element[fill[t]++] = std::uint32_t(i);
  return lists;
}

void correction_weights(const BoundaryMesh& mesh, const Element& e, complex z, int on_node,
                        std::span<double> pot, std::span<complex> grad) {
  const std::size_t n = e.count;
  // Scratch for the point weights. Not `complex gw[4096]`: std::complex's constructor
  // zeroes all 64 kB on every call (5% of a dynamics profile).
  thread_local std::vector<double> pw;
  thread_local std::vector<complex> gw;
  if (pw.size() < n) pw.resize(n), gw.resize(n);
  const std::span<double> pp = pot.empty() ? std::span<double>{} : std::span<double>(pw.data(), n);
  const std::span<complex> gp =
      grad.empty() ? std::span<complex>{} : std::span<complex>(gw.data(), n);
  // A circle's nodes sit at its centre plus R times their normals (discretization.cpp).
  if (e.kind == Element::Kind::circle && pot.empty() && on_node < 0 &&
      std::norm(z - e.c) > e.radius * e.radius) {
    // A particle node near another particle: the difference in closed form.
    circle_gradient_correction(e.c, e.radius, node_span(mesh.nu, e), z, grad);
    return;
  }
  if (e.kind == Element::Kind::circle) {
    circle_weights(e.c, e.radius, e.theta0, int(n), z, on_node, pot, grad, node_span(mesh.nu, e));
  } else if (e.kind == Element::Kind::arc) {
    complex g;
    arc_weights(e.c, e.radius, e.theta0, e.theta1, z, pot.empty() ? nullptr : pot.data(), g);
    if (!grad.empty()) grad[0] = g;
  } else {
    const auto& rule = mesh.rule(e);
    segment_weights(e.a, e.b, rule.t, rule.w, e.layer, z, on_node, pot, grad);
  }
  point_weights(node_span(mesh.z, e), {mesh.ds.data() + e.begin, n}, node_span(mesh.nu, e), e.layer,
                z, pp, gp);
  for (std::size_t j = 0; j < pp.size(); ++j) pot[j] -= pw[j];
  for (std::size_t j = 0; j < gp.size(); ++j) grad[j] -= gw[j];
}

void NearMatrix::product(std::span<const double> x, std::span<double> y) const {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, row.size() - 1, 256), [&](auto r) {
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      double s = 0;
      for (std::uint32_t k = row[t]; k < row[t + 1]; ++k) {
        const double* v = values.data() + value_offset[k];
        const double* xs = x.data() + col_begin[k];
        for (std::uint32_t j = 0; j < col_count[k]; ++j) s += v[j] * xs[j];
      }
      y[t] = s;
    }
  });
}

NearMatrix assemble_near_matrix(const BoundaryMesh& mesh, const NearLists& near) {
  const std::size_t nt = mesh.size();
  NearMatrix A;
  A.row.assign(near.offset.begin(), near.offset.end());
  const std::size_t entries = near.element.size();
  A.col_begin.resize(entries), A.col_count.resize(entries), A.value_offset.assign(entries + 1, 0);
  // On a particle's own circle the normal derivative of a point source at another node is
  // exactly that of its arc or trapezoidal share, 1/(4 pi R) per unit charge (SPEC
  // §2.1: K' of a circle is half the mean): the only correction left is the node's own
  // term, ds/(4 pi R), one column, the row itself.
  auto own_particle = [&](std::size_t t, const Element& e) {
    return t < mesh.particle_nodes && e.owner == mesh.owner[t];
  };
  for (std::size_t t = 0; t < nt; ++t)
    for (std::uint32_t k = near.offset[t]; k < near.offset[t + 1]; ++k) {
      const Element& e = mesh.elements[near.element[k]];
      const bool contains = t >= e.begin && t < e.begin + e.count;
      A.col_begin[k] = own_particle(t, e) ? std::uint32_t(t) : e.begin;
      A.col_count[k] = own_particle(t, e) ? (contains ? 1 : 0) : e.count;
    }
  for (std::size_t k = 0; k < entries; ++k)
    A.value_offset[k + 1] = A.value_offset[k] + A.col_count[k];
  A.values.resize(A.value_offset[entries]);
  std::uint32_t widest = 0;
  for (const Element& e : mesh.elements) widest = std::max(widest, e.count);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nt, 64), [&](auto r) {
    // Scratch per thread, as wide as the widest element: not 4096 zeroed values per
    // 64 targets (100 MB of memset a solve for the 30 % case, 1 % of its time).
    thread_local std::vector<double> pot_buffer;
    thread_local std::vector<complex> grad_buffer;
    if (pot_buffer.size() < widest) pot_buffer.resize(widest), grad_buffer.resize(widest);
    double* pot = pot_buffer.data();
    complex* grad = grad_buffer.data();
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      const bool particle = t < mesh.particle_nodes;
      for (std::uint32_t k = near.offset[t]; k < near.offset[t + 1]; ++k) {
        const Element& e = mesh.elements[near.element[k]];
        double* v = A.values.data() + A.value_offset[k];
        const bool own = t >= e.begin && t < e.begin + e.count;
        if (own_particle(t, e)) {
          if (own) v[0] = mesh.ds[t] / (4 * std::numbers::pi * e.radius);
          continue;
        }
        const int on_node = own ? int(t - e.begin) : -1;
        if (particle) {
          correction_weights(mesh, e, mesh.z[t], on_node, {}, {grad, e.count});
          for (std::uint32_t j = 0; j < e.count; ++j)
            v[j] = (std::conj(mesh.nu[t]) * grad[j]).real();
        } else {
          correction_weights(mesh, e, mesh.z[t], on_node, {pot, e.count}, {});
          std::copy(pot, pot + e.count, v);
        }
      }
    }
  });
  return A;
}

}  // namespace mrf::bem
