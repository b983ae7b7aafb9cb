#pragma once
// The second-order Runge-Kutta-Chebyshev method (Sommeijer, Shampine & Verwer 1997): an
// explicit method whose real stability interval grows as s^2 with its s stages, where a
// classical pair's stays fixed (2.51 for Bogacki-Shampine 3(2)). The particle dynamics is
// an overdamped gradient flow (SPEC §4.4), so its Jacobian is symmetric and its spectrum
// real; chains along the field make it stiff (docs/dynamics.md, "Integrators").
//
// A step of length h from y0 with f0 = f(y0):
//   Y_1 = y0 + mu_tilde_1 h f0,
//   Y_j = (1 - mu_j - nu_j) y0 + mu_j Y_{j-1} + nu_j Y_{j-2} + mu_tilde_j h f(Y_{j-1})
//         + gamma_tilde_j h f0,                                         j = 2 .. s,
//   y1 = Y_s,
// stable for h lambda in [-beta, 0] on every real eigenvalue lambda of the Jacobian.
#include <vector>

namespace mrf::dynamics {

struct RkcStage {
  double mu = 0, nu = 0, mu_tilde = 0, gamma_tilde = 0;
  double c = 0;  ///< the stage's time as a fraction of h (first order: Y_j ~ y(c h))
};

struct RkcScheme {
  int s = 0;
  double beta = 0;  ///< real stability interval [-beta, 0]
  /// stages[j - 1] makes Y_j; stage 1 uses only mu_tilde (and c).
  std::vector<RkcStage> stages;
};

/// The damping epsilon of Sommeijer et al. (w0 = 1 + epsilon / s^2): beta ~ 0.65 s^2, and
/// |R(z)| reaches 0.95 across the interval.
inline constexpr double rkc2_standard_damping = 2.0 / 13;

/// The second-order scheme with s >= 2 stages and damping epsilon > 0. More damping
/// shortens the interval (beta ~ 0.53 s^2 at epsilon = 2) and damps the stiff modes in it
/// more (|R(z)| within 0.62 on [-beta, -beta / 10] at epsilon = 2 and s >= 5).
RkcScheme rkc2(int s, double damping = rkc2_standard_damping);

/// The fewest stages (>= 2) whose interval holds h rho (rho: spectral radius bound).
int rkc2_stages(double h_rho, double damping = rkc2_standard_damping);

/// The local error estimate of the scheme (Sommeijer et al. 1997, eq. 2.7), per component:
/// 0.8 (y0 - y1) + 0.4 h (f0 + f1), f1 = f(y1).
inline double rkc2_error(double y0, double y1, double h, double f0, double f1) {
  return 0.8 * (y0 - y1) + 0.4 * h * (f0 + f1);
}

}  // namespace mrf::dynamics
