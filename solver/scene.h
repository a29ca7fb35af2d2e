// What a scene is made of, in SI units. Plain "def" structs: every default lives here, once, with
// its unit and a typical value; the case loader (io/case.h) enforces the valid ranges and writes
// the resolved values back out.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "solver/kernels.h"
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

  // Equation of state:
  //   "muller": p = k (rho - rho0), Müller et al. 2003 (the seed's);
  //   "tait":   p = B ((rho / rho0)^7 - 1), B = rho0 c0^2 / 7 (Becker & Teschner, "Weakly
  //             compressible SPH for free surface flows", SCA 2007; after Monaghan 1994).
  std::string equation_of_state = "muller";
  // Tait's speed of sound c0, m/s. 0 = derived: 10 times the fastest speed the scene can reach
  // (free fall over the fluid's height, the initial and emitter speeds), so that density varies
  // by about 1% (Mach 0.1). resolve() fills it in.
  float sound_speed = 0.0f;
  // Pressure force:
  //   "average":   a_i = -sum_j m (p_i + p_j) / (2 rho_i rho_j) grad W   (Müller 2003, the seed's)
  //   "symmetric": a_i = -sum_j m (p_i / rho_i^2 + p_j / rho_j^2) grad W (Monaghan 1992)
  std::string pressure_force = "average";
  // Kernel-gradient correction of the pressure force (the symmetric form; DFSPH ignores it):
  //   "none":   the kernel's gradient as it is (the seed's);
  //   "scalar": each particle's pressure in the momentum equation is scaled by 1 / kappa_i,
  //             kappa_i = -(1/3) (sum_j V_j x_ij . grad W_ij + sum_b V_b x_ib . grad W_ib), the
  //             isotropic part (a third of the trace) of the correction matrix of Bonet & Lok,
  //             "Variational and momentum preservation aspects of SPH formulations", CMAME 180
  //             (1999). A linear pressure field's gradient is then exact wherever the
  //             neighbourhood is isotropic; uncorrected, the sums see it times kappa (0.956 on a
  //             cubic lattice at h = 2 spacings, 0.92 in a settled tank), so a fluid at rest
  //             holds itself up with an equation-of-state pressure 1 / kappa too high. kappa_i is
  //             floored at kMinGradientCorrection's value so that particles with few neighbours
  //             (free surface, splashes) are not stiffened without bound. A per-particle scalar
  //             keeps the pair forces equal and opposite, so momentum is conserved.
  std::string gradient_correction = "none";
  // Viscosity:
  //   "muller":   mu sum_j m (v_j - v_i) / (rho_i rho_j) lap W_visc   (Müller 2003, the seed's)
  //   "monaghan": artificial viscosity Pi_ij = -alpha c l (v_ij . x_ij) / (rho_ij (r^2 + 0.01 l^2))
  //               for approaching pairs (Monaghan, "Smoothed particle hydrodynamics", Annu. Rev.
  //               Astron. Astrophys. 1992), l = h / 2 the smoothing length, c the sound speed.
  std::string viscosity_model = "muller";
  // alpha of Monaghan's artificial viscosity, 1. Typical 0.01 to 0.1.
  float artificial_viscosity = 0.05f;
  // Smoothing kernel of the density and pressure terms (solver/kernels.h):
  //   "muller":       poly6 density, spiky gradient (Müller 2003, the seed's);
  //   "cubic_spline": Monaghan & Lattanzio 1985's M4 B-spline, its own gradient;
  //   "wendland":     Wendland 1995's C2, its own gradient (no pairing: suits h of 2.5 spacings).
  // Viscosity keeps Müller's Laplacian and surface tension poly6 whichever is chosen.
  std::string kernel = "muller";

  // Pressure:
  //   "wcsph": weakly compressible, from the equation of state above (the seed's);
  //   "dfsph": incompressible, Bender & Koschier's divergence-free SPH (solver/dfsph.h), which
  //            ignores equation_of_state, stiffness, sound_speed, pressure_force,
  //            gradient_correction and the clamp,
  //            has no sound speed in its CFL limit, and needs boundary particles (walls.particles).
  std::string pressure_solver = "wcsph";
  // DFSPH: the mean density error (|rho* - rho0| / rho0 over compressed particles) at which the
  // constant-density solve stops, 1. Typical 0.001 (0.1%); Bender & Koschier use 0.0001.
  float density_tolerance = 0.001f;
  // DFSPH: the same for the divergence-free solve, the mean density change over one step that
  // the velocity would make, 1. Typical 0.01 (Bender & Koschier: 0.001).
  float divergence_tolerance = 0.01f;
  // DFSPH: most corrections of each solve per step (a solve that reaches it goes on with the
  // error it has, counted in DfsphStats::unconverged). Typical 100.
  int max_iterations = 100;
};

