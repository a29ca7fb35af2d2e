// Neighbour search on a uniform grid of cubic cells whose edge is at least the search radius, so
// every neighbour of a point lies in its own cell or one of the 26 around it.
//
// Like CompactNSearch it borrows the caller's positions rather than owning them. build() sorts
// particle indices by cell with a counting sort (O(n + cells)) and offers that order, so the
// caller can reorder its own arrays; after reorder the runs below are contiguous index ranges.
// Cells are numbered x-fastest, so the three cells of a row are adjacent and a 27-cell query
// is 9 contiguous runs.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "solver/vec3.h"

namespace sph {

class UniformGrid {
 public:
  // radius: the search radius (m). max_cells bounds memory when particles spread far apart:
  // cells then grow beyond the radius, which stays correct and only costs more candidates.
  explicit UniformGrid(float radius, std::size_t max_cells = std::size_t(1) << 26);

  // Bins the points (bounding box recomputed every call). Coordinates may be negative.
  void build(std::span<const Vec3> points);

  // Indices of the points in cell order; after the caller applies it with
  // Particles::permute, call mark_reordered() so runs index the arrays directly.
  std::span<const uint32_t> order() const { return sorted_; }
  void mark_reordered();

  // Calls f(begin, end) for each run of sorted positions [begin, end) that may hold neighbours
  // of p: at most 9 runs. Positions in the run are order()[k]; after mark_reordered(), k itself.
  template <class F>
  void for_each_run(Vec3 p, F&& f) const {
    int c[3];
    cell_coords(p, c);
    const int x0 = c[0] > 0 ? c[0] - 1 : 0, x1 = c[0] + 1 < dims_[0] ? c[0] + 1 : c[0];
    for (int z = c[2] - 1; z <= c[2] + 1; ++z) {
      if (z < 0 || z >= dims_[2]) continue;
      for (int y = c[1] - 1; y <= c[1] + 1; ++y) {
        if (y < 0 || y >= dims_[1]) continue;
        const std::size_t row = (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0];
        const uint32_t b = start_[row + x0], e = start_[row + x1 + 1];
        if (b < e) f(b, e);
      }
    }
  }

  // Calls f(j, r2) for every point j (including one at p itself) with |p - x_j|^2 < radius^2.
  // points must be the span given to build().
  template <class F>
  void for_each_neighbor(std::span<const Vec3> points, Vec3 p, F&& f) const {
    const float r2max = radius_ * radius_;
    for_each_run(p, [&](uint32_t b, uint32_t e) {
      for (uint32_t k = b; k < e; ++k) {
        const uint32_t j = sorted_[k];
        const float r2 = length2(p - points[j]);
        if (r2 < r2max) f(j, r2);
      }
    });
  }

  float radius() const { return radius_; }
  double cell_size() const { return cell_; }
  std::size_t cell_count() const { return start_.empty() ? 0 : start_.size() - 1; }
  std::size_t memory_bytes() const;

 private:
  // In double, so rounding never puts a neighbour two cells away (cells are a hair wider than
  // the radius to cover the float rounding of distances).
  void cell_coords(Vec3 p, int c[3]) const {
    for (int a = 0; a < 3; ++a) {
      const double t = (double(p[a]) - lo_[a]) * inv_cell_;
      // !(t >= 0) also catches NaN; the step checks report such a particle separately.
      c[a] = !(t >= 0.0) ? 0 : (t >= double(dims_[a] - 1) ? dims_[a] - 1 : int(t));
    }
  }

  float radius_;
  std::size_t max_cells_;
  double cell_ = 0, inv_cell_ = 0;
  double lo_[3] = {0, 0, 0};
  int dims_[3] = {1, 1, 1};
  std::vector<uint32_t> start_;   // cell k holds sorted_[start_[k] .. start_[k+1])
  std::vector<uint32_t> sorted_;  // point indices in cell order
  std::vector<uint32_t> cell_of_;
};

// O(n^2) reference search: every j != i with |x_i - x_j| < radius, ascending. The test oracle.
std::vector<uint32_t> brute_force_neighbors(std::span<const Vec3> points, uint32_t i,
                                            float radius);

}  // namespace sph
