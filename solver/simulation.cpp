#include "solver/simulation.h"

#include <omp.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "solver/errors.h"

namespace sph {

namespace {
class Stopwatch {
 public:
  explicit Stopwatch(double& sink) : sink_(sink), t0_(std::chrono::steady_clock::now()) {}
  ~Stopwatch() {
    sink_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  double& sink_;
  std::chrono::steady_clock::time_point t0_;
};
}  // namespace

double StepLimits::min() const {
  return std::min({cfl, viscous, force});
}

const char* StepLimits::limiting() const {
  const double m = min();
  return m == cfl ? "CFL" : (m == viscous ? "viscous" : "force");
}

Simulation::Simulation(const SceneDef& scene, int threads)
    : scene_(scene),
      kernels_(scene.particles.support_radius),
      grid_(scene.particles.support_radius),
      threads_(std::max(1, threads)) {
  resolve(scene_);
  for (const Vec3& x : initial_positions(scene_))
    particles_.add(x, scene_.particles.initial_velocity);
}

void Simulation::find_neighbours() {
  Stopwatch sw(times_.neighbours);
  grid_.build(particles_.position);
  // Reordering every step keeps each cell's particles contiguous, so the 27-cell scans below
  // read 9 contiguous runs: worth more than the O(n) gather it costs (see bench/).
  particles_.permute(grid_.order());
  grid_.mark_reordered();
  // Split copies of positions and velocities let the neighbour loops run 8 lanes wide.
  const std::size_t n = particles_.size();
  for (auto* a : {&px_, &py_, &pz_, &vx_, &vy_, &vz_}) a->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = particles_.position[i], v = particles_.velocity[i];
    px_[i] = x.x, py_[i] = x.y, pz_[i] = x.z;
    vx_[i] = v.x, vy_[i] = v.y, vz_[i] = v.z;
  }
}

void Simulation::compute_density() {
  Stopwatch sw(times_.density);
  const std::size_t n = particles_.size();
  const float *px = px_.data(), *py = py_.data(), *pz = pz_.data();
  float* rho = particles_.density.data();
  float* p = particles_.pressure.data();
  const float m = scene_.fluid.particle_mass, h2 = kernels_.h2, c = kernels_.poly6_constant();
  const float k = scene_.fluid.stiffness, rho0 = scene_.fluid.rest_density;
  const float p_min =
      scene_.fluid.clamp_negative_pressure ? 0.0f : -std::numeric_limits<float>::max();
  const bool wall_density = scene_.wall_density;
  // Work is cut into chunks of particles, each with its own neighbour buffer. What a particle
  // computes does not depend on the chunk or the thread that runs it.
  const std::size_t chunks = std::clamp<std::size_t>(n / 2048, 1, 16 * std::size_t(threads_));
  chunk_start_.resize(chunks + 1);
  for (std::size_t q = 0; q <= chunks; ++q) chunk_start_[q] = static_cast<uint32_t>(n * q / chunks);
  nb_.resize(chunks);
  nb_begin_.resize(n + 1);
  nb_end_.resize(chunks);
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1) if (chunks > 1)
  for (std::size_t q = 0; q < chunks; ++q) {
    std::vector<uint32_t>& list = nb_[q];
    std::size_t used = 0;
    for (uint32_t i = chunk_start_[q]; i < chunk_start_[q + 1]; ++i) {
      const float xi = px[i], yi = py[i], zi = pz[i];
      uint32_t rb[UniformGrid::kMaxRuns], re[UniformGrid::kMaxRuns];
      const int runs = grid_.runs({xi, yi, zi}, rb, re);
      // Room for every candidate, so the loop below stores without checks.
      std::size_t candidates = 0;
      for (int r = 0; r < runs; ++r) candidates += re[r] - rb[r];
      if (list.size() < used + candidates) list.resize((used + candidates) * 5 / 4);
      uint32_t* out = list.data() + used;
      nb_begin_[i] = static_cast<uint32_t>(used);
      float sum = 0.0f;
      for (int r = 0; r < runs; ++r) {
        for (uint32_t j = rb[r]; j < re[r]; ++j) {
          const float dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
          // Branch-free (most candidates are outside the support, so a branch would mispredict):
          // the sign bit of h^2 - r^2 decides whether j is kept.
          const float d = h2 - (dx * dx + dy * dy + dz * dz);
          const int32_t neg = std::bit_cast<int32_t>(d) >> 31;  // all ones when d < 0
          const float dp = std::bit_cast<float>(std::bit_cast<int32_t>(d) & ~neg);  // max(d, 0)
          sum += dp * dp * dp;
          const uint32_t inside = 1u + static_cast<uint32_t>(neg);
          *out = j;
          out += inside & static_cast<uint32_t>(j != i);  // self is in the density, not the list
        }
      }
      used = static_cast<std::size_t>(out - list.data());
      rho[i] = m * c * sum + (wall_density ? wall_density_(xi, yi, zi) : 0.0f);
      p[i] = std::max(k * (rho[i] - rho0), p_min);
    }
    nb_end_[q] = static_cast<uint32_t>(used);
  }
}

