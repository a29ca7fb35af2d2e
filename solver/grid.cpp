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

void UniformGrid::build(std::span<const Vec3> points, int threads) {
  const std::size_t n = points.size();
  const long count_n = static_cast<long>(n);
  const Vec3* pts = points.data();
  // Non-finite points are left out of the box (the step checks report them).
  float lx = INFINITY, ly = INFINITY, lz = INFINITY, hx = -INFINITY, hy = -INFINITY,
        hz = -INFINITY;
#pragma omp parallel for num_threads(threads) if (count_n > 16384) \
    reduction(min : lx, ly, lz) reduction(max : hx, hy, hz)
  for (long i = 0; i < count_n; ++i) {
    const Vec3 p = pts[i];
    if (!is_finite(p)) continue;
    lx = std::min(lx, p.x), ly = std::min(ly, p.y), lz = std::min(lz, p.z);
    hx = std::max(hx, p.x), hy = std::max(hy, p.y), hz = std::max(hz, p.z);
  }
  const bool any = lx <= hx;
  Vec3 lo = any ? Vec3{lx, ly, lz} : Vec3{}, hi = any ? Vec3{hx, hy, hz} : Vec3{};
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
  uint32_t* cell_of = cell_of_.data();
#pragma omp parallel for num_threads(threads) if (count_n > 16384)
  for (long i = 0; i < count_n; ++i) {
    int c[3];
    cell_coords(pts[i], c);
    cell_of[i] = static_cast<uint32_t>((std::size_t(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0]);
  }
  for (std::size_t i = 0; i < n; ++i) ++start_[cell_of[i] + 1];
  std::partial_sum(start_.begin(), start_.end(), start_.begin());
  sorted_.resize(n);
  // start_[k] serves as cell k's fill cursor, which leaves it at the cell's end, which is cell
  // k + 1's start: one shift restores it (no second array of cells).
  for (std::size_t i = 0; i < n; ++i) sorted_[start_[cell_of[i]]++] = static_cast<uint32_t>(i);
  std::copy_backward(start_.begin(), start_.end() - 1, start_.end());
  start_[0] = 0;
}

void UniformGrid::mark_reordered() {
  std::iota(sorted_.begin(), sorted_.end(), 0u);
}

void UniformGrid::drop_order() {
  std::vector<uint32_t>().swap(sorted_);
  std::vector<uint32_t>().swap(cell_of_);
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
