#pragma once
// Stack scratch for up to N expansion coefficients, left uninitialised: a plain
// `std::complex<double> s[128]` runs the constructor, zeroing 2 kB on every call (a
// rep stos in each M2M and L2L, which cost little more than that at the orders used).
#include <complex>
#include <cstddef>
#include <new>

namespace mrf::fmm::detail {
template <std::size_t N>
class ComplexScratch {
 public:
  // std::complex<double> is an implicit-lifetime type, so the byte array's storage
  // provides its elements (C++20 [intro.object]).
  std::complex<double>* data() {
    return std::launder(reinterpret_cast<std::complex<double>*>(raw_));
  }

 private:
  alignas(std::complex<double>) std::byte raw_[N * sizeof(std::complex<double>)];
};
}  // namespace mrf::fmm::detail
