// Thin features (thin_features.h). A slab of c >= 1/2 of width B, at any orientation, leaves
// face-connected voxels inside it when the voxel is at most B / sqrt(2) (each lattice column
// across the slab then holds a run of inside voxels, and neighbouring columns' runs overlap);
// a tube of diameter B needs B / sqrt(3). Marching cubes joins face-connected inside voxels into
// one surface, so sampling the thinnest band that finely keeps every thin feature in one piece.
// The band is measured where a feature is thinnest across: along the kernel's shortest axis,
// through the (smoothed) centre of a particle with a two-sided neighbourhood.
#include "thin_features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace tait::reconstruct::detail {
namespace {

/// The isovalue of the surface (c = 1/2).
constexpr float kIso = 0.5f;
/// Least peak of c for a thin feature the refinement must hold: 20% above the isovalue. The
/// thinnest features SPH holds at rest peak well above it (a one-particle sheet at 0.88-0.91, a
/// line of particles at 0.69); a peak closer to 1/2 is a sheet tearing or a filament pinching
/// off, whose band narrows to nothing (0.23 spacings at a peak of 0.55 in the crown splash) and
/// would ask for an unbounded refinement. Such a feature is still meshed, at the voxel the others
/// chose.
constexpr float kHeldPeak = 0.6f;
/// Largest kernel support in voxels after refinement (validate_settings' bound on the coarse
/// voxel, kept for the refined one).
constexpr double kMaxSupportVoxels = 64.0;
/// Step of the march along the axis, spacings; each crossing is then placed by linear
/// interpolation between the two samples around it (error ~ step^2 / 8 of the curvature).
constexpr double kBandStep = 0.1;

/// The colour field at x from the kernels in `list`.
float field_at(const KernelSet& k, const std::vector<std::uint32_t>& list, const Vec3f& x) {
  float c = 0.0f;
  for (std::uint32_t j : list) {
    const float d0 = x[0] - k.centre[j][0], d1 = x[1] - k.centre[j][1], d2 = x[2] - k.centre[j][2];
    const auto& m = k.metric[j];
    const float q2 = m[0] * d0 * d0 + m[3] * d1 * d1 + m[5] * d2 * d2 +
                     2.0f * (m[1] * d0 * d1 + m[2] * d0 * d2 + m[4] * d1 * d2);
    if (q2 < 1.0f) {
      const float s = 1.0f - q2;
      c += k.amplitude[j] * s * s * s;
    }
  }
  return c;
}

/// Distance (voxels) from the centre along +-axis to where c falls below 1/2, or a negative
/// value when it does not within reach.
float band_edge(const KernelSet& k, const std::vector<std::uint32_t>& list, const Vec3f& x0,
                const Vec3f& axis, float c0, float step, int steps) {
  float previous = c0;
  for (int s = 1; s <= steps; ++s) {
    const float t = s * step;
    const Vec3f x{x0[0] + t * axis[0], x0[1] + t * axis[1], x0[2] + t * axis[2]};
    const float c = field_at(k, list, x);
    if (c < kIso) return t - step * (kIso - c) / (previous - c); // previous >= 1/2 > c
    previous = c;
  }
  return -1.0f;
}

/// The kernel's thinnest axis: the eigenvector of its metric M = G^T G with the largest
/// eigenvalue (computed here, for the few candidates, rather than kept for every particle).
Vec3f thinnest_axis(const std::array<float, 6>& m) {
  Eigen::Matrix3d M;
  M << m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M);
  const Eigen::Vector3d axis = eig.eigenvectors().col(2); // eigenvalues ascending
  return {float(axis[0]), float(axis[1]), float(axis[2])};
}

} // namespace

ThinFeatureReport measure_thin_features(const KernelSet& k, const AnisotropyResult& aniso,
                                        const Prepared& p, const ReconstructionSettings& s) {
  ThinFeatureReport report;
  const std::size_t n = k.centre.size();
  if (n == 0 || s.thin_features == ThinFeatures::off) return report;
  // No candidate (a thick body): nothing to measure, and no neighbour grid to build.
  if (std::find(aniso.thin_candidate.begin(), aniso.thin_candidate.end(), 1) ==
      aniso.thin_candidate.end())
    return report;
  const double vs = p.voxel / p.spacing; // spacings per voxel
  // A kernel's reach: the half-diagonal of its box, which bounds the ellipsoid whatever its
  // orientation (the largest per-axis extent does not: a diagonal filament reaches 1.7x it).
  auto reach_of = [&](std::size_t j) {
    const auto& e = k.extent[j];
    return std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
  };
  float max_extent = 0.0f;
  for (std::size_t j = 0; j < n; ++j)
    max_extent = std::max(max_extent, reach_of(j));
  const float step = static_cast<float>(kBandStep / vs);
  // A band wider than thin_band_samples coarse voxels needs no refinement, so each edge is
  // looked for that far from the particle at most (a thick body's surface particle stops there,
  // finding no inner edge).
  const double coarse = effective_voxel_size(s); // spacings
  const int steps = static_cast<int>(std::ceil(s.thin_band_samples * coarse / kBandStep));
  const float segment = steps * step; // voxels
  const CellIndex grid(k.centre, std::max(max_extent, 1.0f));
  std::vector<float> band(n, std::numeric_limits<float>::infinity()); // voxels
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const auto& r) {
    std::vector<std::uint32_t> list;
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      if (!aniso.thin_candidate[i]) continue;
      const Vec3f& x0 = k.centre[i];
      // The kernels that can reach the marched segment: centre within segment + their extent.
      list.clear();
      grid.for_each_candidate(x0, segment + max_extent, [&](std::uint32_t j) {
        const float d0 = k.centre[j][0] - x0[0], d1 = k.centre[j][1] - x0[1],
                    d2 = k.centre[j][2] - x0[2];
        const float e = reach_of(j) + segment;
        if (d0 * d0 + d1 * d1 + d2 * d2 < e * e) list.push_back(j);
      });
      const float c0 = field_at(k, list, x0);
      if (c0 < kHeldPeak) continue; // not held, or held too weakly to bound (see kHeldPeak)
      const Vec3f up = thinnest_axis(k.metric[i]);
      const float plus = band_edge(k, list, x0, up, c0, step, steps);
      if (plus < 0.0f) continue; // no edge within reach: a thick body, not a thin feature
      const Vec3f down{-up[0], -up[1], -up[2]};
      const float minus = band_edge(k, list, x0, down, c0, step, steps);
      if (minus < 0.0f) continue;
      band[i] = plus + minus;
    }
  });
  float thinnest = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(band[i])) {
      ++report.particles;
      thinnest = std::min(thinnest, band[i]);
    }
  if (report.particles == 0) return report;
  report.thinnest_band = thinnest * vs;
  // The smallest m with (vs / m) * samples <= band, in spacings.
  const double needed = std::ceil(vs * s.thin_band_samples / report.thinnest_band - 1e-9);
  // At most max_refinement, and never so fine that the support spans more than kMaxSupport
  // voxels (the bound validate_settings puts on the coarse voxel).
  const double support_bound =
      std::max(1.0, std::floor(kMaxSupportVoxels * vs / effective_support_radius(s)));
  const double most = std::min(double(s.max_refinement), support_bound);
  report.refinement = static_cast<int>(std::clamp(needed, 1.0, most));
  report.limited = needed > most;
  return report;
}

} // namespace tait::reconstruct::detail
