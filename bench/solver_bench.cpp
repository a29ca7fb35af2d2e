// Solver throughput: particle-steps per second per thread for the dam break at about 10k, 100k
// and 1M particles on 1 and 2 threads, and milliseconds per step of the seed box. Uses the same
// case files and loader as `sph run` (cases/*.json through sph::io::load_case).
//
//   build/bin/sph_solver_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Each benchmark first runs warm-up steps so the column has started to collapse (a perfect
// lattice is the friendliest possible memory layout), then times steps.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/case.h"
#include "solver/simulation.h"

#ifndef SPH_SOURCE_DIR
#define SPH_SOURCE_DIR "."
#endif

namespace {

// The dam break with a column of n x 2n x n particles (2 n^3 in all); h, radius and dt scale
// with the spacing so the physics per particle is the same at every size.
// models: 1 = the case's own (Tait, symmetric pressure force, leap-frog, wall particles), 0 = the
// seed's (Müller's law with k = 400, the average pressure force, the trapezoid update, the wall
// density term), the figures the README quoted before the case moved to the validated models.
sph::io::Case dam_break(int n, int models = 1) {
  const double a = 0.05715, s = a / n;
  auto num = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", x);
    return std::string(b);
  };
  std::vector<std::string> sets = {"particles.spacing=" + num(s),
                                   "particles.support_radius=" + num(2 * s),
                                   "particles.radius=" + num(s / 2),
                                   "time.dt=" + num(0.00006 * 16.0 / n)};
  if (models == 0)
    for (const char* k : {"fluid.equation_of_state=muller", "fluid.stiffness=400",
                          "fluid.pressure_force=average", "time.integrator=trapezoid",
                          "walls.particles=false", "walls.density=true"})
      sets.push_back(k);
  return sph::io::load_case(std::string(SPH_SOURCE_DIR) + "/cases/dam_break.json", sets);
}

void BM_DamBreak(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const sph::io::Case c = dam_break(n, static_cast<int>(state.range(2)));
  sph::Simulation sim(c.scene, threads);
  const double dt = c.scene.time.dt;
  const int warmup = n >= 60 ? 20 : 200;
  for (int i = 0; i < warmup; ++i) sim.step(dt);
  for (auto _ : state) sim.step(dt);
  const double n_particles = double(sim.particles().size());
  state.counters["particles"] = n_particles;
  state.counters["particle_steps_per_s_per_thread"] = benchmark::Counter(
      n_particles * double(state.iterations()) / threads, benchmark::Counter::kIsRate);
  const sph::PhaseTimes& p = sim.phase_times();
  state.counters["frac_neighbours"] = p.neighbours / p.total();
  state.counters["frac_density"] = p.density / p.total();
  state.counters["frac_forces"] = p.forces / p.total();
}
// n = 17, 37, 79: 9826, 101306 and 986078 particles.
BENCHMARK(BM_DamBreak)
    ->ArgsProduct({{17, 37, 79}, {1, 2}, {0, 1}})
    ->ArgNames({"n", "threads", "models"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

void BM_SeedBox(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const sph::io::Case c = sph::io::load_case(std::string(SPH_SOURCE_DIR) + "/cases/seed_box.json");
  sph::Simulation sim(c.scene, threads);
  for (int i = 0; i < 50; ++i) sim.step(c.scene.time.dt);
  for (auto _ : state) sim.step(c.scene.time.dt);
  state.counters["particles"] = double(sim.particles().size());
}
BENCHMARK(BM_SeedBox)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
