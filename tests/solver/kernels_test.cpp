// Properties of Müller's kernels (solver/kernels.h), h the SUPPORT radius: normalisation, compact
// support, and that each derivative the solver uses is the derivative of the kernel it names.
#include "solver/kernels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sph {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr float kSupports[] = {0.02f, 0.6f, 1.0f};

// Integral of f(r) 4 pi r^2 dr over [0, h] by the midpoint rule in `shells` spherical shells.
// The integrands are polynomials in r of degree <= 8 (the viscosity kernel's h/2r term times r^2
// is linear), so the midpoint error is ~ h^2/shells^2 relative: 1e-9 for 20000 shells. The float
// kernel values add a relative 6e-8 each, so 1e-3 leaves room only for a wrong constant.
double integrate_ball(const std::function<double(double)>& f, double h, int shells = 20000) {
  const double dr = h / shells;
  double sum = 0;
  for (int k = 0; k < shells; ++k) {
    const double r = (k + 0.5) * dr;
    sum += f(r) * 4.0 * kPi * r * r * dr;
  }
  return sum;
}

TEST(Kernels, Poly6IntegratesToOne) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double total =
        integrate_ball([&](double r) { return k.poly6(static_cast<float>(r * r)); }, h);
    EXPECT_NEAR(total, 1.0, 1e-3) << "h = " << h;
  }
}

TEST(Kernels, SpikyIntegratesToOne) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double total =
        integrate_ball([&](double r) { return k.spiky(static_cast<float>(r)); }, h);
    EXPECT_NEAR(total, 1.0, 1e-3) << "h = " << h;
  }
}

TEST(Kernels, ViscosityIntegratesToOne) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double total =
        integrate_ball([&](double r) { return k.viscosity(static_cast<float>(r)); }, h);
    EXPECT_NEAR(total, 1.0, 1e-3) << "h = " << h;
  }
}

TEST(Kernels, ZeroAtAndBeyondSupport) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    for (float f : {1.0f, 1.0001f, 1.5f, 10.0f}) {
      const float r = h * f;
      EXPECT_EQ(k.poly6(r * r), 0.0f) << "h = " << h << " r = " << r;
      EXPECT_EQ(k.spiky(r), 0.0f) << "h = " << h << " r = " << r;
      EXPECT_EQ(k.viscosity(r), 0.0f) << "h = " << h << " r = " << r;
      EXPECT_EQ(k.spiky_dwdr(r), 0.0f) << "h = " << h << " r = " << r;
      EXPECT_EQ(k.viscosity_laplacian(r), 0.0f) << "h = " << h << " r = " << r;
      const Vec3 g = k.poly6_gradient(Vec3{r, 0, 0});
      EXPECT_EQ(g, Vec3{}) << "h = " << h << " r = " << r;
    }
    // ...and positive just inside, so the support really is h and not something smaller.
    const float r = h * 0.999f;
    EXPECT_GT(k.poly6(r * r), 0.0f);
    EXPECT_GT(k.spiky(r), 0.0f);
    EXPECT_GT(k.viscosity(r), 0.0f);
    EXPECT_GT(k.viscosity_laplacian(r), 0.0f);
    EXPECT_LT(k.spiky_dwdr(r), 0.0f);
  }
}

// Central differences of the float kernels. Step 1e-3 h: the truncation error (~1e-6 relative)
// and the rounding error (6e-8 |W| / 1e-3 h, ~1e-4 of the gradient at the r below) both sit well
// under the 1e-3 tolerance.
TEST(Kernels, Poly6GradientMatchesFiniteDifferences) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double delta = 1e-3 * h;
    for (double f : {0.1, 0.3, 0.5, 0.7, 0.9}) {
      // A direction with all three components non-zero and of different sizes.
      const double dir[3] = {1.0 / 3, 2.0 / 3, -2.0 / 3};
      double x[3];
      for (int a = 0; a < 3; ++a) x[a] = f * h * dir[a];
      const Vec3 r{float(x[0]), float(x[1]), float(x[2])};
      const Vec3 g = k.poly6_gradient(r);
      for (int a = 0; a < 3; ++a) {
        auto w_at = [&](double shift) {
          double y[3] = {x[0], x[1], x[2]};
          y[a] += shift;
          return double(k.poly6(float(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])));
        };
        const double fd = (w_at(delta) - w_at(-delta)) / (2 * delta);
        EXPECT_NEAR(g[a], fd, 1e-3 * std::abs(fd))
            << "h = " << h << " |r| = " << f << " h, axis " << a;
      }
    }
  }
}

