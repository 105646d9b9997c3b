// Spatial sorting and the sparse colour-field rasterisation (OpenVDB FloatGrid, TBB).
#include "field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "tait/errors.h"

namespace tait::reconstruct::detail {
namespace {

/// Cells per axis a CellIndex key can address (21 bits per axis in a 64-bit key).
constexpr int kMaxCellsPerAxis = 1 << 21;
/// Edge of an OpenVDB leaf node in voxels (LeafNode<float, 3>).
constexpr int kLeafDim = 8;

/// floor and ceil to int without libm calls (baseline x86-64 has no SSE4.1 round instruction).
inline int floor_int(float v) {
  const int i = static_cast<int>(v);
  return i - (v < static_cast<float>(i));
}
inline int ceil_int(float v) {
  const int i = static_cast<int>(v);
  return i + (v > static_cast<float>(i));
}

} // namespace

CellIndex::CellIndex(const std::vector<Vec3f>& points, float cell) : cell_(cell) {
  const std::size_t n = points.size();
  if (n == 0) return;
  std::vector<std::array<int, 3>> cells(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      cells[i] = cell_of(points[i]);
  });
  lo_ = cells[0];
  hi_ = cells[0];
  for (const auto& c : cells)
    for (int a = 0; a < 3; ++a) {
      lo_[a] = std::min(lo_[a], c[a]);
      hi_[a] = std::max(hi_[a], c[a]);
    }
  for (int a = 0; a < 3; ++a)
    if (static_cast<long long>(hi_[a]) - lo_[a] + 1 >= kMaxCellsPerAxis)
      throw InputError("particles span more than 2^21 cells along an axis; is the particle "
                       "spacing right?");
  std::vector<std::pair<std::uint64_t, std::uint32_t>> sorted(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      sorted[i] = {key(cells[i][0], cells[i][1], cells[i][2]), static_cast<std::uint32_t>(i)};
  });
  // Keys are unique (key, index) pairs, so the sorted order is unique: deterministic.
  tbb::parallel_sort(sorted.begin(), sorted.end());
  order_.resize(n);
  for (std::size_t s = 0; s < n; ++s) {
    order_[s] = sorted[s].second;
    if (s == 0 || sorted[s].first != sorted[s - 1].first) {
      keys_.push_back(sorted[s].first);
      start_.push_back(static_cast<std::uint32_t>(s));
    }
  }
  start_.push_back(static_cast<std::uint32_t>(n));
}

