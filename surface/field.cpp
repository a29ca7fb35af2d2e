#include "surface/field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "solver/grid.h"
#include "solver/kernels.h"

namespace sph {

namespace {

constexpr int kBlock = 32;  // samples per block edge: 128 KiB of floats, a few per particle

// Samples [lo, hi] on one axis within `radius` (grid units) of q, clipped to [0, n - 1].
void sample_range(float q, float radius, int n, int& lo, int& hi) {
  lo = std::max(0, int(std::ceil(q - radius)));
  hi = std::min(n - 1, int(std::floor(q + radius)));
}

// One value per particle, or one for all.
float each(std::span<const float> v, std::size_t j) {
  return v.size() == 1 ? v[0] : v[j];
}

}  // namespace

ScalarGrid splat_volume_fraction(std::span<const Vec3> positions, std::span<const float> volumes,
                                 std::span<const float> radii, double cell, int threads, int pad,
                                 std::size_t max_samples, SplatStats* stats) {
  ScalarGrid g;
  g.cell = cell;
  const std::size_t n = positions.size();
  if (stats) *stats = {};
  if (n == 0) return g;
  if (!(cell > 0) || pad < 1)
    throw std::invalid_argument("splat_volume_fraction: cell must be > 0 and pad >= 1");
  if ((volumes.size() != 1 && volumes.size() != n) || (radii.size() != 1 && radii.size() != n))
    throw std::invalid_argument(
        "splat_volume_fraction: need one volume and radius, or one each "
        "per particle");
  if (n > std::numeric_limits<uint32_t>::max())
    throw std::length_error("splat_volume_fraction: more than 2^32 particles");
  float support = 0;
  for (float r : radii) {
    if (!(r > 0) || !std::isfinite(r))
      throw std::invalid_argument("splat_volume_fraction: kernel radii must be > 0");
    support = std::max(support, r);
  }

  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = positions[0][a];
  for (const Vec3& p : positions) {
    if (!is_finite(p))
      throw std::invalid_argument("splat_volume_fraction: a particle position is not finite");
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], double(p[a])), hi[a] = std::max(hi[a], double(p[a]));
  }
  double samples = 1;
  for (int a = 0; a < 3; ++a) {
    // Samples at (k + 1/2) cell: see field.h.
    const double first = std::floor((lo[a] - support) / cell - 0.5) - pad;
    const double last = std::ceil((hi[a] + support) / cell - 0.5) + pad;
    g.origin[a] = (first + 0.5) * cell;
    samples *= last - first + 1;
    if (samples > double(max_samples))
      throw std::length_error("the surface grid would need more than " +
                              std::to_string(max_samples) +
                              " samples: the particles spread too far for this cell size");
    g.dims[a] = int(last - first + 1);
  }
  g.values.assign(g.size(), 0.0f);

  // Everything below is in grid units (cell = 1): positions stay small and exact enough in float
  // wherever the fluid sits. W(r) = C (H^2 - r^2)^3 = C cell^6 (Hc^2 - rc^2)^3.
  std::vector<float> q(3 * n), hc(n), amp(n);
  for (std::size_t j = 0; j < n; ++j) {
    for (int a = 0; a < 3; ++a)
      q[3 * j + a] = float((double(positions[j][a]) - g.origin[a]) / cell);
    const float h = each(radii, j);
    hc[j] = float(h / cell);
    amp[j] =
        float(double(KernelsMuller2003(h).poly6_constant()) * std::pow(cell, 6) * each(volumes, j));
  }

  // Bin (block, particle) pairs by block with a counting sort that keeps particle order.
  int nb[3];
  for (int a = 0; a < 3; ++a) nb[a] = (g.dims[a] + kBlock - 1) / kBlock;
  const std::size_t blocks = std::size_t(nb[0]) * nb[1] * nb[2];
  std::vector<std::size_t> start(blocks + 1, 0);
  auto for_each_block = [&](std::size_t j, auto&& f) {
    int b0[3], b1[3];
    for (int a = 0; a < 3; ++a) {
      int s0, s1;
      sample_range(q[3 * j + a], hc[j], g.dims[a], s0, s1);
      b0[a] = s0 / kBlock, b1[a] = s1 / kBlock;
    }
    for (int z = b0[2]; z <= b1[2]; ++z)
      for (int y = b0[1]; y <= b1[1]; ++y)
        for (int x = b0[0]; x <= b1[0]; ++x) f((std::size_t(z) * nb[1] + y) * nb[0] + x);
  };
  for (std::size_t j = 0; j < n; ++j) for_each_block(j, [&](std::size_t b) { ++start[b + 1]; });
  for (std::size_t b = 0; b < blocks; ++b) start[b + 1] += start[b];
  std::vector<uint32_t> members(start[blocks]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t j = 0; j < n; ++j)
      for_each_block(j, [&](std::size_t b) { members[fill[b]++] = uint32_t(j); });
  }
  std::vector<std::size_t> touched;
  for (std::size_t b = 0; b < blocks; ++b)
    if (start[b + 1] > start[b]) touched.push_back(b);
  if (stats) *stats = {blocks, touched.size(), members.size()};

  float* const values = g.values.data();