TEST(Kernels, SpikyDerivativeMatchesFiniteDifferences) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double delta = 1e-3 * h;
    for (double f : {0.05, 0.2, 0.4, 0.6, 0.8, 0.95}) {
      const double r = f * h;
      const double fd =
          (double(k.spiky(float(r + delta))) - double(k.spiky(float(r - delta)))) / (2 * delta);
      EXPECT_NEAR(k.spiky_dwdr(float(r)), fd, 1e-3 * std::abs(fd))
          << "h = " << h << " r = " << f << " h";
    }
  }
}

// Radial Laplacian f'' + 2 f'/r by central differences, in double, of the float viscosity
// kernel. With central differences f''_fd + 2 f'_fd / r equals ((r f)'')_fd / r, and r W_visc is a
// quartic, so the truncation error is exactly |(r f)''''| delta^2 / (12 r) = 15/(2 pi h^6)
// delta^2 / r: 2.5e-4 of the Laplacian at r = 0.2 h for delta = 0.02 h. Rounding: the four float
// values of size |f| err by 6e-8 |f| each, divided by delta^2: < 2.5e-4 of the Laplacian there.
TEST(Kernels, ViscosityLaplacianMatchesFiniteDifferences) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double delta = 0.02 * h;
    for (double f : {0.2, 0.35, 0.5, 0.65, 0.8}) {
      const double r = f * h;
      auto w = [&](double s) { return double(k.viscosity(float(s))); };
      const double d2 = (w(r + delta) - 2 * w(r) + w(r - delta)) / (delta * delta);
      const double d1 = (w(r + delta) - w(r - delta)) / (2 * delta);
      const double lap = d2 + 2 * d1 / r;
      EXPECT_NEAR(k.viscosity_laplacian(float(r)), lap, 1e-3 * std::abs(lap))
          << "h = " << h << " r = " << f << " h";
    }
  }
}

// 3D midpoint rule over the cube [-h, h]^3 with n cells per axis, the grid shifted by `shift`
// cells so that it is not mirror-symmetric about the origin (a symmetric grid would cancel any
// odd field exactly, whatever its magnitude).
template <class F>
void for_each_cell(float h, int n, double shift, F&& f) {
  const double d = 2.0 * h / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l)
        f(-h + (i + 0.5 + shift) * d, -h + (j + 0.5 + shift * 0.7) * d,
          -h + (l + 0.5 + shift * 0.3) * d, d * d * d);
}

TEST(Kernels, Poly6GradientIntegratesToZero) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    double sum[3] = {0, 0, 0}, abs_sum = 0;
    for_each_cell(h, 80, 0.37, [&](double x, double y, double z, double dv) {
      const Vec3 g = k.poly6_gradient(Vec3{float(x), float(y), float(z)});
      for (int a = 0; a < 3; ++a) sum[a] += g[a] * dv;
      abs_sum += length(g) * dv;
    });
    // int |grad W| dV = int 6 c (h^2 - r^2)^2 r 4 pi r^2 dr = 315 / (64 h): far from zero.
    ASSERT_GT(abs_sum, 1.0 / h);
    for (int a = 0; a < 3; ++a)
      EXPECT_LT(std::abs(sum[a]), 1e-3 * abs_sum) << "h = " << h << " axis " << a;
  }
}

