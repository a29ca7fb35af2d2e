// One fluid simulation by Müller, Charypar & Gross, "Particle-Based Fluid Simulation for
// Interactive Applications", SCA 2003:
//   density    rho_i = sum_j m W_poly6(x_i - x_j)                   (self included)
//   pressure   p_i   = k (rho_i - rho0), optionally clamped at 0
//   (FluidDef::clamp_negative_pressure) a_i = g - sum_j m (p_i + p_j) / (2 rho_i rho_j) grad
//   W_spiky(x_i - x_j)
//           + mu sum_j m (v_j - v_i) / (rho_i rho_j) lap W_visc(|x_i - x_j|)
//   v' = v + a dt,   x' = x + (v + v') dt / 2,
//   then walls: a particle past a wall is put back on it (its radius inside) and its normal
//   velocity is reflected and scaled by the wall damping.
// Both pair terms are antisymmetric in i, j, so with equal masses they conserve linear momentum.
// h is the kernels' support radius throughout.
//
// Parallelism: each particle gathers from its neighbours (no scattered writes, no atomics), so
// the state after a step is the same bit for bit on any number of threads.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "solver/grid.h"
#include "solver/kernels.h"
#include "solver/particles.h"
#include "solver/scene.h"

namespace sph {

// Wall-clock seconds spent in each phase since construction.
struct PhaseTimes {
  double neighbours = 0, density = 0, forces = 0, integration = 0;
  double total() const { return neighbours + density + forces + integration; }
};

// Upper bounds on a stable explicit step for the current state, s. Factors are for h the support
// radius (= 2 smoothing lengths l, so Monaghan's 0.4 l, 0.125 l^2/nu and 0.25 sqrt(l/a) become
// the constants below).
struct StepLimits {
  double cfl = 0;      // 0.2 h / (c + v_max), c = sqrt(k) the speed of sound
  double viscous = 0;  // 0.03 h^2 / nu, nu = mu / rho0
  double force = 0;    // 0.177 sqrt(h / a_max)
  double sound_speed = 0, max_speed = 0, max_acceleration = 0;
  double min() const;
  const char* limiting() const;  // "CFL", "viscous" or "force"
};

// Everything a simulation needs to continue bit for bit (what a checkpoint holds). The particles
// are in their stored order, not id order: each step's counting sort is stable, so the order of
// the next step, and with it every float sum, depends on this one's. Every array and every
// registered field is included. scalars: the models' state beyond the particles, by name (an
// adaptive step's current dt, say), so a model adds state without a new checkpoint format.
struct SimulationState {
  Particles particles;
  double time = 0;  // s
  int64_t steps = 0;
  std::vector<std::pair<std::string, double>> scalars;
};

class Simulation {
 public:
  // scene must have been resolve()d. threads: OpenMP threads for the particle loops (>= 1).
  Simulation(const SceneDef& scene, int threads);

  // Advances by dt seconds. Throws UnstableError naming the step, the cause and a particle when
  // the new state has a non-finite value, a particle outside the domain, or a particle that
  // moved farther than h in the step (the scheme has lost stability).
  void step(double dt);

  // Neighbours, densities, pressures and accelerations for the current positions, without moving
  // anything (step() does this first). For tests and for sph info.
  void evaluate();

  StepLimits limits() const;  // from the last evaluate()/step()

  const Particles& particles() const { return particles_; }
  Particles& particles() { return particles_; }
  const SceneDef& scene() const { return scene_; }
  double time() const { return time_; }
  int64_t steps() const { return steps_; }
  const PhaseTimes& phase_times() const { return times_; }
  int threads() const { return threads_; }
  std::size_t memory_bytes() const;

  // The state now, and a state to continue from (one that save_state() of a simulation of the
  // same scene returned). restore_state throws std::invalid_argument naming what does not fit:
  // arrays of different lengths, a field this simulation registered that the state lacks (or
  // has with other components), a scalar it keeps that the state lacks, or one it does not know.
  SimulationState save_state() const;
  void restore_state(const SimulationState& state);

  double kinetic_energy() const;  // J
  Vec3 momentum() const;          // kg m/s

 private:
  void find_neighbours();
  void compute_density();
  void compute_accelerations();
  float wall_density_(float x, float y, float z) const;
  void integrate(double dt);
  // The named scalars of SimulationState: {name, pointer to the member} for this or a const this.
  template <class Self>
  static auto scalar_slots(Self& self);
  [[noreturn]] void report_fault(double dt, int32_t bad_value, int32_t outside,
                                 int32_t too_fast) const;

  SceneDef scene_;
  KernelsMuller2003 kernels_;
  UniformGrid grid_;
  Particles particles_;
  int threads_;
  double time_ = 0;
  int64_t steps_ = 0;
  PhaseTimes times_;
  std::vector<float> px_, py_, pz_, vx_, vy_, vz_;  // split copies, refreshed every step
  // Neighbours found by the density pass, reused by the force pass: chunk q covers particles
  // chunk_start_[q] .. chunk_start_[q+1]; particle i's list is nb_[q][nb_begin_[i] .. next),
  // the last one's ends at nb_end_[q].
  std::vector<uint32_t> chunk_start_, nb_begin_, nb_end_;
  std::vector<std::vector<uint32_t>> nb_;
};

}  // namespace sph
