#pragma once
// Plain data shared by every FMM kernel: complex numbers for 2D points and expansion
// coefficients (SPEC §2.3: z = x + iy), and non-owning views of point sets.
#include <complex>
#include <cstddef>
#include <limits>
#include <span>

namespace mrf::fmm {

using complex = std::complex<double>;

/// What an evaluation writes for a potential nobody asked for
/// (FmmEvaluator::potential_only_at): a quiet NaN, so that a reader notices.
inline constexpr double nan_potential = std::numeric_limits<double>::quiet_NaN();

/// A set of points given as two coordinate arrays of equal length (structure of arrays).
struct PointsView {
  std::span<const double> x;
  std::span<const double> y;
  std::size_t size() const { return x.size(); }
};

/// Source strengths in the order of the source points. Either span may be empty
/// (no charges / no dipoles); otherwise it has one entry per source.
///   u(z) = Re sum_j [ charge_j log(z - w_j) + dipole_j / (z - w_j) ]
struct StrengthsView {
  std::span<const double> charge = {};
  std::span<const complex> dipole = {};
};

}  // namespace mrf::fmm
