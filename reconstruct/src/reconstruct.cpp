// reconstruct_surface: particles -> kernels -> sparse colour field -> c = 1/2 mesh -> clean-up ->
// vertex normals (grad c) and velocities.
#include "tait/reconstruct/reconstruct.h"
#include "tait/numbers.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <Eigen/Eigenvalues>
#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cgal_mesh.h"
#include "field.h"
#include "polygons.h"
#include "tait/atomic_file.h"
#include "tait/errors.h"
#include "tait/timing.h"

namespace tait::reconstruct {
namespace {

using detail::Vec3f;

/// The colour-field isovalue: the lecture's surface c(x) = 1/2.
constexpr double kIsoValue = 0.5;
/// Normalisation of the poly6 shape (1 - q^2)^3 over the unit ball: 315 / (64 pi)
/// (Mueller, Charypar & Gross 2003, eq. 20).
constexpr double kPoly6Sigma = 315.0 / (64.0 * kPi);
/// Voxel margin added around the particles when choosing the local anchor (one leaf).
constexpr long long kAnchorMargin = 8;
/// A covariance whose largest eigenvalue is below this fraction of the full-neighbourhood one
/// (coincident points) gets the isotropic k_n kernel instead of a singular one.
constexpr double kDegenerateCovariance = 1e-6;
/// Mean offset (spacings) above which a neighbourhood counts as one-sided (free surface) for
/// the smoothing bias correction: a full lattice neighbourhood has 0, a flat face about 1.
constexpr double kSurfacePull = 0.25;
/// Width of the layer a free-surface particle is smoothed within, spacings: the weight falls
/// as exp(-(normal distance / width)^2), so the next layer down (1 spacing) weighs e^-4.
constexpr double kLayerWidth = 0.5;
/// Lanes of the blocked neighbour sums (aniso): one SSE vector of floats. Must be 4 (the lane
/// sums are added pairwise as four).
constexpr int kLanes = 4;
/// Neighbour-grid cells per neighbourhood radius (aniso).
constexpr double kCellsPerRadius = 2.0;
/// Passes of the layer window (each re-centred on the layer found by the previous one).
constexpr int kLayerIterations = 1;
/// Central-difference step for grad c at a vertex, voxels.
constexpr double kGradientStep = 0.5;
/// Faces with an area below this (voxel^2) count as degenerate and send the mesh to CGAL.
constexpr double kDegenerateArea = 1e-10;

/// Default support radii, spacings: 2 for the isotropic kernel (the smallest that gives a
/// smooth field on a lattice); 4 for the anisotropic one, so that a surface kernel flattened to
/// about 0.3 of its radius still spans the one-spacing gap to the next layer (with 2 the
/// layers separate into sheets with voids between them; 4 also keeps the sphere test's volume
/// within 1.2%).
constexpr double kIsoSupport = 2.0;
constexpr double kAnisoSupport = 4.0;
/// An anisotropic-mode particle counts as deep inside (cheap isotropic kernel) when its
/// neighbourhood holds at least this fraction of a full lattice neighbourhood and its mean
/// offset is below kDeepPull spacings.
constexpr double kDeepFill = 0.97;
constexpr double kDeepPull = 0.1;
/// Neighbourhood fill (fraction of a full lattice one) from which a particle with a short pull
/// (< kSurfacePull) counts as below the free-surface layers.
constexpr double kBelowSurfaceFill = 0.85;
/// A deep-test cell counts as full with at least this fraction of a rest lattice's particles
/// (a compressed or jittered interior stays above it, a free surface falls below).
constexpr double kDeepCellFill = 0.75;
/// Distance to the nearest not-full cell beyond which a particle is deep, spacings: twice the
/// interior support radius, so a deep particle's kernel stays clear of the free-surface layers
/// (whose covariance it no longer needs).
constexpr double kDeepReach = 4.0;
/// Largest dense occupancy mask for the deep-cell test (cells); beyond it the test is skipped.
constexpr long long kMaxDenseCells = 1LL << 25;

/// Default voxel sizes, spacings (see ReconstructionSettings::voxel_size).
constexpr double kIsoVoxel = 1.0;
constexpr double kAnisoVoxel = 0.75;

double effective_support(const ReconstructionSettings& s) {
  if (s.support_radius > 0.0) return s.support_radius;
  return s.kernel == "aniso" ? kAnisoSupport : kIsoSupport;
}

double effective_voxel(const ReconstructionSettings& s) {
  if (s.voxel_size > 0.0) return s.voxel_size;
  return s.kernel == "aniso" ? kAnisoVoxel : kIsoVoxel;
}

/// Weight of the Yu & Turk neighbourhood, w = 1 - (d / r)^3 inside r (Yu & Turk 2010, eq. 5).
inline double yt_weight(double d2, double r) {
  const double q = std::sqrt(d2) / r;
  return q < 1.0 ? 1.0 - q * q * q : 0.0;
}

/// Weight sum and per-axis covariance of a full rest-lattice neighbourhood of radius r
/// (spacings): the reference that makes k_s independent of the scene's scale.
/// Lattice points (self included) within r spacings of a lattice point.
double lattice_count(double r) {
  const int n = static_cast<int>(std::ceil(r));
  double count = 0.0;
  for (int z = -n; z <= n; ++z)
    for (int y = -n; y <= n; ++y)
      for (int x = -n; x <= n; ++x)
        count += double(x) * x + double(y) * y + double(z) * z < r * r;
  return count;
}

std::pair<double, double> lattice_reference(double r) {
  const int n = static_cast<int>(std::ceil(r));
  double sum = 0.0, xx = 0.0;
  for (int z = -n; z <= n; ++z)
    for (int y = -n; y <= n; ++y)
      for (int x = -n; x <= n; ++x) {
        const double d2 = double(x) * x + double(y) * y + double(z) * z;
        const double w = yt_weight(d2, r);
        sum += w;
        xx += w * x * x;
      }
  return {sum, xx / sum};
}

struct Prepared {
  double spacing = 0.0;            // m
  double voxel = 0.0;              // m
  long long anchor[3] = {0, 0, 0}; // voxel index of the local origin (multiple of 8)
  std::vector<Vec3f> local;        // positions in local voxel units
};

Prepared prepare(const cache::ParticleFrame& frame, const ReconstructionSettings& s) {
  Prepared p;
  p.spacing = s.particle_spacing > 0.0 ? s.particle_spacing : frame.meta.particle_spacing;
  if (!(p.spacing > 0.0) || !std::isfinite(p.spacing))
    throw InputError("particle spacing unknown or not positive (frame metadata "
                     "particle_spacing; give --particle-spacing)");
  p.voxel = effective_voxel(s) * p.spacing;
  const std::size_t n = frame.size();
  double lo[3] = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::max()};
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const double x = frame.position[i][a];
      if (!std::isfinite(x))
        throw InputError("particle " + std::to_string(i) + " (id " +
                         std::to_string(frame.id.empty() ? int(i) : frame.id[i]) +
                         ") has a non-finite position");
      lo[a] = std::min(lo[a], x);
    }
  for (int a = 0; a < 3; ++a) {
    if (n == 0) break;
    const double idx = std::floor(lo[a] / p.voxel);
    if (std::abs(idx) > 1e15) throw InputError("particle positions too large for the voxel size");
    long long anchor = static_cast<long long>(idx) - kAnchorMargin;
    anchor -= ((anchor % 8) + 8) % 8; // leaf aligned: the lattice is fixed in world space
    p.anchor[a] = anchor;
  }
  p.local.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      for (int a = 0; a < 3; ++a)
        p.local[i][a] =
            static_cast<float>(frame.position[i][a] / p.voxel - static_cast<double>(p.anchor[a]));
  });
  return p;
}

