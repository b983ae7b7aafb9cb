#pragma once
// Hot kernels are cloned per instruction set and the clone is picked when the library
// loads (GCC target_clones, an ifunc), so a portable build still runs AVX2 or AVX-512
// code, and libmvec's vector log, where the CPU has them. No global -march is needed.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__)
#define MRF_KERNEL_CLONES \
  __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4")))
#else
#define MRF_KERNEL_CLONES
#endif

namespace mrf::fmm::detail {
/// 8 doubles as one operand whatever the clone (GCC's vector extensions: one AVX-512
/// register, two AVX2 or four SSE2 ones), for the kernels that keep their sums in registers.
typedef double v8 __attribute__((vector_size(64)));

/// 8 doubles read or written in place at any address (no alignment, no aliasing rules).
typedef double v8u __attribute__((vector_size(64), aligned(8), may_alias));
inline const v8u& lanes(const double* p) {
  return *reinterpret_cast<const v8u*>(p);
}
inline v8u& lanes(double* p) {
  return *reinterpret_cast<v8u*>(p);
}

/// The sum of the lanes, in their order.
inline double sum_lanes(const v8& v) {
  double s = 0;
  for (int i = 0; i < 8; ++i) s += v[i];
  return s;
}
}  // namespace mrf::fmm::detail
