// Particle sets and meshes the surface tests are built from.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "solver/vec3.h"
#include "surface/mesh.h"

namespace sph::test {

// Lattice points (i + 1/2) s of the box [lo, lo + n s) on every axis: the block's volume is
// exactly N s^3.
inline std::vector<Vec3> lattice_block(Vec3 lo, int nx, int ny, int nz, float s) {
  std::vector<Vec3> p;
  p.reserve(std::size_t(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        p.push_back({lo.x + (float(i) + 0.5f) * s, lo.y + (float(j) + 0.5f) * s,
                     lo.z + (float(k) + 0.5f) * s});
  return p;
}

// Lattice points k s (k integer) within radius r of c, optionally only those with y >= y_min.
inline std::vector<Vec3> lattice_ball(Vec3 c, float r, float s, float y_min = -1e30f) {
  std::vector<Vec3> p;
  const int n = int(std::ceil(r / s)) + 1;
  const int cx = int(std::round(c.x / s)), cy = int(std::round(c.y / s)),
            cz = int(std::round(c.z / s));
  for (int k = cz - n; k <= cz + n; ++k)
    for (int j = cy - n; j <= cy + n; ++j)
      for (int i = cx - n; i <= cx + n; ++i) {
        const Vec3 x{float(i) * s, float(j) * s, float(k) * s};
        if (length2(x - c) <= r * r && x.y >= y_min) p.push_back(x);
      }
  return p;
}

// A deterministic jitter of amplitude a (m) on each coordinate, so a lattice stops being one.
inline void jitter(std::vector<Vec3>& p, float a) {
  uint32_t state = 12345;
  auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1 << 24) * 2.0f - 1.0f;
  };
  for (Vec3& x : p) x += Vec3{next(), next(), next()} * a;
}

// The axis-aligned box [lo, hi] as 12 outward triangles on its 8 corners.
inline SurfaceMesh box_mesh(Vec3 lo, Vec3 hi) {
  SurfaceMesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.push_back({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
  // Each face as two triangles, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

// a and b as one mesh (b's indices shifted).
inline SurfaceMesh merged(SurfaceMesh a, const SurfaceMesh& b) {
  const auto off = int32_t(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
  a.normals.clear();
  return a;
}

inline SurfaceMesh flipped(SurfaceMesh m) {
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

}  // namespace sph::test
