// Smoothing kernels. A scene picks one with FluidDef::kernel ("fluid.kernel"):
//  * "muller" (the seed's): Müller, Charypar & Gross, "Particle-Based Fluid Simulation for
//    Interactive Applications", SCA 2003 (section 3.5, eqs. 20-22): poly6 for the density, the
//    spiky kernel's gradient for pressure (KernelsMuller2003);
//  * "cubic_spline": the M4 cubic B-spline of Monaghan & Lattanzio, "A refined particle method
//    for astrophysical problems", Astron. Astrophys. 149, 1985 (CubicSplineMonaghan1985);
//  * "wendland": Wendland's C2 function in 3D, Wendland, "Piecewise polynomial, positive definite
//    and compactly supported radial functions of minimal degree", Adv. Comput. Math. 4, 1995
//    (WendlandC2Wendland1995). Dehnen & Aly, "Improving convergence in smoothed particle
//    hydrodynamics simulations without pairing instability", MNRAS 425, 2012, show that Wendland
//    kernels, unlike the B-splines, do not let particles pair up however many neighbours there
//    are, which is why a larger support helps them and not the cubic spline.
// A non-Müller kernel gives the density, the pressure force (its own gradient), the boundary
// particles' volumes, density and pressure terms, and DFSPH's gradients. Every kernel keeps
// Müller's viscosity Laplacian for the viscosity force (its Laplacian is positive on the whole
// support, so viscosity never accelerates a pair apart; the second derivatives of the spline and
// Wendland kernels change sign) and poly6 for surface tension's colour field (Müller's model).
//
// Convention used everywhere in this project: h is the kernel's SUPPORT RADIUS (W = 0 for r >= h),
// as in Müller's paper, not a smoothing length. Units: h and r in metres, W in 1/m^3,
// gradients in 1/m^4, Laplacians in 1/m^5. Every kernel integrates to 1 over its support ball.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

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

// Each non-Müller kernel is W(r) = value_constant() shape(q) and -dW/dr = slope_constant()
// slope(q), q = r / h, for 0 <= q; shape and slope are 0 from q = 1 on. The passes evaluate
// shape and slope (vectorised in solver/simulation.cpp, which mirrors these formulas) and scale
// by the constants once. Shape gives shape(q), slope(q) and the constants' numerators:
// value_constant() = Shape::kValue / (pi h^3), slope_constant() = Shape::kSlope / (pi h^4).
template <class Shape>
struct RadialKernel : Shape {
  explicit RadialKernel(float support_radius)
      : h(support_radius), h2(support_radius * support_radius), inv_h(1.0f / support_radius) {
    const double hd = support_radius, pi = std::numbers::pi;
    value_c_ = static_cast<float>(Shape::kValue / (pi * hd * hd * hd));
    slope_c_ = static_cast<float>(Shape::kSlope / (pi * hd * hd * hd * hd));
  }

  float h;      // support radius, m
  float h2;     // h^2
  float inv_h;  // 1 / h

  float w(float r) const { return value_c_ * Shape::shape(r * inv_h); }
  float dwdr(float r) const { return -slope_c_ * Shape::slope(r * inv_h); }
  float value_constant() const { return value_c_; }  // 1/m^3
  float slope_constant() const { return slope_c_; }  // 1/m^4

 private:
  float value_c_, slope_c_;
};

// M4 cubic B-spline on the support radius h. In its usual form on the smoothing length l = h / 2,
// s = r / l = 2 q: W = 1 / (pi l^3) (1 - 3/2 s^2 + 3/4 s^3) for s < 1, 1 / (4 pi l^3) (2 - s)^3 for
// 1 <= s < 2. With l = h / 2 that is 8 / (pi h^3) (1 - 6 q^2 + 6 q^3) for q < 1/2 and
// 8 / (pi h^3) 2 (1 - q)^3 for 1/2 <= q < 1. Normalisation: 4 pi h^3 8 / (pi h^3) int_0^1 q^2 f
// dq = 32 (19/960 + 11/960) = 1, with int_0^1/2 q^2 (1 - 6q^2 + 6q^3) dq = 1/24 - 3/80 + 1/64 and
// int_1/2^1 2 q^2 (1 - q)^3 dq = 2 (1/64 - 1/80 + 1/384). -dW/dr = 48 / (pi h^4) q (2 - 3q) for
// q < 1/2 and 48 / (pi h^4) (1 - q)^2 beyond.
struct CubicSplineShape {
  static constexpr double kValue = 8.0, kSlope = 48.0;
  static float shape(float q) {
    if (q < 0.5f) return 1.0f + 6.0f * q * q * (q - 1.0f);
    const float t = std::max(1.0f - q, 0.0f);
    return 2.0f * t * t * t;
  }
  static float slope(float q) {
    if (q < 0.5f) return q * (2.0f - 3.0f * q);
    const float t = std::max(1.0f - q, 0.0f);
    return t * t;
  }
};
using CubicSplineMonaghan1985 = RadialKernel<CubicSplineShape>;

