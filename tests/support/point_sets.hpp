#pragma once
// Point distributions shared by the FMM tests and benchmarks: uniform in a square, on
// many small circles (the boundary-element workload), tight clusters, a line, and a
// 1000:1 box. Deterministic for a given seed.
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace mrf::testing {

struct PointSet {
  std::vector<double> x, y;
  std::size_t size() const { return x.size(); }
};

PointSet make_points(const std::string& dist, std::size_t n, std::uint64_t seed);

}  // namespace mrf::testing