// Divergence theorem on the half ball x > 0: int dW/dx dV = -int_{disc x=0} W dA, because W = 0 on
// the sphere. Ties the gradient's magnitude to the kernel, not just its symmetry.
TEST(Kernels, GradientsIntegrateToFluxThroughHalfBall) {
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const int shells = 20000;
    const double dr = h / shells;
    // Radial: int_{x>0} f'(r) cos(theta) dV = pi int f'(r) r^2 dr; flux: -2 pi int f(r) r dr.
    double spiky_lhs = 0, spiky_flux = 0, poly6_flux = 0;
    for (int s = 0; s < shells; ++s) {
      const double r = (s + 0.5) * dr;
      spiky_lhs += kPi * k.spiky_dwdr(float(r)) * r * r * dr;
      spiky_flux -= 2 * kPi * k.spiky(float(r)) * r * dr;
      poly6_flux -= 2 * kPi * k.poly6(float(r * r)) * r * dr;
    }
    EXPECT_NEAR(spiky_lhs, spiky_flux, 1e-3 * std::abs(spiky_flux)) << "h = " << h;

    // poly6_gradient as a vector field, on a grid whose x faces lie on the plane x = 0.
    double poly6_lhs = 0;
    for_each_cell(h, 80, 0.0, [&](double x, double y, double z, double dv) {
      if (x > 0) poly6_lhs += k.poly6_gradient(Vec3{float(x), float(y), float(z)}).x * dv;
    });
    EXPECT_NEAR(poly6_lhs, poly6_flux, 1e-3 * std::abs(poly6_flux)) << "h = " << h;
  }
}

TEST(Kernels, ViscosityLaplacianIntegratesToFlux) {
  // Gauss on the shell eps < r < h: int lap W dV = 4 pi h^2 W'(h) - 4 pi eps^2 W'(eps), with
  // W'(r) = 15/(2 pi h^3) (-3 r^2/(2 h^3) + 2 r/h^2 - h/(2 r^2)). W'(h) = 0, and
  // 4 pi eps^2 W'(eps) -> -15/h^2 as eps -> 0 (the h/2r term), so the ball integral is 15/h^2.
  for (float h : kSupports) {
    const KernelsMuller2003 k(h);
    const double total =
        integrate_ball([&](double r) { return k.viscosity_laplacian(float(r)); }, h);
    const double expected = 15.0 / (double(h) * h);
    EXPECT_NEAR(total, expected, 1e-3 * expected) << "h = " << h;
  }
}

// The kernels FluidDef::kernel can choose besides Müller's, through one interface (w, dwdr,
// shape, slope): normalisation, compact support, sign, W's derivative, and the double-precision
// density_kernel() that sets the particle mass.
template <class K>
class ChosenKernel : public ::testing::Test {};
using ChosenKernels = ::testing::Types<CubicSplineMonaghan1985, WendlandC2Wendland1995>;
TYPED_TEST_SUITE(ChosenKernel, ChosenKernels);

constexpr KernelKind kind_of(const CubicSplineMonaghan1985&) {
  return KernelKind::CubicSpline;
}
constexpr KernelKind kind_of(const WendlandC2Wendland1995&) {
  return KernelKind::Wendland;
}

// The integrands are piecewise polynomials of degree <= 7 in r, the cubic spline's pieces joined
// at q = 1/2 (a shell boundary for an even number of shells): the midpoint error is ~1e-9
// relative as for Müller's kernels above, so 1e-3 catches any wrong constant (1 / (pi h^3) in
// place of 8 / (pi h^3) misses by a factor 8). The double form has no float rounding: 1e-6.
TYPED_TEST(ChosenKernel, IntegratesToOne) {
  for (float h : kSupports) {
    const TypeParam k(h);
    const double total = integrate_ball([&](double r) { return k.w(static_cast<float>(r)); }, h);
    EXPECT_NEAR(total, 1.0, 1e-3) << "h = " << h;
    const double exact =
        integrate_ball([&](double r) { return density_kernel(kind_of(k), r, double(h)); }, h);
    EXPECT_NEAR(exact, 1.0, 1e-6) << "h = " << h;
  }
}

