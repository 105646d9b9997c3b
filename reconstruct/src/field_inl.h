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
  for_each_slot_in_cells(from, to, [&](std::uint32_t s) { fn(order_[s]); });
}

template <typename Fn>
void CellIndex::for_each_slot_in_cells(const std::array<int, 3>& from, const std::array<int, 3>& to,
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
          fn(s);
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

inline void CellIndex::row_bounds(int x0, int x1, int y, int z, std::uint32_t* out) const {
  const int count = x1 - x0 + 2;
  if (keys_.empty() || y < lo_[1] || y > hi_[1] || z < lo_[2] || z > hi_[2]) {
    std::fill(out, out + count, 0u);
    return;
  }
  // Cells left of lo (right of hi) start where lo starts (hi + 1 starts); hi + 1 - lo < 2^21,
  // so key(hi + 1, y, z) is the key just past the row.
  auto clamp_x = [&](int x) { return std::clamp(x, lo_[0], hi_[0] + 1); };
  auto it = std::lower_bound(keys_.begin(), keys_.end(), key(clamp_x(x0), y, z));
  for (int k = 0; k < count; ++k) {
    const std::uint64_t first = key(clamp_x(x0 + k), y, z);
    while (it != keys_.end() && *it < first)
      ++it;
    out[k] = start_[static_cast<std::size_t>(it - keys_.begin())];
  }
}

inline RowTable::RowTable(const CellIndex& grid, float max_radius)
    : grid_(grid), reach_(static_cast<int>(std::ceil(max_radius / grid.cell())) + 1) {
  const std::size_t side = 2 * static_cast<std::size_t>(reach_) + 1;
  bounds_.resize(side * side * (side + 1));
}

inline void RowTable::set_home(const std::array<int, 3>& home) {
  home_ = home;
  const int side = 2 * reach_ + 1;
  std::uint32_t* out = bounds_.data();
  for (int dz = -reach_; dz <= reach_; ++dz)
    for (int dy = -reach_; dy <= reach_; ++dy, out += side + 1)
      grid_.row_bounds(home[0] - reach_, home[0] + reach_, home[1] + dy, home[2] + dz, out);
}

template <typename Fn> void RowTable::for_each_run(const Vec3f& p, float radius, Fn&& fn) const {
  const CellIndex& g = grid_;
  if (g.keys().empty()) return;
  const float cell = g.cell();
  int c0[3], c1[3];
  for (int a = 0; a < 3; ++a) {
    c0[a] = std::max(g.lo()[a], static_cast<int>(std::floor((p[a] - radius) / cell)));
    c1[a] = std::min(g.hi()[a], static_cast<int>(std::floor((p[a] + radius) / cell)));
    if (c0[a] > c1[a]) return;
    if (c0[a] < home_[a] - reach_ || c1[a] > home_[a] + reach_) {
      g.for_each_run(p, radius, fn); // outside the table (radius too large or p elsewhere)
      return;
    }
  }
  const int side = 2 * reach_ + 1;
  const float r2 = radius * radius;
  // The rows, tests and order of CellIndex::for_each_run, each row clipped to its chord.
  for (int z = c0[2]; z <= c1[2]; ++z) {
    const float z_lo = z * cell, z_hi = z_lo + cell;
    const float dz = p[2] < z_lo ? z_lo - p[2] : (p[2] > z_hi ? p[2] - z_hi : 0.0f);
    for (int y = c0[1]; y <= c1[1]; ++y) {
      const float y_lo = y * cell, y_hi = y_lo + cell;
      const float dy = p[1] < y_lo ? y_lo - p[1] : (p[1] > y_hi ? p[1] - y_hi : 0.0f);
      if (dz * dz + dy * dy > r2) continue;
      const std::uint32_t* row =
          bounds_.data() +
          static_cast<std::size_t>((z - home_[2] + reach_) * side + (y - home_[1] + reach_)) *
              (side + 1);
      // Clipped to the cells the row's chord of the sphere reaches: a point of the row within
      // radius of p has |dx| <= sqrt(radius^2 - dy^2 - dz^2).
      const float chord = std::sqrt(r2 - (dz * dz + dy * dy));
      const int xa = std::max(c0[0], static_cast<int>(std::floor((p[0] - chord) / cell)));
      const int xb = std::min(c1[0], static_cast<int>(std::floor((p[0] + chord) / cell)));
      if (xa > xb) continue;
      const int x0 = home_[0] - reach_;
      const std::uint32_t begin = row[xa - x0], end = row[xb + 1 - x0];
      if (begin != end) fn(begin, end);
    }
  }
}

} // namespace tait::reconstruct::detail