/// Particle volumes m_j / rho_j in voxel units (V / voxel^3).
std::vector<float> particle_volumes(const cache::ParticleFrame& frame,
                                    const ReconstructionSettings& s, const Prepared& p,
                                    std::vector<std::string>& warnings) {
  const std::size_t n = frame.size();
  const double cell3 = p.spacing * p.spacing * p.spacing;
  const double voxel3 = p.voxel * p.voxel * p.voxel;
  const double m = frame.meta.particle_mass, rho0 = frame.meta.rest_density;
  const double rest = (m > 0.0 && rho0 > 0.0) ? m / rho0 : cell3;
  std::vector<float> v(n, static_cast<float>(rest / voxel3));
  if (s.volume == "rest") return v;

  bool have_density = frame.density.size() == n && n > 0;
  for (std::size_t i = 0; have_density && i < n; ++i)
    if (!(frame.density[i] > 0.0f) || !std::isfinite(frame.density[i])) have_density = false;
  if (have_density) {
    const double mass = m > 0.0 ? m : (rho0 > 0.0 ? rho0 * cell3 : 0.0);
    if (mass > 0.0) {
      for (std::size_t i = 0; i < n; ++i)
        v[i] = static_cast<float>(mass / frame.density[i] / voxel3);
      return v;
    }
  }
  // No usable density: summation of the colour kernel itself, V_j = 1 / sum_k W(x_j - x_k)
  // (m_j / rho_j with rho_j = m sum_k W; the mass cancels).
  warnings.push_back("volume=summation: frame has no usable density; summing the colour kernel");
  const float radius = static_cast<float>(effective_support(s) / effective_voxel(s)); // voxels
  const detail::CellIndex grid(p.local, radius);
  const double norm = kPoly6Sigma / (double(radius) * radius * radius);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Vec3f& x = p.local[i];
      double sum = 0.0;
      grid.for_each_candidate(x, radius, [&](std::uint32_t j) {
        const double dx = p.local[j][0] - x[0], dy = p.local[j][1] - x[1],
                     dz = p.local[j][2] - x[2];
        const double q2 = (dx * dx + dy * dy + dz * dz) / (double(radius) * radius);
        if (q2 < 1.0) sum += norm * (1.0 - q2) * (1.0 - q2) * (1.0 - q2);
      });
      v[i] = static_cast<float>(1.0 / sum); // sum >= W(0) > 0 (self)
    }
  });
  return v;
}

void set_isotropic(detail::KernelSet& k, std::size_t i, double radius_vox, double volume_vox) {
  const float inv = static_cast<float>(1.0 / (radius_vox * radius_vox));
  k.metric[i] = {inv, 0.0f, 0.0f, inv, 0.0f, inv};
  k.amplitude[i] =
      static_cast<float>(volume_vox * kPoly6Sigma / (radius_vox * radius_vox * radius_vox));
  const float e = static_cast<float>(radius_vox);
  k.extent[i] = {e, e, e};
}

