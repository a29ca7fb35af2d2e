// The surface module's two stages as Google Benchmarks, on the synthetic wave-slab frame that
// sph_surface_bench also surfaces (bench/wave_slab.h): BM_Splat (the particles' volume fraction
// onto the grid, surface_field) and BM_MarchingCubes (extract_surface with smoothing off: VTK's
// flying edges, the seam fix-up and the normals). particles_per_s counts the frame's particles
// through the stage per second.
//
//   build/bin/sph_surface_phases_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <span>
#include <vector>

#include "surface/reconstruct.h"
#include "wave_slab.h"

namespace {

using sph::bench::kSpacing;

void BM_Splat(benchmark::State& state) {
  const std::vector<sph::Vec3> p = sph::bench::wave_slab(std::size_t(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
  const float vol = kSpacing * kSpacing * kSpacing;
  const sph::SurfaceDef def;
  for (auto _ : state) {
    sph::ScalarGrid g = sph::surface_field(p, std::span(&vol, 1), kSpacing, def, threads);
    benchmark::DoNotOptimize(g);
  }
  state.counters["particles_per_s"] =
      benchmark::Counter(double(p.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Splat)
    ->ArgsProduct({{100000, 1000000}, {1, 2}})
    ->ArgNames({"particles", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MarchingCubes(benchmark::State& state) {
  const std::vector<sph::Vec3> p = sph::bench::wave_slab(std::size_t(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
  const float vol = kSpacing * kSpacing * kSpacing;
  sph::SurfaceDef def;
  def.smoothing_iterations = 0;
  const sph::ScalarGrid field = sph::surface_field(p, std::span(&vol, 1), kSpacing, def, threads);
  std::size_t triangles = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sph::ScalarGrid g = field;  // extract_surface takes the field by value
    state.ResumeTiming();
    const sph::SurfaceMesh m = sph::extract_surface(std::move(g), def, threads);
    triangles = m.triangles.size();
  }
  state.counters["triangles"] = double(triangles);
  state.counters["particles_per_s"] =
      benchmark::Counter(double(p.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_MarchingCubes)
    ->ArgsProduct({{100000, 1000000}, {1, 2}})
    ->ArgNames({"particles", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
