// Yu & Turk 2010, section 4 (anisotropy.h): smoothed centres (eq. 6), weighted covariance
// (eqs. 7-8), its eigen-decomposition (the SVD of a symmetric positive semi-definite matrix,
// eq. 9), clamping (eq. 10) and the kernel matrix G = (1/h) R Sigma~^-1 R^T (eq. 11); the kernel
// is W(r, G) = sigma det(G) P(|G r|) (eq. 12). All data is kept in the cell-sorted order of the
// neighbour grid (locality); every sum runs over neighbours in that fixed order.
#include "anisotropy.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "deep_cells.h"
#include "neighbour_sums.h"

namespace tait::reconstruct::detail {
namespace {

/// A covariance whose largest eigenvalue is below this fraction of the full-neighbourhood one
/// (coincident points) gets the isotropic k_n kernel instead of a singular one.
constexpr double kDegenerateCovariance = 1e-6;
/// Mean offset (spacings) above which a neighbourhood counts as one-sided (free surface) for
/// the smoothing bias correction: a full lattice neighbourhood has 0, a flat face about 1.
constexpr double kSurfacePull = 0.25;
/// Width of the layer a free-surface particle is smoothed within, spacings: the weight falls
/// as exp(-(normal distance / width)^2), so the next layer down (1 spacing) weighs e^-4.
constexpr double kLayerWidth = 0.5;
/// Neighbour-grid cells per neighbourhood radius. Half-radius cells: few cell look-ups per
/// neighbourhood (finer cells with rows clipped to the sphere scan less but spend more on
/// look-ups: measured 3x slower), and enough particles per cell for the deep-cell fill count.
constexpr double kCellsPerRadius = 2.0;
/// An anisotropic-mode particle counts as deep inside (cheap isotropic kernel) when its
/// neighbourhood holds at least this fraction of a full lattice neighbourhood and its mean
/// offset is below kDeepPull spacings.
constexpr double kDeepFill = 0.97;
constexpr double kDeepPull = 0.1;
/// Neighbourhood fill (fraction of a full lattice one) from which a particle with a short pull
/// (< kSurfacePull) counts as below the free-surface layers.
constexpr double kBelowSurfaceFill = 0.85;
/// Largest neighbourhood fill (fraction of a full lattice neighbourhood within r_i) of a thin
/// candidate: a sheet two particles thick fills about 0.3 of it (2 layers of a disc of radius
/// r_i against the ball), one particle thick about 0.15, a line 0.02; a body three or more
/// layers thick has a c >= 1/2 band of over 2 spacings, which never needs refining at the
/// default voxel. Keeps the band measurement to the few particles that can need it.
constexpr double kThinFill = 0.35;
/// k_s in Yu & Turk's units: their covariance scale for a full neighbourhood (see k_s).
constexpr double kPaperKs = 1400.0;

/// Weight of the Yu & Turk neighbourhood, w = 1 - (d / r)^3 inside r (Yu & Turk 2010, eq. 5).
double yt_weight(double d2, double r) {
  const double q = std::sqrt(d2) / r;
  return q < 1.0 ? 1.0 - q * q * q : 0.0;
}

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

/// Per-axis weighted covariance (spacings^2) of a full rest-lattice neighbourhood of radius r
/// (spacings): the reference that makes k_s independent of the scene's scale.
double lattice_reference(double r) {
  const int n = static_cast<int>(std::ceil(r));
  double sum = 0.0, xx = 0.0;
  for (int z = -n; z <= n; ++z)
    for (int y = -n; y <= n; ++y)
      for (int x = -n; x <= n; ++x) {
        const double w = yt_weight(double(x) * x + double(y) * y + double(z) * z, r);
        sum += w;
        xx += w * x * x;
      }
  return xx / sum;
}

/// The sorted particles and the radii every pass shares.
struct Neighbourhoods {
  Neighbourhoods(const ReconstructionSettings& s, const Prepared& p)
      : n(p.local.size()), vs(p.voxel / p.spacing), r(s.neighbourhood_radius),
        rf(static_cast<float>(r / vs)),
        rs(static_cast<float>((s.smoothing_radius > 0.0 ? s.smoothing_radius : r) / vs)),
        grid(p.local, static_cast<float>(r / vs / kCellsPerRadius)), x(n), px(n + kLanes, 0.0f),
        py(n + kLanes, 0.0f), pz(n + kLanes, 0.0f) {
    const auto& order = grid.order();
    // Padded by kLanes zeros: the lane-blocked loops read up to kLanes - 1 slots past a row.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        x[i] = p.local[order[i]];
        px[i] = x[i][0];
        py[i] = x[i][1];
        pz[i] = x[i][2];
      }
    });
  }
  SortedPositions positions() const { return {px.data(), py.data(), pz.data()}; }
  std::size_t cells() const { return grid.keys().size(); }
  /// Calls fn(slot, rows) for every slot of every cell, a cell's rows looked up once.
  template <typename Fn> void for_each_slot(const std::vector<std::uint8_t>& skip, Fn&& fn) const {
    const float table_radius = std::max(rf, rs);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells(), 8), [&](const auto& range) {
      RowTable rows(grid, table_radius);
      std::vector<Run> runs;
      for (std::size_t cell = range.begin(); cell != range.end(); ++cell) {
        bool home = false;
        for (std::size_t i = grid.starts()[cell]; i != grid.starts()[cell + 1]; ++i) {
          if (skip[i]) continue;
          if (!home) rows.set_home(grid.cell_coords(cell));
          home = true;
          fn(i, rows, runs);
        }
      }
    });
  }

  std::size_t n;
  double vs; ///< spacings per voxel
  double r;  ///< neighbourhood radius, spacings
  float rf;  ///< neighbourhood radius, voxels
  float rs;  ///< smoothing radius, voxels
  CellIndex grid;
  std::vector<Vec3f> x;          ///< sorted positions (slot s holds particle order[s])
  std::vector<float> px, py, pz; ///< the same, one array per axis
};

