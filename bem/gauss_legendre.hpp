#pragma once
// Gauss-Legendre rules on [-1, 1] and Legendre polynomial values: the panels of the
// wall discretization carry their density at these nodes (SPEC §2.4).
#include <vector>

namespace mrf::bem {

struct GaussLegendre {
  std::vector<double> t;  ///< nodes, ascending
  std::vector<double> w;  ///< weights, sum 2
};

/// The q-point rule (q >= 1) to full double precision (Newton on P_q).
GaussLegendre gauss_legendre(int q);

/// P_0(t) .. P_{n-1}(t) into p[0..n).
void legendre_values(double t, int n, double* p);

}  // namespace mrf::bem
