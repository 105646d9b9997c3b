// Kernel oracles: normalisation (integral over a fine lattice = 1), vanishing gradient sum,
// compact support, symmetry, gradients against finite differences, and the Laplacian of a
// quadratic field (exactly 6 in 3D for |x|^2).
#include <gtest/gtest.h>

#include <cmath>

#include "tait/numbers.h"
#include "tait/sim/kernels.h"

using namespace tait::sim;

namespace {

constexpr double kH = 0.04;           // support radius, m
constexpr int kLatticePerRadius = 60; // fine lattice: dx = H/60

// Riemann sum of f over a cubic lattice with spacing H/n, offset by `shift` cells.
template <class F> double lattice_sum(F&& f, int n, double shift) {
  const double dx = kH / n;
  double sum = 0;
  for (int i = -n - 1; i <= n + 1; ++i)
    for (int j = -n - 1; j <= n + 1; ++j)
      for (int k = -n - 1; k <= n + 1; ++k) {
        const double x = (i + shift) * dx, y = (j + shift) * dx, z = (k + shift) * dx;
        const double r2 = x * x + y * y + z * z;
        sum += f(r2, std::sqrt(r2), x, y, z);
      }
  return sum * dx * dx * dx;
}

template <class K> void expect_normalised(const K& kernel, const char* name) {
  const double integral =
      lattice_sum([&](double r2, double r, double, double, double) { return kernel.value(r2, r); },
                  kLatticePerRadius, 0.0);
  EXPECT_NEAR(integral, 1.0, 1e-4) << name;
}

template <class K> void expect_compact_and_symmetric(const K& kernel, const char* name) {
  for (double f : {1.0, 1.0001, 1.5, 3.0}) {
    const double r = f * kH;
    EXPECT_EQ(kernel.value(r * r, r), 0.0) << name << " at r = " << f << " H";
  }
  // Radial, so W(x) = W(-x) trivially; check the value is non-negative and non-increasing.
  double previous = kernel.value(0.0, 0.0);
  for (int i = 1; i < 100; ++i) {
    const double r = kH * i / 100.0;
    const double w = kernel.value(r * r, r);
    EXPECT_GE(w, 0.0) << name;
    EXPECT_LE(w, previous + 1e-12 * std::abs(previous)) << name << " at r = " << r;
    previous = w;
  }
}

// grad W = g(r) x must match the central difference of W along x.
template <class K> void expect_gradient_matches(const K& kernel, const char* name) {
  for (double f : {0.1, 0.3, 0.49, 0.51, 0.7, 0.95}) {
    const double x = f * kH * 0.8, y = f * kH * 0.6, z = 0;
    const double r2 = x * x + y * y + z * z, r = std::sqrt(r2);
    const double e = 1e-7 * kH;
    auto w = [&](double xx) {
      const double rr2 = xx * xx + y * y + z * z;
      return kernel.value(rr2, std::sqrt(rr2));
    };
    const double numeric = (w(x + e) - w(x - e)) / (2 * e);
    const double analytic = kernel.gradient_factor(r2, r) * x;
    EXPECT_NEAR(analytic, numeric, 1e-5 * std::abs(numeric) + 1e-6) << name << " at q = " << f;
  }
}

} // namespace

TEST(Kernels, IntegralOverFineLatticeIsOne) {
  expect_normalised(CubicSpline<double>(kH), "cubic_spline");
  expect_normalised(Poly6<double>(kH), "poly6");
  expect_normalised(Spiky<double>(kH), "spiky");
}

TEST(Kernels, ViscosityKernelIsNormalised) {
  // The viscosity kernel has an integrable 1/r singularity at 0, where a lattice sum is poor;
  // integrate radially instead: 4 pi int_0^H W(r) r^2 dr (midpoint rule, 10^5 cells).
  const ViscosityKernel<double> kernel(kH);
  const int n = 100000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double r = (i + 0.5) * kH / n;
    sum += kernel.value(r * r, r) * r * r;
  }
  EXPECT_NEAR(4 * tait::kPi * sum * kH / n, 1.0, 1e-6);
}

TEST(Kernels, ZeroBeyondSupportAndMonotone) {
  expect_compact_and_symmetric(CubicSpline<double>(kH), "cubic_spline");
  expect_compact_and_symmetric(Poly6<double>(kH), "poly6");
  expect_compact_and_symmetric(Spiky<double>(kH), "spiky");
  const ViscosityKernel<double> visc(kH);
  EXPECT_EQ(visc.laplacian_value(kH * kH, kH), 0.0);
  EXPECT_EQ(visc.laplacian_value(4 * kH * kH, 2 * kH), 0.0);
  const CubicSplineSet<double> set(kH);
  EXPECT_EQ(set.gradient_factor(kH * kH, kH), 0.0);
  EXPECT_EQ(set.laplacian(1.1 * 1.1 * kH * kH, 1.1 * kH), 0.0);
}