/// Per-slot results of the passes.
struct Moments {
  explicit Moments(std::size_t n) : cov(n), offset(n), count(n), deep(n, 0), w_sum(n), m1(n) {}
  std::vector<std::array<float, 6>> cov;    ///< spacings^2
  std::vector<std::array<float, 3>> offset; ///< x_i^w - x_i, spacings
  std::vector<std::uint32_t> count;         ///< neighbours within r, self excluded
  std::vector<std::uint8_t> deep;
  /// Pass 1's weight sum and first moment (voxels), reused by pass 2 for particles whose
  /// smoothing weights are exactly pass 1's (no layer window, same radius).
  std::vector<float> w_sum;
  std::vector<Vec3f> m1;
};

/// Covariance (spacings^2) from a weight sum and first and second moments (voxels).
std::array<float, 6> covariance(float w_sum, const float m1[3], const float m2[6], double vs) {
  const float inv = 1.0f / w_sum, vs2 = static_cast<float>(vs * vs);
  const float mean[3] = {m1[0] * inv, m1[1] * inv, m1[2] * inv};
  return {(m2[0] * inv - mean[0] * mean[0]) * vs2, (m2[1] * inv - mean[0] * mean[1]) * vs2,
          (m2[2] * inv - mean[0] * mean[2]) * vs2, (m2[3] * inv - mean[1] * mean[1]) * vs2,
          (m2[4] * inv - mean[1] * mean[2]) * vs2, (m2[5] * inv - mean[2] * mean[2]) * vs2};
}

