#include <algorithm>
#include <cmath>
#include <mrfluid/fmm/parameters.hpp>

namespace mrf::fmm {

// Every accepted M2L converges at least like theta^p (interaction_lists.hpp). Measured
// on five distributions (perf/RESULTS.md, "choice of order"), the largest relative error
// of potential and gradient is about 0.03 theta^p: random phases cancel most of the
// worst-case bound. The order asks for 0.1 theta^p <= eps, a margin of three or more.
int order_for(double eps, double theta) {
  return order_for_log(order_log(eps), theta);
}

double order_log(double eps) {
  return std::log(std::clamp(eps, 1e-15, 1e-1) / 0.1);
}

int order_for_log(double log_eps, double theta) {
  return std::clamp(static_cast<int>(std::ceil(log_eps / std::log(theta))), 4, 64);
}

Parameters parameters_for(double eps) {
  Parameters prm;
  prm.theta = 0.5;
  prm.order = order_for(eps, prm.theta);
  prm.leaf_size = 40;
  return prm;
}

}  // namespace mrf::fmm
