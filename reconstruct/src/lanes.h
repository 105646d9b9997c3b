// Four float lanes, written once for SSE2 and for plain C++: the vector type of the anisotropy's
// neighbour sums (neighbour_sums.h) and the colour field's rows (field.cpp). Both do the same
// operations in the same order and sum the lanes in one fixed order, so a result never depends
// on the thread count; across builds (SSE2 or not, -march=native or not) the compiler may fuse a
// multiply and an add differently, so bitwise equality is promised only within one binary.
// Not a public header.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace tait::reconstruct::detail {

/// Lanes per vector.
inline constexpr int kLanes = 4;

/// Four floats. Arithmetic is lane-wise; select() keeps a lane where the mask is set.
struct F4 {
#if defined(__SSE2__)
  __m128 v;
  static F4 all(float x) {
    return {_mm_set1_ps(x)};
  }
  static F4 load(const float* p) {
    return {_mm_loadu_ps(p)};
  }
  void store(float* p) const {
    _mm_storeu_ps(p, v);
  }
  friend F4 operator+(F4 a, F4 b) {
    return {_mm_add_ps(a.v, b.v)};
  }
  friend F4 operator-(F4 a, F4 b) {
    return {_mm_sub_ps(a.v, b.v)};
  }
  friend F4 operator*(F4 a, F4 b) {
    return {_mm_mul_ps(a.v, b.v)};
  }
  friend F4 operator/(F4 a, F4 b) {
    return {_mm_div_ps(a.v, b.v)};
  }
  friend F4 max(F4 a, F4 b) {
    return {_mm_max_ps(a.v, b.v)};
  }
  friend F4 sqrt(F4 a) {
    return {_mm_sqrt_ps(a.v)};
  }
  /// 1 where a < b, else 0.
  friend F4 less(F4 a, F4 b) {
    return {_mm_and_ps(_mm_cmplt_ps(a.v, b.v), _mm_set1_ps(1.0f))};
  }
  /// (lane0 + lane1) + (lane2 + lane3): the fixed order of every horizontal sum.
  float sum() const {
    float lane[kLanes];
    _mm_storeu_ps(lane, v);
    return (lane[0] + lane[1]) + (lane[2] + lane[3]);
  }
#else
  float v[kLanes];
  static F4 all(float x) {
    return {{x, x, x, x}};
  }
  static F4 load(const float* p) {
    return {{p[0], p[1], p[2], p[3]}};
  }
  void store(float* p) const {
    for (int l = 0; l < kLanes; ++l)
      p[l] = v[l];
  }
  template <typename Op> static F4 map(F4 a, F4 b, Op op) {
    return {{op(a.v[0], b.v[0]), op(a.v[1], b.v[1]), op(a.v[2], b.v[2]), op(a.v[3], b.v[3])}};
  }
  friend F4 operator+(F4 a, F4 b) {
    return map(a, b, [](float x, float y) { return x + y; });
  }
  friend F4 operator-(F4 a, F4 b) {
    return map(a, b, [](float x, float y) { return x - y; });
  }
  friend F4 operator*(F4 a, F4 b) {
    return map(a, b, [](float x, float y) { return x * y; });
  }
  friend F4 operator/(F4 a, F4 b) {
    return map(a, b, [](float x, float y) { return x / y; });
  }
  // SSE's maxps returns the second operand when either is NaN; so does this.
  friend F4 max(F4 a, F4 b) {
    return map(a, b, [](float x, float y) { return x > y ? x : y; });
  }
  friend F4 sqrt(F4 a) {
    return {{std::sqrt(a.v[0]), std::sqrt(a.v[1]), std::sqrt(a.v[2]), std::sqrt(a.v[3])}};
  }
  friend F4 less(F4 a, F4 b) {
    return map(a, b, [](float x, float y) { return x < y ? 1.0f : 0.0f; });
  }
  float sum() const {
    return (v[0] + v[1]) + (v[2] + v[3]);
  }
#endif
};

/// A contiguous range of slots in a CellIndex's sorted order (one row of cells).
struct Run {
  std::uint32_t begin, end;
};

/// Calls step(jb, in) for every block of kLanes slots of every run, in order: in is 1 for the
/// lanes inside the run and 0 for those past its end (the arrays are padded, so those loads
/// are safe). No per-row scalar tail: rows of ~10 slots made the tail dominate.
template <typename Step> inline void for_each_block(const std::vector<Run>& runs, Step&& step) {
  // in for a block with 1, 2 or 3 lanes inside the run.
  static const float kTail[3][kLanes] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 1, 1, 0}};
  for (const Run& run : runs) {
    std::uint32_t jb = run.begin;
    for (; jb + kLanes <= run.end; jb += kLanes)
      step(jb, F4::all(1.0f));
    if (jb < run.end) step(jb, F4::load(kTail[run.end - jb - 1]));
  }
}

} // namespace tait::reconstruct::detail
