#include "tait/reconstruct/openvdb_surfacer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/ParticlesToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>

#include "polygons.h"
#include "tait/errors.h"
#include "tait/timing.h"

namespace tait::reconstruct {
namespace {

// Particles in local coordinates (relative to a voxel-aligned origin near the particles), so
// float mesh positions keep their precision far from the world origin.
class LocalParticles {
public:
  using PosType = openvdb::Vec3R; // what OpenVDB's point partitioner asks of a particle list
  LocalParticles(const cache::ParticleFrame& frame, const openvdb::Vec3d& origin, double radius)
      : frame_(frame), origin_(origin), radius_(radius) {}
  std::size_t size() const { return frame_.size(); }
  void getPos(std::size_t n, openvdb::Vec3R& xyz) const {
    const auto& p = frame_.position[n];
    xyz = openvdb::Vec3R(p[0], p[1], p[2]) - origin_;
  }
  void getPosRad(std::size_t n, openvdb::Vec3R& xyz, openvdb::Real& radius) const {
    getPos(n, xyz);
    radius = radius_;
  }

private:
  const cache::ParticleFrame& frame_;
  openvdb::Vec3d origin_;
  double radius_;
};

} // namespace

SurfaceResult reconstruct_openvdb_surfacer(const cache::ParticleFrame& frame,
                                           const OpenVdbSurfacerSettings& settings) {
  openvdb::initialize();
  const auto start = Clock::now();
  const double dx =
      settings.particle_spacing > 0 ? settings.particle_spacing : frame.meta.particle_spacing;
  if (!(dx > 0))
    throw InputError("openvdb surfacer: particle spacing unknown (give --particle-spacing)");
  if (!(settings.voxel_size > 0) || !(settings.radius > 0) || !(settings.half_width >= 1))
    throw InputError("openvdb surfacer: voxel_size and radius must be > 0, half_width >= 1");
  const double voxel = settings.voxel_size * dx;

  SurfaceResult result;
  result.particles = frame.size();
  result.voxel_size = voxel;
  if (frame.size() == 0) {
    result.warnings.push_back("empty mesh: the frame has no particles");
    result.metrics = compute_metrics(result.mesh);
    return result;
  }
  // The local origin is a whole number of voxels, so the lattice stays fixed in world space.
  openvdb::Vec3d lo(frame.position[0][0], frame.position[0][1], frame.position[0][2]);
  for (const auto& p : frame.position)
    for (int c = 0; c < 3; ++c)
      lo[c] = std::min(lo[c], p[c]);
  openvdb::Vec3d origin;
  for (int c = 0; c < 3; ++c)
    origin[c] = std::floor(lo[c] / voxel) * voxel;

  auto phase = Clock::now();
  auto grid = openvdb::FloatGrid::create(static_cast<float>(settings.half_width * voxel));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid> raster(*grid);
  const LocalParticles particles(frame, origin, settings.radius * dx);
  // ParticlesToLevelSet drops spheres under 1.5 voxels by default; at the finer voxel sizes
  // compare uses that would be every particle, so the floor is lowered to the radius itself.
  raster.setRmin(std::min(raster.getRmin(), settings.radius * dx / voxel));
  raster.rasterizeSpheres(particles);
  raster.finalize(/*prune=*/true);
  if (raster.ignoredParticles())
    result.warnings.push_back(std::to_string(raster.getMinCount()) +
                              " particles ignored by ParticlesToLevelSet (radius under " +
                              std::to_string(raster.getRmin()) + " voxels)");
  result.seconds.field = seconds_since(phase);
  result.active_voxels = grid->activeVoxelCount();

  phase = Clock::now();
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, tris, quads, /*isovalue=*/0.0, /*adaptivity=*/0.0);
  TriangleMesh& mesh = result.mesh;
  detail::append_outward_triangles(points, quads, tris, mesh);
  // volumeToMesh can leave points no polygon uses; drop them so every vertex is on the surface.
  {
    std::vector<std::uint32_t> remap(points.size(), UINT32_MAX);
    std::vector<openvdb::Vec3s> used_points;
    used_points.reserve(points.size());
    for (auto& t : mesh.triangles)
      for (auto& v : t) {
        if (remap[v] == UINT32_MAX) {
          remap[v] = static_cast<std::uint32_t>(used_points.size());
          used_points.push_back(points[v]);
        }
        v = remap[v];
      }
    points.swap(used_points);
    mesh.positions.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      mesh.positions[i] = {points[i][0] + origin[0], points[i][1] + origin[1],
                           points[i][2] + origin[2]};
  }
  result.seconds.mesh = seconds_since(phase);

  // No clean-up pass: the baseline is the mesh OpenVDB's tools give a user (it can hold a few
  // zero-area triangles where volumeToMesh puts coincident points; it stays closed).
  // Normals: central differences of the level set (it grows outwards), trilinear samples.
  phase = Clock::now();
  auto accessor = grid->getConstAccessor();
  mesh.normals.resize(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const auto& p = mesh.positions[i];
    const openvdb::Vec3d index = grid->transform().worldToIndex(
        openvdb::Vec3d(p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]));
    openvdb::Vec3d gradient;
    for (int c = 0; c < 3; ++c) {
      openvdb::Vec3d step(0.0);
      step[c] = 0.5;
      gradient[c] = openvdb::tools::BoxSampler::sample(accessor, index + step) -
                    openvdb::tools::BoxSampler::sample(accessor, index - step);
    }
    const double length = gradient.length();
    mesh.normals[i] = length > 0 ? std::array<float, 3>{static_cast<float>(gradient[0] / length),
                                                        static_cast<float>(gradient[1] / length),
                                                        static_cast<float>(gradient[2] / length)}
                                 : std::array<float, 3>{0.f, 1.f, 0.f};
  }
  result.seconds.attributes = seconds_since(phase);
  result.metrics = compute_metrics(mesh);
  if (mesh.triangles.empty()) result.warnings.push_back("empty mesh: no surface found");
  result.seconds.total = seconds_since(start);
  return result;
}

} // namespace tait::reconstruct