/// Marks particles whose every neighbour cell within r spacings is at least kDeepCellFill full:
/// no free surface near, so their kernels cannot shape the surface. Cells are a whole number of
/// spacings wide (so a lattice never aliases into half-empty cells); the "all neighbours full"
/// test is an erosion of a dense occupancy mask by a box of the radius, separable along x, y,
/// z. Skipped (nothing marked) when the particles' box holds too many cells for a dense mask.
void mark_deep_cells(const std::vector<Vec3f>& x, double vs, double r,
                     std::vector<std::uint8_t>& deep) {
  const std::size_t n = x.size();
  if (n == 0) return;
  const double cell_spacings = std::max(2.0, std::floor(r / 2.0));
  const float cell = static_cast<float>(cell_spacings / vs); // voxels
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<int>::max();
    hi[a] = std::numeric_limits<int>::min();
  }
  std::vector<std::array<int, 3>> c(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      c[i][a] = static_cast<int>(std::floor(x[i][a] / cell));
      lo[a] = std::min(lo[a], c[i][a]);
      hi[a] = std::max(hi[a], c[i][a]);
    }
  const long long dims[3] = {hi[0] - lo[0] + 1LL, hi[1] - lo[1] + 1LL, hi[2] - lo[2] + 1LL};
  if (dims[0] * dims[1] * dims[2] > kMaxDenseCells) return;
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  auto at = [&](std::size_t i, std::size_t j, std::size_t k) { return (k * ny + j) * nx + i; };
  std::vector<std::uint32_t> count(nx * ny * nz, 0);
  for (std::size_t i = 0; i < n; ++i)
    ++count[at(c[i][0] - lo[0], c[i][1] - lo[1], c[i][2] - lo[2])];
  const double threshold = kDeepCellFill * cell_spacings * cell_spacings * cell_spacings;
  std::vector<std::uint8_t> full(count.size());
  for (std::size_t q = 0; q < count.size(); ++q)
    full[q] = count[q] >= threshold;
  // Erode by `reach` cells along each axis (outside the box counts as empty).
  const int reach = static_cast<int>(std::ceil(std::min(r, kDeepReach) / cell_spacings));
  std::vector<std::uint8_t> tmp(full.size());
  const std::size_t dim[3] = {nx, ny, nz};
  for (int axis = 0; axis < 3; ++axis) {
    // Each output cell depends only on `full`: slices in parallel, same result.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nz, 1), [&](const auto& slices) {
      for (std::size_t k = slices.begin(); k != slices.end(); ++k)
        for (std::size_t j = 0; j < ny; ++j)
          for (std::size_t i = 0; i < nx; ++i) {
            const std::size_t idx[3] = {i, j, k};
            std::uint8_t v = 1;
            for (int d = -reach; d <= reach && v; ++d) {
              const long long t = static_cast<long long>(idx[axis]) + d;
              if (t < 0 || t >= static_cast<long long>(dim[axis])) {
                v = 0;
                break;
              }
              std::size_t jdx[3] = {i, j, k};
              jdx[axis] = static_cast<std::size_t>(t);
              v = full[at(jdx[0], jdx[1], jdx[2])];
            }
            tmp[at(i, j, k)] = v;
          }
    });
    full.swap(tmp);
  }
  for (std::size_t i = 0; i < n; ++i)
    deep[i] = full[at(c[i][0] - lo[0], c[i][1] - lo[1], c[i][2] - lo[2])];
}

/// A contiguous range of slots in a CellIndex's sorted order (one row of cells).
struct Run {
  std::uint32_t begin, end;
};

/// Lane-blocked neighbour sums of pass 1 (Yu & Turk eqs. 5, 7, 8) over `runs`: each run is
/// swept kLanes slots at a time (slots past the run's end masked to weight 0), accumulating per
/// lane; the lanes are summed once at the end, in a fixed order. No per-row reduction or scalar
/// tail, which dominated with rows of ~10 slots. Positions relative to (x0, x1, x2); out = weight
/// sum, first moments (3), second moments (xx xy xz yy yz zz) and the count within r.
inline void covariance_sums(const std::vector<Run>& runs, const float* px, const float* py,
                            const float* pz, float x0, float x1, float x2, float inv_r, float r2,
                            float out[11]) {
#if defined(__SSE2__)
  __m128 w_sum = _mm_setzero_ps(), s0 = w_sum, s1 = w_sum, s2 = w_sum, s00 = w_sum, s01 = w_sum,
         s02 = w_sum, s11 = w_sum, s12 = w_sum, s22 = w_sum, cnt = w_sum;
  const __m128 X0 = _mm_set1_ps(x0), X1 = _mm_set1_ps(x1), X2 = _mm_set1_ps(x2);
  const __m128 IR = _mm_set1_ps(inv_r), R2 = _mm_set1_ps(r2), ONE = _mm_set1_ps(1.0f);
  const __m128 ZERO = _mm_setzero_ps();
  const __m128i LANE = _mm_set_epi32(3, 2, 1, 0);
  auto step = [&](std::uint32_t jb, __m128 in) {
    const __m128 d0 = _mm_sub_ps(_mm_loadu_ps(px + jb), X0);
    const __m128 d1 = _mm_sub_ps(_mm_loadu_ps(py + jb), X1);
    const __m128 d2 = _mm_sub_ps(_mm_loadu_ps(pz + jb), X2);
    const __m128 dd =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(d0, d0), _mm_mul_ps(d1, d1)), _mm_mul_ps(d2, d2));
    const __m128 q = _mm_mul_ps(_mm_sqrt_ps(dd), IR);
    // Yu & Turk eq. 5, 0 beyond r and past the run's end.
    const __m128 w =
        _mm_and_ps(_mm_max_ps(ZERO, _mm_sub_ps(ONE, _mm_mul_ps(_mm_mul_ps(q, q), q))), in);
    const __m128 w0 = _mm_mul_ps(w, d0), w1 = _mm_mul_ps(w, d1), w2 = _mm_mul_ps(w, d2);
    w_sum = _mm_add_ps(w_sum, w);
    s0 = _mm_add_ps(s0, w0);
    s1 = _mm_add_ps(s1, w1);
    s2 = _mm_add_ps(s2, w2);
    s00 = _mm_add_ps(s00, _mm_mul_ps(w0, d0));
    s01 = _mm_add_ps(s01, _mm_mul_ps(w0, d1));
    s02 = _mm_add_ps(s02, _mm_mul_ps(w0, d2));
    s11 = _mm_add_ps(s11, _mm_mul_ps(w1, d1));
    s12 = _mm_add_ps(s12, _mm_mul_ps(w1, d2));
    s22 = _mm_add_ps(s22, _mm_mul_ps(w2, d2));
    cnt = _mm_add_ps(cnt, _mm_and_ps(_mm_and_ps(_mm_cmplt_ps(dd, R2), in), ONE));
  };
  const __m128 all = _mm_castsi128_ps(_mm_set1_epi32(-1));
  for (const Run& run : runs) {
    std::uint32_t jb = run.begin;
    for (; jb + kLanes <= run.end; jb += kLanes)
      step(jb, all);
    if (jb < run.end)
      step(jb, _mm_castsi128_ps(
                   _mm_cmplt_epi32(_mm_add_epi32(_mm_set1_epi32(static_cast<int>(jb)), LANE),
                                   _mm_set1_epi32(static_cast<int>(run.end)))));
  }
  const __m128 acc[11] = {w_sum, s0, s1, s2, s00, s01, s02, s11, s12, s22, cnt};
  for (int k = 0; k < 11; ++k) {
    float lane[kLanes];
    _mm_storeu_ps(lane, acc[k]);
    out[k] = (lane[0] + lane[1]) + (lane[2] + lane[3]);
  }