// Wendland C2 in 3D on the support radius h: W = 21 / (2 pi h^3) (1 - q)^4 (1 + 4q), q = r / h.
// Normalisation: 4 pi h^3 21 / (2 pi h^3) int_0^1 q^2 (1 - q)^4 (1 + 4q) dq = 42 (1/105 + 4/280)
// = 1 (Beta integrals B(3, 5) = 1/105, B(4, 5) = 1/280). dW/dq = 21 / (2 pi h^3) (1 - q)^3
// (-4 (1 + 4q) + 4 (1 - q)) = -21 / (2 pi h^3) 20 q (1 - q)^3:
// -dW/dr = 210 / (pi h^4) q (1 - q)^3.
struct WendlandC2Shape {
  static constexpr double kValue = 21.0 / 2.0, kSlope = 210.0;
  static float shape(float q) {
    const float t = std::max(1.0f - q, 0.0f), t2 = t * t;
    return t2 * t2 * (1.0f + 4.0f * q);
  }
  static float slope(float q) {
    const float t = std::max(1.0f - q, 0.0f);
    return q * t * t * t;
  }
};
using WendlandC2Wendland1995 = RadialKernel<WendlandC2Shape>;

// The scene's choice (FluidDef::kernel).
enum class KernelKind : int { Muller, CubicSpline, Wendland };

// "muller", "cubic_spline" or "wendland"; anything else throws std::invalid_argument naming
// fluid.kernel, the value and the allowed values.
inline KernelKind kernel_kind(const std::string& name) {
  if (name == "muller") return KernelKind::Muller;
  if (name == "cubic_spline") return KernelKind::CubicSpline;
  if (name == "wendland") return KernelKind::Wendland;
  throw std::invalid_argument("fluid.kernel = \"" + name +
                              "\" is not allowed: use one of \"muller\", \"cubic_spline\", "
                              "\"wendland\"");
}

// W(r) of the kernel that gives the density (poly6 for Müller's), 1/m^3, in double precision
// (for sums over lattices that set the particle mass and boundary volumes).
inline double density_kernel(KernelKind kind, double r, double h) {
  const double q = r / h, pi = std::numbers::pi;
  if (q >= 1.0) return 0.0;
  switch (kind) {
    case KernelKind::CubicSpline:
      return 8.0 / (pi * h * h * h) *
             (q < 0.5 ? 1.0 - 6.0 * q * q + 6.0 * q * q * q : 2.0 * std::pow(1.0 - q, 3));
    case KernelKind::Wendland:
      return 21.0 / (2.0 * pi * h * h * h) * std::pow(1.0 - q, 4) * (1.0 + 4.0 * q);
    case KernelKind::Muller:
      break;
  }
  return 315.0 / (64.0 * pi * std::pow(h, 9)) * std::pow(h * h - r * r, 3);
}

// grad W(x_i - x_j) = -f d with d = x_i - x_j, f in 1/m^5: for Müller's kernels the spiky
// gradient, f = 3 c (h - r)^2 / r (cs = 3 c), otherwise f = slope_c slope(r / h) / r; 0 for
// coincident points (r^2 <= tiny2), which have no direction.
inline float gradient_factor(const KernelsMuller2003&, float r2, float h, float cs, float tiny2) {
  if (r2 <= tiny2) return 0.0f;
  const float r = std::sqrt(r2), hr = std::max(h - r, 0.0f);
  return cs * hr * hr / r;
}
template <class K>
float gradient_factor(const K& kernel, float r2, float, float, float tiny2) {
  if (r2 <= tiny2) return 0.0f;
  const float r = std::sqrt(r2);
  return kernel.slope_constant() * kernel.slope(r * kernel.inv_h) / r;
}

}  // namespace sph
