#include <mrfluid/fmm/parameters.hpp>

#include <algorithm>
#include <cmath>

namespace mrf::fmm {

// The truncation error of one M2L between cells of radius r at distance d decays like
// (r / (d - r))^p; with r_S = r_T and the acceptance rule r_S + r_T = theta d that ratio
// is theta / (2 - theta). Observed errors sit below that bound (random phases), so the
// order below is the bound's with a safety margin measured in tests/fmm.
Parameters parameters_for(double eps) {
  eps = std::clamp(eps, 1e-15, 1e-1);
  Parameters prm;
  prm.theta = 0.6;
  const double ratio = prm.theta / (2.0 - prm.theta);
  prm.order = std::clamp(static_cast<int>(std::ceil(std::log(eps) / std::log(ratio))) + 1, 4, 64);
  prm.leaf_size = 40;
  return prm;
}

}  // namespace mrf::fmm
