// CGAL parts of tait_colliders: the mesh checks (Polygon_mesh_processing) and the inside test
// (AABB tree, Side_of_triangle_mesh). The only translation unit that includes CGAL.
#include <cmath>
#include <utility>

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include "internal.h"
#include "tait/errors.h"

namespace tait::colliders {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

void soup(const ColliderMesh& in, std::vector<Point>& points,
          std::vector<std::array<std::size_t, 3>>& faces) {
  points.clear();
  faces.clear();
  for (const auto& p : in.vertices)
    points.emplace_back(p[0], p[1], p[2]);
  for (const auto& t : in.triangles)
    faces.push_back({t[0], t[1], t[2]});
}

Mesh to_mesh(const ColliderMesh& in) {
  std::vector<Point> points;
  std::vector<std::array<std::size_t, 3>> faces;
  soup(in, points, faces);
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  return mesh;
}

} // namespace

namespace detail {

void check_mesh(ColliderMesh& m) {
  std::vector<Point> points;
  std::vector<std::array<std::size_t, 3>> faces;
  soup(m, points, faces);
  m.manifold = true;
  if (!PMP::is_polygon_soup_a_polygon_mesh(faces)) {
    // Either the winding flips between neighbours, or an edge has more than two triangles or a
    // vertex's fan is not a disc. orient_polygon_soup fixes the first and splits vertices for
    // the second (then returns false).
    if (PMP::orient_polygon_soup(points, faces)) {
      m.warnings.push_back(m.source +
                           ": triangles were not consistently oriented; reoriented on load");
    } else {
      m.manifold = false;
      m.warnings.push_back(m.source +
                           ": mesh is not manifold (an edge with more than two triangles or a "
                           "pinched vertex); vertices were split, inside tests refuse it");
    }
  }
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);

  std::size_t border = 0;
  for (auto h : mesh.halfedges())
    if (mesh.is_border(h)) ++border;
  m.closed = border == 0;
  if (!m.closed)
    m.warnings.push_back(m.source + ": mesh is not closed (" + std::to_string(border) +
                         " border edges); usable as an open obstacle only, not for "
                         "rejecting fluid inside it");
  m.volume = 0.0;
  m.outward = false;
  const bool self_intersecting = PMP::does_self_intersect(mesh);
  if (self_intersecting)
    m.warnings.push_back(m.source + ": mesh intersects itself; inside tests may be wrong near "
                                    "the intersections");
  if (m.closed) {
    const double before = PMP::volume(mesh);
    if (!self_intersecting) {
      // Each connected component outward, nested ones (a hollow) inward, so that the mesh
      // bounds a volume; needs a closed mesh free of self-intersections.
      PMP::orient_to_bound_a_volume(mesh);
    } else if (before < 0.0) {
      PMP::reverse_face_orientations(mesh); // no per-component test possible: flip the whole
    }
    const double after = PMP::volume(mesh);
    // Relative 1e-9: the same triangles summed in another orientation differ only by rounding.
    if (std::abs(after - before) > 1e-9 * std::abs(after))
      m.warnings.push_back(m.source + ": closed mesh was inside out (negative volume, in whole "
                                      "or in some components); reoriented to face outward");
    m.volume = after;
    m.outward = m.manifold && after > 0.0;
  }
  m.area = PMP::area(mesh);

  m.vertices.clear();
  m.triangles.clear();
  for (auto v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    m.vertices.push_back({p.x(), p.y(), p.z()});
  }
  for (auto f : mesh.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
      if (k < 3) t[k++] = static_cast<std::uint32_t>(v.idx());
    m.triangles.push_back(t);
  }
  m.min = m.max = m.vertices.front();
  for (const auto& p : m.vertices)
    for (int i = 0; i < 3; ++i) {
      m.min[i] = std::min(m.min[i], p[i]);
      m.max[i] = std::max(m.max[i], p[i]);
    }
}

} // namespace detail

struct SolidTest::Impl {
  using Side = CGAL::Side_of_triangle_mesh<Mesh, Kernel>;
  using Tree = Side::AABB_tree;
  Mesh mesh;
  Tree tree;
  std::unique_ptr<Side> side;
};

SolidTest::SolidTest(const ColliderMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (!mesh.closed || !mesh.manifold)
    throw InputError(mesh.source + ": collider mesh is " +
                     (!mesh.closed ? "not closed" : "not manifold") +
                     "; fluid sampling needs a closed manifold solid to test inside points");
  impl_->mesh = to_mesh(mesh);
  impl_->tree.insert(faces(impl_->mesh).first, faces(impl_->mesh).second, impl_->mesh);
  impl_->tree.build();
  // Built now, not lazily on the first query, so concurrent const queries never write.
  impl_->tree.accelerate_distance_queries();
  impl_->side = std::make_unique<Impl::Side>(impl_->tree);
}

SolidTest::~SolidTest() = default;
SolidTest::SolidTest(SolidTest&&) noexcept = default;
SolidTest& SolidTest::operator=(SolidTest&&) noexcept = default;

bool SolidTest::inside(const std::array<double, 3>& p) const {
  return (*impl_->side)(Point(p[0], p[1], p[2])) != CGAL::ON_UNBOUNDED_SIDE;
}

double SolidTest::distance(const std::array<double, 3>& p) const {
  return std::sqrt(impl_->tree.squared_distance(Point(p[0], p[1], p[2])));
}

} // namespace tait::colliders
