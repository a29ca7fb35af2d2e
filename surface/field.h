// The particles' volume-fraction field, sampled on a regular grid around them:
//
//   phi(x) = sum_j V_j W(x - x_j),   V_j = m_j / rho_j  (m^3),
//
// the SPH interpolant of the constant 1 (Müller, Charypar & Gross, "Particle-Based Fluid
// Simulation for Interactive Applications", SCA 2003, eq. 3 with A = 1), with W their poly6
// kernel (solver/kernels.h; support radius H, W = 0 beyond H). phi is dimensionless: about 1
// inside the fluid, 0 farther than H from every particle. Where the fluid is a lattice of pitch
// s with V = s^3, phi falls through 1/2 where the particles' volume N s^3 ends: half a spacing
// beyond the outer layer of a flat face.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "solver/vec3.h"

namespace sph {

// Samples of a scalar on a regular grid: value(i, j, k) at origin + (i, j, k) * cell.
struct ScalarGrid {
  double origin[3] = {0, 0, 0};  // m: position of sample (0, 0, 0)
  double cell = 0;               // m: distance between neighbouring samples
  int dims[3] = {0, 0, 0};       // samples per axis
  std::vector<float> values;     // dims[0] * dims[1] * dims[2], x fastest

  std::size_t size() const { return std::size_t(dims[0]) * dims[1] * dims[2]; }
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(k) * dims[1] + j) * dims[0] + i;
  }
  float value(int i, int j, int k) const { return values[index(i, j, k)]; }
};

struct SplatStats {
  std::size_t blocks = 0;          // blocks of 32^3 samples in the grid
  std::size_t blocks_touched = 0;  // blocks within H of a particle: the only ones computed
  std::size_t pairs = 0;           // (block, particle) pairs splatted
};

// phi on a grid of pitch `cell` (m) covering every point within its kernel's support of a
// particle, plus `pad` samples on each side, so every border sample is exactly 0. Samples sit at
// (k + 1/2) cell for integer k, so equal particles give equal grids wherever they sit, and planes
// at round coordinates (walls, the faces of a lattice block, where phi = 1/2) fall between
// sample planes: on them, phi = iso at whole planes of samples would make slivers.
//
// volumes: V_j (m^3); radii: support radius H_j of particle j's kernel (m). Each holds one value
// per particle, or a single value for all. Each particle adds its kernel only to the samples
// within H_j of it (per-particle splatting); the grid is cut into blocks of 32^3 samples and each
// block, on one thread, sums its particles in index order, so the values are the same bit for bit
// on any number of threads. Empty positions give an empty grid. Throws std::length_error when
// the grid would exceed max_samples, std::invalid_argument for bad arguments.
ScalarGrid splat_volume_fraction(std::span<const Vec3> positions, std::span<const float> volumes,
                                 std::span<const float> radii, double cell, int threads,
                                 int pad = 2, std::size_t max_samples = std::size_t(1) << 29,
                                 SplatStats* stats = nullptr);

// Kernel radii that keep small drops visible. With the common radius H, a lone particle of
// volume s^3 peaks at phi = 315 / (64 pi) (s / H)^3 (0.2 for H = 2 s): below any useful iso, so
// spray and drops of a few particles would vanish, taking their volume with them. Like Yu & Turk
// ("Reconstructing surfaces of particle-based fluids using anisotropic kernels", ACM TOG 2013,
// sec. 3.3), particles with a sparse neighbourhood get a smaller kernel; here the change is
// continuous, so a drop does not pop as it leaves the bulk. With f_j = phi(x_j) for radius H
// (gathered over neighbours) and f0_j = V_j W_H(0) its value for a lone particle:
//   t_j = clamp((f_j - f0_j) / (0.4 - f0_j), 0, 1),  H_j = H_iso + (H - H_iso) t_j^2 (3 - 2 t_j).
// A particle whose kernel is at least 40% full (every particle of a lattice's faces, edges and
// corners for H <= 2.5 s) keeps H. Same result on any number of threads.
std::vector<float> adaptive_radii(std::span<const Vec3> positions, std::span<const float> volumes,
                                  float support, float isolated_support, int threads);

}  // namespace sph
