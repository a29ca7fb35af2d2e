// Surface reconstruction benchmark: one frame of ~1M particles (a slab with a travelling wave on
// it, as a dam break looks once it has collapsed), surfaced by sph::surface stage by stage, then
// by the route a ParaView user has today on the same grid (vtkSPHInterpolator with the quintic
// kernel onto a vtkImageData, Shepard sum, then vtkFlyingEdges3D), then a sweep of cell size,
// kernel radius and iso-level: time per frame vs volume error vs triangle count.
//
//   sph_surface_bench [--particles N] [--threads T] [--sweep-particles N] [--no-paraview]
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSPHInterpolator.h>
#include <vtkSPHQuinticKernel.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "surface/certify.h"
#include "surface/reconstruct.h"
#include "surface/vtk_threads.h"
#include "wave_slab.h"

using namespace sph;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

using sph::bench::kSpacing;
using sph::bench::wave_slab;

struct Result {
  SurfaceTimes t;
  double certify = 0;
  MeshCertificate c;
  std::size_t samples = 0;
};

Result run(const std::vector<Vec3>& p, const SurfaceDef& def, int threads, bool certify,
           ScalarGrid* grid_out = nullptr) {
  const float vol = kSpacing * kSpacing * kSpacing;
  Result r;
  auto t0 = Clock::now();
  ScalarGrid g = surface_field(p, std::span(&vol, 1), kSpacing, def, threads);
  r.t.splat = since(t0);
  r.samples = g.size();
  if (grid_out) {
    grid_out->cell = g.cell, grid_out->values.clear();
    std::memcpy(grid_out->origin, g.origin, sizeof g.origin);
    std::memcpy(grid_out->dims, g.dims, sizeof g.dims);
  }
  SurfaceTimes et;
  const SurfaceMesh m = extract_surface(std::move(g), def, threads, &et);
  r.t.extract = et.extract, r.t.smooth = et.smooth;
  t0 = Clock::now();
  if (certify)
    r.c = certify_mesh(m, double(p.size()) * vol);
  else
    r.c.triangles = m.triangles.size(), r.c.volume = signed_volume(m),
    r.c.volume_error = r.c.volume / (double(p.size()) * vol) - 1;
  r.certify = since(t0);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 1'000'000, sweep_n = 0;
  int threads = 2;
  bool paraview = true;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&] {
      if (a + 1 >= argc) std::exit((std::fprintf(stderr, "%s needs a value\n", argv[a]), 2));
      return std::string(argv[++a]);
    };
    if (arg == "--particles")
      n = std::stoul(next());
    else if (arg == "--threads")
      threads = std::stoi(next());
    else if (arg == "--sweep-particles")
      sweep_n = std::stoul(next());
    else if (arg == "--no-paraview")
      paraview = false;
    else {
      std::fprintf(stderr,
                   "usage: %s [--particles N] [--threads T] [--sweep-particles N] "
                   "[--no-paraview]\n",
                   argv[0]);
      return 2;
    }
  }
  if (sweep_n == 0) sweep_n = n;
  set_vtk_threads(threads);

  const std::vector<Vec3> p = wave_slab(n);
  const SurfaceDef def;
  std::printf("frame: wave slab, %zu particles, spacing %.3f m; %d thread(s)\n", p.size(),
              double(kSpacing), threads);
  std::printf("settings: cell %.2f s, kernel %.2f s, iso %.2f, %d smoothing passes\n\n",
              double(def.cell_size), double(def.kernel_radius), double(def.iso),
              def.smoothing_iterations);

  ScalarGrid grid;
  const Result r = run(p, def, threads, true, &grid);
  const double np = double(p.size());
  std::printf("sph::surface  grid %d x %d x %d = %.1f M samples\n", grid.dims[0], grid.dims[1],
              grid.dims[2], double(r.samples) / 1e6);
  std::printf("  splat    %7.3f s  %6.2f M particles/s/thread\n", r.t.splat,
              np / r.t.splat / threads / 1e6);
  std::printf("  extract  %7.3f s\n", r.t.extract);
  std::printf("  smooth   %7.3f s\n", r.t.smooth);
  std::printf("  certify  %7.3f s\n", r.certify);
  std::printf("  total    %7.3f s  %6.2f M particles/s/thread (without certify)\n", r.t.total(),
              np / r.t.total() / threads / 1e6);
  std::printf("  %zu triangles, %zu component(s), %s, volume error %+.2f%%\n\n", r.c.triangles,
              r.c.components, r.c.watertight() ? "watertight" : "NOT WATERTIGHT",
              100 * r.c.volume_error);

  if (paraview) {
    // The same particles, volume and support radius H (quintic: cutoff 3 spatial steps), onto
    // the same grid, contoured at the same iso-level.
    vtkNew<vtkPoints> pts;
    pts->SetDataTypeToFloat();
    pts->SetNumberOfPoints(vtkIdType(p.size()));
    for (std::size_t j = 0; j < p.size(); ++j) pts->SetPoint(vtkIdType(j), p[j].x, p[j].y, p[j].z);
    const float rho0 = 1000.0f, mass = rho0 * kSpacing * kSpacing * kSpacing;
    vtkNew<vtkFloatArray> rho, m;
    rho->SetName("density"), m->SetName("mass");
    rho->SetNumberOfTuples(vtkIdType(p.size())), m->SetNumberOfTuples(vtkIdType(p.size()));
    rho->FillValue(rho0), m->FillValue(mass);
    vtkNew<vtkPolyData> particles;
    particles->SetPoints(pts);
    particles->GetPointData()->AddArray(rho);
    particles->GetPointData()->AddArray(m);

    vtkNew<vtkImageData> image;
    image->SetDimensions(grid.dims);
    image->SetOrigin(grid.origin);
    image->SetSpacing(grid.cell, grid.cell, grid.cell);

    vtkNew<vtkSPHQuinticKernel> kernel;
    kernel->SetSpatialStep(def.kernel_radius * kSpacing / 3.0);
    kernel->SetDimension(3);
    vtkNew<vtkSPHInterpolator> interp;
    interp->SetInputData(image);
    interp->SetSourceData(particles);
    interp->SetKernel(kernel);
    interp->SetDensityArrayName("density");
    interp->SetMassArrayName("mass");
    interp->AddExcludedArray("density");
    interp->AddExcludedArray("mass");
    interp->ComputeShepardSumOn();
    interp->PassPointArraysOff();
    auto t0 = Clock::now();
    interp->Update();
    const double t_interp = since(t0);

    vtkNew<vtkFlyingEdges3D> fe;
    fe->SetInputConnection(interp->GetOutputPort());
    fe->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS,
                               interp->GetShepardSumArrayName().c_str());
    fe->SetValue(0, def.iso);
    fe->ComputeNormalsOff();
    fe->ComputeScalarsOff();
    t0 = Clock::now();
    fe->Update();
    const double t_fe = since(t0);
    vtkPolyData* out = fe->GetOutput();
    SurfaceMesh pm;
    for (vtkIdType i = 0; i < out->GetNumberOfPoints(); ++i) {
      double x[3];
      out->GetPoint(i, x);
      pm.vertices.push_back({float(x[0]), float(x[1]), float(x[2])});
    }
    vtkNew<vtkIdList> ids;
    for (vtkIdType c = 0; c < out->GetNumberOfCells(); ++c) {
      out->GetCellPoints(c, ids);
      pm.triangles.push_back(
          {int32_t(ids->GetId(0)), int32_t(ids->GetId(1)), int32_t(ids->GetId(2))});
    }
    const double pv =
        std::abs(signed_volume(pm)) / (np * double(kSpacing) * kSpacing * kSpacing) - 1;
    const double ours = r.t.splat + r.t.extract;
    std::printf("ParaView route (vtkSPHInterpolator quintic + vtkFlyingEdges3D), same grid\n");
    std::printf("  interpolate %7.3f s  %6.3f M particles/s/thread\n", t_interp,
                np / t_interp / threads / 1e6);
    std::printf("  contour     %7.3f s\n", t_fe);
    std::printf("  %zu triangles, volume error %+.2f%%\n", pm.triangles.size(), 100 * pv);
    std::printf(
        "  ratio: %.1fx slower than sph::surface splat + extract (%.3f s), %.1fx slower "
        "than its whole pipeline with smoothing (%.3f s)\n\n",
        (t_interp + t_fe) / ours, ours, (t_interp + t_fe) / r.t.total(), r.t.total());
  }

  const std::vector<Vec3> q = sweep_n == p.size() ? p : wave_slab(sweep_n);
  std::printf("sweep on %zu particles (certified; volume error vs N s^3)\n", q.size());
  std::printf(
      "  cell  kernel  iso   samples   splat  extract  smooth   frame   triangles  "
      "volume err  certified\n");
  struct Setting {
    float cell, kernel, iso;
  };
  for (const Setting s :
       {Setting{1.0f, 2.0f, 0.5f}, Setting{0.75f, 2.0f, 0.5f}, Setting{0.5f, 2.0f, 0.5f},
        Setting{0.35f, 2.0f, 0.5f}, Setting{0.5f, 2.0f, 0.4f}, Setting{0.5f, 2.0f, 0.45f},
        Setting{0.5f, 2.0f, 0.55f}, Setting{0.5f, 3.0f, 0.5f}}) {
    SurfaceDef d;
    d.cell_size = s.cell, d.kernel_radius = s.kernel, d.iso = s.iso;
    const Result x = run(q, d, threads, true);
    std::printf("  %4.2f  %6.1f  %4.2f  %7.1fM  %6.3f  %7.3f  %6.3f  %6.3f  %10zu  %+9.2f%%  %s\n",
                double(s.cell), double(s.kernel), double(s.iso), double(x.samples) / 1e6, x.t.splat,
                x.t.extract, x.t.smooth, x.t.total(), x.c.triangles, 100 * x.c.volume_error,
                x.c.watertight() ? "watertight" : "NO");
  }
  return 0;
}