#else
  float acc[11][kLanes] = {};
  for (const Run& run : runs)
    for (std::uint32_t jb = run.begin; jb < run.end; jb += kLanes)
      for (int l = 0; l < kLanes; ++l) {
        const std::uint32_t j = jb + static_cast<std::uint32_t>(l);
        const float in = j < run.end ? 1.0f : 0.0f;
        const float d0 = px[j] - x0, d1 = py[j] - x1, d2 = pz[j] - x2;
        const float dd = d0 * d0 + d1 * d1 + d2 * d2;
        const float q = std::sqrt(dd) * inv_r;
        const float w = std::max(0.0f, 1.0f - q * q * q) * in; // Yu & Turk eq. 5, 0 beyond r
        const float w0 = w * d0, w1 = w * d1, w2 = w * d2;
        acc[0][l] += w;
        acc[1][l] += w0;
        acc[2][l] += w1;
        acc[3][l] += w2;
        acc[4][l] += w0 * d0;
        acc[5][l] += w0 * d1;
        acc[6][l] += w0 * d2;
        acc[7][l] += w1 * d1;
        acc[8][l] += w1 * d2;
        acc[9][l] += w2 * d2;
        acc[10][l] += dd < r2 ? in : 0.0f;
      }
  for (int k = 0; k < 11; ++k)
    out[k] = (acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3]);
#endif
}

/// Lane-blocked sums of pass 2 (the in-layer smoothing) over `runs`, as covariance_sums: weight
/// sum and first moments (out[0..3]) with the eq. 5 weight of radius 1 / inv_r times the layer
/// weight (1 + h^2/16)^-16, h = d . (n0, n1, n2) - hs (a stand-in for exp(-h^2), equal to 1e-2
/// up to h = 1.5, that needs no libm call and vectorises).
inline void layer_sums(const std::vector<Run>& runs, const float* px, const float* py,
                       const float* pz, float x0, float x1, float x2, float inv_r, float n0,
                       float n1, float n2, float hs, float out[4]) {
#if defined(__SSE2__)
  __m128 w_sum = _mm_setzero_ps(), s0 = w_sum, s1 = w_sum, s2 = w_sum;
  const __m128 X0 = _mm_set1_ps(x0), X1 = _mm_set1_ps(x1), X2 = _mm_set1_ps(x2);
  const __m128 IR = _mm_set1_ps(inv_r), ONE = _mm_set1_ps(1.0f), ZERO = _mm_setzero_ps();
  const __m128 N0 = _mm_set1_ps(n0), N1 = _mm_set1_ps(n1), N2 = _mm_set1_ps(n2);
  const __m128 HS = _mm_set1_ps(hs), C16 = _mm_set1_ps(0.0625f);
  const __m128i LANE = _mm_set_epi32(3, 2, 1, 0);
  auto step = [&](std::uint32_t jb, __m128 in) {
    const __m128 d0 = _mm_sub_ps(_mm_loadu_ps(px + jb), X0);
    const __m128 d1 = _mm_sub_ps(_mm_loadu_ps(py + jb), X1);
    const __m128 d2 = _mm_sub_ps(_mm_loadu_ps(pz + jb), X2);
    const __m128 dd =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(d0, d0), _mm_mul_ps(d1, d1)), _mm_mul_ps(d2, d2));
    const __m128 q = _mm_mul_ps(_mm_sqrt_ps(dd), IR);
    __m128 w = _mm_and_ps(_mm_max_ps(ZERO, _mm_sub_ps(ONE, _mm_mul_ps(_mm_mul_ps(q, q), q))), in);
    const __m128 h = _mm_sub_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(d0, N0), _mm_mul_ps(d1, N1)), _mm_mul_ps(d2, N2)), HS);
    const __m128 g = _mm_div_ps(ONE, _mm_add_ps(ONE, _mm_mul_ps(_mm_mul_ps(C16, h), h)));
    const __m128 g2 = _mm_mul_ps(g, g), g4 = _mm_mul_ps(g2, g2), g8 = _mm_mul_ps(g4, g4);
    w = _mm_mul_ps(w, _mm_mul_ps(g8, g8));
    w_sum = _mm_add_ps(w_sum, w);
    s0 = _mm_add_ps(s0, _mm_mul_ps(w, d0));
    s1 = _mm_add_ps(s1, _mm_mul_ps(w, d1));
    s2 = _mm_add_ps(s2, _mm_mul_ps(w, d2));
  };
  const __m128 all = _mm_castsi128_ps(_mm_set1_epi32(-1));
  for (const Run& run : runs) {
    std::uint32_t jb = run.begin;
    for (; jb + kLanes <= run.end; jb += kLanes)
      step(jb, all);
    if (jb < run.end)
      step(jb, _mm_castsi128_ps(
                   _mm_cmplt_epi32(_mm_add_epi32(_mm_set1_epi32(static_cast<int>(jb)), LANE),
                                   _mm_set1_epi32(static_cast<int>(run.end)))));
  }
  const __m128 acc[4] = {w_sum, s0, s1, s2};
  for (int k = 0; k < 4; ++k) {
    float lane[kLanes];
    _mm_storeu_ps(lane, acc[k]);
    out[k] = (lane[0] + lane[1]) + (lane[2] + lane[3]);
  }
