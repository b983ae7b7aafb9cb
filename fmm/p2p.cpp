// Compiled with -ffast-math (see cmake/mrfluid_settings.cmake): the source loop is a
// reduction that must be reassociated to vectorise, and log() then maps to libmvec.
#include <cmath>
#include <mrfluid/fmm/detail/clones.hpp>
#include <mrfluid/fmm/p2p.hpp>

namespace mrf::fmm {
namespace {

// One target against a block of sources; the formulas of p2p.hpp with 1/(z - w) =
// (dx - i dy) / r^2 and log|z - w| = log(r^2) / 2. Coincident points are masked.

template <bool Charges, bool Dipoles, bool Potential, bool Gradient>
MRF_KERNEL_CLONES void p2p_kernel(const SourceBlock& src, std::span<const double> tx,
                                  std::span<const double> ty, std::span<double> pot,
                                  std::span<double> gx, std::span<double> gy) {
  const std::size_t ns = src.x.size();
  const double* __restrict sx = src.x.data();
  const double* __restrict sy = src.y.data();
  const double* __restrict q = Charges ? src.charge.data() : nullptr;
  const double* __restrict dx_ = Dipoles ? src.dipole_x.data() : nullptr;
  const double* __restrict dy_ = Dipoles ? src.dipole_y.data() : nullptr;
  for (std::size_t i = 0; i < tx.size(); ++i) {
    const double zx = tx[i], zy = ty[i];
    double u = 0, fr = 0, fi = 0;  // potential, F' = fr + i fi
#pragma omp simd reduction(+ : u, fr, fi)
    for (std::size_t j = 0; j < ns; ++j) {
      const double ex = zx - sx[j], ey = zy - sy[j];
      const double r2 = ex * ex + ey * ey;
      const bool near = r2 > 0.0;
      const double inv = near ? 1.0 / r2 : 0.0;
      const double ar = ex * inv, ai = -ey * inv;  // 1/(z - w)
      if constexpr (Charges) {
        if constexpr (Potential) u += 0.5 * q[j] * std::log(near ? r2 : 1.0);
        if constexpr (Gradient) {
          fr += q[j] * ar;
          fi += q[j] * ai;
        }
      }
      if constexpr (Dipoles) {
        if constexpr (Potential) u += dx_[j] * ar - dy_[j] * ai;
        if constexpr (Gradient) {
          const double br = ar * ar - ai * ai, bi = 2.0 * ar * ai;  // 1/(z - w)^2
          fr -= dx_[j] * br - dy_[j] * bi;
          fi -= dx_[j] * bi + dy_[j] * br;
        }
      }
    }
    if constexpr (Potential) pot[i] += u;
    if constexpr (Gradient) {
      gx[i] += fr;
      gy[i] -= fi;  // grad = conj(F')
    }
  }
}

template <bool Potential, bool Gradient>
void p2p_of(const SourceBlock& src, std::span<const double> tx, std::span<const double> ty,
            std::span<double> pot, std::span<double> gx, std::span<double> gy) {
  const bool c = !src.charge.empty(), d = !src.dipole_x.empty();
  if (c && d)
    p2p_kernel<true, true, Potential, Gradient>(src, tx, ty, pot, gx, gy);
  else if (c)
    p2p_kernel<true, false, Potential, Gradient>(src, tx, ty, pot, gx, gy);
  else if (d)
    p2p_kernel<false, true, Potential, Gradient>(src, tx, ty, pot, gx, gy);
}

}  // namespace

void p2p(const SourceBlock& src, std::span<const double> tx, std::span<const double> ty,
         std::span<double> pot, std::span<double> gx, std::span<double> gy) {
  // Without a potential output the logarithm, most of a charge's cost, is skipped;
  // without a gradient, the dipoles' second powers.
  const bool p = !pot.empty(), g = !gx.empty();
  if (p && g)
    p2p_of<true, true>(src, tx, ty, pot, gx, gy);
  else if (p)
    p2p_of<true, false>(src, tx, ty, pot, gx, gy);
  else if (g)
    p2p_of<false, true>(src, tx, ty, pot, gx, gy);
}

}  // namespace mrf::fmm
