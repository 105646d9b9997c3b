/// @brief Surface tension, one of two models (material.surface_tension.model):
/// - akinci: Akinci, Akinci & Teschner 2013, eqs. 1-6: a_i -= gamma sum_j K_ij (m C(r) x_ij/r
///   + n_i - n_j), the cohesion spline C(r) = 32/(pi H^9) {(H-r)^3 r^3 for H/2 < r <= H;
///   2 (H-r)^3 r^3 - H^6/64 for 0 < r <= H/2} and the curvature term with the scaled colour-field
///   normals n_i = H sum_j m/rho_j grad W_ij (eq. 3, a pass of its own before the force pass),
///   symmetrised by K_ij = 2 rho0 / (rho_i + rho_j);
/// - becker_teschner: Becker & Teschner 2007 eq. 13, a_i -= kappa sum_j x_ij W(r), with W taken
///   at no less than the rest spacing: below it the pull would keep growing as a pair closes and
///   draw the particles into clusters (measured: nearest neighbours 0.85 dx -> 0.0 in 0.4 s on
///   a cube) that pressure does not resist (SPlisHSPlasH guards its Becker 2007 force the same
///   way).
/// Each model runs in a lane loop of its own per block: inside the fused loop GCC no longer
/// if-converts the body and the whole loop runs scalar, 7x slower. Adds the capillary time-step
/// limit dt <= capillary_factor sqrt(rho0 h^3 / (2 pi sigma)) (Brackbill, Kothe & Zemach 1992;
/// Morris 2000).
#pragma once

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tait/numbers.h"

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct SurfaceTensionTerm : TermDefaults {
  static constexpr Effect effect = Effect::surface_tension;
  static constexpr unsigned needs = effect_bit(Effect::surface_tension);
  static constexpr bool own_block = true;

  /// The sums, and the particle's own normal (Akinci) for the curvature term.
  struct Sums {
    LaneSums3<Real> s;
    Real nx = 0, ny = 0, nz = 0;
  };

  // Constants as the lanes use them. C(r) = 32/(pi H^3) c(u), u = r/H (Akinci et al. 2013 eq. 2
  // in units of H, so that no power of H beyond the third meets float range: 1/H^9 overflows
  // below H ~ 70 um).
  bool akinci;
  Real coefficient; ///< the model's gamma (akinci) or kappa (becker_teschner)
  Real m;           ///< particle mass, kg
  Real cH, inv_cH, cH6_64, c_norm, two_rho0, spacing;
  Real r_floor; ///< the smallest r the Akinci term divides by, m

  SurfaceTensionTerm(const SolverCore<Real>& core, const K&)
      : akinci(core.scene.material.surface_tension_model == SurfaceTensionModel::akinci),
        coefficient(Real(core.surface_tension)), m(Real(core.mass)), cH(Real(core.H)),
        inv_cH(Real(1.0 / core.H)), cH6_64(Real(1.0 / 64.0)),
        c_norm(Real(32.0 / (kPi * core.H * core.H * core.H))), two_rho0(Real(2 * core.rho0)),
        spacing(Real(core.scene.particle_spacing)), r_floor(Real(1e-6 * core.H)) {}

  [[gnu::always_inline]] Sums start(const Particle<Real>& pi, const FluidView<Real>& f) const {
    Sums s;
    if (akinci) s.nx = f.nx[pi.i], s.ny = f.ny[pi.i], s.nz = f.nz[pi.i];
    return s;
  }

  [[gnu::always_inline]] void fluid_block(Sums& s, std::uint32_t j0, int live, const K& kernels,
                                          const Particle<Real>& pi,
                                          const FluidView<Real>& f) const {
    // Copies in the block's scope: read through `this`, the compiler must reload them after
    // every store and the loops stay scalar.
    const K kern = kernels;
    const Real k_m = m, k_cH = cH, k_inv_cH = inv_cH, k_cH6_64 = cH6_64, k_c_norm = c_norm,
               k_two_rho0 = two_rho0, k_spacing = spacing, k_r_floor = r_floor;
    const Real nxi = s.nx, nyi = s.ny, nzi = s.nz, rhoi = pi.rho;
    LaneSums3<Real>& sum = s.s;
    if (akinci) {
      for_each_lane(j0, live, pi.x, pi.y, pi.z, f.x, f.y, f.z, [&](int l, Lane<Real> p) {
        const Real u = p.r * k_inv_cH, hu = std::max(Real(1) - u, Real(0));
        const Real cubes = hu * hu * hu * u * u * u;
        const Real C = k_c_norm * (Real(2) * p.r > k_cH ? cubes : Real(2) * cubes - k_cH6_64);
        // At r = 0 (the particle itself, or a coincident one) x_ij = 0, and the floor keeps
        // C/r finite, so the term is exactly 0.
        const Real inv_r = Real(1) / std::max(p.r, k_r_floor);
        const bool pair = p.in & (p.r < k_cH);
        const Real k_raw = k_two_rho0 / (rhoi + f.rho[p.j]);
        const Real kij = pair ? k_raw : Real(0);
        const Real t = kij * k_m * C * inv_r;
        sum.x.lane[l] += t * p.dx + kij * (nxi - f.nx[p.j]);
        sum.y.lane[l] += t * p.dy + kij * (nyi - f.ny[p.j]);
        sum.z.lane[l] += t * p.dz + kij * (nzi - f.nz[p.j]);
      });
    } else {
      for_each_lane(j0, live, pi.x, pi.y, pi.z, f.x, f.y, f.z, [&](int l, Lane<Real> p) {
        const Real rw = std::max(p.r, k_spacing);
        const Real w = kern.density(rw * rw, rw);
        const Real t = p.in ? w : Real(0);
        sum.x.lane[l] += t * p.dx, sum.y.lane[l] += t * p.dy, sum.z.lane[l] += t * p.dz;
      });
    }
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All&, Accel<Real>& a,
                                     const Particle<Real>&) const {
    a.x -= coefficient * s.s.x.sum(), a.y -= coefficient * s.s.y.sum(),
        a.z -= coefficient * s.s.z.sum();
  }

  static double step_limit(const StepInputs& in) {
    if (!(in.sigma > 0)) return std::numeric_limits<double>::infinity();
    return in.time.capillary_factor *
           std::sqrt(in.rho0 * in.h * in.h * in.h / (2.0 * kPi * in.sigma));
  }

  /// Whether the model needs the normals pass (and the normal columns).
  static bool needs_normals(const Scene& scene) {
    return scene.effects.has(Effect::surface_tension) &&
           scene.material.surface_tension_model == SurfaceTensionModel::akinci;
  }

  /// Akinci et al. 2013 eq. 3: the scaled colour-field normals n_i = H sum_j m_j/rho_j
  /// grad W_ij (nonzero only near the surface), before the force pass.
  static void prepass(SolverCore<Real>& core, const K& kernels) {
    if (!needs_normals(core.scene)) return; // becker_teschner
    FluidParticles<Real>& fl = core.fluid;
    const Real scale = Real(core.H * core.mass), radius = Real(core.H);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, fl.n, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        const Real* __restrict X = fl.x.data();
                        const Real* __restrict Y = fl.y.data();
                        const Real* __restrict Z = fl.z.data();
                        const Real* __restrict IR = fl.inv_rho.data();
                        const K kern = kernels;
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const Real xi = X[i], yi = Y[i], zi = Z[i];
                          LaneSums3<Real> s;
                          typename NeighbourGrid<Real>::CandidateRows rows;
                          fl.grid.candidate_rows(xi, yi, zi, radius, rows);
                          for_each_lane_block<Real>(rows, [&](std::uint32_t j0, int live) {
                            for_each_lane(j0, live, xi, yi, zi, X, Y, Z, [&](int l, Lane<Real> p) {
                              const Real g = kern.gradient_factor(p.r2, p.r) * IR[p.j];
                              const Real t = p.in ? g : Real(0);
                              s.x.lane[l] += t * p.dx, s.y.lane[l] += t * p.dy,
                                  s.z.lane[l] += t * p.dz;
                            });
                          });
                          fl.nx[i] = scale * s.x.sum(), fl.ny[i] = scale * s.y.sum(),
                          fl.nz[i] = scale * s.z.sum();
                        }
                      });
  }
};

} // namespace tait::sim
