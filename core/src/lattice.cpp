// Particle frames on the cubic lattice (tait/cache/lattice.h).
#include "tait/cache/lattice.h"

#include <cmath>
#include <cstdint>
#include <random>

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

} // namespace tait::cache
