// The law of the wall: the shear stress a turbulent (or laminar) boundary layer puts on a
// smooth wall, given the flow's speed at a distance from it. The effect wall_law
// (sim/src/effects/wall_law.h) applies it to the fluid next to the boundary particles, where a
// particle spacing of millimetres cannot resolve the layer itself.
#pragma once

namespace tait::sim {

/// The constants of the smooth-wall law: von Karman's kappa and the log law's intercept B
/// (Pope 2000, "Turbulent Flows", sec. 7.1.4: kappa = 0.41, B = 5.2).
struct WallLawConstants {
  double kappa = 0.41;
  double intercept = 5.2;
};

/// Spalding's (1961, J. Appl. Mech. 28, 455, "A single formula for the law of the wall", eq. 6)
/// y+ of u+: y+ = u+ + e^(-kappa B) (e^(kappa u+) - 1 - kappa u+ - (kappa u+)^2/2 - (kappa
/// u+)^3/6), one formula for the viscous sublayer (y+ ~ u+), the buffer layer and the log layer (u+
/// ~ ln(y+)/kappa + B).
double spalding_y_plus(double u_plus, const WallLawConstants& law = {});

/// The friction velocity u_tau = sqrt(tau_w / rho), m/s, of a flow of speed `speed` (m/s,
/// relative to the wall, along it) at `distance` from the wall (m), for kinematic viscosity
/// `kinematic_viscosity` (m^2/s): the u_tau whose u+ = speed/u_tau and y+ = distance u_tau / nu
/// satisfy Spalding's formula. 0 when the speed is 0. Solved by Newton's method on
/// ln(u+ y+(u+)) = ln(speed distance / nu) inside a bisection bracket, to 1e-12 relative.
double wall_friction_velocity(double speed, double distance, double kinematic_viscosity,
                              const WallLawConstants& law = {});

} // namespace tait::sim
