// Particles (solver/particles.h): every per-particle array, registered ones included, follows a
// permutation, and fields() lists what writers need.
#include "solver/particles.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

namespace sph {
namespace {

// n particles whose every value is distinct and derived from its index k, so a misplaced value
// is always detected: position (k, 2k, 3k)/8, velocity, density, pressure, acceleration, extras.
void fill(Particles& p, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    const float f = float(k);
    p.add({f / 8, f / 4, 3 * f / 8}, {-f, f + 0.5f, 2 * f});
  }
  for (std::size_t k = 0; k < n; ++k) {
    const float f = float(k);
    p.density[k] = 1000 + f;
    p.pressure[k] = -f * 3;
    p.acceleration[k] = {f * 7, -f * 11, f * 13};
  }
}

// With the extra fields "temperature" (1 component, registered before the particles exist),
// "vorticity" (3) and "uv" (2), registered after.
Particles make(std::size_t n) {
  Particles p;
  p.add_field("temperature", 1);
  fill(p, n);
  p.add_field("vorticity", 3);
  p.add_field("uv", 2);
  // References only after the last registration: registering may move the earlier fields.
  std::vector<float>& scalar = p.add_field("temperature", 1);
  std::vector<float>& vector = p.add_field("vorticity", 3);
  std::vector<float>& pair = p.add_field("uv", 2);
  for (std::size_t k = 0; k < n; ++k) {
    scalar[k] = 300.0f + float(k);
    for (int c = 0; c < 3; ++c) vector[3 * k + c] = float(k) * 10 + float(c);
    for (int c = 0; c < 2; ++c) pair[2 * k + c] = -float(k) * 10 - float(c);
  }
  return p;
}

TEST(Particles, AddFillsEveryArray) {
  Particles p;
  std::vector<float>& t = p.add_field("t", 1);
  EXPECT_TRUE(t.empty());
  p.add({1, 2, 3}, {4, 5, 6});
  p.add({7, 8, 9}, {0, 0, 1});
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.velocity.size(), 2u);
  EXPECT_EQ(p.acceleration.size(), 2u);
  EXPECT_EQ(p.density.size(), 2u);
  EXPECT_EQ(p.pressure.size(), 2u);
  EXPECT_EQ(p.id, (std::vector<int32_t>{0, 1}));
  EXPECT_EQ(p.position[1], (Vec3{7, 8, 9}));
  EXPECT_EQ(p.velocity[0], (Vec3{4, 5, 6}));
  // The field registered earlier grew with the particles, zero-filled.
  EXPECT_EQ(p.add_field("t", 1), (std::vector<float>{0, 0}));
  // A field registered later starts zero-filled at the current size.
  EXPECT_EQ(p.add_field("w", 3), (std::vector<float>(6, 0.0f)));
}

TEST(Particles, AddFieldReturnsTheExistingField) {
  Particles p;
  fill(p, 5);
  std::vector<float>& a = p.add_field("temperature", 1);
  a[3] = 42.0f;
  std::vector<float>& b = p.add_field("temperature", 1);
  EXPECT_EQ(&a, &b);
  EXPECT_EQ(b[3], 42.0f);
  EXPECT_EQ(p.fields().size(), 5u) << "registering twice must not add a second field";
}

