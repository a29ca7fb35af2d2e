#include "surface/field.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "shapes.h"
#include "solver/kernels.h"

namespace sph {
namespace {

constexpr float kS = 0.1f;  // particle spacing, m

// The ripple of a lattice's phi shrinks fast with the kernel radius: measured +-1.6% for 2 s,
// 0.5% for 2.5 s, 0.2% for 3 s, 10% for 1.5 s.
TEST(VolumeFraction, IsOneInsideALatticeOfParticleVolumes) {
  const auto p = test::lattice_block({0, 0, 0}, 16, 16, 16, kS);
  const float vol = kS * kS * kS, h = 2 * kS;
  const ScalarGrid g = splat_volume_fraction(p, std::span(&vol, 1), std::span(&h, 1), 0.5 * kS, 1);
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) {
        const double x[3] = {g.origin[0] + i * g.cell, g.origin[1] + j * g.cell,
                             g.origin[2] + k * g.cell};
        // Farther than h from the block's faces [0, 1.6]: the kernel sees only fluid.
        bool deep = true;
        for (double c : x) deep = deep && c > h && c < 16 * kS - h;
        if (!deep) continue;
        lo = std::min(lo, double(g.value(i, j, k)));
        hi = std::max(hi, double(g.value(i, j, k)));
      }
  EXPECT_NEAR(lo, 1.0, 0.02);
  EXPECT_NEAR(hi, 1.0, 0.02);
}

TEST(VolumeFraction, IntegratesToTheParticlesVolume) {
  auto p = test::lattice_block({0, 0, 0}, 6, 5, 4, kS);
  test::jitter(p, 0.3f * kS);
  std::vector<float> vol(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) vol[j] = (0.5f + 0.01f * float(j)) * 1e-3f;
  std::vector<float> radii(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) radii[j] = (1.5f + 0.02f * float(j % 20)) * kS;
  const ScalarGrid g = splat_volume_fraction(p, vol, radii, 0.25 * kS, 1);
  double integral = 0, total = 0;
  for (float v : g.values) integral += v;
  integral *= g.cell * g.cell * g.cell;
  for (float v : vol) total += v;
  EXPECT_NEAR(integral / total, 1.0, 2e-3);
}

TEST(VolumeFraction, BorderSamplesAreZero) {
  auto p = test::lattice_block({-0.3f, 0.2f, 5.0f}, 7, 3, 5, kS);
  test::jitter(p, 0.2f * kS);
  const float vol = 1e-3f;
  const float h = 0.25f;
  const ScalarGrid g = splat_volume_fraction(p, std::span(&vol, 1), std::span(&h, 1), 0.04, 1);
  std::size_t border = 0;
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) {
        const bool on = i == 0 || j == 0 || k == 0 || i == g.dims[0] - 1 || j == g.dims[1] - 1 ||
                        k == g.dims[2] - 1;
        if (!on) continue;
        ++border;
        ASSERT_EQ(g.value(i, j, k), 0.0f) << i << " " << j << " " << k;
      }
  EXPECT_GT(border, 0u);
  // Samples sit at (k + 1/2) cell, whatever the particles.
  for (double o : g.origin) EXPECT_NEAR(o / g.cell - 0.5, std::round(o / g.cell - 0.5), 1e-9);
}

TEST(VolumeFraction, EqualsTheBruteForceSum) {
  auto p = test::lattice_block({0, 0, 0}, 5, 4, 6, kS);
  test::jitter(p, 0.45f * kS);
  std::vector<float> vol(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) vol[j] = 1e-3f * (1 + float(j % 7) / 7);
  const float h = 0.23f;
  std::vector<float> radii(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) radii[j] = h * (0.5f + float(j % 11) / 20);
  const ScalarGrid g = splat_volume_fraction(p, vol, radii, 0.037, 2);
  double worst = 0;
  for (int k = 0; k < g.dims[2]; ++k)
    for (int j = 0; j < g.dims[1]; ++j)
      for (int i = 0; i < g.dims[0]; ++i) {
        const Vec3 x{float(g.origin[0] + i * g.cell), float(g.origin[1] + j * g.cell),
                     float(g.origin[2] + k * g.cell)};
        double sum = 0;
        for (std::size_t n = 0; n < p.size(); ++n)
          sum += vol[n] * KernelsMuller2003(radii[n]).poly6(length2(x - p[n]));
        worst = std::max(worst, std::abs(sum - g.value(i, j, k)));
      }
  EXPECT_LT(worst, 1e-5);  // phi is O(1): float rounding of positions and sums
}

