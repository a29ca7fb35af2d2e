// UniformGrid (solver/grid.h) against the brute-force oracle, on random and degenerate sets.
#include "solver/grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "solver/particles.h"

namespace sph {
namespace {

std::vector<Vec3> random_points(std::size_t n, uint32_t seed, Vec3 lo, Vec3 hi) {
  std::mt19937 rng(seed);
  std::vector<Vec3> p(n);
  for (Vec3& x : p)
    for (int a = 0; a < 3; ++a) x[a] = std::uniform_real_distribution<float>(lo[a], hi[a])(rng);
  return p;
}

// Grid neighbours of point i, j == i excluded, ascending; also checks that i itself is reported
// exactly once (the contract includes the point at p itself) and with r2 = 0.
std::vector<uint32_t> grid_neighbors(const UniformGrid& grid, std::span<const Vec3> points,
                                     uint32_t i) {
  std::vector<uint32_t> out;
  int self = 0;
  grid.for_each_neighbor(points, points[i], [&](uint32_t j, float r2) {
    EXPECT_LT(j, points.size());
    EXPECT_LT(r2, grid.radius() * grid.radius());
    if (j == i) {
      ++self;
      EXPECT_EQ(r2, 0.0f);
      return;
    }
    out.push_back(j);
  });
  EXPECT_EQ(self, 1) << "point " << i << " must be reported once as its own neighbour";
  std::sort(out.begin(), out.end());
  return out;
}

// Compares every point's neighbour set; returns the number of neighbour pairs seen, so callers
// can check that the set was not trivially empty.
std::size_t expect_same_as_brute_force(const UniformGrid& grid, std::span<const Vec3> points,
                                       const std::string& what) {
  std::size_t pairs = 0;
  for (uint32_t i = 0; i < points.size(); ++i) {
    const std::vector<uint32_t> expected = brute_force_neighbors(points, i, grid.radius());
    const std::vector<uint32_t> got = grid_neighbors(grid, points, i);
    EXPECT_EQ(got, expected) << what << ": point " << i << " at (" << points[i].x << ", "
                             << points[i].y << ", " << points[i].z << ")";
    if (got != expected) return pairs;  // one report per set is enough
    pairs += got.size();
  }
  return pairs;
}

// Both cell sizes the grid offers: the radius (27 cells searched) and half of it (125 cells).
constexpr int kSubdivisions[] = {1, 2};

TEST(Grid, MatchesBruteForceOnRandomSets) {
  const float radius = 0.1f;
  for (int sub : kSubdivisions)
    for (uint32_t seed : {1u, 2u, 3u}) {
      for (std::size_t n : {std::size_t(2), std::size_t(50), std::size_t(500), std::size_t(2000)}) {
        const auto pts =
            random_points(n, seed * 7919 + uint32_t(n), {0.2f, -0.3f, 1.0f}, {1.2f, 0.4f, 1.5f});
        UniformGrid grid(radius, sub);
        grid.build(pts);
        const std::size_t pairs =
            expect_same_as_brute_force(grid, pts,
                                       "subdivisions " + std::to_string(sub) + " seed " +
                                           std::to_string(seed) + " n " + std::to_string(n));
        if (n >= 500) {
          EXPECT_GT(pairs, n) << "the set should have many neighbour pairs";
        }
      }
    }
}

TEST(Grid, AllPointsInOneCell) {
  const float radius = 1.0f;
  // Within 0.15 radius: inside one cell of either size.
  const auto pts = random_points(300, 11, {5.0f, 5.0f, 5.0f}, {5.15f, 5.15f, 5.15f});
  for (int sub : kSubdivisions) {
    UniformGrid grid(radius, sub);
    grid.build(pts);
    EXPECT_EQ(grid.cell_count(), 1u);
    // Every point is every other point's neighbour.
    EXPECT_EQ(expect_same_as_brute_force(grid, pts, "one cell"), 300u * 299u);
  }
}

TEST(Grid, ManyCoincidentPoints) {
  const float radius = 0.25f;
  auto pts = random_points(200, 12, {0, 0, 0}, {2, 2, 2});
  const Vec3 a{1.0f, 1.0f, 1.0f}, b{0.3f, 1.7f, 0.1f};
  for (int k = 0; k < 150; ++k) pts.push_back(a);
  for (int k = 0; k < 50; ++k) pts.insert(pts.begin() + 3 * k, b);
  for (int sub : kSubdivisions) {
    UniformGrid grid(radius, sub);
    grid.build(pts);
    EXPECT_GT(expect_same_as_brute_force(grid, pts, "coincident"), 150u * 149u + 50u * 49u - 1);
  }
}

// Lattices whose coordinates are exact multiples of the radius: points sit on (or within rounding
// of) cell faces, and axis neighbours are exactly one radius apart, which is not "< radius".
TEST(Grid, PointsOnCellFaces) {
  for (float radius : {0.5f, 0.25f, 0.1f, 1.0f / 3.0f}) {
    std::vector<Vec3> pts;
    for (int i = -3; i <= 3; ++i)
      for (int j = -2; j <= 2; ++j)
        for (int k = 0; k <= 4; ++k)
          pts.push_back({float(i) * radius, float(j) * radius, float(k) * radius});
    // Points half a radius apart along x, on and between the faces.
    for (int i = -6; i <= 6; ++i) pts.push_back({float(i) * radius * 0.5f, radius, 2 * radius});
    for (int sub : kSubdivisions) {
      UniformGrid grid(radius, sub);
      grid.build(pts);
      expect_same_as_brute_force(grid, pts, "faces, radius " + std::to_string(radius));
    }
  }
  // With an exactly representable radius the lattice distances are exact: the axis neighbours
  // at distance == radius are not neighbours, the half-spaced points are.
  const float radius = 0.5f;
  const std::vector<Vec3> line = {{0, 0, 0}, {0.5f, 0, 0}, {1.0f, 0, 0}, {0.25f, 0, 0}};
  for (int sub : kSubdivisions) {
    UniformGrid grid(radius, sub);
    grid.build(line);
    EXPECT_EQ(grid_neighbors(grid, line, 0), (std::vector<uint32_t>{3}));
    EXPECT_EQ(grid_neighbors(grid, line, 3), (std::vector<uint32_t>{0, 1}));
    expect_same_as_brute_force(grid, line, "line");
  }
}

TEST(Grid, NegativeCoordinates) {
  for (int sub : kSubdivisions) {
    for (uint32_t seed : {21u, 22u}) {
      const auto pts = random_points(1000, seed, {-10.0f, -7.5f, -3.0f}, {-8.0f, -6.5f, -2.0f});
      UniformGrid grid(0.15f, sub);
      grid.build(pts);
      EXPECT_GT(expect_same_as_brute_force(grid, pts, "negative"), 1000u);
    }
    // Straddling zero.
    const auto pts = random_points(1000, 23, {-0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, 0.5f});
    UniformGrid grid(0.12f, sub);
    grid.build(pts);
    EXPECT_GT(expect_same_as_brute_force(grid, pts, "around zero"), 1000u);
  }
}

// Clusters far apart in a huge box: the cell count is capped, so cells become larger than the
// radius, and the search must still return exactly the points within the radius.
TEST(Grid, HugeExtentWithCappedCells) {
  std::vector<Vec3> pts;
  uint32_t seed = 31;
  for (Vec3 c : {Vec3{-5000, -5000, -5000}, Vec3{5000, 5000, 5000}, Vec3{0, 0, 0},
                 Vec3{-5000, 4999, 0}, Vec3{1.5f, 0, 0}}) {
    const auto cluster = random_points(200, seed++, c - Vec3{2, 2, 2}, c + Vec3{2, 2, 2});
    pts.insert(pts.end(), cluster.begin(), cluster.end());
  }
  for (int sub : kSubdivisions) {
    for (std::size_t max_cells : {std::size_t(1), std::size_t(8), std::size_t(1000)}) {
      const float radius = 1.0f;
      UniformGrid grid(radius, sub, max_cells);
      grid.build(pts);
      EXPECT_LE(grid.cell_count(), max_cells);
      EXPECT_GT(grid.cell_size(), 100.0 * radius) << "the cap should have forced big cells";
      const std::string what =
          "subdivisions " + std::to_string(sub) + " capped at " + std::to_string(max_cells);
      EXPECT_GT(expect_same_as_brute_force(grid, pts, what), pts.size());
    }
    // The default cap keeps cells at radius / subdivisions for a moderate extent.
    UniformGrid grid(1.0f, sub);
    grid.build(std::span<const Vec3>(pts).subspan(800));  // the cluster near (1.5, 0, 0)
    EXPECT_GE(grid.cell_size(), 1.0 / sub);
    EXPECT_LT(grid.cell_size(), 1.001 / sub);
  }
}

TEST(Grid, SinglePoint) {
  const std::vector<Vec3> pts = {{-3.0f, 2.0f, 7.0f}};
  UniformGrid grid(0.5f, 2);
  grid.build(pts);
  EXPECT_TRUE(grid_neighbors(grid, pts, 0).empty());
  EXPECT_TRUE(brute_force_neighbors(pts, 0, 0.5f).empty());
  ASSERT_EQ(grid.order().size(), 1u);
  EXPECT_EQ(grid.order()[0], 0u);
  // A query next to the point finds it; one far away does not.
  int found = 0;
  grid.for_each_neighbor(pts, Vec3{-3.2f, 2.1f, 7.0f}, [&](uint32_t j, float) {
    EXPECT_EQ(j, 0u);
    ++found;
  });
  EXPECT_EQ(found, 1);
  grid.for_each_neighbor(pts, Vec3{-2.0f, 2.0f, 7.0f}, [&](uint32_t, float) { ++found; });
  EXPECT_EQ(found, 1);
}

TEST(Grid, EmptySet) {
  const std::vector<Vec3> pts;
  UniformGrid grid(0.5f);
  grid.build(pts);
  EXPECT_TRUE(grid.order().empty());
  int calls = 0;
  grid.for_each_neighbor(pts, Vec3{0, 0, 0}, [&](uint32_t, float) { ++calls; });
  grid.for_each_run(Vec3{1, 2, 3}, [&](uint32_t, uint32_t) { ++calls; });
  EXPECT_EQ(calls, 0);
  // Rebuilding on a non-empty set afterwards works as usual.
  const auto more = random_points(100, 41, {0, 0, 0}, {1, 1, 1});
  grid.build(more);
  expect_same_as_brute_force(grid, more, "after empty");
}

TEST(Grid, RebuildAfterPointsMove) {
  auto pts = random_points(800, 51, {0, 0, 0}, {1, 1, 1});
  UniformGrid grid(0.1f, 2);
  grid.build(pts);
  expect_same_as_brute_force(grid, pts, "first");
  // Spread the points to a different box: the bounding box and cells must follow.
  for (Vec3& p : pts) p = p * 3.0f - Vec3{4, 4, 4};
  grid.build(pts);
  EXPECT_GT(expect_same_as_brute_force(grid, pts, "moved"), 0u);
}

TEST(Grid, OrderIsAPermutationSortedByCell) {
  const auto pts = random_points(1500, 61, {0, 0, 0}, {1, 2, 0.5f});
  UniformGrid grid(0.1f, 2);
  grid.build(pts);
  std::vector<uint32_t> order(grid.order().begin(), grid.order().end());
  ASSERT_EQ(order.size(), pts.size());
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  std::vector<uint32_t> iota(pts.size());
  std::iota(iota.begin(), iota.end(), 0u);
  EXPECT_EQ(sorted, iota);
}

// After the caller reorders its arrays by order() and calls mark_reordered(), the runs index the
// reordered positions directly, and still cover exactly the brute-force neighbours.
TEST(Grid, RunsIndexPermutedArraysAfterMarkReordered) {
  for (int sub : kSubdivisions)
    for (uint32_t seed : {71u, 72u}) {
      Particles p;
      for (const Vec3& x : random_points(1200, seed, {-1, 0, 0}, {1, 0.8f, 0.6f}))
        p.add(x, Vec3{x.z, x.x, x.y});
      const std::vector<Vec3> before = p.position;
      const float radius = 0.13f;
      UniformGrid grid(radius, sub);
      grid.build(p.position);
      p.permute(grid.order());
      grid.mark_reordered();
      // The permutation really moved particles (the random input is not in cell order).
      std::size_t moved = 0;
      for (std::size_t i = 0; i < p.size(); ++i) moved += p.id[i] != int32_t(i);
      EXPECT_GT(moved, p.size() / 2);

      std::size_t pairs = 0;
      for (uint32_t i = 0; i < p.size(); ++i) {
        EXPECT_EQ(p.position[i], before[p.id[i]]);
        std::vector<uint32_t> got;
        int runs = 0;
        uint32_t last_end = 0;
        grid.for_each_run(p.position[i], [&](uint32_t b, uint32_t e) {
          ++runs;
          EXPECT_LT(b, e);
          EXPECT_LE(e, p.size());
          EXPECT_GE(b, last_end) << "runs must not overlap";
          last_end = e;
          for (uint32_t k = b; k < e; ++k)
            if (k != i && length2(p.position[i] - p.position[k]) < radius * radius)
              got.push_back(k);
        });
        // One run per row of cells: 3 x 3 rows for cells of the radius, 5 x 5 for half of it.
        EXPECT_LE(runs, sub == 1 ? 9 : 25);
        EXPECT_LE(runs, UniformGrid::kMaxRuns);
        std::sort(got.begin(), got.end());
        const auto expected = brute_force_neighbors(p.position, i, radius);
        ASSERT_EQ(got, expected) << "seed " << seed << " particle " << i;
        pairs += got.size();
      }
      EXPECT_GT(pairs, p.size());
      // for_each_neighbor on the permuted positions agrees too.
      expect_same_as_brute_force(grid, p.position, "permuted, seed " + std::to_string(seed));
    }
}

TEST(Grid, RejectsNonPositiveRadius) {
  EXPECT_THROW(UniformGrid(0.0f), std::invalid_argument);
  EXPECT_THROW(UniformGrid(-1.0f), std::invalid_argument);
  EXPECT_THROW(UniformGrid(1.0f, 0), std::invalid_argument);
  EXPECT_THROW(UniformGrid(1.0f, 3), std::invalid_argument);
}

}  // namespace
}  // namespace sph
