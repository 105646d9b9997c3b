// Pressure-impulse theory for a box of liquid that hits a rigid wall face-on: the oracle of the
// flat-impact test (scripts/study/pressure_impulse.py evaluates the same series on the block's
// lattice, for docs/accuracy.md, "Violent impacts").
#pragma once

#include <cmath>

namespace tait::sim::hard {

/// The share of its momentum normal to the wall that a box of liquid (lengths `normal` along its
/// velocity, `height` and `width` across it, m) gives up in the instant it hits the wall
/// face-on: I / (M V), where I is the pressure impulse integrated over the struck face.
/// Cooker & Peregrine (1995), "Pressure-impulse theory for liquid impact problems", J. Fluid
/// Mech. 297, eqs. 2.1-2.4: P = ∫p dt is harmonic in the box, P = 0 on its free faces,
/// dP/dn = 0 on a floor it slides along (`on_floor`: the face y = 0 of its height), and
/// dP/dn = -rho V on the struck face (n pointing into the liquid). Separated in the two transverse
/// directions, with c_m the coefficients of 1 in each set of eigenfunctions (sin of odd multiples
/// of pi / width; on a floor, cos of (m + 1/2) pi / height):
///   P(0, s, t) = rho V sum c_m c_n f_m(s) g_n(t) tanh(k_mn L) / k_mn,
///   I / (M V) = sum c_m^2 c_n^2 tanh(k_mn L) / (4 k_mn L).
/// For one struck face it is also the share of the kinetic energy the impact takes (Kelvin's
/// impulse-energy relation: the energy lost is V I / 2, Batchelor 1967, section 6.10).
/// `modes` terms of each series (the terms fall as 1/(m n)^2 / k: 400 give about 6 digits).
inline double impulse_share(double normal, double height, double width, bool on_floor,
                            int modes = 400) {
  const double pi = 3.14159265358979323846;
  double share = 0;
  for (int m = 0; m < modes; ++m) {
    const double ks = on_floor ? (m + 0.5) * pi / height : (2 * m + 1) * pi / height;
    const double cs = on_floor ? 2.0 / ((m + 0.5) * pi) : 4.0 / ((2 * m + 1) * pi); // |c_m|
    for (int n = 0; n < modes; ++n) {
      const double kt = (2 * n + 1) * pi / width;
      const double ct = 4.0 / ((2 * n + 1) * pi);
      const double k = std::sqrt(ks * ks + kt * kt);
      share += cs * cs * ct * ct * std::tanh(k * normal) / (4 * k * normal);
    }
  }
  return share;
}

} // namespace tait::sim::hard
