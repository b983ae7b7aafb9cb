#pragma once
// Near-field (P2P) sums and the direct reference sum of the 2D Laplace kernel.
//
// For targets z_i and sources w_j with real charges c_j and complex dipoles d_j,
//   F(z)  = sum_j [ c_j log(z - w_j) + d_j / (z - w_j) ]           (SPEC §2.3)
//   u(z)  = Re F(z),    grad u = d_x u + i d_y u = conj(F'(z)),
//   F'(z) = sum_j [ c_j / (z - w_j) - d_j / (z - w_j)^2 ].
// A source at exactly the target's position (distance 0: the target itself, or a
// coincident point) contributes nothing. This is the rule everywhere in mrfluid.
#include <cstdint>
#include <mrfluid/fmm/types.hpp>
#include <span>

namespace mrf::fmm {

/// Sources of a near-field sum in split (structure-of-arrays) form. `charge` and
/// `dipole_x/dipole_y` may be empty (absent); dipole d = dipole_x + i dipole_y.
struct SourceBlock {
  std::span<const double> x, y;
  std::span<const double> charge;
  std::span<const double> dipole_x, dipole_y;
};

/// Adds the field of `src` at each target (tx[i], ty[i]) to pot[i] and (gx[i], gy[i]);
/// an empty `pot` skips the potential (and the logarithms it costs), empty `gx`, `gy`
/// the gradient. Vectorised; the reference it follows is direct_sum().
void p2p(const SourceBlock& src, std::span<const double> tx, std::span<const double> ty,
         std::span<double> pot, std::span<double> gx, std::span<double> gy);

/// A run of sources [begin, end) in the arrays of a SourceBlock.
struct SourceRange {
  std::uint32_t begin, end;
};

/// The gradient alone (added to gx, gy) of the sources of `all` that lie in `ranges`: the
/// near field of a leaf whose near sources are a few runs of the tree's arrays, read in
/// place rather than gathered into a block. The targets are held in vector registers, up
/// to 40 at a time, and each source is read once per such group; no horizontal sums.
/// The same sums as p2p() to round-off (each target adds its sources in range order).
void p2p_gradient(const SourceBlock& all, std::span<const SourceRange> ranges,
                  std::span<const double> tx, std::span<const double> ty, std::span<double> gx,
                  std::span<double> gy);

/// Reference: the plain O(N M) sum in complex arithmetic, for tests and error
/// measurement. Writes (not adds) potential and gradient at every target.
void direct_sum(PointsView sources, StrengthsView strengths, PointsView targets,
                std::span<double> potential, std::span<complex> gradient);

}  // namespace mrf::fmm