float Simulation::wall_density_(float x, float y, float z) const {
  // Each wall face counts as a half-space of fluid at rest density: its poly6 sum at distance d
  // is rho0 F(d/h), F(u) = 315/256 * int_u^1 (1 - t^2)^4 dt (Harada, Koshizuka & Kawaguchi
  // 2007's wall weight, for poly6; F(0) = 1/2). Corners count both faces.
  const float inv_h = 1.0f / kernels_.h;
  const float p[3] = {x, y, z};
  float sum = 0.0f;
  for (int a = 0; a < 3; ++a)
    for (const float d : {p[a] - scene_.domain.min[a], scene_.domain.max[a] - p[a]}) {
      const float u = std::max(d * inv_h, 0.0f);
      if (u >= 1.0f) continue;
      const float u2 = u * u;
      // G(u) = u - 4u^3/3 + 6u^5/5 - 4u^7/7 + u^9/9, the antiderivative of (1 - u^2)^4.
      const float g = u * (1.0f + u2 * (-4.0f / 3 + u2 * (6.0f / 5 + u2 * (-4.0f / 7 + u2 / 9))));
      sum += 0.5f - (315.0f / 256.0f) * g;
    }
  return scene_.fluid.rest_density * sum;
}

void Simulation::compute_accelerations() {
  Stopwatch sw(times_.forces);
  const float *px = px_.data(), *py = py_.data(), *pz = pz_.data();
  const float *vx = vx_.data(), *vy = vy_.data(), *vz = vz_.data();
  const float* rho = particles_.density.data();
  const float* p = particles_.pressure.data();
  const int32_t* id = particles_.id.data();
  Vec3* acc = particles_.acceleration.data();
  const float m = scene_.fluid.particle_mass, h = kernels_.h;
  const float mu = scene_.fluid.viscosity;
  // grad W_spiky = -3 c (h - r)^2 r_hat and lap W_visc = 3 c (h - r), c = 15 / (pi h^6).
  const float c3 = 3.0f * kernels_.spiky_constant();
  const float tiny2 = 1e-12f * kernels_.h2;
  const Vec3 g = scene_.gravity;
  // Coincident particles have no separation direction: push them apart along a fixed axis,
  // signed by id so the pair force stays antisymmetric.
  const float ex = 1.0f / std::sqrt(14.0f), ey = 2.0f * ex, ez = 3.0f * ex;
  const std::size_t chunks = nb_.size();
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1) if (chunks > 1)
  for (std::size_t q = 0; q < chunks; ++q) {
    const uint32_t* list = nb_[q].data();
    const uint32_t last = chunk_start_[q + 1];
    for (uint32_t i = chunk_start_[q]; i < last; ++i) {
      const float xi = px[i], yi = py[i], zi = pz[i], vxi = vx[i], vyi = vy[i], vzi = vz[i];
      const float pi_ = p[i], m_rhoi = m / rho[i];
      const int32_t idi = id[i];
      const uint32_t b = nb_begin_[i], e = i + 1 < last ? nb_begin_[i + 1] : nb_end_[q];
      float ax = 0, ay = 0, az = 0;
      for (uint32_t k = b; k < e; ++k) {
        const uint32_t j = list[k];
        float dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
        const float r2 = dx * dx + dy * dy + dz * dz;
        float r, inv_r;
        if (r2 > tiny2) [[likely]] {
          r = std::sqrt(r2);
          inv_r = 1.0f / r;
        } else {
          const float s = idi < id[j] ? -1.0f : 1.0f;
          dx = s * ex, dy = s * ey, dz = s * ez;
          r = 0.0f;
          inv_r = 1.0f;
        }
        const float hr = h - r;
        const float w = m_rhoi / rho[j] * c3 * hr;
        // Pressure: -m (p_i + p_j) / (2 rho_i rho_j) dW/dr r_hat, dW/dr = -c3 (h - r)^2.
        const float fp = w * 0.5f * (pi_ + p[j]) * hr * inv_r;
        // Viscosity: mu m (v_j - v_i) / (rho_i rho_j) c3 (h - r).
        const float fv = mu * w;
        ax += fp * dx + fv * (vx[j] - vxi);
        ay += fp * dy + fv * (vy[j] - vyi);
        az += fp * dz + fv * (vz[j] - vzi);
      }
      acc[i] = Vec3{ax, ay, az} + g;
    }
  }
}