/// Pass 1: weighted mean and covariance (eqs. 7-8) of the raw positions, and the deep test of
/// the particles the cell test left.
void covariance_pass(const Neighbourhoods& nb, bool interior, Moments& mo) {
  const double full_count = lattice_count(nb.r);
  const float r2 = nb.rf * nb.rf, inv_r = 1.0f / nb.rf;
  // The cell test's deep particles are skipped; a slot's own flag is the only one its step
  // reads or writes, so the pass can update the flags it iterates over.
  nb.for_each_slot(mo.deep, [&](std::size_t i, const RowTable& rows, std::vector<Run>& runs) {
    runs.clear();
    rows.for_each_run(nb.x[i], nb.rf, [&](std::uint32_t b, std::uint32_t e) {
      runs.push_back({b, e});
    });
    float sum[11];
    covariance_sums(runs, nb.positions(), nb.px[i], nb.py[i], nb.pz[i], inv_r, r2, sum);
    mo.w_sum[i] = sum[0];
    mo.m1[i] = {sum[1], sum[2], sum[3]};
    mo.cov[i] = covariance(sum[0], sum + 1, sum + 4, nb.vs);
    const float inv = 1.0f / sum[0], vs = static_cast<float>(nb.vs);
    mo.offset[i] = {sum[1] * inv * vs, sum[2] * inv * vs, sum[3] * inv * vs};
    const auto c = static_cast<std::uint32_t>(sum[10]);
    mo.count[i] = c > 0 ? c - 1 : 0;
    const auto& o = mo.offset[i];
    const float pull = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
    // Below the free-surface layers (short pull, nearly full neighbourhood) an isotropic kernel
    // is what Yu & Turk's construction gives anyway; the interior radius keeps it from
    // reaching the surface zone it would only blur.
    mo.deep[i] = interior && ((c >= kDeepFill * full_count && pull < kDeepPull) ||
                              (c >= kBelowSurfaceFill * full_count && pull < kSurfacePull));
  });
}

/// Pass 2: Laplacian smoothing of the kernel centres (eq. 6), x_bar = x + lambda (x^w - x).
/// With the bias correction, near a free surface (one-sided neighbourhood: a long mean offset)
/// the weights also fall off with the distance along that offset, so the particle is averaged
/// within its own layer and not pulled inwards. Deep particles keep their centre (their kernel
/// never shapes the surface).
std::vector<Vec3f> smoothing_pass(const Neighbourhoods& nb, const ReconstructionSettings& s,
                                  const Moments& mo) {
  std::vector<Vec3f> centre = nb.x;
  if (!(s.lambda > 0.0)) return centre;
  const float scale = static_cast<float>(nb.vs / kLayerWidth);
  nb.for_each_slot(mo.deep, [&](std::size_t i, const RowTable& rows, std::vector<Run>& runs) {
    const auto& m = mo.offset[i];
    const float len = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    float w_sum = mo.w_sum[i], m1[3] = {mo.m1[i][0], mo.m1[i][1], mo.m1[i][2]};
    if (s.bias_correction && len > kSurfacePull) {
      // The layer window: weights also by the distance along the offset (one pass, centred on
      // the particle's own layer).
      const float nrm[3] = {m[0] / len, m[1] / len, m[2] / len};
      runs.clear();
      rows.for_each_run(nb.x[i], nb.rs, [&](std::uint32_t b, std::uint32_t e) {
        runs.push_back({b, e});
      });
      float sums[4];
      layer_sums(runs, nb.positions(), nb.px[i], nb.py[i], nb.pz[i], 1.0f / nb.rs, nrm[0] * scale,
                 nrm[1] * scale, nrm[2] * scale, 0.0f, sums);
      w_sum = sums[0];
      m1[0] = sums[1];
      m1[1] = sums[2];
      m1[2] = sums[3];
    }
    const float lambda = static_cast<float>(s.lambda) / w_sum;
    const Vec3f xi = nb.x[i];
    centre[i] = {xi[0] + lambda * m1[0], xi[1] + lambda * m1[1], xi[2] + lambda * m1[2]};
  });
  return centre;
}

