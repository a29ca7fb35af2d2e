// The random cloud the pass tests share (tests/solver/simulation_test.cpp,
// kernel_choice_test.cpp): positions uniform in a cube of side 1.4 about the origin (so the
// pressures vary in sign and size) and random velocities (so viscosity acts).
#pragma once

#include <cstdint>
#include <random>

#include "solver/particles.h"

namespace sph::test {

inline void scatter_cloud(Particles& p, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.position[i] = Vec3{u(rng), u(rng), u(rng)} * 0.7f;
    p.velocity[i] = Vec3{u(rng) + 0.3f, u(rng) - 0.2f, u(rng) + 0.1f};
  }
}

}  // namespace sph::test
