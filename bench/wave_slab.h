// The synthetic frame both surface benchmarks surface: lattice columns of a slab 2 nz wide and
// 1 nz deep whose height follows a wave, jittered by 0.1 spacing so the particles are no lattice
// (as a dam break looks once it has collapsed); about n particles.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "solver/vec3.h"

namespace sph::bench {

constexpr float kSpacing = 0.01f;  // m

inline std::vector<Vec3> wave_slab(std::size_t n) {
  const int nz = std::max(4, int(std::cbrt(double(n) / 1.0)));  // x: 2 nz, y: ~nz / 2
  const int nx = 2 * nz;
  std::vector<Vec3> p;
  uint32_t state = 1;
  auto jitter = [&] {
    state = state * 1664525u + 1013904223u;
    return (float(state >> 8) / float(1 << 24) - 0.5f) * 0.2f * kSpacing;
  };
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      const double x = double(i) / nx, z = double(k) / nz;
      const int height =
          int(nz * (0.5 + 0.2 * std::sin(2 * std::numbers::pi * (1.5 * x + 0.5 * z))));
      for (int j = 0; j < height; ++j)
        p.push_back({(float(i) + 0.5f) * kSpacing + jitter(),
                     (float(j) + 0.5f) * kSpacing + jitter(),
                     (float(k) + 0.5f) * kSpacing + jitter()});
    }
  return p;
}

}  // namespace sph::bench
