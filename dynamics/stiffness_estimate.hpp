#pragma once
// The stable part's spectral radius of a Jacobian known only through its products J v
// (each one a full solve in the particle dynamics), for RKC2's stage count: the Ritz
// values of a few Arnoldi steps (Saad, "Numerical methods for large eigenvalue problems",
// ch. 6). Where the top of the spectrum is a cluster of tens of modes (chains in the
// seed's 30 % case), a power iteration of the same products stalls below it, and a shift
// is needed for a positive dominant eigenvalue (a pair about to close); the Krylov space
// holds both ends at once.
#include <functional>
#include <span>
#include <vector>

namespace mrf::dynamics {

/// Writes J v into out; false if the product could not be formed (the caller's
/// displacement inadmissible), which ends the iteration with what it has.
using JacobianProduct = std::function<bool(std::span<const double> v, std::span<double> out)>;

struct StiffnessEstimate {
  /// Largest |theta| over Ritz values theta with a negative real part (0: none): the
  /// stable part's spectral radius.
  double stable = 0;
  double most_positive = 0;  ///< largest real part over all Ritz values (0 if none > 0)
  int products = 0;          ///< calls of the product
  std::vector<double> mode;  ///< the Ritz vector of `stable` (real part), unit length
};

/// At most max_products Arnoldi steps from `start` (any nonzero vector; the last mode to
/// continue). Stops early once the stable Ritz value moved by at most `tolerance` (relative)
/// over the last step and its residual |J x - theta x| is at most `tolerance` |theta|.
StiffnessEstimate arnoldi_stiffness(const JacobianProduct& product, std::span<const double> start,
                                    int max_products, double tolerance);

}  // namespace mrf::dynamics
