#include "solver/scene.h"

#include <cmath>

#include "solver/kernels.h"

namespace sph {

double lattice_density_sum(double spacing, double support_radius) {
  const KernelsMuller2003 w(static_cast<float>(support_radius));
  const double c = w.poly6_constant(), h2 = support_radius * support_radius;
  const long n = static_cast<long>(std::ceil(support_radius / spacing));
  double sum = 0;
  for (long i = -n; i <= n; ++i)
    for (long j = -n; j <= n; ++j)
      for (long k = -n; k <= n; ++k) {
        const double r2 = double(i * i + j * j + k * k) * spacing * spacing;
        if (r2 < h2) sum += c * (h2 - r2) * (h2 - r2) * (h2 - r2);
      }
  return sum;
}

void resolve(SceneDef& scene) {
  if (scene.fluid.particle_mass <= 0.0f) {
    // The mass that gives the bulk of the initial lattice exactly the rest density, so a fluid
    // block starts at rest instead of with a pressure offset (rho0 s^3 is 1% heavy at h = 2 s).
    scene.fluid.particle_mass = static_cast<float>(
        scene.fluid.rest_density /
        lattice_density_sum(scene.particles.spacing, scene.particles.support_radius));
  }
}

std::vector<Vec3> initial_positions(const SceneDef& scene) {
  std::vector<Vec3> out;
  const double s = scene.particles.spacing;
  for (const Box& b : scene.particles.blocks) {
    long n[3];
    for (int a = 0; a < 3; ++a) {
      // A block whose size is a whole number of spacings gets exactly that many particles
      // despite float rounding.
      const double cells = (double(b.max[a]) - double(b.min[a])) / s;
      n[a] = std::max(0L, static_cast<long>(std::floor(cells + 1e-4)));
    }
    for (long k = 0; k < n[2]; ++k)
      for (long j = 0; j < n[1]; ++j)
        for (long i = 0; i < n[0]; ++i)
          out.push_back({static_cast<float>(b.min.x + (double(i) + 0.5) * s),
                         static_cast<float>(b.min.y + (double(j) + 0.5) * s),
                         static_cast<float>(b.min.z + (double(k) + 0.5) * s)});
  }
  return out;
}

}  // namespace sph
