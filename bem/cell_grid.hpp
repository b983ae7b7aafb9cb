#pragma once
// A uniform grid of cells over a point set, for the O(N) neighbour queries of the
// near field and of the gap checks: every point within a radius of a centre.
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

namespace mrf::bem {

class CellGrid {
 public:
  /// Cells of side about `cell` (grown if the grid would exceed ~4 cells per point).
  CellGrid(std::span<const std::complex<double>> points, double cell);

  /// Calls f(i) for every point i with |points[i] - c| <= r, in increasing i within
  /// each cell (cells in row order).
  template <class F>
  void for_each_within(std::complex<double> c, double r, F&& f) const {
    if (points_.empty()) return;
    const int x0 = cell_x(c.real() - r), x1 = cell_x(c.real() + r);
    const int y0 = cell_y(c.imag() - r), y1 = cell_y(c.imag() + r);
    const double r2 = r * r;
    for (int cy = y0; cy <= y1; ++cy)
      for (int cx = x0; cx <= x1; ++cx) {
        const std::size_t id = std::size_t(cy) * nx_ + cx;
        for (std::uint32_t k = start_[id]; k < start_[id + 1]; ++k) {
          const std::uint32_t i = order_[k];
          if (std::norm(points_[i] - c) <= r2) f(i);
        }
      }
  }

  double cell() const { return h_; }

 private:
  int cell_x(double x) const;
  int cell_y(double y) const;
  std::span<const std::complex<double>> points_;
  double x0_ = 0, y0_ = 0, h_ = 1;
  int nx_ = 1, ny_ = 1;
  std::vector<std::uint32_t> start_, order_;
};

}  // namespace mrf::bem
