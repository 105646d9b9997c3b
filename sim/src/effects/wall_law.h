/// @brief The law of the wall: the shear of a smooth wall's boundary layer on the fluid next to
/// the boundary particles, for walls and colliders alike.
///
/// A particle spacing of millimetres cannot resolve a boundary layer a fraction of a millimetre
/// thick: the viscous term against the wall (wall_friction with mu_w = mu) then gives the shear
/// mu u / s across a whole spacing s, 5-20 times less than the layer's. This term supplies the
/// layer's shear from the flow a particle sees, as a RANS wall function does (Launder & Spalding
/// 1974), with Spalding's (1961) single formula across the sublayer, buffer and log layers
/// (tait/sim/wall_law.h). Per fluid particle i, over its boundary neighbours b (Akinci volumes
/// psi_b = rho0 V_b, density kernel W):
///   S = sum_b psi_b W_ib,  D = sum_b psi_b W_ib (x_i - x_b),  v_w = sum_b psi_b W_ib v_b / S.
/// For a plane of boundary particles every x_i - x_b has the same normal part, so the wall
/// normal is n = D/|D| and the particle's distance from the wall y = |D|/S, exactly; at edges and
/// corners they blend the faces'. With u_t the part of v_i - v_w along the wall and u_tau =
/// wall_friction_velocity(|u_t|, max(y, y_min), nu), the wall shear tau_w = rho0 u_tau^2 is
/// spread over the fluid in the wall's reach as a body force per volume
///   f = -tau_w sum_b A_b W_ib / C_wet  along u_t/|u_t|,
/// A_b the area a boundary particle stands for (A_b = V_b w0 for the single Akinci layer,
/// V_b = psi_b / rho0 = 1/sum_b' W_bb', w0 = w(0)), w(y) = 2 pi int_y^H W(r) r dr the kernel's
/// mass on a plane at distance y, and C_wet = sum_k s w(gap + k s) the share of a boundary
/// particle's kernel that the fluid lattice fills above a wet flat wall (its layers start at
/// the wall gap). So a wet wall passes on tau_w per area, whatever the gap and the support
/// radius; a layer thinner than the kernel's reach receives the part it fills, never more.
///   a_i = -u_tau^2 (w0 / C_wet) S / rho_i * u_t/|u_t|.
/// The drag is explicit: a rate k = u_tau^2 (w0 / C_wet) (S / rho_i) / |u_t| per second. In the
/// sublayer (u_tau^2 = nu |u_t| / y) k is at most nu (w0 / C_wet) / y_min, which the term's step
/// limit keeps below kWallLawDragPerStep per step; in the log layer (u+ >= 5) k dt is below
/// (w0 H / 2 C_wet) CFL / u+^2, under 0.1 for the cubic spline at H = 2 s, by the CFL condition.
#pragma once

#include <algorithm>
#include <cmath>

#include "slip_faces.h"
#include "tait/numbers.h"
#include "tait/sim/wall_law.h"
#include "term.h"

