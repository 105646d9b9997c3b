// All CGAL code of tait lives in this one translation unit (CGAL headers are heavy to compile).
#include "cgal_mesh.h"

#include <array>
#include <cstdint>
#include <vector>

// Eigen, instantiated by CGAL's Garland-Heckbert policies, trips GCC 12's
// -Wmaybe-uninitialized inside its own headers; not our code.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/angle_and_area_smoothing.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_distance_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_ratio_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_policies.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

namespace tait::reconstruct::cgal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

Mesh to_surface_mesh(const TriangleMesh& in, std::size_t* non_manifold_split) {
  std::vector<Point> points;
  points.reserve(in.positions.size());
  for (const auto& p : in.positions)
    points.emplace_back(p[0], p[1], p[2]);
  std::vector<std::array<std::size_t, 3>> faces;
  faces.reserve(in.triangles.size());
  for (const auto& t : in.triangles)
    faces.push_back({t[0], t[1], t[2]});
  Mesh mesh;
  // A soup that already is a valid mesh is taken as it is: merging coincident points first
  // (repair_polygon_soup) could pinch a closed surface where two sheets touch.
  if (PMP::is_polygon_soup_a_polygon_mesh(faces)) {
    PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
    if (non_manifold_split) *non_manifold_split = 0;
    return mesh;
  }
  // Merges duplicate points, removes duplicate and degenerate (repeated-index) polygons.
  PMP::repair_polygon_soup(points, faces);
  if (PMP::is_polygon_soup_a_polygon_mesh(faces)) {
    PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  } else {
    // Non-manifold edges: orient_polygon_soup duplicates what it must; it keeps the winding of
    // the faces it can (ours are already consistent).
    PMP::orient_polygon_soup(points, faces);
    PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  }
  const std::size_t n = PMP::duplicate_non_manifold_vertices(mesh);
  if (non_manifold_split) *non_manifold_split = n;
  return mesh;
}

void from_surface_mesh(Mesh& mesh, TriangleMesh& out) {
  mesh.collect_garbage();
  out.positions.clear();
  out.triangles.clear();
  out.normals.clear();
  out.velocities.clear();
  out.positions.reserve(mesh.number_of_vertices());
  for (auto v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    out.positions.push_back({p.x(), p.y(), p.z()});
  }
  out.triangles.reserve(mesh.number_of_faces());
  for (auto f : mesh.faces()) {
    std::array<std::uint32_t, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (k < 3) t[k] = static_cast<std::uint32_t>(v.idx());
      ++k;
    }
    if (k == 3) out.triangles.push_back(t);
  }
}

} // namespace

RepairStats repair(TriangleMesh& mesh) {
  RepairStats stats;
  stats.faces_before = mesh.triangles.size();
  Mesh m = to_surface_mesh(mesh, &stats.non_manifold_vertices_split);
  stats.degenerate_removed = PMP::remove_degenerate_faces(m);
  PMP::remove_isolated_vertices(m);
  from_surface_mesh(m, mesh);
  stats.faces_after = mesh.triangles.size();
  return stats;
}

void smooth(TriangleMesh& mesh, int iterations) {
  if (iterations <= 0 || mesh.triangles.empty()) return;
  Mesh m = to_surface_mesh(mesh, nullptr);
  PMP::angle_and_area_smoothing(m, CGAL::parameters::number_of_iterations(iterations)
                                       .use_safety_constraints(true)
                                       .do_project(true));
  from_surface_mesh(m, mesh);
}

void decimate(TriangleMesh& mesh, double ratio, double max_error) {
  if (mesh.triangles.empty()) return;
  const bool bounded = max_error > 0.0;
  if (!bounded && !(ratio > 0.0 && ratio < 1.0)) return;
  namespace SMS = CGAL::Surface_mesh_simplification;
  Mesh m = to_surface_mesh(mesh, nullptr);
  SMS::Count_ratio_stop_predicate<Mesh> stop(bounded && ratio >= 1.0 ? 0.0 : ratio);
  using Policies = SMS::GarlandHeckbert_plane_policies<Mesh, Kernel>;
  Policies policies(m);
  if (bounded) {
    using Placement = SMS::Bounded_distance_placement<Policies::Get_placement, Kernel>;
    const Placement placement(max_error, policies.get_placement());
    SMS::edge_collapse(m, stop,
                       CGAL::parameters::get_cost(policies.get_cost()).get_placement(placement));
  } else {
    SMS::edge_collapse(
        m, stop,
        CGAL::parameters::get_cost(policies.get_cost()).get_placement(policies.get_placement()));
  }
  from_surface_mesh(m, mesh);
}

} // namespace tait::reconstruct::cgal
