// Obstacles from triangle-mesh files: a closed solid read from .stl (ASCII or binary), .obj or
// .ply, as a Shape (solver/shapes.h). Lengths in metres after the transform.
//
// Reading goes through CGAL 5.5's polygon-soup readers (one code path for the three formats, and
// the soup keeps what a file really holds, so a hole can be counted and named before anything is
// built). The mesh is refused unless it is a closed, manifold solid without self-intersections;
// a consistently or inconsistently wound mesh is accepted and reoriented outward, since a closed
// manifold solid has exactly one outward orientation and exporters often get it wrong. Polygons
// with more than three corners are triangulated.
//
// Queries: the closest point and triangle come from a CGAL AABB tree, inside or outside from
// CGAL's ray-parity test (Side_of_triangle_mesh) on the same tree. Both trees are built in the
// constructor, so concurrent const queries do no lazy work and are thread safe.
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>

#include "solver/shapes.h"
#include "solver/vec3.h"

namespace sph::io {

// A mesh file that is missing, unreadable, or not a closed manifold solid. The message starts
// with the file's path and says what is wrong (for a hole, how many boundary edges).
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The mesh in `file`, each vertex v placed at scale * v + translate (m). scale > 0.
// Throws MeshError. signed_distance is exact up to double rounding (the result is a float);
// its normal is the direction from the closest surface point to x (flipped inside), or the
// closest triangle's normal when x lies on the surface. sample_surface puts a point on every
// vertex, points at most `spacing` apart along every edge and a barycentric grid of pitch at
// most `spacing` inside every triangle, then drops points closer than spacing / 2 to one kept
// before them (so a mesh finer than the spacing is not sampled finer than it).
std::shared_ptr<const Shape> load_mesh_shape(const std::filesystem::path& file, float scale = 1,
                                             Vec3 translate = {});

}  // namespace sph::io
