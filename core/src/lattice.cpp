// Particle frames on the cubic lattice (tait/cache/lattice.h).
#include "tait/cache/lattice.h"

#include <cmath>
#include <cstdint>
#include <random>

#include "tait/numbers.h"

namespace tait::cache {

ParticleFrame lattice_frame(double spacing, double rest_density) {
  ParticleFrame f;
  f.meta.particle_spacing = spacing;
  f.meta.rest_density = rest_density;
  f.meta.particle_mass = rest_density * spacing * spacing * spacing;
  f.meta.support_radius = 2.0 * spacing;
  f.meta.kernel = "cubic_spline";
  return f;
}

void add_lattice_particle(ParticleFrame& f, const std::array<double, 3>& x,
                          const std::array<float, 3>& v) {
  f.position.push_back(x);
  f.velocity.push_back(v);
  f.density.push_back(static_cast<float>(f.meta.rest_density));
  f.pressure.push_back(0.0f);
  f.id.push_back(static_cast<std::int32_t>(f.id.size()));
}

ParticleFrame lattice_sphere(double spacing, double radius, const std::array<double, 3>& centre,
                             double rest_density) {
  ParticleFrame f = lattice_frame(spacing, rest_density);
  const int n = static_cast<int>(std::ceil(radius)) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k)
        if (double(i) * i + double(j) * j + double(k) * k <= radius * radius)
          add_lattice_particle(
              f, {centre[0] + i * spacing, centre[1] + j * spacing, centre[2] + k * spacing});
  return f;
}

ParticleFrame jittered_box(double spacing, const std::array<int, 3>& n, double jitter,
                           unsigned seed, double rest_density) {
  ParticleFrame f = lattice_frame(spacing, rest_density);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        const double a = u(rng), b = u(rng), c = u(rng);
        add_lattice_particle(
            f, {(i + 0.5 + a) * spacing, (j + 0.5 + b) * spacing, (k + 0.5 + c) * spacing});
      }
  return f;
}

std::array<std::array<double, 3>, 3> tilt_rotation(double degrees) {
  std::array<double, 3> k{0.0, 0.0, 1.0};
  double angle = degrees * kPi / 180.0;
  if (degrees < 0.0) {
    const double n = std::sqrt(0.37 * 0.37 + 0.62 * 0.62 + 0.69 * 0.69);
    k = {0.37 / n, -0.62 / n, 0.69 / n};
    angle = 71.0 * kPi / 180.0;
  }
  const double c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
  return {{{t * k[0] * k[0] + c, t * k[0] * k[1] - s * k[2], t * k[0] * k[2] + s * k[1]},
           {t * k[0] * k[1] + s * k[2], t * k[1] * k[1] + c, t * k[1] * k[2] - s * k[0]},
           {t * k[0] * k[2] - s * k[1], t * k[1] * k[2] + s * k[0], t * k[2] * k[2] + c}}};
}

ParticleFrame rotated_lattice(double spacing, const std::array<int, 3>& n, double degrees,
                              const std::array<double, 3>& offset, double rest_density) {
  ParticleFrame f = lattice_frame(spacing, rest_density);
  const auto r = tilt_rotation(degrees);
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        const std::array<double, 3> p{i * spacing, j * spacing, k * spacing};
        std::array<double, 3> x;
        for (int a = 0; a < 3; ++a)
          x[a] = r[a][0] * p[0] + r[a][1] * p[1] + r[a][2] * p[2] + offset[a] * spacing;
        add_lattice_particle(f, x);
      }
  return f;
}

} // namespace tait::cache