namespace tait::sim {

/// The smallest distance from the wall a particle's velocity is taken at, in particle spacings:
/// a particle's velocity stands for the fluid within half a spacing of its centre, and the
/// sublayer's shear mu u / y must not grow without bound for a particle pressed into the wall.
inline constexpr double kWallLawMinDistance = 0.5;
/// The largest share of the relative speed the sublayer's drag may remove in one step: at most
/// half, so the explicit drag never reverses the flow along the wall (it would at 1) nor
/// oscillates (at 2).
inline constexpr double kWallLawDragPerStep = 0.5;

/// w(y) = 2 pi int_y^H W(r) r dr: the density kernel's mass on a plane at distance y from its
/// centre (r dr = rho drho in the plane), by Simpson's rule on 128 intervals on each side of
/// H/2, where the cubic spline's pieces join (exact for the pieces' polynomials).
template <class K> double kernel_plane_mass(const K& kernels, double y, double H) {
  if (y >= H) return 0;
  auto simpson = [&](double a, double b) {
    constexpr int kIntervals = 128;
    const double dr = (b - a) / kIntervals;
    double sum = 0;
    for (int k = 0; k <= kIntervals; ++k) {
      const double r = a + k * dr;
      sum += (k == 0 || k == kIntervals ? 1 : (k % 2 ? 4 : 2)) * kernels.density(r * r, r) * r;
    }
    return sum * dr / 3;
  };
  const double joint = 0.5 * H;
  const double inner = y < joint ? simpson(y, joint) : 0.0;
  return 2 * pi_v<double> * (inner + simpson(std::max(y, joint), H));
}

/// w0 / C_wet (1/m): the kernel's mass on the wall plane over the share of a boundary particle's
/// kernel the fluid lattice (spacing s, first layer at the wall gap) fills over a wet flat wall,
/// C_wet = sum_k s w(gap + k s). Evaluated in double whatever the solver's precision.
template <class K> double wall_shear_scale(const K& kernels, double s, double gap, double H) {
  double wet = 0;
  for (double y = gap; y < H; y += s)
    wet += s * kernel_plane_mass(kernels, y, H);
  return kernel_plane_mass(kernels, 0.0, H) / wet;
}

template <typename Real, class K> struct WallLawTerm : TermDefaults {
  static constexpr Effect effect = Effect::wall_law;
  static constexpr unsigned needs = effect_bit(Effect::walls) | effect_bit(Effect::wall_law);
  static constexpr bool boundary_pairs = true;
  struct Sums {
    LaneSums<Real> weight;  ///< S, kg/m^3
    LaneSums3<Real> offset; ///< D, kg/m^2
    LaneSums3<Real> moving; ///< S v_w, kg/(m^2 s)
  };

  double nu = 0;           ///< kinematic viscosity, m^2/s
  double min_distance = 0; ///< y_min, m
  double scale = 0;        ///< w0 / C_wet, 1/m (core.wall_shear_scale)
  SlipFaces<Real> slip;

  WallLawTerm(const SolverCore<Real>& core, const K&)
      : nu(core.scene.material.viscosity / core.rho0),
        min_distance(kWallLawMinDistance * core.scene.particle_spacing),
        scale(core.wall_shear_scale), slip(core) {}

  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void boundary_lane(Sums& s, int l, Lane<Real> p, const K& kernels,
                                            const Particle<Real>&,
                                            const BoundaryView<Real>& b) const {
    const bool take = p.in & !(slip.any & slip.holds(b, p.j));
    // Lanes past the candidates read whatever follows the columns: select, never multiply by 0.
    const Real w = take ? b.psi[p.j] * kernels.density(p.r2, p.r) : Real(0);
    s.weight.lane[l] += w;
    s.offset.x.lane[l] += w * p.dx, s.offset.y.lane[l] += w * p.dy, s.offset.z.lane[l] += w * p.dz;
    s.moving.x.lane[l] += take ? w * b.vx[p.j] : Real(0);
    s.moving.y.lane[l] += take ? w * b.vy[p.j] : Real(0);
    s.moving.z.lane[l] += take ? w * b.vz[p.j] : Real(0);
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All&, Accel<Real>& a,
                                     const Particle<Real>& pi) const {
    const double S = double(s.weight.sum());
    if (!(S > 0)) return; // no wall within reach
    const double D[3] = {double(s.offset.x.sum()), double(s.offset.y.sum()),
                         double(s.offset.z.sum())};
    const double d = std::sqrt(D[0] * D[0] + D[1] * D[1] + D[2] * D[2]);
    // A particle with walls all around it (d ~ 0) has no one wall side: no shear direction.
    if (!(d > 1e-9 * S * min_distance)) return;
    const double n[3] = {D[0] / d, D[1] / d, D[2] / d};
    const double rel[3] = {double(pi.vx) - double(s.moving.x.sum()) / S,
                           double(pi.vy) - double(s.moving.y.sum()) / S,
                           double(pi.vz) - double(s.moving.z.sum()) / S};
    const double normal = rel[0] * n[0] + rel[1] * n[1] + rel[2] * n[2];
    const double t[3] = {rel[0] - normal * n[0], rel[1] - normal * n[1], rel[2] - normal * n[2]};
    const double speed = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    if (!(speed > 0)) return;
    const double y = std::max(d / S, min_distance);
    const double u_tau = wall_friction_velocity(speed, y, nu);
    // a = -tau_w sum_b A_b W_ib / (C_wet rho_i) along u_t, tau_w = rho0 u_tau^2 and
    // sum_b A_b W_ib = (w0 / rho0) S.
    const double c = u_tau * u_tau * scale * S * double(pi.inv_rho) / speed;
    a.x -= Real(c * t[0]), a.y -= Real(c * t[1]), a.z -= Real(c * t[2]);
  }

  /// dt <= kWallLawDragPerStep y_min / (nu w0 / C_wet): the sublayer's largest drag rate.
  static double step_limit(const StepInputs& in) {
    const double nu = in.scene.material.viscosity / in.rho0;
    const double min_distance = kWallLawMinDistance * in.scene.particle_spacing;
    return kWallLawDragPerStep * min_distance / (nu * in.wall_shear_scale);
  }
};

} // namespace tait::sim
