#include "surface/reconstruct.h"

#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "surface/vtk_threads.h"

namespace sph {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void require(bool ok, const std::string& key, double value, const std::string& allowed) {
  if (ok) return;
  std::ostringstream s;
  s << "surface." << key << " = " << value << " is out of range: allowed " << allowed;
  throw std::invalid_argument(s.str());
}

SurfaceMesh to_mesh(vtkPolyData* poly) {
  SurfaceMesh m;
  const vtkIdType np = poly->GetNumberOfPoints();
  if (np > std::numeric_limits<int32_t>::max())
    throw std::length_error("the surface has more than 2^31 vertices");
  m.vertices.resize(std::size_t(np));
  for (vtkIdType i = 0; i < np; ++i) {
    double x[3];
    poly->GetPoint(i, x);
    m.vertices[std::size_t(i)] = {float(x[0]), float(x[1]), float(x[2])};
  }
  vtkCellArray* polys = poly->GetPolys();
  m.triangles.reserve(std::size_t(polys->GetNumberOfCells()));
  auto it = vtk::TakeSmartPointer(polys->NewIterator());
  for (it->GoToFirstCell(); !it->IsDoneWithTraversal(); it->GoToNextCell()) {
    vtkIdType n;
    const vtkIdType* p;
    it->GetCurrentCell(n, p);
    if (n == 3) m.triangles.push_back({int32_t(p[0]), int32_t(p[1]), int32_t(p[2])});
  }
  return m;
}

}  // namespace

void validate(const SurfaceDef& d) {
  require(d.kernel_radius >= 1.5f && d.kernel_radius <= 6.0f, "kernel_radius", d.kernel_radius,
          "1.5 <= surface.kernel_radius <= 6 (particle spacings)");
  require(d.isolated_kernel_radius >= 0.5f && d.isolated_kernel_radius <= d.kernel_radius,
          "isolated_kernel_radius", d.isolated_kernel_radius,
          "0.5 <= surface.isolated_kernel_radius <= surface.kernel_radius (particle spacings)");
  require(d.cell_size >= 0.05f && d.cell_size <= 0.5f * d.kernel_radius, "cell_size", d.cell_size,
          "0.05 <= surface.cell_size <= surface.kernel_radius / 2 (particle spacings)");
  require(d.iso > 0.0f && d.iso < 1.0f, "iso", d.iso, "0 < surface.iso < 1");
  require(d.smoothing_iterations >= 0 && d.smoothing_iterations <= 200, "smoothing_iterations",
          d.smoothing_iterations, "0 <= surface.smoothing_iterations <= 200");
  require(d.smoothing_pass_band > 0.0f && d.smoothing_pass_band <= 2.0f, "smoothing_pass_band",
          d.smoothing_pass_band, "0 < surface.smoothing_pass_band <= 2");
  if (d.volume != "rest" && d.volume != "density")
    throw std::invalid_argument("surface.volume = \"" + d.volume +
                                "\" is not allowed: use one of \"rest\", \"density\"");
}

ScalarGrid surface_field(std::span<const Vec3> positions, std::span<const float> volumes,
                         float spacing, const SurfaceDef& def, int threads, SplatStats* stats) {
  validate(def);
  if (!(spacing > 0)) throw std::invalid_argument("surface_field: spacing must be > 0");
  const std::vector<float> radii = adaptive_radii(positions, volumes, def.kernel_radius * spacing,
                                                  def.isolated_kernel_radius * spacing, threads);
  return splat_volume_fraction(positions, volumes, radii, double(def.cell_size) * spacing, threads,
                               2, std::size_t(1) << 29, stats);
}

SurfaceMesh extract_surface(ScalarGrid field, const SurfaceDef& def, int threads,
                            SurfaceTimes* times) {
  validate(def);
  SurfaceTimes t;
  if (field.size() == 0) {
    if (times) *times = t;
    return {};
  }
  auto t0 = Clock::now();
  // A sample equal to iso puts a vertex on the grid point, shared by up to six cut edges:
  // zero-area triangles and coincident vertices. Moving such samples by 1e-3 iso shifts the
  // surface by ~1e-3 of a cell, and keeps every vertex a few 1e-3 cells off the grid points.
  const float iso = def.iso, eps = 1e-3f * def.iso;
  for (float& v : field.values)
    if (std::abs(v - iso) < eps) v = v < iso ? iso - eps : iso + eps;

  vtkNew<vtkFloatArray> phi;
  phi->SetName("phi");
  phi->SetArray(field.values.data(), vtkIdType(field.size()), 1);  // borrowed: VTK won't free it
  vtkNew<vtkImageData> image;
  image->SetDimensions(field.dims);
  image->SetOrigin(field.origin);
  image->SetSpacing(field.cell, field.cell, field.cell);
  image->GetPointData()->SetScalars(phi);

  set_vtk_threads(threads);
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, iso);
  contour->ComputeNormalsOff();  // recomputed after smoothing, from the final triangles
  contour->ComputeGradientsOff();
  contour->ComputeScalarsOff();
  contour->InterpolateAttributesOff();
  contour->Update();
  vtkSmartPointer<vtkPolyData> poly = contour->GetOutput();
  t.extract = since(t0);

  if (def.smoothing_iterations > 0 && poly->GetNumberOfPolys() > 0) {
    t0 = Clock::now();
    vtkNew<vtkWindowedSincPolyDataFilter> smooth;
    smooth->SetInputData(poly);
    smooth->SetNumberOfIterations(def.smoothing_iterations);
    smooth->SetPassBand(def.smoothing_pass_band);
    smooth->NormalizeCoordinatesOn();  // scale-independent: the pass band means the same in m or mm
    smooth->BoundarySmoothingOff();    // there is no boundary: the mesh is closed
    smooth->FeatureEdgeSmoothingOff();
    smooth->NonManifoldSmoothingOff();
    smooth->Update();
    poly = smooth->GetOutput();
    t.smooth = since(t0);
  }

  t0 = Clock::now();
  SurfaceMesh mesh = to_mesh(poly);
  // Marching cubes orients all triangles alike, by the sign of phi's gradient; which way is a
  // convention of the case tables, so it is measured: the enclosed volume must come out positive.
  if (signed_volume(mesh) < 0)
    for (auto& tri : mesh.triangles) std::swap(tri[1], tri[2]);
  compute_vertex_normals(mesh);
  t.extract += since(t0);
  if (times) *times = t;
  return mesh;
}

SurfaceMesh reconstruct_surface(std::span<const Vec3> positions, std::span<const float> volumes,
                                float spacing, const SurfaceDef& def, int threads,
                                SurfaceTimes* times) {
  const auto t0 = Clock::now();
  ScalarGrid field = surface_field(positions, volumes, spacing, def, threads);
  const double splat = since(t0);
  SurfaceMesh mesh = extract_surface(std::move(field), def, threads, times);
  if (times) times->splat = splat;
  return mesh;
}

}  // namespace sph
