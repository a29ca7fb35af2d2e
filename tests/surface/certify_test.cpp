#include "surface/certify.h"

#include <gtest/gtest.h>

#include <cmath>

#include "shapes.h"

namespace sph {
namespace {

const SurfaceMesh kCube = test::box_mesh({0, 0, 0}, {1, 2, 3});

TEST(Certify, BoxIsWatertightWithItsVolume) {
  const MeshCertificate c = certify_mesh(kCube, 6.0);
  EXPECT_TRUE(c.watertight());
  EXPECT_EQ(c.components, 1u);
  EXPECT_EQ(c.vertices, 8u);
  EXPECT_EQ(c.triangles, 12u);
  EXPECT_DOUBLE_EQ(c.volume, 6.0);
  EXPECT_DOUBLE_EQ(c.volume_error, 0.0);
  EXPECT_NEAR(signed_volume(kCube), 6.0, 1e-12);
}

TEST(Certify, ReportsTheVolumeErrorAgainstTheReference) {
  const MeshCertificate c = certify_mesh(kCube, 5.0);
  EXPECT_NEAR(c.volume_error, 0.2, 1e-12);
}

TEST(Certify, InsideOutIsNotOutward) {
  const MeshCertificate c = certify_mesh(test::flipped(kCube));
  EXPECT_TRUE(c.closed());
  EXPECT_TRUE(c.manifold());
  EXPECT_TRUE(c.oriented());
  EXPECT_FALSE(c.outward);
  EXPECT_FALSE(c.watertight());
  EXPECT_DOUBLE_EQ(c.volume, -6.0);
}

TEST(Certify, AHoleIsReported) {
  SurfaceMesh m = kCube;
  m.triangles.pop_back();
  const MeshCertificate c = certify_mesh(m, 6.0);
  EXPECT_FALSE(c.closed());
  EXPECT_EQ(c.border_edges, 3u);
  EXPECT_TRUE(c.manifold());
  EXPECT_FALSE(c.watertight());
  EXPECT_TRUE(std::isnan(c.volume));  // an open surface encloses nothing
  EXPECT_TRUE(std::isnan(c.volume_error));
}

TEST(Certify, ASelfIntersectionIsReported) {
  // Two boxes overlapping in space, in one mesh: closed and manifold, but not a boundary.
  const SurfaceMesh m = test::merged(kCube, test::box_mesh({0.5f, 0.5f, 0.5f}, {2, 3, 4}));
  const MeshCertificate c = certify_mesh(m);
  EXPECT_TRUE(c.closed());
  EXPECT_TRUE(c.manifold());
  EXPECT_EQ(c.components, 2u);
  EXPECT_GT(c.self_intersections, 0u);
  EXPECT_FALSE(c.watertight());
}

TEST(Certify, SeparateBoxesAreTwoComponents) {
  const SurfaceMesh m = test::merged(kCube, test::box_mesh({5, 0, 0}, {6, 1, 1}));
  const MeshCertificate c = certify_mesh(m, 7.0);
  EXPECT_TRUE(c.watertight());
  EXPECT_EQ(c.components, 2u);
  EXPECT_DOUBLE_EQ(c.volume, 7.0);
}

TEST(Certify, AnInwardCavityIsOutward) {
  // A hollow box: the inner shell faces into the cavity, as the surface of a bubble does.
  const SurfaceMesh m =
      test::merged(kCube, test::flipped(test::box_mesh({0.25f, 0.5f, 0.5f}, {0.75f, 1, 1})));
  const MeshCertificate c = certify_mesh(m);
  EXPECT_TRUE(c.watertight());
  EXPECT_EQ(c.components, 2u);
  EXPECT_NEAR(c.volume, 6.0 - 0.125, 1e-12);
  // The same cavity facing outward is two overlapping solids, not a boundary.
  const MeshCertificate d =
      certify_mesh(test::merged(kCube, test::box_mesh({0.25f, 0.5f, 0.5f}, {0.75f, 1, 1})));
  EXPECT_FALSE(d.outward);
}

TEST(Certify, AnEdgeOfFourTrianglesIsNonManifold) {
  // Two boxes sharing the edge x = 1, y = 1 (same vertex indices): four triangles on it.
  SurfaceMesh m =
      test::merged(test::box_mesh({0, 0, 0}, {1, 1, 1}), test::box_mesh({1, 1, 0}, {2, 2, 1}));
  // Weld b's corners (1,1,0) and (1,1,1) (its vertices 8 and 12) onto a's 3 and 7.
  for (auto& t : m.triangles)
    for (auto& v : t) v = v == 8 ? 3 : (v == 12 ? 7 : v);
  const MeshCertificate c = certify_mesh(m);
  EXPECT_EQ(c.nonmanifold_edges, 1u);
  EXPECT_FALSE(c.manifold());
  EXPECT_EQ(c.unused_vertices, 2u);
  EXPECT_FALSE(c.watertight());
  EXPECT_GE(c.components, 1u);
}

TEST(Certify, TwoBoxesTouchingAtACornerHaveANonManifoldVertex) {
  SurfaceMesh m =
      test::merged(test::box_mesh({0, 0, 0}, {1, 1, 1}), test::box_mesh({1, 1, 1}, {2, 2, 2}));
  for (auto& t : m.triangles)
    for (auto& v : t) v = v == 8 ? 7 : v;  // b's corner (1,1,1) is a's corner 7
  const MeshCertificate c = certify_mesh(m);
  EXPECT_EQ(c.nonmanifold_vertices, 1u);
  EXPECT_EQ(c.nonmanifold_edges, 0u);
  EXPECT_TRUE(c.closed());
  EXPECT_FALSE(c.manifold());
}

TEST(Certify, MisorientedAndDegenerateTrianglesAreCounted) {
  SurfaceMesh m = kCube;
  std::swap(m.triangles[0][1], m.triangles[0][2]);  // one triangle flipped: its 3 edges
  MeshCertificate c = certify_mesh(m);
  EXPECT_EQ(c.misoriented_edges, 3u);
  EXPECT_FALSE(c.oriented());
  EXPECT_FALSE(c.watertight());

  m = kCube;
  m.triangles.push_back({0, 0, 1});
  m.triangles.push_back({0, 1, 99});
  c = certify_mesh(m);
  EXPECT_EQ(c.degenerate_triangles, 2u);
  EXPECT_FALSE(c.manifold());
}

TEST(Certify, AZeroAreaTriangleIsASelfIntersection) {
  // Corner 2 (0, 2, 0) moved onto the midpoint of the diagonal 0-3 of the face z = 0: the
  // triangle (0, 2, 3) keeps its three distinct indices but has no area.
  SurfaceMesh m = kCube;
  m.vertices[2] = {0.5f, 1, 0};
  const MeshCertificate c = certify_mesh(m);
  EXPECT_TRUE(c.closed());
  EXPECT_TRUE(c.manifold());
  EXPECT_GT(c.self_intersections, 0u);
  EXPECT_FALSE(c.watertight());
}

TEST(Certify, EmptyMeshIsValid) {
  const MeshCertificate c = certify_mesh(SurfaceMesh{}, 0.0);
  EXPECT_TRUE(c.watertight());
  EXPECT_EQ(c.components, 0u);
  EXPECT_EQ(c.volume, 0.0);
}

}  // namespace
}  // namespace sph
