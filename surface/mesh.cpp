#include "surface/mesh.h"

#include <algorithm>
#include <cmath>

namespace sph {

void compute_vertex_normals(SurfaceMesh& mesh) {
  // Accumulate in double: a vertex of a fine mesh collects many tiny, nearly cancelling terms.
  std::vector<double> n(3 * mesh.vertices.size(), 0.0);
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const double u[3] = {double(b.x) - a.x, double(b.y) - a.y, double(b.z) - a.z};
    const double v[3] = {double(c.x) - a.x, double(c.y) - a.y, double(c.z) - a.z};
    // |u x v| is twice the area: the cross product itself is the area weighting.
    const double w[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    for (int k = 0; k < 3; ++k)
      for (int a2 = 0; a2 < 3; ++a2) n[3 * std::size_t(t[k]) + a2] += w[a2];
  }
  mesh.normals.assign(mesh.vertices.size(), Vec3{});
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const double l =
        std::sqrt(n[3 * i] * n[3 * i] + n[3 * i + 1] * n[3 * i + 1] + n[3 * i + 2] * n[3 * i + 2]);
    if (l > 0)
      mesh.normals[i] = {float(n[3 * i] / l), float(n[3 * i + 1] / l), float(n[3 * i + 2] / l)};
  }
}

double signed_volume(const SurfaceMesh& mesh) {
  // Sum of tetrahedra (0, a, b, c) about the centroid of the vertices' box: the terms stay small
  // when the mesh sits far from the origin, so little is lost to cancellation.
  if (mesh.vertices.empty()) return 0.0;
  Vec3 lo = mesh.vertices[0], hi = lo;
  for (const Vec3& p : mesh.vertices)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  const double o[3] = {0.5 * (double(lo.x) + hi.x), 0.5 * (double(lo.y) + hi.y),
                       0.5 * (double(lo.z) + hi.z)};
  double v = 0;
  for (const auto& t : mesh.triangles) {
    double p[3][3];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) p[k][a] = double(mesh.vertices[t[k]][a]) - o[a];
    v += p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
         p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
         p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
  }
  return v / 6.0;
}

}  // namespace sph
