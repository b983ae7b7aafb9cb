#include <algorithm>
#include <cmath>
#include <mrfluid/fmm/parameters.hpp>

namespace mrf::fmm {

// Every accepted M2L converges at least like theta^p (interaction_lists.hpp), so p terms
// give a relative error of about theta^p; one term of margin covers the constants
// (measured in tests/engine/test_fmm_accuracy.cpp on all distributions).
Parameters parameters_for(double eps) {
  eps = std::clamp(eps, 1e-15, 1e-1);
  Parameters prm;
  prm.theta = 0.45;
  prm.order =
      std::clamp(static_cast<int>(std::ceil(std::log(eps) / std::log(prm.theta))) + 1, 4, 64);
  prm.leaf_size = 40;
  return prm;
}

}  // namespace mrf::fmm