TEST(Kernels, SumOfGradientsVanishes) {
  // On an offset lattice (no point at the origin) the gradient sum is zero by antisymmetry;
  // compare with the sum of magnitudes so the test is scale-free.
  for (double shift : {0.0, 0.5, 0.25}) {
    double sx = 0, sy = 0, sz = 0, magnitude = 0;
    const CubicSpline<double> cubic(kH);
    const Spiky<double> spiky(kH);
    for (const auto* kernel_name : {"cubic", "spiky"}) {
      sx = sy = sz = magnitude = 0;
      lattice_sum(
          [&](double r2, double r, double x, double y, double z) {
            const double g = std::string(kernel_name) == "cubic" ? cubic.gradient_factor(r2, r)
                                                                 : spiky.gradient_factor(r2, r);
            sx += g * x, sy += g * y, sz += g * z;
            magnitude += std::abs(g) * r;
            return 0.0;
          },
          20, shift);
      // With shift 0.25 the lattice is not symmetric about 0, yet the sum of grad W over a
      // lattice fine relative to H vanishes to the lattice's quadrature error.
      const double tolerance = shift == 0.25 ? 1e-3 : 1e-12;
      EXPECT_LT(std::abs(sx) / magnitude, tolerance) << kernel_name << " shift " << shift;
      EXPECT_LT(std::abs(sy) / magnitude, tolerance) << kernel_name << " shift " << shift;
      EXPECT_LT(std::abs(sz) / magnitude, tolerance) << kernel_name << " shift " << shift;
    }
  }
}

TEST(Kernels, GradientsMatchFiniteDifferences) {
  expect_gradient_matches(CubicSpline<double>(kH), "cubic_spline");
  expect_gradient_matches(Poly6<double>(kH), "poly6");
  expect_gradient_matches(Spiky<double>(kH), "spiky");
}

TEST(Kernels, GradientIsAntisymmetric) {
  // grad W(x_ij) = g(r) x_ij: swapping i and j negates it exactly (same r, same g).
  const CubicSpline<float> k(0.04f);
  const float xi[3] = {0.1f, 0.2f, 0.3f}, xj[3] = {0.11f, 0.19f, 0.315f};
  float a[3], b[3];
  for (int d = 0; d < 3; ++d)
    a[d] = xi[d] - xj[d], b[d] = xj[d] - xi[d];
  const float r2a = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
  const float r2b = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
  EXPECT_EQ(r2a, r2b);
  for (int d = 0; d < 3; ++d)
    EXPECT_EQ(k.gradient_factor(r2a, std::sqrt(r2a)) * a[d],
              -(k.gradient_factor(r2b, std::sqrt(r2b)) * b[d]));
}

TEST(Kernels, CubicLaplacianOfQuadraticIsSix) {
  // Brookshaw's Laplacian: sum_j V_j (A_j - A_i) L_ij with A = |x|^2, A_i = 0 at the origin,
  // V_j = dx^3 on a lattice: lap |x|^2 = 6 in 3D (up to the eps^2 regulariser, ~0.5%).
  const CubicSplineSet<double> set(kH);
  const double lap = lattice_sum(
      [&](double r2, double r, double, double, double) { return r2 * set.laplacian(r2, r); },
      kLatticePerRadius, 0.0);
  EXPECT_NEAR(lap, 6.0, 0.06);
}

TEST(Kernels, MullerSetUsesItsThreeKernels) {
  const MullerSet<double> set(kH);
  const double r = 0.3 * kH;
  EXPECT_EQ(set.density(r * r, r), Poly6<double>(kH).value(r * r, r));
  EXPECT_EQ(set.gradient_factor(r * r, r), Spiky<double>(kH).gradient_factor(r * r, r));
  EXPECT_EQ(set.laplacian(r * r, r), ViscosityKernel<double>(kH).laplacian_value(r * r, r));
  EXPECT_EQ(set.gradient_factor(0.0, 0.0), 0.0); // coincident particles: no NaN
}

// The Mueller set at a 20 um spacing (H = 40 um) in float: every normalisation is in units of H,
// so nothing overflows (315/(64 pi H^9) is 3.3e42 m^-9 there, beyond float's 3.4e38). The
// kernels must be finite, agree with the double ones to float precision, and still integrate
// to one.
TEST(Kernels, MullerSetInFloatAtTwentyMicrons) {
  const double H = 40e-6;
  const MullerSet<float> f(static_cast<float>(H));
  const MullerSet<double> d(H);
  for (double q : {0.0, 0.1, 0.37, 0.5, 0.81, 0.99}) {
    const double r = q * H, r2 = r * r;
    const float rf = static_cast<float>(r), r2f = rf * rf;
    ASSERT_TRUE(std::isfinite(f.density(r2f, rf))) << q;
    EXPECT_NEAR(f.density(r2f, rf) / d.density(r2, r), 1.0, 1e-5) << q;
    EXPECT_NEAR(f.laplacian(r2f, rf) / d.laplacian(r2, r), 1.0, 1e-5) << q;
    if (q > 0) {
      EXPECT_NEAR(f.gradient_factor(r2f, rf) / d.gradient_factor(r2, r), 1.0, 1e-5) << q;
      EXPECT_NEAR(f.density_kernel.gradient_factor(r2f, rf) /
                      d.density_kernel.gradient_factor(r2, r),
                  1.0, 1e-5)
          << q;
    }
  }
  // Integral of the float poly6 over a fine lattice (the sum in double).
  const int n = 40;
  const double dx = H / n;
  double sum = 0;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const float rf = static_cast<float>(dx * std::sqrt(double(i * i + j * j + k * k)));
        sum += f.density(rf * rf, rf);
      }
  EXPECT_NEAR(sum * dx * dx * dx, 1.0, 1e-3);
}
