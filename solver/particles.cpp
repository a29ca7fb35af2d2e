#include "solver/particles.h"

#include <algorithm>

namespace sph {

void Particles::add(Vec3 x, Vec3 v) {
  id.push_back(static_cast<int32_t>(position.size()));
  position.push_back(x);
  velocity.push_back(v);
  acceleration.emplace_back();
  density.push_back(0.0f);
  pressure.push_back(0.0f);
  for (Extra& e : extras_) e.data.resize(position.size() * e.components, 0.0f);
}

std::vector<float>& Particles::add_field(const std::string& name, int components) {
  for (Extra& e : extras_)
    if (e.name == name) return e.data;
  extras_.push_back({name, components, std::vector<float>(size() * components, 0.0f)});
  return extras_.back().data;
}

const std::vector<float>* Particles::find_field(const std::string& name) const {
  for (const Extra& e : extras_)
    if (e.name == name) return &e.data;
  return nullptr;
}

std::vector<FieldView> Particles::fields() const {
  std::vector<FieldView> out = {
      {"velocity", 3, FieldView::Type::Float32, velocity.data()},
      {"density", 1, FieldView::Type::Float32, density.data()},
      {"pressure", 1, FieldView::Type::Float32, pressure.data()},
      {"id", 1, FieldView::Type::Int32, id.data()},
  };
  for (const Extra& e : extras_)
    out.push_back({e.name, e.components, FieldView::Type::Float32, e.data.data()});
  return out;
}

namespace {
// new[i] = old[order[i]] for n elements of `width` values of T: gathered into the scratch, then
// copied back, so one buffer serves every array (the cheaper figure per particle in memory;
// the copy back is a fraction of the gather's time).
template <class T>
void gather(T* v, std::size_t width, std::span<const uint32_t> order,
            std::vector<unsigned char>& scratch, int threads) {
  const long n = static_cast<long>(order.size());
  const std::size_t bytes = order.size() * width * sizeof(T);
  if (scratch.size() < bytes) scratch.resize(bytes);
  T* out = reinterpret_cast<T*>(scratch.data());
  const uint32_t* o = order.data();
#pragma omp parallel num_threads(threads) if (n > 16384)
  {
#pragma omp for schedule(static)
    for (long i = 0; i < n; ++i)
      for (std::size_t c = 0; c < width; ++c) out[i * width + c] = v[o[i] * width + c];
#pragma omp for schedule(static)
    for (long i = 0; i < n; ++i)
      for (std::size_t c = 0; c < width; ++c) v[i * width + c] = out[i * width + c];
  }
}
}  // namespace

void Particles::permute(std::span<const uint32_t> order, int threads) {
  // Positions, velocities and accelerations as three floats each.
  static_assert(sizeof(Vec3) == 3 * sizeof(float));
  gather(reinterpret_cast<float*>(position.data()), 3, order, scratch_, threads);
  gather(reinterpret_cast<float*>(velocity.data()), 3, order, scratch_, threads);
  gather(reinterpret_cast<float*>(acceleration.data()), 3, order, scratch_, threads);
  gather(density.data(), 1, order, scratch_, threads);
  gather(pressure.data(), 1, order, scratch_, threads);
  gather(id.data(), 1, order, scratch_, threads);
  for (Extra& e : extras_)
    gather(e.data.data(), std::size_t(e.components), order, scratch_, threads);
}

}  // namespace sph
