// Vertex attributes (attributes.h). The normal is -grad c / |grad c| (c falls outwards), by
// central differences of the trilinear field; the velocity is the Shepard-normalised kernel
// average sum_j V_j W_j v_j / c at the vertex.
#include "attributes.h"

#include <cmath>

#include <openvdb/tools/Interpolation.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace tait::reconstruct::detail {
namespace {

/// Central-difference step for grad c at a vertex, voxels.
constexpr double kGradientStep = 0.5;
/// Smallest c at which a vertex velocity is normalised (the vertex sits at c = 1/2, so this
/// only guards a field that vanished there).
constexpr double kVelocityFieldFloor = 1e-6;

/// Area-weighted face normals for the vertices where grad c vanished.
void fill_missing_normals(TriangleMesh& mesh) {
  const std::size_t nv = mesh.positions.size();
  bool missing = false;
  for (const auto& nn : mesh.normals)
    missing = missing || (nn[0] == 0.0f && nn[1] == 0.0f && nn[2] == 0.0f);
  if (!missing) return;
  std::vector<std::array<double, 3>> acc(nv, {0.0, 0.0, 0.0});
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.positions[t[0]];
    const auto& b = mesh.positions[t[1]];
    const auto& c = mesh.positions[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double f[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        acc[t[k]][a] += f[a];
  }
  for (std::size_t u = 0; u < nv; ++u) {
    auto& m = mesh.normals[u];
    if (m[0] != 0.0f || m[1] != 0.0f || m[2] != 0.0f) continue;
    const double len =
        std::sqrt(acc[u][0] * acc[u][0] + acc[u][1] * acc[u][1] + acc[u][2] * acc[u][2]);
    m = len > 0.0 ? std::array<float, 3>{float(acc[u][0] / len), float(acc[u][1] / len),
                                         float(acc[u][2] / len)}
                  : std::array<float, 3>{0.0f, 1.0f, 0.0f};
  }
}

} // namespace

void set_vertex_attributes(TriangleMesh& mesh, const Field& field, const Prepared& p,
                           bool with_velocity) {
  const std::size_t nv = mesh.positions.size();
  mesh.normals.assign(nv, {0.0f, 0.0f, 0.0f});
  if (with_velocity) mesh.velocities.assign(nv, {0.0f, 0.0f, 0.0f});
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 1024), [&](const auto& r) {
    auto acc = field.colour->getConstAccessor();
    using Sampler = openvdb::tools::BoxSampler;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const openvdb::Vec3d x(mesh.positions[v][0], mesh.positions[v][1], mesh.positions[v][2]);
      openvdb::Vec3d g;
      for (int a = 0; a < 3; ++a) {
        openvdb::Vec3d e(0.0);
        e[a] = kGradientStep;
        g[a] = (Sampler::sample(acc, x + e) - Sampler::sample(acc, x - e)) / (2.0 * kGradientStep);
      }
      const double len = g.length();
      if (len > 0.0 && std::isfinite(len)) // c falls outwards: the outward normal is -grad c
        mesh.normals[v] = {float(-g[0] / len), float(-g[1] / len), float(-g[2] / len)};
    }
    if (with_velocity) {
      auto vacc = field.velocity->getConstAccessor();
      for (std::size_t v = r.begin(); v != r.end(); ++v) {
        const openvdb::Vec3d x(mesh.positions[v][0], mesh.positions[v][1], mesh.positions[v][2]);
        const double c = Sampler::sample(acc, x);
        const openvdb::Vec3s u = Sampler::sample(vacc, x);
        if (c > kVelocityFieldFloor)
          mesh.velocities[v] = {float(u[0] / c), float(u[1] / c), float(u[2] / c)};
      }
    }
  });
  fill_missing_normals(mesh);
  for (auto& x : mesh.positions)
    for (int a = 0; a < 3; ++a)
      x[a] = (x[a] + static_cast<double>(p.anchor[a])) * p.voxel;
}

} // namespace tait::reconstruct::detail