// Müller 2003's surface tension (section 4.4): the colour field c = sum_j m / rho_j W_poly6, its
// normal n = grad c, and the force density f = -sigma lap(c) n / |n| where |n| > threshold / h.
// Only scenes with a "surface_tension" block compute it.
struct SurfaceTensionDef {
  bool enabled = false;
  float coefficient = 0.0728f;  // sigma, N/m (water-air: 0.0728)
  float threshold = 0.1f;       // |n| threshold times h, 1 (Müller's l, made resolution-free)
  // "none": the colour field c = sum_j V_j W counts fluid particles only, so fluid at a wall sees
  // a surface there too (Müller's, the default). "fluid": boundary particles count as fluid
  // (their volumes psi_b / rho0), so a wall is no surface and only the free surface is pulled.
  std::string walls = "none";
};

// A nozzle that adds fluid: discs of particles on a square lattice of the particle spacing, in
// the plane through `position` normal to `direction`, within `radius`, moving at `speed`.
struct EmitterDef {
  Vec3 position;             // nozzle centre, m
  Vec3 direction{0, -1, 0};  // unit direction of the jet (normalised by resolve())
  float speed = 1.0f;        // m/s
  float radius = 0.01f;      // m
  // Volume flow, m^3/s. 0 = speed * (the disc's particle count * spacing^2): one disc every
  // spacing / speed seconds, particles one spacing apart along the jet too.
  double rate = 0.0;
  double start = 0.0, stop = 1e30;  // active from start to stop, s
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
  // "float": positions and velocities are floats (24 bits: a step's move v dt below 6e-8 of a
  // coordinate is rounded away). "double": the integrator keeps them in double (a float plus a
  // float low part, about 48 bits; 24 more bytes per particle); densities, pressures and the
  // interaction passes stay float, on the rounded positions.
  std::string precision = "float";
};

struct TimeDef {
  // Fixed time step, s; with adaptive stepping the largest step taken.
  double dt = 0.0005;
  double end = 1.0;              // simulated end time, s
  double frame_interval = 0.02;  // simulated time between written frames, s (50 frames/s)
  // Adaptive stepping: each step takes safety * min(CFL, viscous, force limit) (StepLimits in
  // solver/simulation.h gives the factors), at most dt.
  bool adaptive = false;
  double safety = 1.0;  // 1
  // "trapezoid": v' = v + a dt, x' = x + (v + v') dt / 2 (the seed's);
  // "leapfrog":  kick-drift-kick, v += a dt/2, x += v dt, a' = a(x', v), v += a' dt/2
  //              (symplectic, second order; one force evaluation per step).
  std::string integrator = "trapezoid";
};

