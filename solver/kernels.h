// Smoothing kernels of Müller, Charypar & Gross, "Particle-Based Fluid Simulation for Interactive
// Applications", SCA 2003 (section 3.5, eqs. 20-22).
//
// Convention used everywhere in this project: h is the kernel's SUPPORT RADIUS (W = 0 for r >= h),
// as in Müller's paper, not a smoothing length. Units: h and r in metres, W in 1/m^3,
// gradients in 1/m^4, Laplacians in 1/m^5. Every kernel integrates to 1 over its support ball.
#pragma once

#include <numbers>

#include "solver/vec3.h"

namespace sph {

struct KernelsMuller2003 {
  explicit KernelsMuller2003(float support_radius);

  float h;   // support radius, m
  float h2;  // h^2

  // poly6: W(r) = 315 / (64 pi h^9) (h^2 - r^2)^3, used for density. Takes r^2 (no sqrt needed).
  float poly6(float r2) const {
    if (r2 >= h2) return 0.0f;
    const float d = h2 - r2;
    return poly6_c_ * d * d * d;
  }
  // Gradient of poly6 with respect to x_i, for the separation r = x_i - x_j.
  Vec3 poly6_gradient(Vec3 r) const {
    const float r2 = length2(r);
    if (r2 >= h2) return {};
    const float d = h2 - r2;
    return r * (-6.0f * poly6_c_ * d * d);
  }

  // spiky: W(r) = 15 / (pi h^6) (h - r)^3, whose gradient does not vanish at r = 0, so pressure
  // keeps particles apart where poly6's would not.
  float spiky(float r) const {
    if (r >= h) return 0.0f;
    const float d = h - r;
    return spiky_c_ * d * d * d;
  }
  // dW_spiky/dr = -45 / (pi h^6) (h - r)^2 (negative inside the support, 0 outside).
  float spiky_dwdr(float r) const {
    if (r >= h) return 0.0f;
    const float d = h - r;
    return -3.0f * spiky_c_ * d * d;
  }

  // viscosity: W(r) = 15 / (2 pi h^3) (-r^3 / (2 h^3) + r^2 / h^2 + h / (2 r) - 1) for 0 < r < h.
  float viscosity(float r) const;
  // Its Laplacian: 45 / (pi h^6) (h - r), positive on the whole support, which is why Müller uses
  // it: the viscous force never accelerates particles apart.
  float viscosity_laplacian(float r) const {
    if (r >= h) return 0.0f;
    return 3.0f * spiky_c_ * (h - r);
  }

  float poly6_constant() const { return poly6_c_; }
  float spiky_constant() const { return spiky_c_; }

 private:
  float poly6_c_;  // 315 / (64 pi h^9)
  float spiky_c_;  // 15 / (pi h^6)
};

inline KernelsMuller2003::KernelsMuller2003(float support_radius)
    : h(support_radius), h2(support_radius * support_radius) {
  const double hd = support_radius, pi = std::numbers::pi;
  poly6_c_ = static_cast<float>(315.0 / (64.0 * pi * std::pow(hd, 9)));
  spiky_c_ = static_cast<float>(15.0 / (pi * std::pow(hd, 6)));
}

inline float KernelsMuller2003::viscosity(float r) const {
  if (r >= h || r <= 0.0f) return 0.0f;
  const double hd = h, rd = r, pi = std::numbers::pi;
  const double v = -rd * rd * rd / (2 * hd * hd * hd) + rd * rd / (hd * hd) + hd / (2 * rd) - 1;
  return static_cast<float>(15.0 / (2.0 * pi * hd * hd * hd) * v);
}

}  // namespace sph
