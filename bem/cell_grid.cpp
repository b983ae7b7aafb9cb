#include <algorithm>
#include <cmath>
#include <mrfluid/bem/cell_grid.hpp>

namespace mrf::bem {

CellGrid::CellGrid(std::span<const std::complex<double>> points, double cell) : points_(points) {
  if (points.empty()) return;
  double xmin = points[0].real(), xmax = xmin, ymin = points[0].imag(), ymax = ymin;
  for (const auto& p : points) {
    xmin = std::min(xmin, p.real()), xmax = std::max(xmax, p.real());
    ymin = std::min(ymin, p.imag()), ymax = std::max(ymax, p.imag());
  }
  h_ = cell > 0 ? cell : 1;
  const double max_cells = 4.0 * points.size() + 16;
  while ((xmax - xmin) / h_ * (ymax - ymin) / h_ > max_cells) h_ *= 2;
  x0_ = xmin, y0_ = ymin;
  nx_ = int((xmax - xmin) / h_) + 1;
  ny_ = int((ymax - ymin) / h_) + 1;
  std::vector<std::uint32_t> id(points.size());
  start_.assign(std::size_t(nx_) * ny_ + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    id[i] = std::uint32_t(cell_y(points[i].imag())) * nx_ + cell_x(points[i].real());
    ++start_[id[i] + 1];
  }
  for (std::size_t c = 0; c + 1 < start_.size(); ++c) start_[c + 1] += start_[c];
  order_.resize(points.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) order_[fill[id[i]]++] = std::uint32_t(i);
}

int CellGrid::cell_x(double x) const {
  return int(std::clamp(std::floor((x - x0_) / h_), 0.0, double(nx_ - 1)));
}
int CellGrid::cell_y(double y) const {
  return int(std::clamp(std::floor((y - y0_) / h_), 0.0, double(ny_ - 1)));
}

}  // namespace mrf::bem