Field rasterise(const KernelSet& kernels) {
  Field field;
  field.colour = openvdb::FloatGrid::create(0.0f);
  field.colour->setName("density");
  const bool with_velocity = !kernels.velocity.empty();
  if (with_velocity) {
    field.velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    field.velocity->setName("v");
  }
  const std::size_t n = kernels.centre.size();
  if (n == 0) return field;

  float max_extent = 0.0f;
  for (const auto& e : kernels.extent)
    max_extent = std::max({max_extent, e[0], e[1], e[2]});
  // Kernels bucketed by centre into cells about one kernel radius wide, so a leaf visits only
  // the cells whose kernels can reach it.
  const int cell = std::clamp(static_cast<int>(std::lround(max_extent)), 2, kLeafDim);
  const CellIndex sources(kernels.centre, static_cast<float>(cell));

  // Target leaves: every leaf some kernel's box reaches (union of per-source-leaf boxes).
  const std::size_t ns = sources.keys().size();
  std::vector<std::array<int, 6>> boxes(ns);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ns, 64), [&](const auto& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      std::array<int, 6> b{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
                           std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
                           std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
      for (std::uint32_t s = sources.starts()[k]; s < sources.starts()[k + 1]; ++s) {
        const std::uint32_t i = sources.order()[s];
        for (int a = 0; a < 3; ++a) {
          const float c = kernels.centre[i][a], e = kernels.extent[i][a];
          b[a] = std::min(b[a], floor_int(static_cast<float>(ceil_int(c - e)) / kLeafDim));
          b[a + 3] = std::max(b[a + 3], floor_int(static_cast<float>(floor_int(c + e)) / kLeafDim));
        }
      }
      boxes[k] = b;
    }
  });
  std::vector<std::array<int, 3>> targets;
  for (const auto& b : boxes)
    for (int z = b[2]; z <= b[5]; ++z)
      for (int y = b[1]; y <= b[4]; ++y)
        for (int x = b[0]; x <= b[3]; ++x)
          targets.push_back({z, y, x});
  tbb::parallel_sort(targets.begin(), targets.end());
  targets.erase(std::unique(targets.begin(), targets.end()), targets.end());

  using Leaf = openvdb::FloatTree::LeafNodeType;
  using VLeaf = openvdb::Vec3STree::LeafNodeType;
  std::vector<Leaf*> leaves(targets.size(), nullptr);
  std::vector<VLeaf*> vleaves(targets.size(), nullptr);
  std::vector<std::size_t> active(targets.size(), 0);
  constexpr int kVoxels = kLeafDim * kLeafDim * kLeafDim;

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, targets.size(), 4), [&](const auto& r) {
    std::vector<float> value(kVoxels);
    std::vector<std::array<float, 3>> vel(with_velocity ? kVoxels : 0);
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      const int ox = targets[t][2] * kLeafDim, oy = targets[t][1] * kLeafDim,
                oz = targets[t][0] * kLeafDim;
      std::fill(value.begin(), value.end(), 0.0f);
      if (with_velocity) std::fill(vel.begin(), vel.end(), std::array<float, 3>{0, 0, 0});
      bool touched = false;
      // Cells holding centres within max_extent of the leaf's voxels.
      const std::array<int, 3> from{floor_int((ox - max_extent) / cell),
                                    floor_int((oy - max_extent) / cell),
                                    floor_int((oz - max_extent) / cell)};
      const std::array<int, 3> to{floor_int((ox + kLeafDim - 1 + max_extent) / cell),
                                  floor_int((oy + kLeafDim - 1 + max_extent) / cell),
                                  floor_int((oz + kLeafDim - 1 + max_extent) / cell)};
      sources.for_each_in_cells(from, to, [&](std::uint32_t i) {
        const Vec3f& c = kernels.centre[i];
        const Vec3f& e = kernels.extent[i];
        const int x0 = std::max(ox, ceil_int(c[0] - e[0]));
        const int x1 = std::min(ox + kLeafDim - 1, floor_int(c[0] + e[0]));
        const int y0 = std::max(oy, ceil_int(c[1] - e[1]));
        const int y1 = std::min(oy + kLeafDim - 1, floor_int(c[1] + e[1]));
        const int z0 = std::max(oz, ceil_int(c[2] - e[2]));
        const int z1 = std::min(oz + kLeafDim - 1, floor_int(c[2] + e[2]));
        if (x0 > x1 || y0 > y1 || z0 > z1) return;
        const auto& m6 = kernels.metric[i]; // xx xy xz yy yz zz
        const float M[3][3] = {{m6[0], m6[1], m6[2]}, {m6[1], m6[3], m6[4]}, {m6[2], m6[4], m6[5]}};
        const float amp = kernels.amplitude[i];
        const Vec3f v = with_velocity ? kernels.velocity[i] : Vec3f{0, 0, 0};
        // Rows run along the kernel's longest box axis (kk), so a flattened kernel is swept in
        // few long rows rather than many short ones.
        const int kk = (e[0] >= e[1] && e[0] >= e[2]) ? 0 : (e[1] >= e[2] ? 1 : 2);
        const int pa = kk == 0 ? 1 : 0, qa = kk == 2 ? 1 : 2;
        const int lo_[3] = {x0, y0, z0}, hi_[3] = {x1, y1, z1}, org[3] = {ox, oy, oz};
        constexpr int kStride[3] = {kLeafDim * kLeafDim, kLeafDim, 1};
        const float mkk = M[kk][kk], inv_kk = 1.0f / mkk;
        for (int u = lo_[pa]; u <= hi_[pa]; ++u) {
          const float du = u - c[pa];
          for (int w = lo_[qa]; w <= hi_[qa]; ++w) {
            const float dw = w - c[qa];
            // q^2(t) = m_kk t^2 + 2 b t + a for t along the row; solve q^2 < 1 for its span.
            const float a = M[pa][pa] * du * du + 2.0f * M[pa][qa] * du * dw + M[qa][qa] * dw * dw;
            const float b = M[kk][pa] * du + M[kk][qa] * dw;
            const float disc = b * b - mkk * (a - 1.0f);
            if (disc <= 0.0f) continue;
            const float root = std::sqrt(disc);
            const int ta = std::max(lo_[kk], ceil_int(c[kk] + (-b - root) * inv_kk));
            const int tb = std::min(hi_[kk], floor_int(c[kk] + (-b + root) * inv_kk));
            const int base =
                (u - org[pa]) * kStride[pa] + (w - org[qa]) * kStride[qa] - org[kk] * kStride[kk];
            const int stride = kStride[kk];
            if (with_velocity) {
              for (int t = ta; t <= tb; ++t) {
                const float dt = t - c[kk];
                const float q2 = a + dt * (2.0f * b + mkk * dt);
                const float sq = std::max(0.0f, 1.0f - q2);
                const float wt = amp * sq * sq * sq;
                const int idx = base + t * stride;
                value[idx] += wt;
                auto& uv = vel[idx];
                uv[0] += wt * v[0];
                uv[1] += wt * v[1];
                uv[2] += wt * v[2];
              }
            } else {
              for (int t = ta; t <= tb; ++t) {
                const float dt = t - c[kk];
                const float q2 = a + dt * (2.0f * b + mkk * dt);
                const float sq = std::max(0.0f, 1.0f - q2);
                value[base + t * stride] += amp * sq * sq * sq;
              }
            }
            touched = true;
          }
        }
      });
      if (!touched) continue;
      std::size_t count = 0;
      for (float x : value)
        count += x > 0.0f;
      if (count == 0) continue;
      auto* leaf = new Leaf(openvdb::Coord(ox, oy, oz), 0.0f, false);
      VLeaf* vleaf = with_velocity
                         ? new VLeaf(openvdb::Coord(ox, oy, oz), openvdb::Vec3s(0.0f), false)
                         : nullptr;
      for (int k = 0; k < kVoxels; ++k) {
        if (value[k] > 0.0f) {
          leaf->setValueOn(static_cast<openvdb::Index>(k), value[k]);
          if (vleaf)
            vleaf->setValueOn(static_cast<openvdb::Index>(k),
                              openvdb::Vec3s(vel[k][0], vel[k][1], vel[k][2]));
        }
      }
      leaves[t] = leaf;
      vleaves[t] = vleaf;
      active[t] = count;
    }
  });
  for (std::size_t t = 0; t < targets.size(); ++t) {
    if (!leaves[t]) continue;
    field.colour->tree().addLeaf(leaves[t]);
    if (vleaves[t]) field.velocity->tree().addLeaf(vleaves[t]);
    field.active_voxels += active[t];
  }
  return field;
}

} // namespace tait::reconstruct::detail
