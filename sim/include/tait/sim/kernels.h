// SPH smoothing kernels as value objects that hold their support radius, normalised in 3D.
// Each offers, for a distance r (and r^2):
//   value(r2, r)         W(r)
//   gradient_factor(r2, r)  g(r) = W'(r) / r, so that grad W(x_ij) = g(r) x_ij (x_ij = x_i - x_j)
// and kernel sets pair a density kernel, a gradient kernel and a Laplacian weight:
//   laplacian(r2, r)     L(r) >= 0 with  lap A_i ~= sum_j V_j (A_j - A_i) L(r_ij)
// All functions are branch-free (selects), so the pair loops that call them vectorise, and are
// zero at and beyond the support radius.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "tait/numbers.h"

namespace tait::sim {

/// Cubic B-spline kernel (Monaghan 1992; written for support radius H as in
/// Koschier et al. 2019, "Smoothed Particle Hydrodynamics Techniques for the Physics Based
/// Simulation of Fluids and Solids", eq. 4 with h = H/2): sigma = 8/(pi H^3), q = r/H,
/// W = sigma (6q^3 - 6q^2 + 1) for q <= 1/2, 2 sigma (1-q)^3 for 1/2 < q <= 1.
template <typename Real> struct CubicSpline {
  Real radius;     ///< support radius H, m
  Real inv_radius; ///< 1/H
  Real sigma;      ///< 8/(pi H^3)
  static constexpr const char* name = "cubic_spline";

  explicit CubicSpline(Real support_radius)
      : radius(support_radius), inv_radius(Real(1) / support_radius),
        sigma(Real(8) / (pi_v<Real> * support_radius * support_radius * support_radius)) {}

  Real value(Real /*r2*/, Real r) const {
    const Real q = r * inv_radius;
    const Real inner = sigma * (Real(6) * q * q * q - Real(6) * q * q + Real(1));
    // 1 - r/H is not exactly 0 at r = H when r * (1/H) rounds below 1 (with FMA contraction
    // it is the exact residual, ~1e-16): compare r itself so W is exactly 0 from H on.
    const Real t = r < radius ? std::max(Real(1) - q, Real(0)) : Real(0);
    const Real outer = Real(2) * sigma * t * t * t;
    return q <= Real(0.5) ? inner : outer;
  }
  /// W'(r)/r: inner branch sigma/H^2 (18q - 12) (finite at r = 0), outer -6 sigma (1-q)^2/(H r).
  Real gradient_factor(Real /*r2*/, Real r) const {
    const Real q = r * inv_radius;
    const Real s = sigma * inv_radius * inv_radius;
    const Real inner = s * (Real(18) * q - Real(12));
    const Real t = r < radius ? std::max(Real(1) - q, Real(0)) : Real(0);
    const Real outer = Real(-6) * s * t * t / std::max(q, Real(0.5));
    return q <= Real(0.5) ? inner : outer;
  }
};

/// Mueller, Charypar & Gross 2003, eq. 20: W_poly6 = 315/(64 pi H^9) (H^2 - r^2)^3, evaluated in
/// units of H as sigma (1 - r^2/H^2)^3 with sigma = 315/(64 pi H^3), so that no power of H beyond
/// the third meets float range (315/(64 pi H^9) overflows float below H ~ 55 um; the Akinci
/// spline had the same fix, effects/surface_tension.h).
template <typename Real> struct Poly6 {
  Real radius, radius2, inv_radius2, sigma;
  Real gradient_sigma; ///< -6 sigma / H^2
  static constexpr const char* name = "poly6";
  explicit Poly6(Real support_radius)
      : radius(support_radius), radius2(support_radius * support_radius),
        inv_radius2(Real(1) / (support_radius * support_radius)),
        sigma(Real(315) /
              (Real(64) * pi_v<Real> * support_radius * support_radius * support_radius)),
        gradient_sigma(Real(-6) * sigma * inv_radius2) {}
  // The compare keeps W exactly 0 from H on: inlined into a caller, 1 - r2 / H^2 may be
  // contracted to an FMA whose exact residual is ~1e-16 at r = H.
  Real value(Real r2, Real /*r*/) const {
    const Real d = r2 < radius2 ? std::max(Real(1) - r2 * inv_radius2, Real(0)) : Real(0);
    return sigma * d * d * d;
  }
  /// W'(r)/r = -6 sigma/H^2 (1 - r^2/H^2)^2.
  Real gradient_factor(Real r2, Real /*r*/) const {
    const Real d = r2 < radius2 ? std::max(Real(1) - r2 * inv_radius2, Real(0)) : Real(0);
    return gradient_sigma * d * d;
  }
};

/// Mueller, Charypar & Gross 2003, eq. 21: W_spiky = 15/(pi H^6) (H - r)^3; its gradient does
/// not vanish at r -> 0, so close particles still repel. At r = 0 exactly the direction is
/// undefined and the factor is 0 (coincident particles get no force rather than NaN).
template <typename Real> struct Spiky {
  Real radius, sigma;
  static constexpr const char* name = "spiky";
  explicit Spiky(Real support_radius)
      : radius(support_radius), sigma(Real(15) / (pi_v<Real> * std::pow(support_radius, Real(6)))) {
  }
  Real value(Real /*r2*/, Real r) const {
    const Real d = std::max(radius - r, Real(0));
    return sigma * d * d * d;
  }
  /// W'(r)/r = -3 sigma (H - r)^2 / r.
  Real gradient_factor(Real /*r2*/, Real r) const {
    const Real d = std::max(radius - r, Real(0));
    // Division on a selected operand (never by zero), so the vectoriser may if-convert it.
    const Real inv_r =
        r > Real(0) ? Real(1) / std::max(r, std::numeric_limits<Real>::min()) : Real(0);
    return Real(-3) * sigma * d * d * inv_r;
  }
};

/// Mueller, Charypar & Gross 2003, eq. 22: the viscosity kernel
/// W = 15/(2 pi H^3) (-r^3/(2H^3) + r^2/H^2 + H/(2r) - 1), with laplacian 45/(pi H^6) (H - r).
template <typename Real> struct ViscosityKernel {
  Real radius, sigma, laplacian_sigma;
  static constexpr const char* name = "viscosity";
  explicit ViscosityKernel(Real support_radius)
      : radius(support_radius),
        sigma(Real(15) / (Real(2) * pi_v<Real> * support_radius * support_radius * support_radius)),
        laplacian_sigma(Real(45) / (pi_v<Real> * std::pow(support_radius, Real(6)))) {}
  /// Singular (integrably, as 1/r) at r = 0; returns 0 there.
  Real value(Real r2, Real r) const {
    const Real q = r / radius;
    const Real inv_q = Real(1) / (q > Real(0) ? q : Real(1));
    const Real w = sigma * (-q * q * q / Real(2) + q * q + inv_q / Real(2) - Real(1));
    return (r2 >= radius * radius || r <= Real(0)) ? Real(0) : w;
  }
  Real laplacian_value(Real /*r2*/, Real r) const {
    return laplacian_sigma * std::max(radius - r, Real(0));
  }
};

/// The cubic spline for density and gradient; the Laplacian of Brookshaw (1985) /
/// Monaghan 2005 eq. 3.29 (exact for quadratic fields):
/// lap A_i ~= sum_j V_j (A_j - A_i) * (-2 g(r) r^2 / (r^2 + eps^2)).
/// The regulariser eps^2 exists for kernels whose g(r) = W'(r)/r is singular at r = 0; the
/// cubic spline's g is finite there (sigma/H^2 (18q - 12) -> -12 sigma/H^2), so eps = 0 here:
/// the weight is -2 g(r), coincident particles included, and the pair loop saves a division.
template <typename Real> struct CubicSplineSet {
  CubicSpline<Real> kernel;
  static constexpr const char* name = "cubic_spline";
  explicit CubicSplineSet(Real support_radius) : kernel(support_radius) {}
  Real radius() const { return kernel.radius; }
  Real density(Real r2, Real r) const { return kernel.value(r2, r); }
  Real gradient_factor(Real r2, Real r) const { return kernel.gradient_factor(r2, r); }
  Real laplacian(Real r2, Real r) const { return Real(-2) * kernel.gradient_factor(r2, r); }
};

/// Mueller, Charypar & Gross 2003: poly6 for density (eq. 3), spiky for the pressure gradient
/// (eq. 10), the viscosity kernel's Laplacian for viscosity (eq. 14).
template <typename Real> struct MullerSet {
  Poly6<Real> density_kernel;
  Spiky<Real> gradient_kernel;
  ViscosityKernel<Real> viscosity_kernel;
  static constexpr const char* name = "muller";
  explicit MullerSet(Real support_radius)
      : density_kernel(support_radius), gradient_kernel(support_radius),
        viscosity_kernel(support_radius) {}
  Real radius() const { return density_kernel.radius; }
  Real density(Real r2, Real r) const { return density_kernel.value(r2, r); }
  Real gradient_factor(Real r2, Real r) const { return gradient_kernel.gradient_factor(r2, r); }
  Real laplacian(Real r2, Real r) const { return viscosity_kernel.laplacian_value(r2, r); }
};

} // namespace tait::sim
