// Surface distances with CGAL's AABB tree (part of tait_reconstruct_cgal, the CGAL target).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "tait/reconstruct/compare.h"

namespace tait::reconstruct {
namespace {

// Distances need no exact predicates: a plain double kernel is what CGAL's own
// approximate_Hausdorff_distance uses for its queries.
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

std::vector<Triangle> triangles_of(const TriangleMesh& mesh) {
  std::vector<Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  auto point = [&](std::uint32_t i) {
    const auto& p = mesh.positions[i];
    return Point(p[0], p[1], p[2]);
  };
  for (const auto& t : mesh.triangles) {
    Triangle triangle(point(t[0]), point(t[1]), point(t[2]));
    if (!triangle.is_degenerate()) triangles.push_back(triangle);
  }
  return triangles;
}

// Vertices and face centroids: the centroids stop a coarse mesh's flat faces from hiding
// distance between its vertices.
std::vector<Point> samples_of(const TriangleMesh& mesh) {
  std::vector<Point> samples;
  samples.reserve(mesh.positions.size() + mesh.triangles.size());
  for (const auto& p : mesh.positions)
    samples.emplace_back(p[0], p[1], p[2]);
  for (const auto& t : mesh.triangles) {
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d)
        c[d] += mesh.positions[t[k]][d] / 3.0;
    samples.emplace_back(c[0], c[1], c[2]);
  }
  return samples;
}

struct OneSided {
  double max = 0.0, mean = 0.0;
};

OneSided one_sided(const std::vector<Point>& samples, const std::vector<Triangle>& target) {
  if (samples.empty()) return {};
  if (target.empty())
    return {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Tree tree(target.begin(), target.end());
  tree.accelerate_distance_queries();
  struct Sum {
    double max = 0.0, total = 0.0;
  };
  // Fixed-grain reduction in index order: the sum is the same for any thread count.
  const Sum sum = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, samples.size(), 1024), Sum{},
      [&](const tbb::blocked_range<std::size_t>& range, Sum s) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const double d = std::sqrt(tree.squared_distance(samples[i]));
          s.max = std::max(s.max, d);
          s.total += d;
        }
        return s;
      },
      [](Sum a, const Sum& b) {
        a.max = std::max(a.max, b.max);
        a.total += b.total;
        return a;
      },
      tbb::simple_partitioner());
  return {sum.max, sum.total / samples.size()};
}

} // namespace

SurfaceDistances surface_distances(const TriangleMesh& a, const TriangleMesh& b) {
  SurfaceDistances d;
  if (a.triangles.empty() && b.triangles.empty()) return d;
  const OneSided ab = one_sided(samples_of(a), triangles_of(b));
  const OneSided ba = one_sided(samples_of(b), triangles_of(a));
  d.a_to_b_max = ab.max;
  d.a_to_b_mean = ab.mean;
  d.b_to_a_max = ba.max;
  d.b_to_a_mean = ba.mean;
  d.hausdorff = std::max(ab.max, ba.max);
  d.mean = 0.5 * (ab.mean + ba.mean);
  return d;
}

} // namespace tait::reconstruct
