// Solver throughput, the figures behind issue 5's targets and the README's "Performance" table:
//  * BM_DamBreak: particle-steps per second per thread for the dam break at about 10k, 100k and
//    1M particles on 1 and 2 threads, and bytes_per_particle, the solver's memory
//    (Simulation::memory_bytes(), what `sph info` prints) after the timed steps;
//  * BM_TwoThreads: the 2-thread speed-up, timed as a ratio in one run: a 1-thread and a
//    2-thread simulation of the same case step in turn, so the machine's load hits both alike;
//    beside it the machine's ceiling (two independent 1-thread simulations stepping at once) and
//    each phase's own speed-up;
//  * BM_Phase: each phase of a step alone (neighbour search, density, forces, integration) at
//    101k particles on 1 and 2 threads, timed by the solver's phase clocks;
//  * BM_SeedBox: milliseconds per step of the seed box.
// Uses the same case files and loader as `sph run` (cases/*.json through sph::io::load_case).
//
//   build/bin/sph_solver_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
//   build/bin/sph_solver_bench --benchmark_filter='BM_TwoThreads' --benchmark_repetitions=3
//
// Like `sph run`, it runs itself again with OMP_WAIT_POLICY=passive unless that is set: threads
// spinning at barriers on a shared 2-core machine made 2 threads slower than 1.
// Each benchmark first runs warm-up steps so the column has started to collapse (a perfect
// lattice is the friendliest possible memory layout), then times steps.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "io/case.h"
#include "solver/simulation.h"

#ifndef SPH_SOURCE_DIR
#define SPH_SOURCE_DIR "."
#endif

namespace {

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// The dam break with a column of n x 2n x n particles (2 n^3 in all); h, radius and dt scale
// with the spacing so the physics per particle is the same at every size.
// models: 1 = the case's own (Tait, symmetric pressure force with the gradient correction,
// leap-frog, free-slip wall particles with the wall drag), 0 = the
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
                          "walls.particles=false", "walls.density=true",
                          "fluid.gradient_correction=none", "walls.drag_coefficient=0"})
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
  const double cpu0 = process_cpu_seconds();
  for (auto _ : state) sim.step(dt);
  const double cpu = process_cpu_seconds() - cpu0;
  const double n_particles = double(sim.particles().size());
  state.counters["particles"] = n_particles;
  state.counters["particle_steps_per_s_per_thread"] = benchmark::Counter(
      n_particles * double(state.iterations()) / threads, benchmark::Counter::kIsRate);
  // The same work over the CPU seconds the process used (all threads): what one core does per
  // second, whatever else the machine runs (on a shared machine the wall-clock rate also counts
  // the time other programs held the cores).
  state.counters["cpu_particle_steps_per_s_per_thread"] =
      cpu > 0 ? n_particles * double(state.iterations()) / cpu : 0;
  state.counters["bytes_per_particle"] = double(sim.memory_bytes()) / n_particles;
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

