#pragma once
// Least-squares fits of SPEC §5 (seed section 4.2): the relaxation of a run's observables,
//
//   mu_eff(t) ≈ A (1 − exp(−t/t1)) + C      (saturation)
//   E(t)      ≈ A exp(−t/t1) + C            (decay)
//
// and, across runs, the relaxation time against the area fraction (seed eq. 4.2),
//
//   t1(phi)   ≈ A phi^(−n) + C,
//
// and the same without the offset, t1 ≈ A phi^(−n): a straight line in log–log, whose
// exponent is the slope. With C free, n and C trade off against each other over a few
// fractions (docs/analysis.md), so the line is the steadier measure of how t1 scales.
//
// Plain functions on plain data, in whatever units the data come in (the fitted A and C
// are in the unit of y, t1 in the unit of t). Each is an unweighted least-squares fit by
// Levenberg–Marquardt (Eigen's MINPACK port) with the analytic Jacobian, started from the
// best of a scan over the nonlinear parameter (t1 or n) in which A and C are solved
// linearly, the scan seeded by the data's ends and a log-linear guess. Standard errors come
// from the covariance s² (JᵀJ)⁻¹ at the optimum, s² = RSS / (n − 3) (docs/analysis.md).
//
//   const auto fit = mrf::dynamics::fit_saturation(t, mu_eff);   // throws invalid_argument
//   if (fit.stats.converged) use(fit.t1.value, fit.t1.std_error);
#include <array>
#include <cstddef>
#include <span>
#include <string>

namespace mrf::dynamics {

/// A fitted parameter and its standard error (NaN when the fit has no degree of freedom
/// left, n = 3; +inf when the data do not determine it: a singular JᵀJ).
struct FitParameter {
  double value = 0;
  double std_error = 0;
};

/// How a fit went: the data, the residual and the solver's verdict.
struct FitStatistics {
  std::size_t points = 0;  ///< n, the data points fitted
  double rss = 0;  ///< residual sum of squares at the optimum, in y's unit squared (chi², weighted)
  int evaluations = 0;     ///< model evaluations of Levenberg–Marquardt
  bool converged = false;  ///< LM met its tolerances and JᵀJ is regular
  std::string status;      ///< the LM verdict in words ("relative reduction too small", ...)
  /// s² (JᵀJ)⁻¹ in the order (A, t1 or n, C); NaN where the standard errors are.
  std::array<std::array<double, 3>, 3> covariance{};
};

/// y ≈ A (1 − exp(−t/t1)) + C or y ≈ A exp(−t/t1) + C: C is the value at t = 0 (saturation)
/// or at t → ∞ (decay); t1 > 0.
struct RelaxationFit {
  FitParameter A, t1, C;
  FitStatistics stats;
};

/// t1 ≈ A phi^(−n) + C.
struct PowerLawFit {
  FitParameter A, n, C;
  FitStatistics stats;
};

/// mu_eff(t) ≈ A (1 − exp(−t/t1)) + C (SPEC §5). t and y of equal length, finite, with at
/// least 3 distinct t; otherwise throws std::invalid_argument saying which.
RelaxationFit fit_saturation(std::span<const double> t, std::span<const double> y);

/// E(t) ≈ A exp(−t/t1) + C (SPEC §5); the same requirements.
RelaxationFit fit_decay(std::span<const double> t, std::span<const double> y);

/// t1(phi) ≈ A phi^(−n) + C (seed eq. 4.2) over runs at area fractions phi > 0, at least 3
/// distinct; throws std::invalid_argument otherwise. With `t1_std_error` (the runs' fits'
/// standard errors, all > 0) each run is weighted by 1/sigma², so that a well-determined t1
/// counts for more; then stats.rss is chi² = sum ((t1_fit − t1)/sigma)² and the covariance
/// is still scaled by chi² / (n − 3).
PowerLawFit fit_power_law(std::span<const double> phi, std::span<const double> t1,
                          std::span<const double> t1_std_error = {});

/// t1(phi) ≈ A phi^(−n), C = 0 not fitted: linear least squares of log t1 against
/// log phi, at least 2 distinct phi > 0 and every t1 > 0 (else std::invalid_argument). With
/// `t1_std_error`, each log t1 is weighted by t1 / sigma, its inverse standard error to
/// first order. stats.rss is in log t1 squared (chi² weighted); the covariance, in the order
/// (A, n, C) with C's row and column 0, is scaled by rss / (points − 2) (NaN with 2 points).
PowerLawFit fit_power_law_without_offset(std::span<const double> phi, std::span<const double> t1,
                                         std::span<const double> t1_std_error = {});

}  // namespace mrf::dynamics
