#include "solver/grid.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace sph {

UniformGrid::UniformGrid(float radius, int subdivisions, std::size_t max_cells)
    : radius_(radius), reach_(subdivisions), max_cells_(std::max<std::size_t>(max_cells, 1)) {
  if (!(radius > 0.0f)) throw std::invalid_argument("UniformGrid: radius must be > 0");
  if (subdivisions != 1 && subdivisions != 2)
    throw std::invalid_argument("UniformGrid: subdivisions must be 1 or 2");
}

void UniformGrid::build(std::span<const Vec3> points) {
  const std::size_t n = points.size();
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  bool any = false;
  for (const Vec3& p : points) {
    if (!is_finite(p)) continue;
    if (!any) {
      lo = hi = p;
      any = true;
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  for (int a = 0; a < 3; ++a) lo_[a] = lo[a];
  // The cell is the radius unless that would need more than max_cells_ cells.
  double cell = double(radius_) / reach_ * (1.0 + 1e-5);
  auto count = [&](double c) {
    double total = 1;
    for (int a = 0; a < 3; ++a) total *= std::floor((hi[a] - lo[a]) / c) + 1;
    return total;
  };
  while (count(cell) > static_cast<double>(max_cells_)) cell *= 1.26;  // ~2^(1/3): halves cells
  cell_ = cell;
  inv_cell_ = 1.0 / cell_;
  for (int a = 0; a < 3; ++a)
    dims_[a] = static_cast<int>(std::floor((double(hi[a]) - lo_[a]) * inv_cell_)) + 1;
  const std::size_t cells = std::size_t(dims_[0]) * dims_[1] * dims_[2];

  start_.assign(cells + 1, 0);
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    cell_coords(points[i], c);
    const uint32_t k =
        static_cast<uint32_t>((std::size_t(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0]);
    cell_of_[i] = k;
    ++start_[k + 1];
  }
  std::partial_sum(start_.begin(), start_.end(), start_.begin());
  sorted_.resize(n);
  std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) sorted_[fill[cell_of_[i]]++] = static_cast<uint32_t>(i);
}

void UniformGrid::mark_reordered() {
  std::iota(sorted_.begin(), sorted_.end(), 0u);
}

std::size_t UniformGrid::memory_bytes() const {
  return (start_.capacity() + sorted_.capacity() + cell_of_.capacity()) * sizeof(uint32_t);
}

std::vector<uint32_t> brute_force_neighbors(std::span<const Vec3> points, uint32_t i,
                                            float radius) {
  std::vector<uint32_t> out;
  for (uint32_t j = 0; j < points.size(); ++j)
    if (j != i && length2(points[i] - points[j]) < radius * radius) out.push_back(j);
  return out;
}

}  // namespace sph