void Simulation::integrate(double dt_d) {
  Stopwatch sw(times_.integration);
  const long n = static_cast<long>(particles_.size());
  Vec3* x = particles_.position.data();
  Vec3* v = particles_.velocity.data();
  const Vec3* acc = particles_.acceleration.data();
  const float* rho = particles_.density.data();
  const int32_t* id = particles_.id.data();
  const float dt = static_cast<float>(dt_d);
  const float r = scene_.particles.radius, damping = scene_.wall_damping;
  const Box wall{scene_.domain.min + Vec3{r, r, r}, scene_.domain.max - Vec3{r, r, r}};
  const Box& dom = scene_.domain;
  // The step check rides along: the lowest id with each kind of fault, the same on any
  // number of threads.
  constexpr int32_t none = std::numeric_limits<int32_t>::max();
  int32_t bad_value = none, outside = none, too_fast = none;
  // A particle that moves farther than the kernel's support in one step has outrun every
  // neighbour it could interact with: the explicit scheme has lost stability (CFL number > 1).
  const float vmax2 = (kernels_.h / dt) * (kernels_.h / dt);
#pragma omp parallel for num_threads(threads_) schedule(static) \
    reduction(min                                               \
              : bad_value, outside, too_fast) if (n > 4096)
  for (long i = 0; i < n; ++i) {
    const Vec3 v_old = v[i];
    Vec3 vn = v_old + acc[i] * dt;
    Vec3 xn = x[i] + (v_old + vn) * (0.5f * dt);
    for (int a = 0; a < 3; ++a) {
      if (xn[a] < wall.min[a]) {
        xn[a] = wall.min[a];
        if (vn[a] < 0.0f) vn[a] = -damping * vn[a];
      } else if (xn[a] > wall.max[a]) {
        xn[a] = wall.max[a];
        if (vn[a] > 0.0f) vn[a] = -damping * vn[a];
      }
    }
    x[i] = xn;
    v[i] = vn;
    if (!is_finite(xn) || !is_finite(vn) || !std::isfinite(rho[i]))
      bad_value = std::min(bad_value, id[i]);
    else if (!dom.contains(xn))
      outside = std::min(outside, id[i]);
    else if (length2(vn) > vmax2)
      too_fast = std::min(too_fast, id[i]);
  }
  time_ += dt_d;
  ++steps_;
  if (bad_value != none || outside != none || too_fast != none)
    report_fault(dt_d, bad_value, outside, too_fast);
}

void Simulation::report_fault(double dt, int32_t bad_value, int32_t outside,
                              int32_t too_fast) const {
  const Vec3* x = particles_.position.data();
  const Vec3* v = particles_.velocity.data();
  const int32_t* id = particles_.id.data();
  constexpr int32_t none = std::numeric_limits<int32_t>::max();
  const bool nonfinite = bad_value != none;
  const int32_t who = nonfinite ? bad_value : (outside != none ? outside : too_fast);
  std::size_t k = 0;
  while (id[k] != who) ++k;
  std::ostringstream msg;
  msg << "step " << steps_ << " (t = " << time_ << " s, dt = " << dt << " s): particle " << who;
  if (nonfinite)
    msg << " has a non-finite value (position " << x[k].x << ", " << x[k].y << ", " << x[k].z
        << "; velocity " << v[k].x << ", " << v[k].y << ", " << v[k].z << ")";
  else if (outside != none)
    msg << " left the domain (position " << x[k].x << ", " << x[k].y << ", " << x[k].z << ")";
  else
    msg << " moved " << length(v[k]) * dt << " m in one step (speed " << length(v[k])
        << " m/s), farther than the kernel support h = " << kernels_.h << " m";
  // The velocities are already blown up; the limits worth quoting are those of the state the
  // step started from: the sound-speed CFL and the force limit of its accelerations.
  StepLimits lim = limits();
  lim.cfl = 0.2 * kernels_.h / lim.sound_speed;
  msg << ". The stable step at the start of this step was about " << lim.min() << " s ("
      << lim.limiting() << " limit); use --set time.dt=" << std::setprecision(2) << 0.9 * lim.min()
      << " or smaller";
  throw UnstableError(msg.str(), steps_, time_, who);
}

void Simulation::evaluate() {
  find_neighbours();
  compute_density();
  compute_accelerations();
}

void Simulation::step(double dt) {
  evaluate();
  integrate(dt);
}

StepLimits Simulation::limits() const {
  StepLimits l;
  const double h = kernels_.h;
  double vmax2 = 0, amax2 = 0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    vmax2 = std::max<double>(vmax2, length2(particles_.velocity[i]));
    amax2 = std::max<double>(amax2, length2(particles_.acceleration[i]));
  }
  l.sound_speed = std::sqrt(double(scene_.fluid.stiffness));
  l.max_speed = std::sqrt(vmax2);
  l.max_acceleration = std::sqrt(amax2);
  const double inf = std::numeric_limits<double>::infinity();
  l.cfl = (l.sound_speed + l.max_speed) > 0 ? 0.2 * h / (l.sound_speed + l.max_speed) : inf;
  const double nu = double(scene_.fluid.viscosity) / scene_.fluid.rest_density;
  l.viscous = nu > 0 ? 0.03 * h * h / nu : inf;
  l.force = l.max_acceleration > 0 ? 0.177 * std::sqrt(h / l.max_acceleration) : inf;
  return l;
}