#else
  float acc[4][kLanes] = {};
  for (const Run& run : runs)
    for (std::uint32_t jb = run.begin; jb < run.end; jb += kLanes)
      for (int l = 0; l < kLanes; ++l) {
        const std::uint32_t j = jb + static_cast<std::uint32_t>(l);
        const float in = j < run.end ? 1.0f : 0.0f;
        const float d0 = px[j] - x0, d1 = py[j] - x1, d2 = pz[j] - x2;
        const float dd = d0 * d0 + d1 * d1 + d2 * d2;
        const float q = std::sqrt(dd) * inv_r;
        float w = std::max(0.0f, 1.0f - q * q * q) * in; // eq. 5 weight, 0 beyond the radius
        const float h = (d0 * n0 + d1 * n1) + d2 * n2 - hs;
        const float g = 1.0f / (1.0f + 0.0625f * h * h);
        const float g2 = g * g, g4 = g2 * g2, g8 = g4 * g4;
        w *= g8 * g8;
        acc[0][l] += w;
        acc[1][l] += w * d0;
        acc[2][l] += w * d1;
        acc[3][l] += w * d2;
      }
  for (int k = 0; k < 4; ++k)
    out[k] = (acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3]);
#endif
}

/// Yu & Turk 2010, section 4: smoothed centres (eq. 6), weighted covariance (eqs. 7-8), its
/// eigen-decomposition (the SVD of a symmetric positive semi-definite matrix, eq. 9), clamping
/// (eq. 10) and the kernel matrix G = (1/h) R Sigma~^-1 R^T (eq. 11); the kernel is
/// W(r, G) = sigma det(G) P(|G r|) (eq. 12). All data is kept in the cell-sorted order of the
/// neighbour grid (locality); every sum runs over neighbours in that fixed order.
std::size_t set_anisotropic(detail::KernelSet& k, const ReconstructionSettings& s,
                            const Prepared& p, const std::vector<float>& volume) {
  const std::size_t n = p.local.size();
  const double vs = effective_voxel(s);    // spacings per voxel
  const double r = s.neighbourhood_radius; // spacings
  const double r_vox = r / vs;
  const double h_vox = effective_support(s) / vs; // kernel support, voxels
  const double h_interior_vox = s.interior_support_radius / vs;
  const double full_count = lattice_count(r);
  // A plain variable, not a structured binding: lambdas below capture it, which C++17 allows
  // only for variables (clang rejects captured bindings).
  const double sigma_ref = lattice_reference(r).second;
  // k_s in Yu & Turk's units: covariance (spacing^2) / (1400 sigma_ref), see the settings.
  constexpr double kPaperKs = 1400.0;
  const double ks = s.k_s / (kPaperKs * sigma_ref); // 1 / spacing^2
  // Neighbour grid of half-radius cells: few cell look-ups per neighbourhood (finer cells with
  // rows clipped to the sphere scan less but spend more on look-ups: measured 3x slower), and
  // enough particles per cell for the deep-cell fill count.
  const detail::CellIndex grid(p.local, static_cast<float>(r_vox / kCellsPerRadius));
  const auto& order = grid.order();

  // Sorted copies (slot s holds particle order[s]); positions in voxel units, also as a
  // structure of arrays for the vectorised pair loops.
  std::vector<Vec3f> x(n);
  // Padded by kLanes zeros: the lane-blocked loops read up to kLanes - 1 slots past a row.
  std::vector<float> px(n + kLanes, 0.0f), py(n + kLanes, 0.0f), pz(n + kLanes, 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      x[i] = p.local[order[i]];
      px[i] = x[i][0];
      py[i] = x[i][1];
      pz[i] = x[i][2];
    }
  });
  const float rf = static_cast<float>(r_vox);
  const float r2 = rf * rf;
  const float inv_r = 1.0f / rf;
  // Free-surface particles are smoothed within their layer over the (wider) smoothing radius.
  const float rs_vox = static_cast<float>(
      (s.smoothing_radius > 0.0 ? s.smoothing_radius : s.neighbourhood_radius) / vs);
  auto weight = [inv_r](float d2) {
    const float q = std::sqrt(d2) * inv_r;
    return 1.0f - q * q * q; // Yu & Turk eq. 5 (caller ensures d2 < r^2)
  };

  std::vector<std::array<float, 6>> cov(n);    // spacings^2
  std::vector<std::array<float, 3>> offset(n); // x_i^w - x_i, spacings
  std::vector<std::uint32_t> count(n);         // neighbours within r, self excluded
  std::vector<std::uint8_t> deep(n, 0);
  // Pass 1's weight sum and first moment (voxels), reused by pass 2 for particles whose
  // smoothing weights are exactly pass 1's (no layer window, same radius).
  std::vector<float> w_sum1(n);
  std::vector<Vec3f> m1_sum1(n);

  // Deep cells first (cheap): a cell is deep when every cell within the neighbourhood radius
  // holds at least kDeepCellFill of a rest lattice's particles, so no free surface is near. Its
  // particles skip the neighbour passes and get the interior kernel.
  if (h_interior_vox > 0.0) mark_deep_cells(x, vs, r, deep);

  // Pass 1: weighted mean and covariance (eqs. 7-8) of the raw positions. Branch-free inner
  // loops over contiguous runs of the sorted structure-of-arrays (vectorised by the compiler;
  // the order of every sum is fixed, whatever the thread count).
  // Particles are visited cell by cell, so each cell's rows are looked up once (RowTable).
  const float table_radius = std::max(rf, rs_vox);
  const std::size_t cells = grid.keys().size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells, 8), [&](const auto& range) {
    detail::RowTable rows(grid, table_radius);
    std::vector<Run> runs;
    for (std::size_t cell = range.begin(); cell != range.end(); ++cell) {
      bool home = false;
      for (std::size_t i = grid.starts()[cell]; i != grid.starts()[cell + 1]; ++i) {
        if (deep[i]) continue;
        if (!home) rows.set_home(grid.cell_coords(cell));
        home = true;
        runs.clear();
        rows.for_each_run(x[i], rf, [&](std::uint32_t b, std::uint32_t e) {
          runs.push_back({b, e});
        });
        float sum[11];
        covariance_sums(runs, px.data(), py.data(), pz.data(), px[i], py[i], pz[i], inv_r, r2, sum);
        const float w_sum = sum[0], m1[3] = {sum[1], sum[2], sum[3]},
                    m2[6] = {sum[4], sum[5], sum[6], sum[7], sum[8], sum[9]}, cnt = sum[10];
        w_sum1[i] = w_sum;
        m1_sum1[i] = {m1[0], m1[1], m1[2]};
        const std::uint32_t c = static_cast<std::uint32_t>(cnt);
        const float inv = 1.0f / w_sum, vs2 = static_cast<float>(vs * vs);
        const float mean[3] = {m1[0] * inv, m1[1] * inv, m1[2] * inv}; // voxels
        cov[i] = {(m2[0] * inv - mean[0] * mean[0]) * vs2, (m2[1] * inv - mean[0] * mean[1]) * vs2,
                  (m2[2] * inv - mean[0] * mean[2]) * vs2, (m2[3] * inv - mean[1] * mean[1]) * vs2,
                  (m2[4] * inv - mean[1] * mean[2]) * vs2, (m2[5] * inv - mean[2] * mean[2]) * vs2};
        offset[i] = {static_cast<float>(mean[0] * vs), static_cast<float>(mean[1] * vs),
                     static_cast<float>(mean[2] * vs)};
        count[i] = c > 0 ? c - 1 : 0;
        const float pull = std::sqrt(offset[i][0] * offset[i][0] + offset[i][1] * offset[i][1] +
                                     offset[i][2] * offset[i][2]);
        deep[i] = h_interior_vox > 0.0 && c >= kDeepFill * full_count && pull < kDeepPull;
        // Below the free-surface layers (short pull, nearly full neighbourhood) an isotropic
        // kernel is what Yu & Turk's construction gives anyway; the interior radius keeps it
        // from reaching the surface zone it would only blur.
        if (h_interior_vox > 0.0 && c >= kBelowSurfaceFill * full_count && pull < kSurfacePull)
          deep[i] = 1;
        if (deep[i]) offset[i] = {0.0f, 0.0f, 0.0f};
      }
    }
  });

  // Pass 2: (1) Laplacian smoothing of the kernel centres (eq. 6), x_bar = x + lambda (x^w - x).
  // With the bias correction, near a free surface (one-sided neighbourhood: a long mean offset)
  // the weights also fall off with the distance along that offset, so the particle is averaged
  // within its own layer and not pulled inwards. Deep particles keep their centre (their
  // kernel never shapes the surface).
  std::vector<Vec3f> centre = x;
  if (s.lambda > 0.0) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells, 8), [&](const auto& range) {
      detail::RowTable rows(grid, table_radius);
      std::vector<Run> runs;
      for (std::size_t cell = range.begin(); cell != range.end(); ++cell) {
        bool home = false;
        for (std::size_t i = grid.starts()[cell]; i != grid.starts()[cell + 1]; ++i) {
          if (deep[i]) continue;
          const Vec3f xi = x[i];
          const auto& m = offset[i];
          const float len = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
          const bool layer = s.bias_correction && len > kSurfacePull;
          const float scale = static_cast<float>(vs / kLayerWidth);
          const float nrm[3] = {layer ? m[0] / len : 0.0f, layer ? m[1] / len : 0.0f,
                                layer ? m[2] / len : 0.0f};
          // The layer window is re-centred on the layer found so far (a particle that sits above
          // its layer must not pick the neighbours at its own height): kLayerIterations passes.
          float w_sum = 0.0f, m1[3] = {0, 0, 0};
          float h0 = 0.0f; // normal offset of the window centre, voxels
          const float rs = layer ? rs_vox : rf, inv_rs = 1.0f / rs;
          const float x0 = px[i], x1 = py[i], x2 = pz[i];
          const float n0 = nrm[0] * scale, n1 = nrm[1] * scale, n2 = nrm[2] * scale;
          // Without the layer window the weights are pass 1's (radius r, layer factor 1): its
          // sums are reused.
          const int iterations = layer ? kLayerIterations : 0;
          if (!layer) {
            w_sum = w_sum1[i];
            m1[0] = m1_sum1[i][0];
            m1[1] = m1_sum1[i][1];
            m1[2] = m1_sum1[i][2];
          }
          for (int it = 0; it < iterations; ++it) {
            w_sum = 0.0f;
            m1[0] = m1[1] = m1[2] = 0.0f;
            const float hs = h0 * scale;
            if (!home) rows.set_home(grid.cell_coords(cell));
            home = true;
            runs.clear();
            rows.for_each_run(xi, rs, [&](std::uint32_t b, std::uint32_t e) {
              runs.push_back({b, e});
            });
            float sums[4];
            layer_sums(runs, px.data(), py.data(), pz.data(), x0, x1, x2, inv_rs, n0, n1, n2, hs,
                       sums);
            w_sum = sums[0];
            m1[0] = sums[1];
            m1[1] = sums[2];
            m1[2] = sums[3];
            h0 = (m1[0] * nrm[0] + m1[1] * nrm[1] + m1[2] * nrm[2]) / w_sum;
          }
          const float lambda = static_cast<float>(s.lambda) / w_sum;
          centre[i] = {xi[0] + lambda * m1[0], xi[1] + lambda * m1[1], xi[2] + lambda * m1[2]};
        }
      }
    });
  }

  // Pass 3 (optional): covariance of the neighbours' smoothed centres, same weights.
  if (s.smoothed_covariance && s.lambda > 0.0) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        if (deep[i]) continue;
        const Vec3f xi = x[i], ci = centre[i];
        float w_sum = 0.0f, m1[3] = {0, 0, 0}, m2[6] = {0, 0, 0, 0, 0, 0};
        grid.for_each_slot(xi, rf, [&](std::uint32_t j) {
          const float e0 = x[j][0] - xi[0], e1 = x[j][1] - xi[1], e2 = x[j][2] - xi[2];
          const float dd = e0 * e0 + e1 * e1 + e2 * e2;
          if (dd >= r2) return;
          const float w = weight(dd);
          const float d0 = centre[j][0] - ci[0], d1 = centre[j][1] - ci[1],
                      d2 = centre[j][2] - ci[2];
          w_sum += w;
          m1[0] += w * d0;
          m1[1] += w * d1;
          m1[2] += w * d2;
          m2[0] += w * d0 * d0;
          m2[1] += w * d0 * d1;
          m2[2] += w * d0 * d2;
          m2[3] += w * d1 * d1;
          m2[4] += w * d1 * d2;
          m2[5] += w * d2 * d2;
        });
        const float inv = 1.0f / w_sum, vs2 = static_cast<float>(vs * vs);
        const float mean[3] = {m1[0] * inv, m1[1] * inv, m1[2] * inv};
        cov[i] = {(m2[0] * inv - mean[0] * mean[0]) * vs2, (m2[1] * inv - mean[0] * mean[1]) * vs2,
                  (m2[2] * inv - mean[0] * mean[2]) * vs2, (m2[3] * inv - mean[1] * mean[1]) * vs2,
                  (m2[4] * inv - mean[1] * mean[2]) * vs2, (m2[5] * inv - mean[2] * mean[2]) * vs2};
      }
    });
  }

  // (3)-(5): decomposition, clamping, G; results scattered back to particle order.
  std::vector<std::uint8_t> aniso(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
    for (std::size_t slot = range.begin(); slot != range.end(); ++slot) {
      const std::uint32_t i = order[slot];
      k.centre[i] = centre[slot];
      if (deep[slot]) {
        // Deep inside: the cheap isotropic kernel (Yu & Turk's interior kernels are isotropic).
        set_isotropic(k, i, h_interior_vox, volume[i]);
        continue;
      }
      const auto& c = cov[slot];
      Eigen::Matrix3d C;
      C << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
      bool use_aniso = static_cast<int>(count[slot]) >= s.n_eps;
      Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
      Eigen::Vector3d sigma(s.k_n, s.k_n, s.k_n); // Sigma~, dimensionless (1 = isotropic h)
      if (use_aniso) {
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
        const Eigen::Vector3d ev = eig.eigenvalues(); // ascending
        const double s1 = ev[2];
        if (eig.info() == Eigen::Success && std::isfinite(s1) &&
            s1 > kDegenerateCovariance * sigma_ref) {
          R = eig.eigenvectors();
          for (int a = 0; a < 3; ++a)
            sigma[a] = ks * std::max(ev[a], s1 / s.k_r);
        } else {
          use_aniso = false; // coincident points: the isotropic k_n kernel
        }
      }
      aniso[slot] = use_aniso;
      // M = G^T G = (1/h^2) R Sigma~^-2 R^T, det G = 1 / (h^3 prod Sigma~), voxel units.
      Eigen::Vector3d inv2;
      for (int a = 0; a < 3; ++a)
        inv2[a] = 1.0 / (sigma[a] * sigma[a] * h_vox * h_vox);
      const Eigen::Matrix3d M = R * inv2.asDiagonal() * R.transpose();
      k.metric[i] = {float(M(0, 0)), float(M(0, 1)), float(M(0, 2)),
                     float(M(1, 1)), float(M(1, 2)), float(M(2, 2))};
      const double det_g = 1.0 / (h_vox * h_vox * h_vox * sigma[0] * sigma[1] * sigma[2]);
      k.amplitude[i] = static_cast<float>(volume[i] * kPoly6Sigma * det_g);
      for (int a = 0; a < 3; ++a) {
        double e2 = 0.0;
        for (int b = 0; b < 3; ++b)
          e2 += R(a, b) * R(a, b) * sigma[b] * sigma[b];
        // A hair of slack so float rounding never clips a voxel the ellipsoid reaches.
        k.extent[i][a] = static_cast<float>(h_vox * std::sqrt(e2) * (1.0 + 1e-5));
      }
    }
  });
  std::size_t total = 0;
  for (std::size_t i = 0; i < n; ++i)
    total += aniso[i] || deep[i];
  return total;
}

