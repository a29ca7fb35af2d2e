#include "solver/particles.h"

#include <algorithm>
#include <cstring>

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

void Particles::reserve(std::size_t n) {
  position.reserve(n);
  velocity.reserve(n);
  acceleration.reserve(n);
  density.reserve(n);
  pressure.reserve(n);
  id.reserve(n);
  for (Extra& e : extras_) e.data.reserve(n * e.components);
}

std::vector<float>& Particles::add_field(const std::string& name, int components, bool written) {
  for (Extra& e : extras_)
    if (e.name == name) return e.data;
  extras_.push_back({name, components, std::vector<float>(size() * components, 0.0f), written});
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
    out.push_back({e.name, e.components, FieldView::Type::Float32, e.data.data(), e.written});
  return out;
}

namespace {
// new[i] = old[order[i]] for n elements of `width` values of T: gathered into the scratch, then
// copied back, so one buffer serves every array (the copy back costs a fraction of the gather).
// The scratch is floats; values of other types go in and out with memcpy. Called inside a
// parallel region (or outside any, serially): its loops are shared among the region's threads.
// W: the width when known at compile time (0: `width`), so the copies inline.
// next_width: the width of the array gathered next (0: none; the region's end is the barrier
// then). Every thread gathers and copies
// back the same static share of i (the same loop bounds and schedule in one region give the
// same share), so the copy back needs no barrier before the next array's gather as long as
// that one fills the same stretch of the scratch, i.e. has the same width: each thread then
// overwrites only the scratch it has just read itself. A barrier on a shared 2-core machine
// costs a wake-up of tens of microseconds; this leaves 7 of the reordering's 12 (plus the
// region's end).
template <std::size_t W, class T>
void gather(T* v, std::size_t width, std::span<const uint32_t> order, float* out,
            std::size_t next_width) {
  static_assert(sizeof(T) == sizeof(float));
  const long n = static_cast<long>(order.size());
  const std::size_t w = W ? W : width;
  const uint32_t* o = order.data();
  // Every thread's gather must finish before any copy back overwrites v.
#pragma omp for schedule(static)
  for (long i = 0; i < n; ++i) std::memcpy(out + i * w, v + o[i] * w, w * sizeof(T));
#pragma omp for schedule(static) nowait
  for (long i = 0; i < n; ++i) std::memcpy(v + i * w, out + i * w, w * sizeof(T));
  if (next_width != 0 && next_width != w) {
#pragma omp barrier
  }
}
}  // namespace

void Particles::permute(std::span<const uint32_t> order, int threads,
                        std::vector<float>* lent) {
  std::vector<float>& scratch = lent ? *lent : scratch_;
  std::size_t width = 3;
  for (const Extra& e : extras_) width = std::max(width, std::size_t(e.components));
  if (scratch.size() < order.size() * width) scratch.resize(order.size() * width);
  float* out = scratch.data();
  // Positions, velocities and accelerations as three floats each. One parallel region for all
  // the arrays: waking the threads once costs less than once per array.
  static_assert(sizeof(Vec3) == 3 * sizeof(float));
#pragma omp parallel num_threads(threads) if (order.size() > 16384)
  {
    gather<3>(reinterpret_cast<float*>(position.data()), 3, order, out, 3);
    gather<3>(reinterpret_cast<float*>(velocity.data()), 3, order, out, 3);
    gather<3>(reinterpret_cast<float*>(acceleration.data()), 3, order, out, 1);
    gather<1>(density.data(), 1, order, out, 1);
    gather<1>(pressure.data(), 1, order, out, 1);
    gather<1>(id.data(), 1, order, out, extras_.empty() ? 0 : std::size_t(extras_[0].components));
    for (std::size_t k = 0; k < extras_.size(); ++k)
      gather<0>(extras_[k].data.data(), std::size_t(extras_[k].components), order, out,
                k + 1 < extras_.size() ? std::size_t(extras_[k + 1].components) : 0);
  }
}

}  // namespace sph
