// The tank of water at rest that the hydrostatic tests share (tests/solver/models_test.cpp,
// dfsph_test.cpp), and how they measure its balance.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "solver/simulation.h"

namespace sph::test {

// A tank of water at rest: side w, fluid height H, spacing s, h = 2 s.
inline sph::SceneDef tank(float w, float H, float s) {
  sph::SceneDef sc;
  sc.name = "tank";
  sc.domain = {{0, 0, 0}, {w, 1.5f * H, w}};
  sc.fluid.rest_density = 1000;
  sc.fluid.viscosity = 1.0f;
  sc.particles.spacing = s;
  sc.particles.radius = 0.5f * s;
  sc.particles.support_radius = 2 * s;
  sc.particles.blocks = {{{0, 0, 0}, {w, H, w}}};
  sc.wall_damping = 0.5f;
  sc.time.dt = 1e-3;
  return sc;
}

inline void run_to(sph::Simulation& sim, double t_end, double dt) {
  while (sim.time() < t_end - 1e-12) sim.step(std::min(dt, t_end - sim.time()));
}

struct Hydrostatics {
  double floor_pressure = 0;     // extrapolated to y = 0, Pa
  double expected = 0;           // weight per floor area M g / A, Pa
  double max_density_error = 0;  // max |rho - rho0| / rho0 below the top 2 h
  double max_speed = 0;
  double gradient = 0;  // -dp/dy of the fit, Pa/m
};

// Layer means of pressure against height, fitted by a line over the layers below the top 2 h
// (the free surface lacks neighbours) and above the first (the floor's kernel truncation), in the
// column at least h from the side walls, extrapolated to the floor. Averaged over `samples`
// states `interval` apart: a settled tank still carries small sloshing waves.
// dt: the largest step between samples, s.
inline Hydrostatics measure(sph::Simulation& sim, int samples, double interval, double dt = 1e-3) {
  const sph::SceneDef& s = sim.scene();
  const double sp = s.particles.spacing, h = s.particles.support_radius;
  std::map<long, std::pair<double, int>> layers;
  Hydrostatics r;
  for (int k = 0; k < samples; ++k) {
    if (k > 0) run_to(sim, sim.time() + interval, dt);
    const sph::Particles& p = sim.particles();
    double top = 0;
    for (const sph::Vec3& x : p.position) top = std::max(top, double(x.y));
    for (std::size_t i = 0; i < p.size(); ++i) {
      const sph::Vec3 x = p.position[i];
      r.max_speed = std::max(r.max_speed, double(sph::length(p.velocity[i])));
      if (x.y > top - 2 * h) continue;
      if (x.x < s.domain.min.x + h || x.x > s.domain.max.x - h || x.z < s.domain.min.z + h ||
          x.z > s.domain.max.z - h)
        continue;
      r.max_density_error = std::max(r.max_density_error,
                                     std::abs(double(p.density[i]) / s.fluid.rest_density - 1.0));
      auto& l = layers[std::lround(x.y / sp - 0.5)];
      l.first += p.pressure[i];
      ++l.second;
    }
  }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& [k, l] : layers) {
    if (k == 0) continue;
    const double y = (double(k) + 0.5) * sp, pm = l.first / l.second;
    sx += y, sy += pm, sxx += y * y, sxy += y * pm, ++n;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  r.floor_pressure = (sy - slope * sx) / n;
  r.gradient = -slope;
  const double area = double(s.domain.size().x) * s.domain.size().z;
  r.expected = sim.mass() * sph::length(s.gravity) / area;
  return r;
}

}  // namespace sph::test