/// Two triangles per quad, split along the shorter diagonal (better-shaped triangles).

/// True when some face has a repeated index or (near) zero area (local voxel units).
bool has_degenerate_faces(const TriangleMesh& mesh) {
  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
    const auto& a = mesh.positions[t[0]];
    const auto& b = mesh.positions[t[1]];
    const auto& c = mesh.positions[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    if (0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) < kDegenerateArea) return true;
  }
  return false;
}

} // namespace

double effective_support_radius(const ReconstructionSettings& s) {
  return effective_support(s);
}
double effective_voxel_size(const ReconstructionSettings& s) {
  return effective_voxel(s);
}

void validate_settings(const ReconstructionSettings& s) {
  auto fail = [](const std::string& what) { throw InputError("reconstruction settings: " + what); };
  if (s.kernel != "iso" && s.kernel != "aniso")
    fail("kernel must be \"iso\" or \"aniso\", not \"" + s.kernel + "\"");
  if (s.volume != "rest" && s.volume != "summation")
    fail("volume must be \"rest\" or \"summation\", not \"" + s.volume + "\"");
  if (!(s.particle_spacing >= 0.0) || !std::isfinite(s.particle_spacing))
    fail("particle_spacing must be >= 0");
  if (!(s.support_radius >= 0.0) || !std::isfinite(s.support_radius))
    fail("support_radius must be >= 0");
  if (!(s.interior_support_radius >= 0.0)) fail("interior_support_radius must be >= 0");
  if (!(s.voxel_size >= 0.0) || !std::isfinite(s.voxel_size)) fail("voxel_size must be >= 0");
  if (effective_support(s) / effective_voxel(s) > 64.0)
    fail("support_radius / voxel_size must be <= 64");
  if (!(s.neighbourhood_radius > 0.0)) fail("neighbourhood_radius must be > 0");
  if (!(s.lambda >= 0.0 && s.lambda <= 1.0)) fail("lambda must be in [0, 1]");
  if (!(s.k_r >= 1.0)) fail("k_r must be >= 1");
  if (!(s.k_s > 0.0)) fail("k_s must be > 0");
  if (!(s.k_n > 0.0)) fail("k_n must be > 0");
  if (s.n_eps < 0) fail("n_eps must be >= 0");
  if (s.smoothing_iterations < 0) fail("smoothing_iterations must be >= 0");
  if (!(s.decimation_error >= 0.0) || !std::isfinite(s.decimation_error))
    fail("decimation_error must be >= 0");
  if (!(s.decimation_ratio > 0.0 && s.decimation_ratio <= 1.0))
    fail("decimation_ratio must be in (0, 1]");
}

