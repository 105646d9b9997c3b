// Particle sets with known surfaces for the reconstruction tests (no solver involved).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "tait/cache/frame.h"
#include "tait/cache/lattice.h"
#include "tait/numbers.h"
#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct::test {

/// Rest density of the test fluids, kg/m^3 (water).
inline constexpr double kRho0 = 1000.0;

/// An empty frame with metadata for spacing dx (mass = rho0 dx^3).
inline cache::ParticleFrame empty_frame(double dx) {
  return cache::lattice_frame(dx, kRho0);
}

/// Appends a particle with velocity v and the rest density.
inline void add(cache::ParticleFrame& f, std::array<double, 3> x,
                std::array<float, 3> v = {0.0f, 0.0f, 0.0f}) {
  cache::add_lattice_particle(f, x, v);
}

/// Cubic-lattice points within `radius` spacings of `centre` (m), spacing dx (m)
/// (cache::lattice_sphere); velocity is a rigid rotation about y, v = (k, 0, -i) for the point
/// (i, j, k) dx + centre, so interpolated velocities can be checked.
inline cache::ParticleFrame lattice_sphere(double dx, double radius, std::array<double, 3> centre) {
  cache::ParticleFrame f = cache::lattice_sphere(dx, radius, centre, kRho0);
  for (std::size_t p = 0; p < f.size(); ++p) {
    const double i = std::round((f.position[p][0] - centre[0]) / dx);
    const double k = std::round((f.position[p][2] - centre[2]) / dx);
    f.velocity[p] = {static_cast<float>(k), 0.0f, static_cast<float>(-i)};
  }
  return f;
}

/// An nx x ny x nz block of lattice particles jittered uniformly by +-jitter spacings (fixed seed).
inline cache::ParticleFrame jittered_box(double dx, int nx, int ny, int nz, double jitter,
                                         unsigned seed) {
  return cache::jittered_box(dx, {nx, ny, nz}, jitter, seed, kRho0);
}

/// Volume-equivalent radius of n particles of volume dx^3, in units of dx.
inline double equivalent_radius(std::size_t n) {
  return std::cbrt(3.0 * static_cast<double>(n) / (4.0 * tait::kPi));
}

/// RMS of |x - centre| - radius over the vertices, m.
inline double rms_radial_error(const TriangleMesh& mesh, std::array<double, 3> centre,
                               double radius) {
  double sum = 0.0;
  for (const auto& p : mesh.positions) {
    const double d = std::sqrt((p[0] - centre[0]) * (p[0] - centre[0]) +
                               (p[1] - centre[1]) * (p[1] - centre[1]) +
                               (p[2] - centre[2]) * (p[2] - centre[2])) -
                     radius;
    sum += d * d;
  }
  return mesh.positions.empty() ? 0.0 : std::sqrt(sum / mesh.positions.size());
}

/// Fraction of vertices whose normal points away from `centre` (dot > 0).
inline double outward_normal_fraction(const TriangleMesh& mesh, std::array<double, 3> centre) {
  std::size_t good = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    double dot = 0.0;
    for (int a = 0; a < 3; ++a)
      dot += (mesh.positions[v][a] - centre[a]) * mesh.normals[v][a];
    good += dot > 0.0;
  }
  return mesh.positions.empty() ? 0.0 : double(good) / mesh.positions.size();
}

/// Fraction of faces whose geometric normal points away from `centre`.
inline double outward_face_fraction(const TriangleMesh& mesh, std::array<double, 3> centre) {
  std::size_t good = 0;
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.positions[t[0]];
    const auto& b = mesh.positions[t[1]];
    const auto& c = mesh.positions[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    double dot = 0.0;
    for (int k = 0; k < 3; ++k)
      dot += n[k] * ((a[k] + b[k] + c[k]) / 3.0 - centre[k]);
    good += dot > 0.0;
  }
  return mesh.triangles.empty() ? 0.0 : double(good) / mesh.triangles.size();
}

} // namespace tait::reconstruct::test
