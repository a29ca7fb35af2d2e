// Particle storage: a structure of arrays. Hot per-step data (positions, velocities, densities,
// pressures, accelerations) sits in its own contiguous arrays; the id is cold data carried along.
// Models may register extra named fields; exporters list every field through fields() without
// knowing which model made it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "solver/vec3.h"

namespace sph {

// A read-only view of one per-particle field, for writers. data points at size*components values.
struct FieldView {
  enum class Type { Float32, Int32 };
  std::string name;
  int components = 1;
  Type type = Type::Float32;
  const void* data = nullptr;
  // False for solver state that is no output (the low parts of particles.precision = "double"):
  // checkpoints carry it, particle files leave it out.
  bool written = true;
};

class Particles {
 public:
  // Units: position m, velocity m/s, acceleration m/s^2, density kg/m^3, pressure Pa.
  std::vector<Vec3> position;
  std::vector<Vec3> velocity;
  std::vector<Vec3> acceleration;
  std::vector<float> density;
  std::vector<float> pressure;
  std::vector<int32_t> id;  // stable identity: survives the reordering done for cache locality

  std::size_t size() const { return position.size(); }
  void add(Vec3 x, Vec3 v);
  // Room for n particles in every array (no reallocation by add() up to n).
  void reserve(std::size_t n);

  // Registers a float field of `components` values per particle (zero-filled), or returns the
  // existing one of that name. Extra fields follow every reordering. written = false: state
  // for checkpoints only, left out of particle files (FieldView::written).
  std::vector<float>& add_field(const std::string& name, int components, bool written = true);
  // A registered field's values, or nullptr when no field has that name.
  const std::vector<float>* find_field(const std::string& name) const;

  // velocity, density, pressure, id, then registered fields, in that order. Position is not a
  // field: it is the points themselves.
  std::vector<FieldView> fields() const;

  // Reorders every per-particle array so that new[i] = old[order[i]]. order is a permutation.
  // threads: OpenMP threads for the copies (the result does not depend on them). scratch: a
  // buffer the caller lends (it is overwritten, and grown when it holds fewer floats than the
  // widest array); without one, permute() keeps its own between calls.
  void permute(std::span<const uint32_t> order, int threads = 1,
               std::vector<float>* scratch = nullptr);
  // The registered fields' values, by capacity.
  std::size_t field_bytes() const {
    std::size_t b = 0;
    for (const Extra& e : extras_) b += e.data.capacity() * sizeof(float);
    return b;
  }
  // The scratch permute() keeps when no buffer is lent.
  std::size_t scratch_bytes() const { return scratch_.capacity() * sizeof(float); }

 private:
  struct Extra {
    std::string name;
    int components;
    std::vector<float> data;
    bool written;
  };
  std::vector<Extra> extras_;
  std::vector<float> scratch_;
};

}  // namespace sph
