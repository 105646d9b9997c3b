// The anisotropy's neighbour sums (Yu & Turk 2010, eqs. 5, 7, 8, and tait's in-layer smoothing),
// lane-blocked over the contiguous runs of a cell-sorted structure of arrays: each run is swept
// kLanes slots at a time (lanes past its end weigh 0), sums are kept per lane and added once at
// the end in a fixed order, so the result does not depend on the thread count. Not a public
// header.
#pragma once

#include <vector>

#include "lanes.h"

namespace tait::reconstruct::detail {

/// Positions of the sorted particles, one array per axis, padded by kLanes slots.
struct SortedPositions {
  const float* x;
  const float* y;
  const float* z;
};

/// Pass 1 of the anisotropy around (x0, x1, x2) over `runs`: out = the eq. 5 weight sum
/// w = max(0, 1 - (d / r)^3), the first moments (3), the second moments (xx xy xz yy yz zz) of
/// the offsets d, and the count of slots within r (self included).
inline void covariance_sums(const std::vector<Run>& runs, SortedPositions p, float x0, float x1,
                            float x2, float inv_r, float r2, float out[11]) {
  F4 acc[11];
  for (F4& a : acc)
    a = F4::all(0.0f);
  const F4 X0 = F4::all(x0), X1 = F4::all(x1), X2 = F4::all(x2);
  const F4 IR = F4::all(inv_r), R2 = F4::all(r2), ONE = F4::all(1.0f), ZERO = F4::all(0.0f);
  for_each_block(runs, [&](std::uint32_t jb, F4 in) {
    const F4 d0 = F4::load(p.x + jb) - X0, d1 = F4::load(p.y + jb) - X1,
             d2 = F4::load(p.z + jb) - X2;
    const F4 dd = (d0 * d0 + d1 * d1) + d2 * d2;
    const F4 q = sqrt(dd) * IR;
    const F4 w = max(ZERO, ONE - (q * q) * q) * in; // Yu & Turk eq. 5, 0 beyond r
    const F4 w0 = w * d0, w1 = w * d1, w2 = w * d2;
    acc[0] = acc[0] + w;
    acc[1] = acc[1] + w0;
    acc[2] = acc[2] + w1;
    acc[3] = acc[3] + w2;
    acc[4] = acc[4] + w0 * d0;
    acc[5] = acc[5] + w0 * d1;
    acc[6] = acc[6] + w0 * d2;
    acc[7] = acc[7] + w1 * d1;
    acc[8] = acc[8] + w1 * d2;
    acc[9] = acc[9] + w2 * d2;
    acc[10] = acc[10] + less(dd, R2) * in;
  });
  for (int k = 0; k < 11; ++k)
    out[k] = acc[k].sum();
}

/// Pass 2 (the in-layer smoothing) over `runs`: out = weight sum and first moments, with the
/// eq. 5 weight of radius 1 / inv_r times the layer weight (1 + h^2/16)^-16,
/// h = d . (n0, n1, n2) - hs: a stand-in for exp(-h^2), within 1e-2 of it up to h = 1.5, that
/// needs no libm call and vectorises.
inline void layer_sums(const std::vector<Run>& runs, SortedPositions p, float x0, float x1,
                       float x2, float inv_r, float n0, float n1, float n2, float hs,
                       float out[4]) {
  F4 acc[4];
  for (F4& a : acc)
    a = F4::all(0.0f);
  const F4 X0 = F4::all(x0), X1 = F4::all(x1), X2 = F4::all(x2);
  const F4 IR = F4::all(inv_r), ONE = F4::all(1.0f), ZERO = F4::all(0.0f);
  const F4 N0 = F4::all(n0), N1 = F4::all(n1), N2 = F4::all(n2);
  const F4 HS = F4::all(hs), C16 = F4::all(0.0625f);
  for_each_block(runs, [&](std::uint32_t jb, F4 in) {
    const F4 d0 = F4::load(p.x + jb) - X0, d1 = F4::load(p.y + jb) - X1,
             d2 = F4::load(p.z + jb) - X2;
    const F4 dd = (d0 * d0 + d1 * d1) + d2 * d2;
    const F4 q = sqrt(dd) * IR;
    const F4 h = ((d0 * N0 + d1 * N1) + d2 * N2) - HS;
    const F4 g = ONE / (ONE + (C16 * h) * h);
    const F4 g2 = g * g, g4 = g2 * g2, g8 = g4 * g4;
    const F4 w = (max(ZERO, ONE - (q * q) * q) * in) * (g8 * g8);
    acc[0] = acc[0] + w;
    acc[1] = acc[1] + w * d0;
    acc[2] = acc[2] + w * d1;
    acc[3] = acc[3] + w * d2;
  });
  for (int k = 0; k < 4; ++k)
    out[k] = acc[k].sum();
}

} // namespace tait::reconstruct::detail
