// Neighbour search on a uniform grid of cubic cells whose edge is radius / subdivisions (or
// more), so every neighbour of a point lies within `subdivisions` cells of its own.
//
// Like CompactNSearch it borrows the caller's positions rather than owning them. build() sorts
// particle indices by cell with a counting sort (O(n + cells)) and offers that order, so the
// caller can reorder its own arrays; after reorder the runs below are contiguous index ranges.
// Cells are numbered x-fastest, so the cells of a row are adjacent and a query is one
// contiguous run per row: 9 runs for 27 cells, 25 for 125.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "solver/vec3.h"

namespace sph {

class UniformGrid {
 public:
  // radius: the search radius (m). subdivisions: 1 for cells of edge radius (27 cells), 2 for
  // cells of radius / 2 (125 smaller cells: a volume of 15.6 radius^3 searched instead of 27,
  // so fewer candidates per neighbour). max_cells bounds memory when particles spread far
  // apart: cells then grow, which stays correct and only costs more candidates.
  explicit UniformGrid(float radius, int subdivisions = 2,
                       std::size_t max_cells = std::size_t(1) << 26);

  // Bins the points (bounding box recomputed every call). Coordinates may be negative.
  // threads: OpenMP threads for the bounding box and the cell numbers (the counting sort itself
  // is serial); the result does not depend on them.
  void build(std::span<const Vec3> points, int threads = 1);

  // Indices of the points in cell order; after the caller applies it with
  // Particles::permute, call mark_reordered() so runs index the arrays directly.
  std::span<const uint32_t> order() const { return sorted_; }
  void mark_reordered();
  // For a grid never rebuilt, after mark_reordered(): frees order() and the per-point cell
  // numbers (8 bytes per point). runs() and for_each_run() still work; for_each_neighbor and
  // order() do not, until the next build().
  void drop_order();

  // Up to this many runs per query: one per row of cells (5 x 5 when cells are radius / 2).
  static constexpr int kMaxRuns = 25;

  // The runs of sorted positions [begin[k], end[k]) that may hold neighbours of p, one per row
  // of cells along x. Positions in a run are order()[k]; after mark_reordered(), k itself.
  // Returns the number of runs. Plain arrays rather than a callback, so the caller's loops over a
  // run keep their accumulators in registers.
  int runs(Vec3 p, uint32_t (&begin)[kMaxRuns], uint32_t (&end)[kMaxRuns]) const {
    int c[3];
    cell_coords(p, c);
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = c[a] - reach_ > 0 ? c[a] - reach_ : 0;
      hi[a] = c[a] + reach_ < dims_[a] ? c[a] + reach_ : dims_[a] - 1;
    }
    int n = 0;
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const std::size_t row = (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0];
        const uint32_t b = start_[row + lo[0]], e = start_[row + hi[0] + 1];
        if (b < e) begin[n] = b, end[n++] = e;
      }
    return n;
  }
  template <class F>
  void for_each_run(Vec3 p, F&& f) const {
    uint32_t b[kMaxRuns], e[kMaxRuns];
    const int n = runs(p, b, e);
    for (int k = 0; k < n; ++k) f(b[k], e[k]);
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
  int reach_;  // cells searched on each side: the subdivisions
  std::size_t max_cells_;
  double cell_ = 0, inv_cell_ = 0;
  double lo_[3] = {0, 0, 0};
  int dims_[3] = {1, 1, 1};
  std::vector<uint32_t> start_;   // cell k holds sorted_[start_[k] .. start_[k+1])
  std::vector<uint32_t> sorted_;  // point indices in cell order
  std::vector<uint32_t> cell_of_;
};

// O(n^2) reference search: every j != i with |x_i - x_j| < radius, ascending. The test oracle.
std::vector<uint32_t> brute_force_neighbors(std::span<const Vec3> points, uint32_t i, float radius);

}  // namespace sph