TEST(VolumeFraction, SameBitsOnOneAndTwoThreads) {
  auto p = test::lattice_block({0, 0, 0}, 40, 12, 30, kS);  // many 32^3 blocks
  test::jitter(p, 0.4f * kS);
  const float vol = kS * kS * kS;
  const std::vector<float> ra = adaptive_radii(p, std::span(&vol, 1), 2 * kS, kS, 1);
  const std::vector<float> rb = adaptive_radii(p, std::span(&vol, 1), 2 * kS, kS, 2);
  EXPECT_TRUE(ra == rb);
  SplatStats stats;
  const ScalarGrid a = splat_volume_fraction(p, std::span(&vol, 1), ra, 0.5 * kS, 1, 2,
                                             std::size_t(1) << 29, &stats);
  const ScalarGrid b = splat_volume_fraction(p, std::span(&vol, 1), rb, 0.5 * kS, 2);
  EXPECT_GT(stats.blocks_touched, 4u);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)), 0);
}

TEST(VolumeFraction, TouchesOnlyBlocksNearParticles) {
  // Two particles far apart: the grid spans both, but only the blocks around them are computed.
  const std::vector<Vec3> p = {{0, 0, 0}, {10, 10, 10}};
  const float vol = 1e-3f, h = 0.2f;
  SplatStats stats;
  const ScalarGrid g = splat_volume_fraction(p, std::span(&vol, 1), std::span(&h, 1), 0.05, 1, 2,
                                             std::size_t(1) << 29, &stats);
  EXPECT_GT(stats.blocks, 100u);
  EXPECT_LE(stats.blocks_touched, 16u);
  EXPECT_THROW(splat_volume_fraction(p, std::span(&vol, 1), std::span(&h, 1), 0.01, 1),
               std::length_error);
}

TEST(AdaptiveRadii, ShrinkOnlyWhereNeighboursAreMissing) {
  // A 10^3 block and, far from it, a lone particle and a pair.
  auto p = test::lattice_block({0, 0, 0}, 10, 10, 10, kS);
  p.push_back({5, 5, 5});
  p.push_back({-5, 0, 0});
  p.push_back({-5 + kS, 0, 0});
  const float vol = kS * kS * kS;
  const std::vector<float> r = adaptive_radii(p, std::span(&vol, 1), 2 * kS, kS, 2);
  for (std::size_t j = 0; j < 1000; ++j) EXPECT_EQ(r[j], 2 * kS) << j;  // corners included
  EXPECT_NEAR(r[1000], kS, 1e-7f);                                      // alone
  EXPECT_GT(r[1001], kS);                                               // a pair: in between
  EXPECT_LT(r[1001], 2 * kS);
  EXPECT_EQ(r[1001], r[1002]);
  // Off when the isolated radius is the full one.
  const std::vector<float> off = adaptive_radii(p, std::span(&vol, 1), 2 * kS, 2 * kS, 1);
  EXPECT_TRUE(std::all_of(off.begin(), off.end(), [](float x) { return x == 2 * kS; }));
}

TEST(VolumeFraction, NoParticlesGiveAnEmptyGrid) {
  const float vol = 1, h = 0.2f;
  const ScalarGrid g = splat_volume_fraction({}, std::span(&vol, 1), std::span(&h, 1), 0.05, 1);
  EXPECT_EQ(g.size(), 0u);
  EXPECT_TRUE(g.values.empty());
}

}  // namespace
}  // namespace sph
