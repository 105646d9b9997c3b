// The collider's narrow-band signed distance field (OpenVDB; the only translation unit that
// includes it in tait_colliders).
#include <algorithm>
#include <cmath>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>

#include "tait/colliders/collider.h"
#include "tait/errors.h"

namespace tait::colliders {

struct SignedDistanceField::Impl {
  openvdb::FloatGrid::Ptr grid;
  double voxel = 0.0;
  double band = 0.0;

  double sample(const std::array<double, 3>& p) const {
    // A ConstAccessor per query: accessors cache tree nodes and must not be shared between
    // threads; building one is a few pointer stores.
    openvdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
    const openvdb::Vec3d ijk = grid->transform().worldToIndex(openvdb::Vec3d(p[0], p[1], p[2]));
    float v = 0.0f;
    openvdb::tools::BoxSampler::sample(acc, ijk, v); // trilinear in the voxel cell
    // At or beyond the band (the float background): exactly +-band in double.
    if (std::abs(v) >= static_cast<float>(band)) return std::copysign(band, static_cast<double>(v));
    return static_cast<double>(v);
  }
};

SignedDistanceField::SignedDistanceField(const ColliderMesh& mesh, double voxel_size,
                                         double band_half_width)
    : impl_(std::make_unique<Impl>()) {
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size) || !(band_half_width >= voxel_size) ||
      !std::isfinite(band_half_width))
    throw InputError(mesh.source + ": distance field needs voxel size > 0 and band half-width "
                                   ">= voxel size");
  if (!mesh.closed)
    throw InputError(mesh.source + ": collider mesh is not closed; a signed distance field "
                                   "(inside/outside) needs a closed solid");
  openvdb::initialize();
  // The band in whole voxels (at least one), so the returned clamp equals the stored background.
  const double voxels = std::ceil(band_half_width / voxel_size - 1e-9);
  impl_->voxel = voxel_size;
  impl_->band = voxels * voxel_size;
  // Positions relative to nothing: float world positions are precise to ~1e-7 relative, well
  // below the voxel size for scenes of tens of metres at millimetre voxels.
  std::vector<openvdb::Vec3s> points;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices)
    points.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]),
                        static_cast<float>(v[2]));
  std::vector<openvdb::Vec3I> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    triangles.emplace_back(t[0], t[1], t[2]);
  const std::vector<openvdb::Vec4I> quads;
  const auto xform = openvdb::math::Transform::createLinearTransform(voxel_size);
  impl_->grid = openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
      *xform, points, triangles, quads, static_cast<float>(voxels), static_cast<float>(voxels));
}

SignedDistanceField::~SignedDistanceField() = default;
SignedDistanceField::SignedDistanceField(SignedDistanceField&&) noexcept = default;
SignedDistanceField& SignedDistanceField::operator=(SignedDistanceField&&) noexcept = default;

double SignedDistanceField::signed_distance(const std::array<double, 3>& p) const {
  return impl_->sample(p);
}

std::array<double, 3> SignedDistanceField::gradient(const std::array<double, 3>& p) const {
  const double h = impl_->voxel;
  std::array<double, 3> g{};
  for (int k = 0; k < 3; ++k) {
    std::array<double, 3> lo = p, hi = p;
    lo[k] -= h;
    hi[k] += h;
    g[k] = impl_->sample(hi) - impl_->sample(lo);
  }
  const double n = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (!(n > 0.0)) return {0.0, 0.0, 0.0};
  return {g[0] / n, g[1] / n, g[2] / n};
}

double SignedDistanceField::band() const {
  return impl_->band;
}
double SignedDistanceField::voxel_size() const {
  return impl_->voxel;
}

} // namespace tait::colliders
