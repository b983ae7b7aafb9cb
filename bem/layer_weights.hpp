#pragma once
// Exact layer potentials of one boundary element, as weights on its nodal densities:
// for a target z, pot[j] and grad[j] are the potential and gradient (d_x + i d_y) at z
// of the element's interpolated density that is 1 at node j and 0 at the others.
// Single layer S = (1/2 pi) \int log|z - q| rho ds, double layer
// D = \int dG/dn_q rho ds = -(1/2 pi) Re \int nu rho ds / (z - q) (SPEC §2.1, §2.3).
//
// These are the near-field corrections of SPEC §2.4: the FMM sums each node as a point
// source ("point" weights below); near an element that sum is replaced by the exact
// integral. A target on the element itself (`on_node` >= 0) gets the principal value.
#include <complex>
#include <span>
#include <vector>

namespace mrf::bem {

using complex = std::complex<double>;

enum class Layer { single, dipole };

/// A straight panel a -> b (counter-clockwise around its region, so the outward normal
/// is -i (b - a)/|b - a|) with the density a polynomial interpolating the values at the
/// q Gauss-Legendre nodes `t` (weights `w`) of [-1, 1]. Product integration in the
/// Legendre basis: Q_k, the Legendre functions of the second kind, by forward recurrence
/// close to the panel, by a 64-point rule further out where the recurrence is unstable.
void segment_weights(complex a, complex b, std::span<const double> t, std::span<const double> w,
                     Layer layer, complex z, int on_node, std::span<double> pot,
                     std::span<complex> grad);

/// |u + sqrt(u^2 - 1)| >= 1: the Bernstein ellipse of [-1, 1] through u.
double bernstein_rho(complex u);

/// A circle of centre c and radius R whose density is the trigonometric interpolant of
/// its values at the n (even) nodes c + R e^{i(theta0 + 2 pi j / n)}; its single layer is
/// then exactly a finite multipole expansion of order n/2 outside and a finite local
/// expansion inside. `unit`, if given, holds the nodes' directions e^{i(theta0 + 2 pi j /
/// n)} (a mesh's normals), which saves a sine and cosine per node.
void circle_weights(complex c, double R, double theta0, int n, complex z, int on_node,
                    std::span<double> pot, std::span<complex> grad,
                    std::span<const complex> unit = {});

/// A circular arc of centre c, radius R, from angle th1 to th2 > th1, carrying a constant
/// single-layer density (the seed's panels, SPEC §2.4): the gradient in closed form
/// (partial fractions in e^{i theta}), the potential (if `pot` is not null) by adaptive
/// Gauss quadrature to rounding (its closed form needs dilogarithms). Targets off the arc.
void arc_weights(complex c, double R, double th1, double th2, complex z, double* pot,
                 complex& grad);

/// The gradient weights of circle_weights minus those of point_weights for the circle's
/// n nodes (weights 2 pi R / n) at a point z outside it, in closed form: with
/// s_j = R e^{i theta_j} / (z - c) and zeta = R / (z - c),
///   exact_j - point_j = conj(-zeta s_j^{n/2} (1 + s_j) / (2 n (1 - s_j))).
/// Half the work of the two apart, and no cancellation between them where the point rule
/// is already accurate. `unit`: the nodes' directions e^{i theta_j} (theta_j = theta0 +
/// 2 pi j / n), a mesh's normals.
void circle_gradient_correction(complex c, double R, std::span<const complex> unit, complex z,
                                std::span<complex> grad);

/// A circle's density u at its n nodes as the series that circle_gradient_correction's
/// weights sum to: sum_j u_j g_j = conj(a S) with S = D_{n/2} + 2 P(xi) / (1 - xi^n),
/// P(xi) = sum_{k=1..n} D_{k+n/2} xi^k, D_m = sum_j u_j e^{2 pi i j m / n} (indices mod n),
/// xi = zeta e^{i theta0}, a = -zeta xi^{n/2} / (2 n): (1 + s)/(1 - s) = 1 + 2 sum s^k, and
/// D is n-periodic. Computed once per circle and density; then each target costs a
/// polynomial of degree n instead of n weights and their sum.
struct CircleSeries {
  int n = 0;
  complex unit0;               ///< e^{i theta0}, the first node's direction
  double d_half = 0;           ///< D_{n/2}
  std::vector<double> re, im;  ///< D_{k+1+n/2}, k = 0..n-1, zero-padded to a multiple of 8
};
CircleSeries circle_series(std::span<const double> u, complex unit0);

/// sum_j u_j (exact_j - point_j) of circle_gradient_correction, from the circle's series:
/// the same closed form, summed (to rounding).
complex circle_gradient_correction_sum(const CircleSeries& series, complex c, double R, complex z);

/// What the FMM sums for nodes `nodes` with quadrature weights `ds` (normals `nu` for the
/// double layer): each node a point source, coincident points left out.
void point_weights(std::span<const complex> nodes, std::span<const double> ds,
                   std::span<const complex> nu, Layer layer, complex z, std::span<double> pot,
                   std::span<complex> grad);

}  // namespace mrf::bem

namespace mrf::bem {

/// Principal-value gradient of a circle's own single layer at its own nodes, for the
/// densities `eta` at its n nodes: normal part mean(eta)/2 (K' = mean/2), tangential
/// part minus half the discrete Hilbert transform (S e^{im theta} = -R/(2|m|) e^{im theta}).
void circle_self_gradient(double theta0, std::span<const double> eta, std::span<complex> grad);

/// What the FMM's point sum of a circle's own n equispaced nodes (weights 2 pi R / n)
/// gives at each of them, the node itself left out: sum_{j != t} (R / n) eta_j
/// conj(1 / (z_t - z_j)), in O(n^2) multiply-adds instead of as many complex divisions.
/// `unit`: the nodes' directions (a mesh's normals).
void circle_point_self_sum(std::span<const complex> unit, std::span<const double> eta,
                           std::span<complex> grad);

}  // namespace mrf::bem

namespace mrf::bem {

/// Coefficients a_0 .. a_{n/2} of the trigonometric interpolant of the values `eta` at
/// the n nodes theta0 + 2 pi j / n (an even n's Nyquist one halved):
/// eta = a_0 + 2 Re sum_{m >= 1} a_m e^{i m theta}.
std::vector<complex> circle_coefficients(double theta0, std::span<const double> eta);

}  // namespace mrf::bem
