// Spatial sorting and the sparse colour-field rasterisation (OpenVDB FloatGrid, TBB).
#include "field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "lanes.h"
#include "tait/errors.h"

namespace tait::reconstruct::detail {
namespace {

/// Cells per axis a CellIndex key can address (21 bits per axis in a 64-bit key).
constexpr int kMaxCellsPerAxis = 1 << 21;
/// Edge of an OpenVDB leaf node in voxels (LeafNode<float, 3>). The row loops evaluate a leaf
/// row as two 4-lane vectors, so it must be 8.
constexpr int kLeafDim = 8;
static_assert(kLeafDim == 8, "rasterise evaluates leaf rows as two 4-lane halves");
/// Widening of each column's row span, voxels (see rasterise).
constexpr float kShadowSlack = 1e-3f;

/// floor and ceil to int without libm calls (baseline x86-64 has no SSE4.1 round instruction).
inline int floor_int(float v) {
  const int i = static_cast<int>(v);
  return i - (v < static_cast<float>(i));
}
inline int ceil_int(float v) {
  const int i = static_cast<int>(v);
  return i + (v > static_cast<float>(i));
}

/// Velocity of kernels that carry none.
constexpr float kZero3[3] = {0.0f, 0.0f, 0.0f};

/// Adds kernel i to the dense leaf buffers of the leaf at `origin` (voxel coordinates of its
/// first voxel); returns false when the kernel's box misses the leaf. `vel` is null without
/// velocities. Rows run along z, the leaf's contiguous axis, and are evaluated whole: the 8
/// voxels of a leaf row (or the half of them the kernel's box reaches) as two 4-lane vectors,
/// q^2(z) = a + 2 b dz + m_zz dz^2, weight amp * max(0, 1 - q^2)^3 (0 outside the ellipsoid, so
/// no per-row span and no data-dependent branch inside a row).
bool splat(const KernelSet& kernels, std::uint32_t i, const std::array<int, 3>& origin,
           float* value, float (*vel)[kLeafDim * kLeafDim * kLeafDim]) {
  const int ox = origin[0], oy = origin[1], oz = origin[2];
  const float* c = kernels.centre[i].data();
  const float* e = kernels.extent[i].data();
  const int x0 = std::max(ox, ceil_int(c[0] - e[0]));
  const int x1 = std::min(ox + kLeafDim - 1, floor_int(c[0] + e[0]));
  const int y0 = std::max(oy, ceil_int(c[1] - e[1]));
  const int y1 = std::min(oy + kLeafDim - 1, floor_int(c[1] + e[1]));
  const int z0 = std::max(oz, ceil_int(c[2] - e[2]));
  const int z1 = std::min(oz + kLeafDim - 1, floor_int(c[2] + e[2]));
  if (x0 > x1 || y0 > y1 || z0 > z1) return false;
  const float* m = kernels.metric[i].data(); // xx xy xz yy yz zz
  const float* v = vel ? kernels.velocity[i].data() : kZero3;
  const bool lo_half = z0 - oz < kLeafDim / 2, hi_half = z1 - oz >= kLeafDim / 2;
  // Rows of a column x: the y-span of the ellipsoid's shadow on the x-y plane, whose matrix is
  // the Schur complement S = M_xy - m_z m_z^T / m_zz.
  const float inv_zz = 1.0f / m[5];
  const float sxx = m[0] - m[2] * m[2] * inv_zz, sxy = m[1] - m[2] * m[4] * inv_zz,
              syy = m[3] - m[4] * m[4] * inv_zz;
  const bool shadow = syy > 0.0f && std::isfinite(syy) && std::isfinite(sxy);
  const float inv_yy = shadow ? 1.0f / syy : 0.0f;
  float dz[kLeafDim], pz[kLeafDim];
  for (int k = 0; k < kLeafDim; ++k) {
    dz[k] = static_cast<float>(oz + k) - c[2];
    pz[k] = m[5] * dz[k] * dz[k];
  }
  const F4 DZ[2] = {F4::load(dz), F4::load(dz + 4)}, PZ[2] = {F4::load(pz), F4::load(pz + 4)};
  const F4 AMP = F4::all(kernels.amplitude[i]), ONE = F4::all(1.0f), ZERO = F4::all(0.0f);
  const F4 V[3] = {F4::all(v[0]), F4::all(v[1]), F4::all(v[2])};
  for (int x = x0; x <= x1; ++x) {
    const float dx = static_cast<float>(x) - c[0];
    int ya = y0, yb = y1;
    if (shadow) {
      const float h = sxy * dx;
      const float disc = h * h - syy * (sxx * dx * dx - 1.0f);
      if (disc <= 0.0f) continue;
      const float half = std::sqrt(disc) * inv_yy, mid = c[1] - h * inv_yy;
      // kShadowSlack: float rounding must never drop a row the ellipsoid reaches (a row too
      // many only adds zeros).
      ya = std::max(y0, ceil_int(mid - half - kShadowSlack));
      yb = std::min(y1, floor_int(mid + half + kShadowSlack));
    }
    for (int y = ya; y <= yb; ++y) {
      const float dy = static_cast<float>(y) - c[1];
      const F4 A = F4::all(m[0] * dx * dx + 2.0f * m[1] * dx * dy + m[3] * dy * dy);
      const F4 B2 = F4::all(2.0f * (m[2] * dx + m[4] * dy));
      const int base = (x - ox) * kLeafDim * kLeafDim + (y - oy) * kLeafDim;
      for (int half = 0; half < 2; ++half) {
        if (!(half == 0 ? lo_half : hi_half)) continue;
        const int at = base + 4 * half;
        const F4 q2 = (A + B2 * DZ[half]) + PZ[half];
        const F4 sq = max(ZERO, ONE - q2);
        const F4 w = AMP * ((sq * sq) * sq);
        (F4::load(value + at) + w).store(value + at);
        if (vel)
          for (int k = 0; k < 3; ++k)
            (F4::load(vel[k] + at) + w * V[k]).store(vel[k] + at);
      }
    }
  }
  return true;
}

} // namespace

CellIndex::CellIndex(const Vec3f* points, std::size_t count, float cell) : cell_(cell) {
  const std::size_t n = count;
  if (n == 0) return;
  Buffer<std::array<int, 3>> cells(n);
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
  Buffer<std::pair<std::uint64_t, std::uint32_t>> sorted(n);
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

namespace {

/// Every leaf some kernel's box reaches (the union of each source cell's box of leaves), as
/// (z, y, x) leaf coordinates, sorted and unique.
std::vector<std::array<int, 3>> target_leaves(const KernelSet& kernels, const CellIndex& sources) {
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
  return targets;
}

} // namespace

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

  const std::vector<std::array<int, 3>> targets = target_leaves(kernels, sources);

  using Leaf = openvdb::FloatTree::LeafNodeType;
  using VLeaf = openvdb::Vec3STree::LeafNodeType;
  std::vector<Leaf*> leaves(targets.size(), nullptr);
  std::vector<VLeaf*> vleaves(targets.size(), nullptr);
  std::vector<std::size_t> active(targets.size(), 0);
  constexpr int kVoxels = kLeafDim * kLeafDim * kLeafDim;

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, targets.size(), 4), [&](const auto& r) {
    // Dense leaf buffers in OpenVDB's leaf order (offset = 64 x + 8 y + z: z contiguous).
    alignas(16) float value[kVoxels];
    alignas(16) float vel[3][kVoxels];
    for (std::size_t t = r.begin(); t != r.end(); ++t) {
      const int ox = targets[t][2] * kLeafDim, oy = targets[t][1] * kLeafDim,
                oz = targets[t][0] * kLeafDim;
      std::fill(std::begin(value), std::end(value), 0.0f);
      if (with_velocity)
        for (auto& component : vel)
          std::fill(component, component + kVoxels, 0.0f);
      bool touched = false;
      // Cells holding centres within max_extent of the leaf's voxels.
      const std::array<int, 3> from{floor_int((ox - max_extent) / cell),
                                    floor_int((oy - max_extent) / cell),
                                    floor_int((oz - max_extent) / cell)};
      const std::array<int, 3> to{floor_int((ox + kLeafDim - 1 + max_extent) / cell),
                                  floor_int((oy + kLeafDim - 1 + max_extent) / cell),
                                  floor_int((oz + kLeafDim - 1 + max_extent) / cell)};
      sources.for_each_in_cells(from, to, [&](std::uint32_t i) {
        touched = splat(kernels, i, {ox, oy, oz}, value, with_velocity ? vel : nullptr) || touched;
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
                              openvdb::Vec3s(vel[0][k], vel[1][k], vel[2][k]));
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