std::size_t Simulation::memory_bytes() const {
  // What is allocated now, capacity included: call after a step for the steady-state figure.
  auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  const Particles& p = particles_;
  std::size_t b = bytes(p.position) + bytes(p.velocity) + bytes(p.acceleration) + bytes(p.density) +
                  bytes(p.pressure) + bytes(p.id);
  b += p.size() * (sizeof(Vec3) + sizeof(float) + sizeof(int32_t));  // permute()'s scratch
  for (const auto* a : {&px_, &py_, &pz_, &vx_, &vy_, &vz_}) b += bytes(*a);
  b += bytes(chunk_start_) + bytes(nb_begin_) + bytes(nb_end_);
  for (const auto& l : nb_) b += bytes(l);
  return b + grid_.memory_bytes();
}

// A model with state beyond the particles and time adds its line here, e.g.
// {"adaptive_dt.current", &self.dt_current_}: checkpoints then carry it with no format change.
template <class Self>
auto Simulation::scalar_slots(Self& self) {
  using Pointer = decltype(&self.time_);  // double* or const double*
  return std::vector<std::pair<const char*, Pointer>>{};
}

SimulationState Simulation::save_state() const {
  SimulationState s;
  s.particles = particles_;
  s.time = time_;
  s.steps = steps_;
  for (const auto& [name, value] : scalar_slots(*this)) s.scalars.emplace_back(name, *value);
  return s;
}

void Simulation::restore_state(const SimulationState& s) {
  const Particles& p = s.particles;
  const std::size_t n = p.size();
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (p.velocity.size() != n || p.acceleration.size() != n || p.density.size() != n ||
      p.pressure.size() != n || p.id.size() != n)
    bad("the state's particle arrays have different lengths");
  const std::vector<FieldView> theirs = p.fields();
  for (const FieldView& f : theirs) {
    const std::vector<float>* data = p.find_field(f.name);
    if (data && data->size() != n * std::size_t(f.components))
      bad("the state's field \"" + f.name + "\" has " + std::to_string(data->size()) +
          " values for " + std::to_string(n) + " particles of " + std::to_string(f.components) +
          " component(s)");
  }
  for (const FieldView& mine : particles_.fields()) {
    const auto it = std::find_if(theirs.begin(), theirs.end(),
                                 [&](const FieldView& f) { return f.name == mine.name; });
    if (it == theirs.end()) bad("the state lacks the field \"" + mine.name + "\"");
    if (it->components != mine.components || it->type != mine.type)
      bad("the state's field \"" + mine.name + "\" has " + std::to_string(it->components) +
          " component(s), this simulation's " + std::to_string(mine.components));
  }
  const auto slots = scalar_slots(*this);
  for (const auto& [name, value] : s.scalars)
    if (std::none_of(slots.begin(), slots.end(), [&](const auto& q) { return name == q.first; }))
      bad("the state holds a scalar \"" + name + "\" that this simulation does not keep");
  for (const auto& [name, value] : slots)
    if (std::none_of(s.scalars.begin(), s.scalars.end(),
                     [&](const auto& q) { return q.first == name; }))
      bad(std::string("the state lacks the scalar \"") + name + "\"");

  // Into the existing arrays, so references a model holds to its registered fields stay valid.
  particles_.position = p.position;
  particles_.velocity = p.velocity;
  particles_.acceleration = p.acceleration;
  particles_.density = p.density;
  particles_.pressure = p.pressure;
  particles_.id = p.id;
  for (const FieldView& f : theirs)
    if (const std::vector<float>* data = p.find_field(f.name))
      particles_.add_field(f.name, f.components) = *data;
  time_ = s.time;
  steps_ = s.steps;
  for (const auto& [name, value] : s.scalars)
    for (const auto& [slot, target] : slots)
      if (name == slot) *target = value;
}

double Simulation::kinetic_energy() const {
  double e = 0;
  for (const Vec3& v : particles_.velocity) e += 0.5 * double(length2(v));
  return e * scene_.fluid.particle_mass;
}

Vec3 Simulation::momentum() const {
  double s[3] = {0, 0, 0};
  for (const Vec3& v : particles_.velocity)
    for (int a = 0; a < 3; ++a) s[a] += v[a];
  const double m = scene_.fluid.particle_mass;
  return {float(s[0] * m), float(s[1] * m), float(s[2] * m)};
}

}  // namespace sph
