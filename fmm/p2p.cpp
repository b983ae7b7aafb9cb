// Compiled with -ffast-math (see cmake/mrfluid_settings.cmake): the source loop is a
// reduction that must be reassociated to vectorise, and log() then maps to libmvec.
#include <algorithm>
#include <cmath>
#include <mrfluid/fmm/detail/clones.hpp>
#include <mrfluid/fmm/p2p.hpp>
#include <type_traits>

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

// Calls f(std::bool_constant<A>, std::bool_constant<B>) for the pair of flags that is
// set (none: no call), so that each kernel is instantiated for what it computes.
template <class F>
void with_flags(bool a, bool b, F&& f) {
  using yes = std::true_type;
  using no = std::false_type;
  if (a && b)
    f(yes{}, yes{});
  else if (a)
    f(yes{}, no{});
  else if (b)
    f(no{}, yes{});
}

// p2p_gradient: C groups of 8 targets in registers against every source of the ranges.
using detail::v8;

template <bool Charges, bool Dipoles, int C>
MRF_KERNEL_CLONES void gradient_groups(const SourceBlock& src, std::span<const SourceRange> ranges,
                                       const double* tx, const double* ty, std::size_t m,
                                       double* gx, double* gy) {
  v8 zx[C], zy[C], fr[C], fi[C];  // targets and F' = fr + i fi at each
  for (int c = 0; c < C; ++c)
    for (int l = 0; l < 8; ++l) {
      const std::size_t i = std::min<std::size_t>(8 * c + l, m - 1);  // pad with the last
      zx[c][l] = tx[i], zy[c][l] = ty[i];
      fr[c][l] = fi[c][l] = 0.0;
    }
  const v8 zero = {}, one = zero + 1.0;
  const double* __restrict sx = src.x.data();
  const double* __restrict sy = src.y.data();
  const double* __restrict q = Charges ? src.charge.data() : nullptr;
  const double* __restrict dx_ = Dipoles ? src.dipole_x.data() : nullptr;
  const double* __restrict dy_ = Dipoles ? src.dipole_y.data() : nullptr;
  for (const SourceRange& r : ranges)
    for (std::uint32_t j = r.begin; j < r.end; ++j) {
      const double wx = sx[j], wy = sy[j];
      for (int c = 0; c < C; ++c) {
        const v8 ex = zx[c] - wx, ey = zy[c] - wy;
        const v8 r2 = ex * ex + ey * ey;
        const auto near = r2 > zero;
        if constexpr (Charges && !Dipoles) {
          // q / (z - w) = q conj(z - w) / r^2 with q on top of the division: two products
          // fewer than through 1/(z - w), on the pipes this loop waits on.
          const v8 qr = near ? q[j] / (near ? r2 : one) : zero;  // coincident points masked
          fr[c] += ex * qr;
          fi[c] -= ey * qr;
        } else {
          const v8 inv = near ? one / (near ? r2 : one) : zero;  // coincident points masked
          const v8 ar = ex * inv, ai = -ey * inv;                // 1/(z - w)
          if constexpr (Charges) {
            fr[c] += q[j] * ar;
            fi[c] += q[j] * ai;
          }
          if constexpr (Dipoles) {
            const v8 br = ar * ar - ai * ai, bi = 2.0 * ar * ai;  // 1/(z - w)^2
            fr[c] -= dx_[j] * br - dy_[j] * bi;
            fi[c] -= dx_[j] * bi + dy_[j] * br;
          }
        }
      }
    }
  for (int c = 0; c < C; ++c)
    for (int l = 0; l < 8 && std::size_t(8 * c + l) < m; ++l) {
      gx[8 * c + l] += fr[c][l];
      gy[8 * c + l] -= fi[c][l];  // grad = conj(F')
    }
}

template <bool Charges, bool Dipoles>
void gradient_of(const SourceBlock& src, std::span<const SourceRange> ranges,
                 std::span<const double> tx, std::span<const double> ty, std::span<double> gx,
                 std::span<double> gy) {
  constexpr std::size_t most = 40;  // 5 groups: 20 of the 32 AVX-512 registers
  for (std::size_t b = 0; b < tx.size(); b += most) {
    const std::size_t m = std::min(most, tx.size() - b);
    const double *x = tx.data() + b, *y = ty.data() + b;
    double *u = gx.data() + b, *v = gy.data() + b;
    using Groups = void (*)(const SourceBlock&, std::span<const SourceRange>, const double*,
                            const double*, std::size_t, double*, double*);
    static constexpr Groups groups[] = {
        gradient_groups<Charges, Dipoles, 1>, gradient_groups<Charges, Dipoles, 2>,
        gradient_groups<Charges, Dipoles, 3>, gradient_groups<Charges, Dipoles, 4>,
        gradient_groups<Charges, Dipoles, 5>};
    groups[(m + 7) / 8 - 1](src, ranges, x, y, m, u, v);
  }
}

}  // namespace

void p2p_gradient(const SourceBlock& all, std::span<const SourceRange> ranges,
                  std::span<const double> tx, std::span<const double> ty, std::span<double> gx,
                  std::span<double> gy) {
  if (tx.empty() || ranges.empty()) return;
  with_flags(!all.charge.empty(), !all.dipole_x.empty(),
             [&](auto c, auto d) { gradient_of<c(), d()>(all, ranges, tx, ty, gx, gy); });
}

void p2p(const SourceBlock& src, std::span<const double> tx, std::span<const double> ty,
         std::span<double> pot, std::span<double> gx, std::span<double> gy) {
  // Without a potential output the logarithm, most of a charge's cost, is skipped;
  // without a gradient, the dipoles' second powers.
  with_flags(!pot.empty(), !gx.empty(), [&](auto p, auto g) {
    with_flags(!src.charge.empty(), !src.dipole_x.empty(),
               [&](auto c, auto d) { p2p_kernel<c(), d(), p(), g()>(src, tx, ty, pot, gx, gy); });
  });
}

}  // namespace mrf::fmm
