#include "solver/simulation.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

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

double StepLimits::min() const { return std::min({cfl, viscous, force}); }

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
  for (const Vec3& x : initial_positions(scene_)) particles_.add(x, scene_.particles.initial_velocity);
}

void Simulation::find_neighbours() {
  Stopwatch sw(times_.neighbours);
  grid_.build(particles_.position);
  // Reordering every step keeps each cell's particles contiguous, so the 27-cell scans below
  // read 9 contiguous runs: worth more than the O(n) gather it costs (see bench/).
  particles_.permute(grid_.order());
  grid_.mark_reordered();
}

void Simulation::compute_density() {
  Stopwatch sw(times_.density);
  const long n = static_cast<long>(particles_.size());
  const Vec3* x = particles_.position.data();
  float* rho = particles_.density.data();
  float* p = particles_.pressure.data();
  const float m = scene_.fluid.particle_mass, h2 = kernels_.h2, c = kernels_.poly6_constant();
  const float k = scene_.fluid.stiffness, rho0 = scene_.fluid.rest_density;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (long i = 0; i < n; ++i) {
    const Vec3 xi = x[i];
    float sum = 0.0f;
    grid_.for_each_run(xi, [&](uint32_t b, uint32_t e) {
#pragma omp simd reduction(+ : sum)
      for (uint32_t j = b; j < e; ++j) {
        const float dx = xi.x - x[j].x, dy = xi.y - x[j].y, dz = xi.z - x[j].z;
        const float d = std::max(h2 - (dx * dx + dy * dy + dz * dz), 0.0f);
        sum += d * d * d;
      }
    });
    rho[i] = m * c * sum;
    p[i] = k * (rho[i] - rho0);
  }
}

void Simulation::compute_accelerations() {
  Stopwatch sw(times_.forces);
  const long n = static_cast<long>(particles_.size());
  const Vec3* x = particles_.position.data();
  const Vec3* v = particles_.velocity.data();
  const float* rho = particles_.density.data();
  const float* p = particles_.pressure.data();
  const int32_t* id = particles_.id.data();
  Vec3* acc = particles_.acceleration.data();
  const float m = scene_.fluid.particle_mass, h = kernels_.h, h2 = kernels_.h2;
  const float mu = scene_.fluid.viscosity;
  // grad W_spiky = -3 c (h - r)^2 r_hat and lap W_visc = 3 c (h - r), c = 15 / (pi h^6).
  const float c3 = 3.0f * kernels_.spiky_constant();
  const float tiny2 = 1e-12f * h2;
  const Vec3 g = scene_.gravity;
  // Coincident particles have no separation direction: push them apart along a fixed axis,
  // signed by id so the pair force stays antisymmetric.
  const Vec3 axis = Vec3{1.0f, 2.0f, 3.0f} / std::sqrt(14.0f);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (long i = 0; i < n; ++i) {
    const Vec3 xi = x[i], vi = v[i];
    const float pi_ = p[i], inv_rhoi = 1.0f / rho[i];
    const int32_t idi = id[i];
    float ax = 0, ay = 0, az = 0;
    grid_.for_each_run(xi, [&](uint32_t b, uint32_t e) {
      for (uint32_t j = b; j < e; ++j) {
        float dx = xi.x - x[j].x, dy = xi.y - x[j].y, dz = xi.z - x[j].z;
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= h2) continue;
        float r, inv_r;
        if (r2 > tiny2) {
          r = std::sqrt(r2);
          inv_r = 1.0f / r;
        } else {
          const float s = idi < id[j] ? -1.0f : (idi > id[j] ? 1.0f : 0.0f);  // self: 0
          dx = axis.x * s, dy = axis.y * s, dz = axis.z * s;
          r = 0.0f;
          inv_r = 1.0f;
        }
        const float hr = h - r;
        const float mj_rhoij = m * inv_rhoi / rho[j];
        // Pressure: -m (p_i + p_j) / (2 rho_i rho_j) * dW/dr * r_hat, with dW/dr = -c3 (h-r)^2.
        const float fp = mj_rhoij * 0.5f * (pi_ + p[j]) * c3 * hr * hr * inv_r;
        // Viscosity: mu m (v_j - v_i) / (rho_i rho_j) * c3 (h - r).
        const float fv = mu * mj_rhoij * c3 * hr;
        ax += fp * dx + fv * (v[j].x - vi.x);
        ay += fp * dy + fv * (v[j].y - vi.y);
        az += fp * dz + fv * (v[j].z - vi.z);
      }
    });
    acc[i] = Vec3{ax, ay, az} + g;
  }
}

void Simulation::integrate(double dt_d) {
  Stopwatch sw(times_.integration);
  const long n = static_cast<long>(particles_.size());
  Vec3* x = particles_.position.data();
  Vec3* v = particles_.velocity.data();
  const Vec3* acc = particles_.acceleration.data();
  const float dt = static_cast<float>(dt_d);
  const float r = scene_.particles.radius, damping = scene_.wall_damping;
  const Box wall{scene_.domain.min + Vec3{r, r, r}, scene_.domain.max - Vec3{r, r, r}};
#pragma omp parallel for num_threads(threads_) schedule(static)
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
  }
  time_ += dt_d;
  ++steps_;
  check(dt_d);
}

void Simulation::check(double dt) const {
  const long n = static_cast<long>(particles_.size());
  const Vec3* x = particles_.position.data();
  const Vec3* v = particles_.velocity.data();
  const float* rho = particles_.density.data();
  const int32_t* id = particles_.id.data();
  const Box& dom = scene_.domain;
  // Find the lowest id with each kind of fault: the message is the same on any thread count.
  int32_t bad_value = std::numeric_limits<int32_t>::max(), outside = bad_value;
#pragma omp parallel for num_threads(threads_) schedule(static) \
    reduction(min : bad_value, outside)
  for (long i = 0; i < n; ++i) {
    if (!is_finite(x[i]) || !is_finite(v[i]) || !std::isfinite(rho[i]))
      bad_value = std::min(bad_value, id[i]);
    else if (!dom.contains(x[i]))
      outside = std::min(outside, id[i]);
  }
  if (bad_value == std::numeric_limits<int32_t>::max() &&
      outside == std::numeric_limits<int32_t>::max())
    return;
  const bool nonfinite = bad_value != std::numeric_limits<int32_t>::max();
  const int32_t who = nonfinite ? bad_value : outside;
  long k = 0;
  while (id[k] != who) ++k;
  std::ostringstream msg;
  msg << "step " << steps_ << " (t = " << time_ << " s, dt = " << dt << " s): particle " << who;
  if (nonfinite)
    msg << " has a non-finite value (position " << x[k].x << ", " << x[k].y << ", " << x[k].z
        << "; velocity " << v[k].x << ", " << v[k].y << ", " << v[k].z << ")";
  else
    msg << " left the domain (position " << x[k].x << ", " << x[k].y << ", " << x[k].z << ")";
  const StepLimits lim = limits();
  msg << ". The stable step for this state is about " << lim.min() << " s (" << lim.limiting()
      << " limit); try a smaller time.dt or a stiffer/more viscous fluid";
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
  const std::size_t n = particles_.size();
  return n * (3 * sizeof(Vec3) + 2 * sizeof(float) + sizeof(int32_t)) * 2  // arrays + scratch
         + grid_.memory_bytes();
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