SurfaceResult reconstruct_surface(const cache::ParticleFrame& frame,
                                  const ReconstructionSettings& s) {
  const auto start = Clock::now();
  validate_settings(s);
  openvdb::initialize();
  frame.check_consistent("frame");
  SurfaceResult result;
  result.particles = frame.size();

  auto phase = Clock::now();
  const Prepared p = prepare(frame, s);
  result.voxel_size = p.voxel;
  const std::size_t n = frame.size();
  if (n == 0) {
    result.warnings.push_back("empty mesh: the frame has no particles");
    result.metrics = compute_metrics(result.mesh);
    result.seconds.total = seconds_since(start);
    return result;
  }
  const std::vector<float> volume = particle_volumes(frame, s, p, result.warnings);
  result.seconds.neighbours = seconds_since(phase);

  // Kernels.
  phase = Clock::now();
  detail::KernelSet kernels;
  kernels.centre = p.local;
  kernels.metric.resize(n);
  kernels.amplitude.resize(n);
  kernels.extent.resize(n);
  const bool with_velocity = s.velocity && frame.velocity.size() == n;
  if (with_velocity) {
    kernels.velocity.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      kernels.velocity[i] = frame.velocity[i];
      for (float x : kernels.velocity[i])
        if (!std::isfinite(x))
          throw InputError("particle " + std::to_string(i) + " has a non-finite velocity");
    }
  }
  if (s.kernel == "iso") {
    const double radius_vox = effective_support(s) / effective_voxel(s);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i)
        set_isotropic(kernels, i, radius_vox, volume[i]);
    });
  } else {
    result.anisotropic_particles = set_anisotropic(kernels, s, p, volume);
  }
  result.seconds.anisotropy = seconds_since(phase);

  // Colour field.
  phase = Clock::now();
  detail::Field field = detail::rasterise(kernels);
  result.active_voxels = field.active_voxels;
  result.seconds.field = seconds_since(phase);

  // Isosurface.
  phase = Clock::now();
  TriangleMesh& mesh = result.mesh;
  {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> tris;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*field.colour, points, tris, quads, kIsoValue, 0.0);
    mesh.positions.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      mesh.positions[i] = {points[i][0], points[i][1], points[i][2]};
    detail::append_outward_triangles(points, quads, tris, mesh);
  }
  result.seconds.mesh = seconds_since(phase);

  // Clean-up (positions still in local voxel units).
  phase = Clock::now();
  // Metrics of the final mesh when the clean-up check already computed them (local voxel
  // units; scaled to metres at the end instead of a second pass over the mesh).
  bool have_metrics = false;
  MeshMetrics metrics;
  if (s.cleanup && !mesh.triangles.empty()) {
    const MeshMetrics before = compute_metrics(mesh);
    metrics = before;
    have_metrics = true;
    if (!before.manifold || !before.closed || has_degenerate_faces(mesh)) {
      have_metrics = false;
      TriangleMesh original = mesh;
      const cgal::RepairStats stats = cgal::repair(mesh);
      const MeshMetrics after = compute_metrics(mesh);
      std::ostringstream note;
      if ((before.closed && !after.closed) || (before.manifold && !after.manifold)) {
        // Never trade a closed manifold surface for one without degenerate faces.
        mesh = std::move(original);
        note << "clean-up: CGAL repair would have opened the surface; kept it with its "
                "degenerate faces";
      } else {
        note << "clean-up: CGAL repair " << stats.faces_before << " -> " << stats.faces_after
             << " faces, " << stats.non_manifold_vertices_split << " non-manifold vertices split";
      }
      result.warnings.push_back(note.str());
    }
  }
  if (s.smoothing_iterations > 0) {
    cgal::smooth(mesh, s.smoothing_iterations);
    have_metrics = false;
  }
  if (s.decimation_ratio < 1.0 || s.decimation_error > 0.0) {
    cgal::decimate(mesh, s.decimation_ratio, s.decimation_error / effective_voxel(s));
    have_metrics = false;
  }
  result.seconds.cleanup = seconds_since(phase);

  // Vertex normals from grad c and velocities, sampled trilinearly in the local grid.
  phase = Clock::now();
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
        if (c > 1e-6) mesh.velocities[v] = {float(u[0] / c), float(u[1] / c), float(u[2] / c)};
      }
    }
  });
  // Fallback normal for vertices where grad c vanished: area-weighted face normals.
  for (std::size_t v = 0; v < nv; ++v) {
    const auto& nn = mesh.normals[v];
    if (nn[0] == 0.0f && nn[1] == 0.0f && nn[2] == 0.0f) {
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
      break;
    }
  }
  // Local voxel units -> world metres.
  for (auto& x : mesh.positions)
    for (int a = 0; a < 3; ++a)
      x[a] = (x[a] + static_cast<double>(p.anchor[a])) * p.voxel;
  result.seconds.attributes = seconds_since(phase);

  if (!s.field_path.empty()) {
    openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(p.voxel);
    xform->postTranslate(
        openvdb::Vec3d(double(p.anchor[0]), double(p.anchor[1]), double(p.anchor[2])) * p.voxel);
    field.colour->setTransform(xform);
    field.colour->setGridClass(openvdb::GRID_FOG_VOLUME);
    write_atomically(s.field_path, [&](const std::string& temporary) {
      openvdb::io::File file(temporary);
      file.write({field.colour});
      file.close();
    });
  }

  if (have_metrics) {
    // Area and volume are translation invariant (compute_metrics takes its origin at a vertex).
    metrics.area *= p.voxel * p.voxel;
    metrics.volume *= p.voxel * p.voxel * p.voxel;
    result.metrics = metrics;
  } else {
    result.metrics = compute_metrics(mesh);
  }
  if (mesh.triangles.empty())
    result.warnings.push_back("empty mesh: the colour field never reaches 1/2 (too few or too "
                              "sparse particles)");
  result.seconds.total = seconds_since(start);
  return result;
}

} // namespace tait::reconstruct
