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
template <class T>
void gather(std::vector<T>& v, std::span<const uint32_t> order, std::vector<T>& scratch) {
  scratch.resize(v.size());
  const std::size_t n = order.size();
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) scratch[i] = v[order[i]];
  v.swap(scratch);
}
}  // namespace

void Particles::permute(std::span<const uint32_t> order) {
  gather(position, order, scratch3_);
  gather(velocity, order, scratch3_);
  gather(acceleration, order, scratch3_);
  gather(density, order, scratch1_);
  gather(pressure, order, scratch1_);
  gather(id, order, scratch_id_);
  for (Extra& e : extras_) {
    if (e.components == 1) {
      gather(e.data, order, scratch1_);
      continue;
    }
    std::vector<float> out(e.data.size());
    const std::size_t c = e.components;
    for (std::size_t i = 0; i < order.size(); ++i)
      std::copy_n(&e.data[order[i] * c], c, &out[i * c]);
    e.data.swap(out);
  }
}

}  // namespace sph
