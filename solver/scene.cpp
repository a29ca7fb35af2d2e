#include "solver/scene.h"

#include <algorithm>
#include <cmath>

#include "solver/kernels.h"

namespace sph {

double lattice_density_sum(double spacing, double support_radius, KernelKind kind) {
  if (kind != KernelKind::Muller) {
    const long n = static_cast<long>(std::ceil(support_radius / spacing));
    double sum = 0;
    for (long i = -n; i <= n; ++i)
      for (long j = -n; j <= n; ++j)
        for (long k = -n; k <= n; ++k)
          sum += density_kernel(kind, std::sqrt(double(i * i + j * j + k * k)) * spacing,
                                support_radius);
    return sum;
  }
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

bool any_obstacle_moves(const SceneDef& scene) {
  return std::any_of(scene.obstacles.begin(), scene.obstacles.end(),
                     [](const ObstacleDef& o) { return o.shape && o.moves(); });
}

double expected_max_speed(const SceneDef& scene) {
  const double g = length(scene.gravity);
  double v = length(scene.particles.initial_velocity);
  if (g > 0) {
    const Vec3 up = scene.gravity * (-1.0f / static_cast<float>(g));
    // The floor: the lowest corner of the domain along gravity.
    double floor = 1e300, top = -1e300;
    for (int c = 0; c < 8; ++c) {
      const Vec3 p{(c & 1 ? scene.domain.max : scene.domain.min).x,
                   (c & 2 ? scene.domain.max : scene.domain.min).y,
                   (c & 4 ? scene.domain.max : scene.domain.min).z};
      floor = std::min(floor, double(dot(p, up)));
    }
    for (const Box& b : scene.particles.blocks)
      for (int c = 0; c < 8; ++c) {
        const Vec3 p{(c & 1 ? b.max : b.min).x, (c & 2 ? b.max : b.min).y,
                     (c & 4 ? b.max : b.min).z};
        top = std::max(top, double(dot(p, up)));
      }
    for (const EmitterDef& e : scene.emitters) top = std::max(top, double(dot(e.position, up)));
    if (top > floor) v = std::max(v, std::sqrt(2.0 * g * (top - floor)));
  }
  for (const EmitterDef& e : scene.emitters) v = std::max(v, double(e.speed));
  return v;
}

double sound_speed(const SceneDef& scene) {
  return scene.fluid.equation_of_state == "tait" ? double(scene.fluid.sound_speed)
                                                 : std::sqrt(double(scene.fluid.stiffness));
}

std::vector<Vec3> emitter_disc(const EmitterDef& e, float spacing) {
  // Two unit vectors normal to the direction.
  const Vec3 d = e.direction;
  const Vec3 helper = std::abs(d.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = helper - d * dot(helper, d);
  u = u / length(u);
  const Vec3 w{d.y * u.z - d.z * u.y, d.z * u.x - d.x * u.z, d.x * u.y - d.y * u.x};
  std::vector<Vec3> out;
  const long n = static_cast<long>(std::floor(e.radius / spacing)) + 1;
  for (long j = -n; j <= n; ++j)
    for (long i = -n; i <= n; ++i) {
      const float a = float(i) * spacing, b = float(j) * spacing;
      if (a * a + b * b <= e.radius * e.radius) out.push_back(u * a + w * b);
    }
  return out;
}

void resolve(SceneDef& scene) {
  for (EmitterDef& e : scene.emitters) {
    const float l = length(e.direction);
    if (l > 0) e.direction = e.direction / l;
  }
  if (scene.fluid.equation_of_state == "tait" && scene.fluid.sound_speed <= 0.0f)
    scene.fluid.sound_speed = static_cast<float>(10.0 * expected_max_speed(scene));
  if (scene.wall_particles) scene.wall_density = false;
  if (scene.fluid.particle_mass <= 0.0f) {
    // The mass that gives the bulk of the initial lattice exactly the rest density, so a fluid
    // block starts at rest instead of with a pressure offset (rho0 s^3 is 1% heavy at h = 2 s).
    scene.fluid.particle_mass = static_cast<float>(
        scene.fluid.rest_density / lattice_density_sum(scene.particles.spacing,
                                                       scene.particles.support_radius,
                                                       kernel_kind(scene.fluid.kernel)));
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