// A solid obstacle inside the domain (solver/shapes.h). The case loader fills in the parameters of
// its type and builds `shape`; the solver uses only `shape` and the motion below.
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
  std::shared_ptr<const Shape> shape;  // where it is at t = 0
  // Motion, for a gate lifted out of the fluid's way or a paddle: the obstacle translates at
  // `velocity` (m/s) from `start` to `stop` (s) and rests before and after. Its boundary
  // particles are moved and their volumes recomputed at every evaluation while it moves, so a
  // still scene pays nothing. Zero velocity: it never moves.
  Vec3 velocity{0, 0, 0};
  double start = 0.0, stop = 1e30;
  bool moves() const { return velocity.x != 0.0f || velocity.y != 0.0f || velocity.z != 0.0f; }
  // Displacement from the t = 0 position at time t, m.
  Vec3 displacement(double t) const {
    const double moving = std::clamp(t - start, 0.0, stop - start);
    return velocity * float(moving);
  }
  // Velocity at time t, m/s.
  Vec3 velocity_at(double t) const { return t >= start && t < stop ? velocity : Vec3{}; }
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
  // Boundary particles on the walls (Akinci et al. 2012, solver/simulation.h): the walls push
  // back through pressure. Replaces wall_density (resolve() turns that off).
  bool wall_particles = false;
  // How much of the fluid's viscosity acts between fluid and boundary particles (walls and
  // obstacles at rest), 0..1: 0 lets the fluid slide freely, 1 is a no-slip wall.
  float wall_friction = 0.0f;
  // Turbulent wall shear stress at the domain's walls (their boundary particles), the
  // quadratic (Chezy) resistance law tau_w = rho C_f |u_t| u_t, u_t the fluid's velocity along
  // the wall: C_f, 1 (0 = off). Dressler, "Hydraulic resistance effect upon the dam-break
  // functions", J. Res. Natl. Bur. Stand. 49 (1952), and Whitham, Proc. R. Soc. A 227 (1955),
  // showed that this resistance is what holds a dam-break surge's tip back from the frictionless
  // front. It stands for the boundary layer of a fluid as thin as water, which no particle
  // resolution here resolves (about 0.5 mm at t = 0.2 s for nu = 1e-6 m^2/s), so unlike
  // wall_friction's viscous stress it does not change as h shrinks. The stress is spread over
  // the fluid next to the wall by |sum_b V_b grad W_ib|, a smoothed delta of the wall surface,
  // scaled so that over a flat wall the fluid's particles together feel exactly tau_w per area;
  // each component of that sum is one axis-normal wall's delta, and drags along that wall, so
  // stresses add where walls meet.
  // The domain's walls only: an obstacle's single layer of samples (and the fluid lattice kept a
  // spacing off it) would need its own normalisation, so obstacles stay free of it (measured
  // with the walls' normalisation on a box's top face: 13-20% of tau_w).
  // Smooth glass or perspex channels: about 0.004 (Manning n = 0.0095 s/m^(1/3) at 1 cm depth,
  // C_f = g n^2 / depth^(1/3); a turbulent flat plate at Re_x = 1e5 gives 0.006).
  float wall_drag = 0.0f;
  std::vector<ObstacleDef> obstacles;
  std::vector<EmitterDef> emitters;
  SurfaceTensionDef surface_tension;
  TimeDef time;
};

// Fills in derived values (particle mass from density, spacing and h; Tait's sound speed;
// emitter directions; wall_density off under wall_particles). Idempotent.
void resolve(SceneDef& scene);

// sum_j W(x_j) over an infinite cubic lattice of the given spacing (1/m^3), W the density kernel
// (poly6 for Müller's).
double lattice_density_sum(double spacing, double support_radius,
                           KernelKind kind = KernelKind::Muller);

// Whether any of the scene's obstacles moves (ObstacleDef::velocity).
bool any_obstacle_moves(const SceneDef& scene);

// The fastest speed the scene is expected to reach, m/s: free fall from the top of the fluid
// (blocks and emitters) to the domain's floor, the initial speed, the emitters' speeds.
double expected_max_speed(const SceneDef& scene);

// The speed of sound of the scene's equation of state, m/s: sqrt(k) for Müller's, c0 for Tait's.
double sound_speed(const SceneDef& scene);

// Lattice points of one emitter's disc, relative to its centre, m.
std::vector<Vec3> emitter_disc(const EmitterDef& e, float spacing);

// Lattice points of the scene's fluid blocks, in block order, x fastest.
std::vector<Vec3> initial_positions(const SceneDef& scene);

}  // namespace sph
