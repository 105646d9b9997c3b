// Boundary particles on a collider surface: per-triangle barycentric lattice candidates,
// visited in a fixed hashed order, thinned by Poisson-disk rejection on a hash grid.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "tait/colliders/collider.h"
#include "tait/errors.h"

namespace tait::colliders {
namespace {

using Vec3 = std::array<double, 3>;

// Lattice blocks of at most kBlock x kBlock candidates are shuffled and processed one after
// another, bounding memory on triangles that are large against the spacing.
constexpr int kBlock = 64;

/// SplitMix64 (Steele, Lea, Flood 2014): a fixed bijective mixer, so the visiting order is the
/// same on every machine and standard library (std::shuffle's algorithm is not specified).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double dist2(const Vec3& a, const Vec3& b) {
  const double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
  return x * x + y * y + z * z;
}

class HashGrid {
public:
  explicit HashGrid(double cell) : inv_(1.0 / cell) {}

  bool has_within(const Vec3& p, double r2, const std::vector<Vec3>& points) const {
    const auto c = cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(key(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == cells_.end()) continue;
          for (std::uint32_t i : it->second)
            if (dist2(points[i], p) < r2) return true;
        }
    return false;
  }
  void insert(const Vec3& p, std::uint32_t index) {
    const auto c = cell(p);
    cells_[key(c[0], c[1], c[2])].push_back(index);
  }

private:
  std::array<std::int64_t, 3> cell(const Vec3& p) const {
    return {static_cast<std::int64_t>(std::floor(p[0] * inv_)),
            static_cast<std::int64_t>(std::floor(p[1] * inv_)),
            static_cast<std::int64_t>(std::floor(p[2] * inv_))};
  }
  static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    // 21 bits per axis: 2 million cells each way, far beyond any scene at any spacing tait runs.
    const std::uint64_t m = (1u << 21) - 1;
    return (static_cast<std::uint64_t>(x) & m) | (static_cast<std::uint64_t>(y) & m) << 21 |
           (static_cast<std::uint64_t>(z) & m) << 42;
  }
  double inv_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

} // namespace

std::vector<std::array<double, 3>> sample_surface(const ColliderMesh& mesh, double spacing) {
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw InputError(mesh.source + ": boundary sampling spacing must be positive and finite");
  const double r = kSampleRejectionFraction * spacing;
  const double r2 = r * r;
  const double step = kSampleCandidateFraction * spacing;
  HashGrid grid(r);
  std::vector<Vec3> samples;
  struct Candidate {
    std::uint64_t order;
    Vec3 p;
  };
  std::vector<Candidate> block;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Vec3& a = mesh.vertices[mesh.triangles[t][0]];
    const Vec3& b = mesh.vertices[mesh.triangles[t][1]];
    const Vec3& c = mesh.vertices[mesh.triangles[t][2]];
    const double longest = std::sqrt(std::max({dist2(a, b), dist2(b, c), dist2(c, a)}));
    // Lattice of n steps per edge: the sub-triangles are copies of the triangle scaled by 1/n,
    // with edges <= step, so every point of the triangle is within step/sqrt(3) of a candidate.
    const int n = std::max(1, static_cast<int>(std::ceil(longest / step)));
    for (int bi = 0; bi <= n; bi += kBlock)
      for (int bj = 0; bj <= n - bi; bj += kBlock) {
        block.clear();
        for (int i = bi; i < std::min(bi + kBlock, n + 1); ++i)
          for (int j = bj; j < std::min(bj + kBlock, n - i + 1); ++j) {
            const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
            Vec3 p{};
            for (int k = 0; k < 3; ++k)
              p[k] = a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]);
            const std::uint64_t id = (static_cast<std::uint64_t>(t) << 40) ^
                                     (static_cast<std::uint64_t>(i) << 20) ^
                                     static_cast<std::uint64_t>(j);
            block.push_back({mix(id), p});
          }
        std::sort(block.begin(), block.end(),
                  [](const Candidate& x, const Candidate& y) { return x.order < y.order; });
        for (const Candidate& cand : block) {
          if (grid.has_within(cand.p, r2, samples)) continue;
          grid.insert(cand.p, static_cast<std::uint32_t>(samples.size()));
          samples.push_back(cand.p);
        }
      }
  }
  return samples;
}

} // namespace tait::colliders
