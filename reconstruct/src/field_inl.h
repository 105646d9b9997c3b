// Template part of field.h.
#pragma once

#include <algorithm>
#include <cmath>

namespace tait::reconstruct::detail {

inline std::array<int, 3> CellIndex::cell_of(const Vec3f& p) const {
  return {static_cast<int>(std::floor(p[0] / cell_)), static_cast<int>(std::floor(p[1] / cell_)),
          static_cast<int>(std::floor(p[2] / cell_))};
}

inline std::uint64_t CellIndex::key(int x, int y, int z) const {
  return (static_cast<std::uint64_t>(z - lo_[2]) << 42) |
         (static_cast<std::uint64_t>(y - lo_[1]) << 21) | static_cast<std::uint64_t>(x - lo_[0]);
}

template <typename Fn>
void CellIndex::for_each_in_cells(const std::array<int, 3>& from, const std::array<int, 3>& to,
                                  Fn&& fn) const {
  if (keys_.empty()) return;
  int c0[3], c1[3];
  for (int a = 0; a < 3; ++a) {
    c0[a] = std::max(lo_[a], from[a]);
    c1[a] = std::min(hi_[a], to[a]);
    if (c0[a] > c1[a]) return;
  }
  for (int z = c0[2]; z <= c1[2]; ++z)
    for (int y = c0[1]; y <= c1[1]; ++y) {
      const std::uint64_t first = key(c0[0], y, z), last = key(c1[0], y, z);
      auto it = std::lower_bound(keys_.begin(), keys_.end(), first);
      for (; it != keys_.end() && *it <= last; ++it) {
        const std::size_t k = static_cast<std::size_t>(it - keys_.begin());
        for (std::uint32_t s = start_[k]; s < start_[k + 1]; ++s)
          fn(order_[s]);
      }
    }
}

// Both visit the slots of for_each_run's rows in the same order, so results do not change
// with the entry point used.
template <typename Fn>
void CellIndex::for_each_candidate(const Vec3f& p, float radius, Fn&& fn) const {
  for_each_slot(p, radius, [&](std::uint32_t s) { fn(order_[s]); });
}

template <typename Fn> void CellIndex::for_each_slot(const Vec3f& p, float radius, Fn&& fn) const {
  for_each_run(p, radius, [&](std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t s = begin; s < end; ++s)
      fn(s);
  });
}

template <typename Fn> void CellIndex::for_each_run(const Vec3f& p, float radius, Fn&& fn) const {
  if (keys_.empty()) return;
  int c0[3], c1[3];
  for (int a = 0; a < 3; ++a) {
    c0[a] = std::max(lo_[a], static_cast<int>(std::floor((p[a] - radius) / cell_)));
    c1[a] = std::min(hi_[a], static_cast<int>(std::floor((p[a] + radius) / cell_)));
    if (c0[a] > c1[a]) return;
  }
  const float r2 = radius * radius;
  for (int z = c0[2]; z <= c1[2]; ++z) {
    const float z_lo = z * cell_, z_hi = z_lo + cell_;
    const float dz = p[2] < z_lo ? z_lo - p[2] : (p[2] > z_hi ? p[2] - z_hi : 0.0f);
    for (int y = c0[1]; y <= c1[1]; ++y) {
      const float y_lo = y * cell_, y_hi = y_lo + cell_;
      const float dy = p[1] < y_lo ? y_lo - p[1] : (p[1] > y_hi ? p[1] - y_hi : 0.0f);
      if (dz * dz + dy * dy > r2) continue;
      const std::uint64_t first = key(c0[0], y, z), last = key(c1[0], y, z);
      auto a = std::lower_bound(keys_.begin(), keys_.end(), first);
      auto b = std::upper_bound(a, keys_.end(), last);
      if (a == b) continue;
      fn(start_[static_cast<std::size_t>(a - keys_.begin())],
         start_[static_cast<std::size_t>(b - keys_.begin())]);
    }
  }
}

} // namespace tait::reconstruct::detail
