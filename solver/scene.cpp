#include "solver/scene.h"

#include <cmath>

namespace sph {

void resolve(SceneDef& scene) {
  if (scene.fluid.particle_mass <= 0.0f) {
    const float s = scene.particles.spacing;
    scene.fluid.particle_mass = scene.fluid.rest_density * s * s * s;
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
