// What a scene is made of, in SI units. Plain "def" structs: every default lives here, once, with
// its unit and a typical value; the case loader (io/case.h) enforces the valid ranges and writes
// the resolved values back out.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "solver/shapes.h"
#include "solver/vec3.h"

namespace sph {

struct FluidDef {
  // Rest density rho0, kg/m^3. Water: 1000. The seed scene: 20.
  float rest_density = 1000.0f;
  // k in Müller's equation of state p = k (rho - rho0), in Pa/(kg/m^3) = m^2/s^2: it is the
  // squared speed of sound c^2. Weakly compressible water wants c >= 10 v_max. The seed: 8.
  float stiffness = 400.0f;
  // Dynamic viscosity mu, Pa s, in Müller's viscosity force mu * Laplacian(v). Far above water's
  // 0.001 at practical resolutions: it also damps the noise of the explicit scheme. Seed: 0.5.
  float viscosity = 0.5f;
  // Clamp the pressure at 0 from below: p = max(0, k (rho - rho0)). Particles at a free surface or
  // a wall lack neighbours, so their density is low; the unclamped law then pulls them inward
  // with accelerations of about k (rho0 - rho) / (rho0 h), thousands of g at water's stiffness,
  // which tears the fluid apart. Off reproduces Müller's law exactly (the seed scenes).
  bool clamp_negative_pressure = true;
  // Mass of one particle, kg. 0 = derived: the mass for which the bulk of the initial lattice has
  // exactly rest_density (about rest_density * spacing^3; resolve() fills it in).
  float particle_mass = 0.0f;
};

struct ParticlesDef {
  // Initial lattice spacing, m. The fluid blocks are filled with a cubic lattice of this pitch.
  float spacing = 0.01f;
  // Collision radius, m: particle centres stay this far inside the walls. Seed: 0.1.
  float radius = 0.005f;
  // Support radius h of the kernels, m (Müller's convention: W = 0 beyond h). Typically
  // 2 to 3 spacings: about 30 to 110 neighbours. Seed: 0.6 (3 spacings).
  float support_radius = 0.02f;
  // Boxes filled with fluid particles at t = 0. Lattice points at min + (i + 1/2) spacing.
  std::vector<Box> blocks;
  // Velocity of every particle at t = 0, m/s.
  Vec3 initial_velocity{0, 0, 0};
};

struct TimeDef {
  double dt = 0.0005;            // fixed time step, s
  double end = 1.0;              // simulated end time, s
  double frame_interval = 0.02;  // simulated time between written frames, s (50 frames/s)
};

// A solid obstacle inside the domain (solver/shapes.h). The case loader fills in the parameters of
// its type and builds `shape`; the solver uses only `shape`.
struct ObstacleDef {
  std::string type;    // "box", "sphere", "cylinder" or "mesh"
  Box box;             // box: its corners, m
  Vec3 centre;         // sphere: centre; cylinder: centre of the base disc, m
  float radius = 0;    // sphere, cylinder, m
  Vec3 axis{0, 1, 0};  // cylinder: unit axis
  float height = 0;    // cylinder, m
  std::string file;    // mesh: .stl/.obj/.ply path, resolved against the case file's folder
  float scale = 1;     // mesh: uniform scale applied first, then translate
  Vec3 translate;      // mesh, m
  std::shared_ptr<const Shape> shape;
};

struct SceneDef {
  std::string name = "unnamed";
  // The box the fluid lives in, m. Its faces are the walls.
  Box domain{{0, 0, 0}, {1, 1, 1}};
  FluidDef fluid;
  ParticlesDef particles;
  // Gravitational acceleration, m/s^2. y is up.
  Vec3 gravity{0.0f, -9.81f, 0.0f};
  // Fraction of the normal velocity a wall gives back when it reflects a particle, 0..1. Seed: 0.8.
  float wall_damping = 0.8f;
  // Count each wall as fluid at rest density in the density sum (a wall weight function, Harada
  // et al. 2007). Without it, particles at a wall lack the neighbours beyond it, their density
  // and pressure are too low, and the fluid above squeezes them into a dense layer that slides
  // along the wall. Off reproduces the seed's walls exactly.
  bool wall_density = true;
  std::vector<ObstacleDef> obstacles;
  TimeDef time;
};

// Fills in derived values (particle mass from density, spacing and h). Idempotent.
void resolve(SceneDef& scene);

// sum_j W_poly6(x_j) over an infinite cubic lattice of the given spacing (1/m^3).
double lattice_density_sum(double spacing, double support_radius);

// Lattice points of the scene's fluid blocks, in block order, x fastest.
std::vector<Vec3> initial_positions(const SceneDef& scene);

}  // namespace sph