/// Pass 3 (optional): covariance of the neighbours' smoothed centres, with pass 1's weights.
void smoothed_covariance_pass(const Neighbourhoods& nb, const std::vector<Vec3f>& centre,
                              Moments& mo) {
  const float r2 = nb.rf * nb.rf, inv_r = 1.0f / nb.rf;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nb.n, 256), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      if (mo.deep[i]) continue;
      const Vec3f xi = nb.x[i], ci = centre[i];
      float w_sum = 0.0f, m1[3] = {0, 0, 0}, m2[6] = {0, 0, 0, 0, 0, 0};
      nb.grid.for_each_slot(xi, nb.rf, [&](std::uint32_t j) {
        const float e0 = nb.x[j][0] - xi[0], e1 = nb.x[j][1] - xi[1], e2 = nb.x[j][2] - xi[2];
        const float dd = e0 * e0 + e1 * e1 + e2 * e2;
        if (dd >= r2) return;
        const float q = std::sqrt(dd) * inv_r;
        const float w = 1.0f - q * q * q; // Yu & Turk eq. 5
        const float d[3] = {centre[j][0] - ci[0], centre[j][1] - ci[1], centre[j][2] - ci[2]};
        w_sum += w;
        for (int a = 0; a < 3; ++a)
          m1[a] += w * d[a];
        m2[0] += w * d[0] * d[0];
        m2[1] += w * d[0] * d[1];
        m2[2] += w * d[0] * d[2];
        m2[3] += w * d[1] * d[1];
        m2[4] += w * d[1] * d[2];
        m2[5] += w * d[2] * d[2];
      });
      mo.cov[i] = covariance(w_sum, m1, m2, nb.vs);
    }
  });
}

/// Steps 3-5: decomposition, clamping (eq. 10), G (eq. 11); results scattered back to particle
/// order. Returns the number of anisotropic or interior kernels.
std::size_t kernel_pass(const Neighbourhoods& nb, const ReconstructionSettings& s,
                        const std::vector<float>& volume, const std::vector<Vec3f>& centre,
                        const Moments& mo, KernelSet& k, AnisotropyResult& out) {
  const double h_vox = effective_support_radius(s) / nb.vs; // kernel support, voxels
  const double h_interior_vox = s.interior_support_radius / nb.vs;
  const double sigma_ref = lattice_reference(nb.r);
  const double ks = s.k_s / (kPaperKs * sigma_ref); // 1 / spacing^2
  const double thin_count = kThinFill * lattice_count(nb.r);
  const auto& order = nb.grid.order();
  std::vector<std::uint8_t> aniso(nb.n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nb.n, 256), [&](const auto& range) {
    for (std::size_t slot = range.begin(); slot != range.end(); ++slot) {
      const std::uint32_t i = order[slot];
      k.centre[i] = centre[slot];
      if (mo.deep[slot]) {
        // Deep inside: the cheap isotropic kernel (Yu & Turk's interior kernels are isotropic).
        set_isotropic(k, i, h_interior_vox, volume[i]);
        continue;
      }
      const auto& c = mo.cov[slot];
      Eigen::Matrix3d C;
      C << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
      bool use_aniso = static_cast<int>(mo.count[slot]) >= s.n_eps;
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
      // Thin features have a two-sided neighbourhood (a short mean offset); a free surface's
      // particles (long offset) bound a thick body, whose band has no inner edge: leaving them
      // out is what keeps the measurement cheap in thick scenes.
      const auto& o = mo.offset[slot];
      out.thin_candidate[i] = use_aniso && mo.count[slot] < thin_count &&
                              o[0] * o[0] + o[1] * o[1] + o[2] * o[2] < kSurfacePull * kSurfacePull;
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
  for (std::size_t i = 0; i < nb.n; ++i)
    total += aniso[i] || mo.deep[i];
  return total;
}

} // namespace

AnisotropyResult set_anisotropic(KernelSet& k, const ReconstructionSettings& s, const Prepared& p,
                                 const std::vector<float>& volume) {
  const Neighbourhoods nb(s, p);
  AnisotropyResult out;
  out.thin_candidate.assign(nb.n, 0);
  Moments mo(nb.n);
  const bool interior = s.interior_support_radius > 0.0;
  // Deep cells first (cheap): their particles skip the neighbour passes.
  if (interior) mark_deep_cells(nb.x, nb.vs, nb.r, mo.deep);
  covariance_pass(nb, interior, mo);
  const std::vector<Vec3f> centre = smoothing_pass(nb, s, mo);
  if (s.smoothed_covariance && s.lambda > 0.0) smoothed_covariance_pass(nb, centre, mo);
  out.anisotropic = kernel_pass(nb, s, volume, centre, mo, k, out);
  return out;
}

} // namespace tait::reconstruct::detail
