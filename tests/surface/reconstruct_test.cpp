#include "surface/reconstruct.h"

#include <gtest/gtest.h>

#include <cstring>
#include <numbers>

#include "shapes.h"
#include "surface/certify.h"

namespace sph {
namespace {

constexpr float kS = 0.02f;  // particle spacing, m
const float kVol = kS * kS * kS;

SurfaceMesh surface(const std::vector<Vec3>& p, const SurfaceDef& def = {}, int threads = 1) {
  return reconstruct_surface(p, std::span(&kVol, 1), kS, def, threads);
}

void expect_watertight(const MeshCertificate& c) {
  EXPECT_TRUE(c.closed()) << c.border_edges << " border edges";
  EXPECT_TRUE(c.manifold()) << c.nonmanifold_edges << " non-manifold edges, "
                            << c.nonmanifold_vertices << " non-manifold vertices";
  EXPECT_TRUE(c.oriented()) << c.misoriented_edges << " misoriented edges";
  EXPECT_TRUE(c.outward);
  EXPECT_EQ(c.self_intersections, 0u);
}

// The honest reference is the particles' own volume N m / rho0 = N s^3: it is all the
// reconstruction knows. For lattice points within radius R it approximates the ball's volume
// (each point stands for the cube of side s around it), which is checked separately, so the
// surface is also within 3% of the ball.
TEST(Reconstruct, BallIsOneClosedComponentOfTheParticlesVolume) {
  const float r = 12 * kS;
  const auto p = test::lattice_ball({0.31f * kS, 0.17f * kS, -0.23f * kS}, r, kS);
  const double particles = double(p.size()) * kVol, ball = 4.0 / 3 * std::numbers::pi * r * r * r;
  ASSERT_NEAR(particles / ball, 1.0, 0.01);

  const MeshCertificate c = certify_mesh(surface(p), particles);
  expect_watertight(c);
  EXPECT_EQ(c.components, 1u);
  EXPECT_LT(std::abs(c.volume_error), 0.03) << "volume error " << c.volume_error;
  EXPECT_LT(std::abs(c.volume / ball - 1), 0.03);
  std::cout << "ball R = 12 s: volume error " << 100 * c.volume_error << "% vs N s^3, "
            << 100 * (c.volume / ball - 1) << "% vs 4/3 pi R^3\n";
}

TEST(Reconstruct, BlockOf50CubedKeepsItsVolume) {
  const auto p = test::lattice_block({0.1f, 0.2f, 0.3f}, 50, 50, 50, kS);
  const MeshCertificate c = certify_mesh(surface(p), double(p.size()) * kVol);
  expect_watertight(c);
  EXPECT_EQ(c.components, 1u);
  EXPECT_LT(std::abs(c.volume_error), 0.02) << "volume error " << c.volume_error;
  std::cout << "50^3 block: volume error " << 100 * c.volume_error << "%, " << c.triangles
            << " triangles\n";
}

TEST(Reconstruct, SeparatedBlobsAreSeparateComponents) {
  auto p = test::lattice_ball({0, 0, 0}, 5 * kS, kS);
  const auto q = test::lattice_ball({14 * kS, 0, 0}, 4 * kS, kS);  // 5 spacings of air between
  p.insert(p.end(), q.begin(), q.end());
  const MeshCertificate c = certify_mesh(surface(p), double(p.size()) * kVol);
  expect_watertight(c);
  EXPECT_EQ(c.components, 2u);
}

TEST(Reconstruct, FluidAgainstAWallIsStillClosed) {
  // A dome resting on the floor y = 0: the lowest particles sit half a spacing above it, as the
  // solver's walls keep them. The surface closes just below the floor.
  const auto p = test::lattice_ball({0, 0, 0}, 10 * kS, kS, 0.0f);
  std::vector<Vec3> q = p;
  for (Vec3& x : q) x.y += 0.5f * kS;
  const SurfaceMesh m = surface(q);
  const MeshCertificate c = certify_mesh(m, double(q.size()) * kVol);
  expect_watertight(c);
  EXPECT_EQ(c.components, 1u);
  EXPECT_LT(std::abs(c.volume_error), 0.03) << "volume error " << c.volume_error;
  float lowest = 1e9f;
  for (const Vec3& v : m.vertices) lowest = std::min(lowest, v.y);
  EXPECT_LT(lowest, 0.0f);
  EXPECT_GT(lowest, -0.5f * kS);
}

TEST(Reconstruct, NoParticlesGiveAnEmptyValidMesh) {
  const SurfaceMesh m = surface({});
  EXPECT_TRUE(m.vertices.empty());
  EXPECT_TRUE(m.triangles.empty());
  const MeshCertificate c = certify_mesh(m, 0.0);
  expect_watertight(c);
  EXPECT_EQ(c.components, 0u);
  EXPECT_EQ(c.volume, 0.0);
  EXPECT_EQ(c.volume_error, 0.0);
}

TEST(Reconstruct, OneParticleIsASmallClosedBlob) {
  const SurfaceMesh m = surface({{1, 2, 3}});
  const MeshCertificate c = certify_mesh(m);
  expect_watertight(c);
  EXPECT_EQ(c.components, 1u);
  // Inside the kernel's support ball, around the particle.
  const double h = SurfaceDef{}.kernel_radius * kS;
  EXPECT_GT(c.volume, 0.0);
  EXPECT_LT(c.volume, 4.0 / 3 * std::numbers::pi * h * h * h);
  for (const Vec3& v : m.vertices) EXPECT_LT(length(v - Vec3{1, 2, 3}), h);
}

TEST(Reconstruct, NormalsAreUnitAndPointOut) {
  const auto p = test::lattice_ball({0, 0, 0}, 8 * kS, kS);
  const SurfaceMesh m = surface(p);
  ASSERT_EQ(m.normals.size(), m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    EXPECT_NEAR(length(m.normals[i]), 1.0f, 1e-5f);
    EXPECT_GT(dot(m.normals[i], m.vertices[i]), 0.0f);  // the ball's centre is the origin
  }
}

TEST(Reconstruct, SameMeshOnOneAndTwoThreads) {
  auto p = test::lattice_block({0, 0, 0}, 40, 12, 30, kS);
  test::jitter(p, 0.3f * kS);
  const SurfaceMesh a = surface(p, {}, 1), b = surface(p, {}, 2);
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  EXPECT_EQ(std::memcmp(a.vertices.data(), b.vertices.data(), a.vertices.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.normals.data(), b.normals.data(), a.normals.size() * sizeof(Vec3)), 0);
  EXPECT_TRUE(a.triangles == b.triangles);
}

TEST(Reconstruct, SmoothingKeepsTheVolume) {
  // Windowed-sinc smoothing must not shrink the fluid the way Laplacian smoothing would.
  const auto p = test::lattice_ball({0, 0, 0}, 10 * kS, kS);
  SurfaceDef raw;
  raw.smoothing_iterations = 0;
  SurfaceDef smooth;
  smooth.smoothing_iterations = 20;
  const double v0 = certify_mesh(surface(p, raw)).volume;
  const double v1 = certify_mesh(surface(p, smooth)).volume;
  EXPECT_NEAR(v1 / v0, 1.0, 0.005);
}

TEST(Reconstruct, InvalidSettingsNameTheKey) {
  SurfaceDef d;
  d.iso = 1.5f;
  try {
    validate(d);
    FAIL() << "iso 1.5 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("surface.iso"), std::string::npos) << e.what();
  }
  d = {};
  d.cell_size = 1.5f;  // above kernel_radius / 2
  EXPECT_THROW(validate(d), std::invalid_argument);
  d = {};
  d.volume = "mass";
  EXPECT_THROW(validate(d), std::invalid_argument);
}

}  // namespace
}  // namespace sph
