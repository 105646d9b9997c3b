// Particle frames on the cubic lattice: the analytic shapes (a ball, a jittered box) whose
// surfaces and volumes are known, for the reconstruction tests and the accuracy study.
#pragma once

#include <array>

#include "tait/cache/frame.h"

namespace tait::cache {

/// An empty frame for particles of spacing `spacing` (m) at `rest_density` (kg/m^3): metadata as
/// a cubic spline of support 2 spacings, particle mass rest_density spacing^3.
ParticleFrame lattice_frame(double spacing, double rest_density = 1000.0);

/// Appends a particle at x (m) with velocity v (m/s), the frame's rest density, zero pressure and
/// the next id.
void add_lattice_particle(ParticleFrame& frame, const std::array<double, 3>& x,
                          const std::array<float, 3>& v = {0.0f, 0.0f, 0.0f});

/// The lattice points (i, j, k) spacing + centre within radius_in_spacings of the centre, at
/// rest, i outermost.
ParticleFrame lattice_sphere(double spacing, double radius_in_spacings,
                             const std::array<double, 3>& centre, double rest_density = 1000.0);

/// n[0] x n[1] x n[2] lattice particles at (i + 1/2) spacing per axis, each coordinate jittered
/// uniformly by +-jitter spacings (std::mt19937 seeded with `seed`): they fill [0, n spacing].
ParticleFrame jittered_box(double spacing, const std::array<int, 3>& n, double jitter,
                           unsigned seed, double rest_density = 1000.0);

/// The rotation of a tilt: `degrees` about z, or (degrees < 0) a generic orientation aligned
/// with no lattice direction, 71 degrees about the axis (0.37, -0.62, 0.69) (Rodrigues' formula).
std::array<std::array<double, 3>, 3> tilt_rotation(double degrees);

/// n[0] x n[1] x n[2] lattice points (i, j, k) spacing, rotated by tilt_rotation(degrees) about
/// the origin and shifted by `offset` spacings, at rest, i outermost: a one-particle sheet is
/// {N, 1, N}, a line of particles {N, 1, 1} (the thin-feature tests and study).
ParticleFrame rotated_lattice(double spacing, const std::array<int, 3>& n, double degrees,
                              const std::array<double, 3>& offset, double rest_density = 1000.0);

} // namespace tait::cache
