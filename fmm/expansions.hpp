#pragma once
// Multipole and local expansions of the 2D Laplace kernel and their translations
// (Greengard & Rokhlin 1987, Lemmas 2.1-2.4), the far-field half of the FMM.
//
// A cell with centre c and half-side s holds p coefficients, stored scaled by s so
// that deep trees neither overflow nor underflow:
//   multipole  F(z) = a_0 log(z - c) + sum_{k=1}^{p-1} a_k / (z - c)^k,   â_k = a_k / s^k
//   local      F(z) = sum_{l=0}^{p-1} b_l (z - c)^l,                       b̂_l = b_l s^l
// The potential is Re F and the gradient conj(F') (SPEC §2.3).
//
// All kernels are plain functions on spans of coefficients; they add into their output.
#include <mrfluid/fmm/p2p.hpp>
#include <mrfluid/fmm/types.hpp>
#include <span>
#include <vector>

namespace mrf::fmm {

/// Binomial coefficients of the translations for an order p, computed once per plan.
struct ExpansionTables {
  explicit ExpansionTables(int order);
  int p;
  std::vector<double> m2l;  ///< [l*p + k] = C(l+k-1, k-1), k >= 1
  std::vector<double> m2m;  ///< [l*p + k] = C(l-1, k-1),   1 <= k <= l
  std::vector<double> l2l;  ///< [l*p + k] = C(k, l),       k >= l
};

/// Sources -> multipole about centre (cx, cy) with scale s.
void p2m(const ExpansionTables& t, const SourceBlock& src, double cx, double cy, double s,
         std::span<complex> multipole);

/// Child multipole (centre c_child, scale s_child) -> parent multipole.
void m2m(const ExpansionTables& t, std::span<const complex> child, complex c_child, double s_child,
         complex c_parent, double s_parent, std::span<complex> parent);

/// Source multipole -> target local. The cells must be well separated.
void m2l(const ExpansionTables& t, std::span<const complex> multipole, complex c_src, double s_src,
         complex c_tgt, double s_tgt, std::span<complex> local);

/// One source of a gathered M2L: its multipole (order coefficients), centre and scale.
struct M2LSource {
  const complex* multipole;
  complex centre;
  double scale;
};

/// Sum of the M2L of many sources into one target local: the same arithmetic as m2l(),
/// with the binomial matrix applied to all sources at once (a small matrix product
/// that vectorises), which is how the FMM evaluator runs it.
void m2l_gather(const ExpansionTables& t, std::span<const M2LSource> sources, complex c_tgt,
                double s_tgt, std::span<complex> local);

/// Parent local -> child local.
void l2l(const ExpansionTables& t, std::span<const complex> parent, complex c_parent,
         double s_parent, complex c_child, double s_child, std::span<complex> child);

/// Local expansion -> potential and gradient at targets (added). `pot` may be empty: the
/// gradient alone, by one Horner chain instead of two.
void l2p(const ExpansionTables& t, std::span<const complex> local, double cx, double cy, double s,
         std::span<const double> tx, std::span<const double> ty, std::span<double> pot,
         std::span<double> gx, std::span<double> gy);

/// The n-th roots of unity to the powers 0..terms-1: [k n + j] = e^{2 pi i jk / n}.
struct CircleTable {
  CircleTable(int n, int terms);
  int n, terms;
  std::vector<double> re, im;
};

/// p2m about the centre, scale R, of n charges equally spaced on a circle of radius R, q_j
/// at c + R e^{i(theta0 + 2 pi j / n)}: â_0 = sum q_j, â_k = -(1/k) e^{ik theta0} sum_j q_j
/// e^{2 pi i jk / n}, for k < t.terms (set, not added). The sums from the table, not from
/// p2m's powers: a third of the arithmetic, and no rounding carried from power to power.
void circle_p2m(const CircleTable& t, std::span<const double> q, double theta0,
                std::span<complex> multipole);

/// Multipole expansion -> potential and gradient at targets outside its disc (added):
///   F = a_0 log(z - c) + sum_{k=1}^{p-1} â_k zeta^k,   zeta = s / (z - c).
/// The near field of a source whose expansion is exact at every distance outside it: a
/// circle carrying the trigonometric interpolant of its n nodal values has the nodes'
/// own multipole of order n/2 + 1 (the last term halved) as its exact single layer
/// (bem/layer_weights.hpp), where a point sum of the nodes needs corrections near it.
/// `terms` <= t.p (at most 512) cuts the series (fewer where the targets are farther). `pot` may be
/// empty: the gradient alone, one Horner chain instead of two.
void m2p(const ExpansionTables& t, std::span<const complex> multipole, int terms, double cx,
         double cy, double s, std::span<const double> tx, std::span<const double> ty,
         std::span<double> pot, std::span<double> gx, std::span<double> gy);

}  // namespace mrf::fmm