TEST(Particles, PermuteAppliesToEveryArray) {
  for (std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(1000)}) {
    Particles p = make(n);
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::mt19937 rng{static_cast<uint32_t>(n)};
    std::shuffle(order.begin(), order.end(), rng);

    Particles before = p;
    const std::vector<float> scalar = before.add_field("temperature", 1);
    const std::vector<float> vector = before.add_field("vorticity", 3);
    const std::vector<float> pair = before.add_field("uv", 2);
    p.permute(order);
    ASSERT_EQ(p.size(), n);
    const std::vector<float>& s = p.add_field("temperature", 1);
    const std::vector<float>& v = p.add_field("vorticity", 3);
    const std::vector<float>& uv = p.add_field("uv", 2);
    ASSERT_EQ(s.size(), n);
    ASSERT_EQ(v.size(), 3 * n);
    ASSERT_EQ(uv.size(), 2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const uint32_t o = order[i];
      EXPECT_EQ(p.position[i], before.position[o]) << i;
      EXPECT_EQ(p.velocity[i], before.velocity[o]) << i;
      EXPECT_EQ(p.acceleration[i], before.acceleration[o]) << i;
      EXPECT_EQ(p.density[i], before.density[o]) << i;
      EXPECT_EQ(p.pressure[i], before.pressure[o]) << i;
      EXPECT_EQ(p.id[i], before.id[o]) << i;
      EXPECT_EQ(s[i], scalar[o]) << i;
      for (int c = 0; c < 3; ++c) EXPECT_EQ(v[3 * i + c], vector[3 * o + c]) << i << "," << c;
      for (int c = 0; c < 2; ++c) EXPECT_EQ(uv[2 * i + c], pair[2 * o + c]) << i << "," << c;
    }
    // Applying the inverse permutation restores the original state exactly.
    std::vector<uint32_t> inverse(n);
    for (std::size_t i = 0; i < n; ++i) inverse[order[i]] = uint32_t(i);
    p.permute(inverse);
    EXPECT_EQ(p.position, before.position);
    EXPECT_EQ(p.velocity, before.velocity);
    EXPECT_EQ(p.acceleration, before.acceleration);
    EXPECT_EQ(p.density, before.density);
    EXPECT_EQ(p.pressure, before.pressure);
    EXPECT_EQ(p.id, before.id);
    EXPECT_EQ(p.add_field("temperature", 1), scalar);
    EXPECT_EQ(p.add_field("vorticity", 3), vector);
    EXPECT_EQ(p.add_field("uv", 2), pair);
  }
}

TEST(Particles, FieldsListsBuiltinsThenExtras) {
  Particles p = make(20);
  std::vector<uint32_t> order(20);
  std::iota(order.rbegin(), order.rend(), 0u);  // reversed
  p.permute(order);
  const std::vector<FieldView> fields = p.fields();
  ASSERT_EQ(fields.size(), 7u);
  const char* names[] = {"velocity", "density", "pressure", "id", "temperature", "vorticity", "uv"};
  const int components[] = {3, 1, 1, 1, 1, 3, 2};
  for (std::size_t k = 0; k < fields.size(); ++k) {
    EXPECT_EQ(fields[k].name, names[k]);
    EXPECT_EQ(fields[k].components, components[k]) << names[k];
    EXPECT_EQ(fields[k].type, k == 3 ? FieldView::Type::Int32 : FieldView::Type::Float32)
        << names[k];
    ASSERT_NE(fields[k].data, nullptr) << names[k];
  }
  // The views point at the current (permuted) data.
  EXPECT_EQ(fields[0].data, static_cast<const void*>(p.velocity.data()));
  EXPECT_EQ(fields[1].data, static_cast<const void*>(p.density.data()));
  EXPECT_EQ(fields[2].data, static_cast<const void*>(p.pressure.data()));
  EXPECT_EQ(fields[3].data, static_cast<const void*>(p.id.data()));
  const float* temperature = static_cast<const float*>(fields[4].data);
  const float* vorticity = static_cast<const float*>(fields[5].data);
  const int32_t* id = static_cast<const int32_t*>(fields[3].data);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(id[i], int32_t(19 - i));
    EXPECT_EQ(temperature[i], 300.0f + float(19 - i));
    EXPECT_EQ(vorticity[3 * i + 2], float(19 - i) * 10 + 2);
  }
}

TEST(Particles, FieldsWithoutExtras) {
  Particles p;
  fill(p, 3);
  const auto fields = p.fields();
  ASSERT_EQ(fields.size(), 4u);
  EXPECT_EQ(fields[0].name, "velocity");
  EXPECT_EQ(fields[3].name, "id");
  // Position is the points, not a field.
  for (const FieldView& f : fields) EXPECT_NE(f.name, "position");
}

}  // namespace
}  // namespace sph
