// The particles made ready for the reconstruction (particles.h).
#include "particles.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tait/errors.h"

namespace tait::reconstruct::detail {
namespace {

/// Voxel margin added around the particles when choosing the local anchor (one leaf).
constexpr long long kAnchorMargin = 8;
/// Edge of an OpenVDB leaf, voxels: the anchor is a multiple of it.
constexpr long long kLeaf = 8;

} // namespace

Prepared prepare(const cache::ParticleFrame& frame, const ReconstructionSettings& s,
                 double voxel_spacings) {
  Prepared p;
  p.spacing = s.particle_spacing > 0.0 ? s.particle_spacing : frame.meta.particle_spacing;
  if (!(p.spacing > 0.0) || !std::isfinite(p.spacing))
    throw InputError("particle spacing unknown or not positive (frame metadata "
                     "particle_spacing; give --particle-spacing)");
  p.voxel = voxel_spacings * p.spacing;
  const std::size_t n = frame.size();
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const double x = frame.position[i][a];
      if (!std::isfinite(x))
        throw InputError("particle " + std::to_string(i) + " (id " +
                         std::to_string(frame.id.empty() ? int(i) : frame.id[i]) +
                         ") has a non-finite position");
      lo[a] = std::min(lo[a], x);
    }
  for (int a = 0; a < 3; ++a) {
    if (n == 0) break;
    const double idx = std::floor(lo[a] / p.voxel);
    if (std::abs(idx) > 1e15) throw InputError("particle positions too large for the voxel size");
    long long anchor = static_cast<long long>(idx) - kAnchorMargin;
    anchor -= ((anchor % kLeaf) + kLeaf) % kLeaf; // leaf aligned: the lattice is fixed in space
    p.anchor[a] = anchor;
  }
  p.local.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      for (int a = 0; a < 3; ++a)
        p.local[i][a] =
            static_cast<float>(frame.position[i][a] / p.voxel - static_cast<double>(p.anchor[a]));
  });
  return p;
}

std::vector<float> particle_volumes(const cache::ParticleFrame& frame,
                                    const ReconstructionSettings& s, const Prepared& p,
                                    std::vector<std::string>& warnings) {
  const std::size_t n = frame.size();
  const double cell3 = p.spacing * p.spacing * p.spacing;
  const double voxel3 = p.voxel * p.voxel * p.voxel;
  const double m = frame.meta.particle_mass, rho0 = frame.meta.rest_density;
  const double rest = (m > 0.0 && rho0 > 0.0) ? m / rho0 : cell3;
  std::vector<float> v(n, static_cast<float>(rest / voxel3));
  if (s.volume == ParticleVolume::rest) return v;

  bool have_density = frame.density.size() == n && n > 0;
  for (std::size_t i = 0; have_density && i < n; ++i)
    if (!(frame.density[i] > 0.0f) || !std::isfinite(frame.density[i])) have_density = false;
  if (have_density) {
    const double mass = m > 0.0 ? m : (rho0 > 0.0 ? rho0 * cell3 : 0.0);
    if (mass > 0.0) {
      for (std::size_t i = 0; i < n; ++i)
        v[i] = static_cast<float>(mass / frame.density[i] / voxel3);
      return v;
    }
  }
  // No usable density: summation of the colour kernel itself, V_j = 1 / sum_k W(x_j - x_k)
  // (m_j / rho_j with rho_j = m sum_k W; the mass cancels).
  warnings.push_back("volume=summation: frame has no usable density; summing the colour kernel");
  const float radius =
      static_cast<float>(effective_support_radius(s) * p.spacing / p.voxel); // voxels
  const CellIndex grid(p.local, radius);
  const double norm = kPoly6Sigma / (double(radius) * radius * radius);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Vec3f& x = p.local[i];
      double sum = 0.0;
      grid.for_each_candidate(x, radius, [&](std::uint32_t j) {
        const double dx = p.local[j][0] - x[0], dy = p.local[j][1] - x[1],
                     dz = p.local[j][2] - x[2];
        const double q2 = (dx * dx + dy * dy + dz * dz) / (double(radius) * radius);
        if (q2 < 1.0) sum += norm * (1.0 - q2) * (1.0 - q2) * (1.0 - q2);
      });
      v[i] = static_cast<float>(1.0 / sum); // sum >= W(0) > 0 (self)
    }
  });
  return v;
}

void set_isotropic(KernelSet& k, std::size_t i, double radius_vox, double volume_vox) {
  const float inv = static_cast<float>(1.0 / (radius_vox * radius_vox));
  k.metric[i] = {inv, 0.0f, 0.0f, inv, 0.0f, inv};
  k.amplitude[i] =
      static_cast<float>(volume_vox * kPoly6Sigma / (radius_vox * radius_vox * radius_vox));
  const float e = static_cast<float>(radius_vox);
  k.extent[i] = {e, e, e};
}

void refine_voxels(KernelSet& k, Prepared& p, int factor) {
  if (factor == 1) return;
  const float f = static_cast<float>(factor), inv2 = 1.0f / (f * f);
  p.voxel /= factor;
  for (long long& a : p.anchor)
    a *= factor;
  const std::size_t n = k.centre.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      for (int a = 0; a < 3; ++a) {
        k.centre[i][a] *= f;
        k.extent[i][a] *= f;
        p.local[i][a] *= f;
      }
      for (float& m : k.metric[i])
        m *= inv2;
      // amplitude = (V / voxel^3) sigma det(G in voxels): both factors scale by f^3 and 1/f^3.
    }
  });
}

} // namespace tait::reconstruct::detail
