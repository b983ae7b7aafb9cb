#pragma once
// Accuracy -> FMM parameters. Users give a relative accuracy eps; the expansion order,
// the leaf size and the acceptance parameter theta are chosen from it (as FMM3D's eps
// or ESPResSo's accuracy=). The choices come from measured errors and timings
// (perf/RESULTS.md); every eps in [1e-14, 1e-2] is covered by tests/fmm.
namespace mrf::fmm {

struct Parameters {
  int order = 0;      ///< number of expansion terms p
  int leaf_size = 0;  ///< a cell with more sources or targets than this is split
  double theta = 0;   ///< convergence ratio of an accepted M2L (interaction_lists.hpp)
};

/// Parameters for a target relative accuracy eps (clamped to [1e-15, 1e-1]).
Parameters parameters_for(double eps);

/// The expansion terms for accuracy eps at acceptance parameter theta (at least 4).
int order_for(double eps, double theta);
/// The same from order_log(eps) (= log(eps / 0.1), eps clamped as there), for callers that
/// ask at one accuracy for many ratios: one logarithm each instead of two.
double order_log(double eps);
int order_for_log(double log_eps, double theta);

}  // namespace mrf::fmm