#pragma omp parallel for schedule(dynamic) num_threads(std::max(1, threads))
  for (std::size_t t = 0; t < touched.size(); ++t) {
    const std::size_t b = touched[t];
    const int bx = int(b % nb[0]), by = int(b / nb[0] % nb[1]), bz = int(b / nb[0] / nb[1]);
    const int blo[3] = {bx * kBlock, by * kBlock, bz * kBlock};
    const int bhi[3] = {std::min(g.dims[0], blo[0] + kBlock) - 1,
                        std::min(g.dims[1], blo[1] + kBlock) - 1,
                        std::min(g.dims[2], blo[2] + kBlock) - 1};
    for (std::size_t m = start[b]; m < start[b + 1]; ++m) {
      const uint32_t j = members[m];
      const float qx = q[3 * j], qy = q[3 * j + 1], qz = q[3 * j + 2];
      const float a = amp[j], h2 = hc[j] * hc[j];
      int r0[3], r1[3];
      for (int ax = 0; ax < 3; ++ax) {
        sample_range(q[3 * j + ax], hc[j], g.dims[ax], r0[ax], r1[ax]);
        r0[ax] = std::max(r0[ax], blo[ax]), r1[ax] = std::min(r1[ax], bhi[ax]);
      }
      for (int k = r0[2]; k <= r1[2]; ++k) {
        const float dz = float(k) - qz, rz = dz * dz;
        if (rz >= h2) continue;
        for (int y = r0[1]; y <= r1[1]; ++y) {
          const float dy = float(y) - qy, rem = h2 - rz - dy * dy;
          if (rem <= 0) continue;
          // The whole row of the support's bounding box, masked: a row holds a few samples, and
          // clipping it to the ball's chord (a sqrt, a ceil, a floor) costs more than the
          // samples it saves; the masked loop vectorises.
          float* row = values + g.index(0, y, k);
          for (int i = r0[0]; i <= r1[0]; ++i) {
            const float dx = float(i) - qx, d = std::max(rem - dx * dx, 0.0f);
            row[i] += a * d * d * d;
          }
        }
      }
    }
  }
  return g;
}

std::vector<float> adaptive_radii(std::span<const Vec3> positions, std::span<const float> volumes,
                                  float support, float isolated_support, int threads) {
  const std::size_t n = positions.size();
  std::vector<float> radii(n, support);
  if (n == 0 || !(isolated_support < support)) return radii;
  if (volumes.size() != 1 && volumes.size() != n)
    throw std::invalid_argument("adaptive_radii: need one volume, or one per particle");
  constexpr double kFull = 0.4;  // f_j from which a particle keeps the full radius
  const KernelsMuller2003 w(support);
  UniformGrid grid(support);
  grid.build(positions);
#pragma omp parallel for schedule(static) num_threads(std::max(1, threads))
  for (std::size_t j = 0; j < n; ++j) {
    const double f0 = double(each(volumes, j)) * w.poly6(0.0f);
    if (f0 >= kFull) continue;  // a lone particle already peaks high enough
    // Each particle sums its own neighbours in the grid's fixed order, and stops once the kernel
    // is full enough (most particles, after a fraction of them): the result is the same.
    double f = 0;
    const Vec3 x = positions[j];
    grid.for_each_run(x, [&](uint32_t b, uint32_t e) {
      for (uint32_t m = b; m < e && f < kFull; ++m) {
        const uint32_t k = grid.order()[m];
        f += double(each(volumes, k)) * w.poly6(length2(x - positions[k]));
      }
    });
    const double t = std::clamp((f - f0) / (kFull - f0), 0.0, 1.0);
    radii[j] = float(isolated_support + (support - isolated_support) * t * t * (3 - 2 * t));
  }
  return radii;
}

}  // namespace sph
