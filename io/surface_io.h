// Surface meshes on disk. The format follows the file's extension:
//   .vtp  vtkPolyData (VTK XML): float32 points, triangles, point data "Normals" (active normals)
//   .vtu  vtkUnstructuredGrid (VTK XML) with VTK_TRIANGLE cells, the same arrays
//   .ply  binary little-endian PLY with per-vertex normals (Blender, MeshLab, most tools)
//   .obj  Wavefront OBJ text with vertex normals
// VTK files use binary appended data, optionally zlib-compressed. Every file is written under a
// temporary name in the same folder and renamed into place, so a reader never sees half a file.
#pragma once

#include <filesystem>

#include "io/vtk_io.h"
#include "surface/mesh.h"

namespace sph::io {

// Throws IoError (unknown extension, or the file cannot be written). compress: VTK files only.
void write_mesh(const SurfaceMesh& mesh, const std::filesystem::path& file, bool compress = true);

// Reads a .vtp or .vtu written by write_mesh (or any whose cells are all triangles; normals are
// recomputed when the file has no "Normals" array). Throws BadFileError when the file is
// missing, unreadable or not a triangle mesh (a cell naming a point it does not have).
SurfaceMesh read_mesh(const std::filesystem::path& file);

}  // namespace sph::io