TYPED_TEST(ChosenKernel, NonNegativeInsideAndZeroFromTheSupportOn) {
  for (float h : kSupports) {
    const TypeParam k(h);
    for (int s = 0; s <= 1000; ++s) {
      const float r = h * float(s) / 1000.0f;
      EXPECT_GE(k.w(r), 0.0f) << "h = " << h << " r = " << r;
      EXPECT_LE(k.dwdr(r), 0.0f) << "h = " << h << " r = " << r;  // monotone: no attraction
    }
    for (float f : {1.0f, 1.0001f, 1.5f, 10.0f}) {
      EXPECT_EQ(k.w(h * f), 0.0f) << "h = " << h << " r = " << f << " h";
      EXPECT_EQ(k.dwdr(h * f), 0.0f) << "h = " << h << " r = " << f << " h";
      EXPECT_EQ(density_kernel(kind_of(k), double(h) * f, h), 0.0);
    }
    EXPECT_GT(k.w(0.999f * h), 0.0f);
    EXPECT_LT(k.dwdr(0.999f * h), 0.0f);
    // Both are smooth at the centre: no force between coincident points.
    EXPECT_EQ(k.dwdr(0.0f), 0.0f);
  }
}

// Central differences as for the spiky kernel above (step 1e-3 h). The radii stay farther than
// the step from the cubic spline's joint at q = 1/2, so each difference sees one piece.
TYPED_TEST(ChosenKernel, DerivativeMatchesFiniteDifferences) {
  for (float h : kSupports) {
    const TypeParam k(h);
    const double delta = 1e-3 * h;
    for (double f : {0.05, 0.2, 0.4, 0.45, 0.55, 0.6, 0.8, 0.95}) {
      const double r = f * h;
      const double fd =
          (double(k.w(float(r + delta))) - double(k.w(float(r - delta)))) / (2 * delta);
      EXPECT_NEAR(k.dwdr(float(r)), fd, 1e-3 * std::abs(fd)) << "h = " << h << " r = " << f << " h";
    }
  }
}

// The float kernel agrees with density_kernel (double), which sets the particle mass.
TYPED_TEST(ChosenKernel, DoubleAndFloatFormsAgree) {
  for (float h : kSupports) {
    const TypeParam k(h);
    for (double f : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9}) {
      const double exact = density_kernel(kind_of(k), f * h, h);
      EXPECT_NEAR(k.w(float(f * h)), exact, 1e-5 * exact) << "h = " << h << " r = " << f << " h";
    }
  }
}

TEST(Kernels, ChosenKernelsAtTheCentreAndByName) {
  const double h = 0.5;
  EXPECT_NEAR(density_kernel(KernelKind::CubicSpline, 0, h), 8 / (kPi * h * h * h), 1e-9);
  EXPECT_NEAR(density_kernel(KernelKind::Wendland, 0, h), 21 / (2 * kPi * h * h * h), 1e-9);
  EXPECT_NEAR(density_kernel(KernelKind::Muller, 0, h), KernelsMuller2003(0.5f).poly6(0.0f), 1e-3);
  EXPECT_EQ(kernel_kind("muller"), KernelKind::Muller);
  EXPECT_EQ(kernel_kind("cubic_spline"), KernelKind::CubicSpline);
  EXPECT_EQ(kernel_kind("wendland"), KernelKind::Wendland);
  try {
    kernel_kind("gauss");
    ADD_FAILURE() << "no error for an unknown kernel";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("fluid.kernel"), std::string::npos) << m;
    EXPECT_NE(m.find("gauss"), std::string::npos) << m;
    EXPECT_NE(m.find("wendland"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace sph