// The speed-up of 2 threads over 1: both simulations step alternately, each step timed alone;
// speedup = (1-thread seconds) / (2-thread seconds) over the same steps (issue 5: >= 1.8 from
// 100k particles).
void BM_TwoThreads(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const sph::io::Case c = dam_break(n, static_cast<int>(state.range(1)));
  sph::Simulation one(c.scene, 1), two(c.scene, 2), pair_a(c.scene, 1), pair_b(c.scene, 1);
  const double dt = c.scene.time.dt;
  for (int i = 0; i < 20; ++i) one.step(dt), two.step(dt), pair_a.step(dt), pair_b.step(dt);
  using Clock = std::chrono::steady_clock;
  const sph::PhaseTimes p1 = one.phase_times(), p2 = two.phase_times();
  double t1 = 0, t2 = 0, t_pair = 0;
  for (auto _ : state) {
    auto a = Clock::now();
    one.step(dt);
    auto b = Clock::now();
    two.step(dt);
    auto e = Clock::now();
    t1 += std::chrono::duration<double>(b - a).count();
    t2 += std::chrono::duration<double>(e - b).count();
    // The machine's own ceiling: two independent 1-thread simulations at once, each on its own
    // thread, share nothing but the hardware (caches, memory bandwidth, and on a virtual machine
    // whatever the host's cores share). No parallel code can beat their throughput.
    auto f = Clock::now();
    std::thread side([&] { pair_b.step(dt); });
    pair_a.step(dt);
    side.join();
    t_pair += std::chrono::duration<double>(Clock::now() - f).count();
  }
  const double ps = double(one.particles().size()) * double(state.iterations());
  state.counters["particles"] = double(one.particles().size());
  state.counters["speedup"] = t2 > 0 ? t1 / t2 : 0;
  // Two steps' work in t_pair against one step's in t1: 2 when the two cores do not slow each
  // other down. speedup / ceiling is what the solver's threading achieves of what the machine
  // allows.
  state.counters["ceiling"] = t_pair > 0 ? 2 * t1 / t_pair : 0;
  state.counters["per_thread_1"] = ps / t1;
  state.counters["per_thread_2"] = ps / t2 / 2;
  // Each phase's own speed-up: which one keeps the whole from scaling.
  const sph::PhaseTimes q1 = one.phase_times(), q2 = two.phase_times();
  auto ratio = [](double a, double b) { return b > 0 ? a / b : 0; };
  state.counters["speedup_neighbours"] =
      ratio(q1.neighbours - p1.neighbours, q2.neighbours - p2.neighbours);
  state.counters["speedup_density"] = ratio(q1.density - p1.density, q2.density - p2.density);
  state.counters["speedup_forces"] = ratio(q1.forces - p1.forces, q2.forces - p2.forces);
  state.counters["speedup_integration"] =
      ratio(q1.integration - p1.integration, q2.integration - p2.integration);
  state.counters["frac_1_neighbours"] = (q1.neighbours - p1.neighbours) / t1;
  state.counters["frac_1_integration"] = (q1.integration - p1.integration) / t1;
}
// n = 37, 79: 101306 and 986078 particles.
BENCHMARK(BM_TwoThreads)
    ->ArgsProduct({{37, 79}, {0}})
    ->ArgNames({"n", "models"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(4.0);

// One phase of the step alone: each iteration steps the dam break (seed's models) and counts
// as its time what the solver's own phase clock (Simulation::phase_times()) gave that phase in
// the step. particles_per_s: particles through the phase per second (all threads).
// neighbours: grid build, reordering and the split position copies; density: the density pass,
// which also builds the neighbour lists, and the pressures; forces; integration.
double phase_of(const sph::PhaseTimes& p, int phase) {
  switch (phase) {
    case 0:
      return p.neighbours;
    case 1:
      return p.density;
    case 2:
      return p.forces;
    default:
      return p.integration;
  }
}
void BM_Phase(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), phase = static_cast<int>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const sph::io::Case c = dam_break(n, 0);
  sph::Simulation sim(c.scene, threads);
  const double dt = c.scene.time.dt;
  for (int i = 0; i < 20; ++i) sim.step(dt);
  for (auto _ : state) {
    const double before = phase_of(sim.phase_times(), phase);
    sim.step(dt);
    state.SetIterationTime(phase_of(sim.phase_times(), phase) - before);
  }
  state.counters["particles_per_s"] =
      benchmark::Counter(double(sim.particles().size()), benchmark::Counter::kIsIterationInvariantRate);
}
// phase 0..3: neighbours, density, forces, integration; n = 37: 101306 particles.
BENCHMARK(BM_Phase)
    ->ArgsProduct({{37}, {0, 1, 2, 3}, {1, 2}})
    ->ArgNames({"n", "phase", "threads"})
    ->Unit(benchmark::kMicrosecond)
    ->UseManualTime()
    ->Iterations(50);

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

int main(int argc, char** argv) {
  if (!std::getenv("OMP_WAIT_POLICY")) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);  // on failure, go on with the default policy
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
