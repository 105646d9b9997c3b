// Mesh metrics in linear time: closedness and manifoldness from per-vertex fans, components by
// union-find, area and enclosed volume by the divergence theorem.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct {
namespace {

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

} // namespace

MeshMetrics compute_metrics(const TriangleMesh& mesh) {
  MeshMetrics m;
  m.vertices = mesh.positions.size();
  m.triangles = mesh.triangles.size();
  const std::size_t nv = mesh.positions.size();
  const std::size_t nt = mesh.triangles.size();
  if (nt == 0) {
    m.closed = true;
    m.manifold = true;
    return m;
  }

  // Area and volume (sum of signed tetrahedra with the origin taken at the first vertex, which
  // keeps the products small for meshes far from the world origin).
  const auto& o = mesh.positions[mesh.triangles[0][0]];
  double area = 0.0, volume6 = 0.0;
  for (const auto& t : mesh.triangles) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = mesh.positions[t[0]][k] - o[k];
      b[k] = mesh.positions[t[1]][k] - o[k];
      c[k] = mesh.positions[t[2]][k] - o[k];
    }
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    volume6 += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
               a[2] * (b[0] * c[1] - b[1] * c[0]);
  }
  m.area = area;
  m.volume = volume6 / 6.0;

  // Vertex -> incident faces (CSR).
  std::vector<std::uint32_t> start(nv + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      ++start[t[k] + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  std::vector<std::uint32_t> incident(3 * nt);
  for (std::size_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k)
      incident[fill[mesh.triangles[f][k]]++] = static_cast<std::uint32_t>(f);

  // Per vertex: outgoing edge targets (next) and incoming sources (prev) of its faces. Closed
  // and oriented-manifold at the vertex: the nexts are distinct, the prevs are distinct, every
  // next is also a prev (the opposite half-edge exists), and the faces form a single fan.
  std::vector<std::uint8_t> open(nv, 0), bad(nv, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 4096), [&](const auto& range) {
    std::vector<std::uint32_t> next, prev, sn, sp; // reused: no allocation per vertex
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      const std::uint32_t b = start[v], e = start[v + 1];
      if (b == e) continue;
      next.clear();
      prev.clear();
      for (std::uint32_t i = b; i < e; ++i) {
        const auto& t = mesh.triangles[incident[i]];
        const int k = t[0] == v ? 0 : (t[1] == v ? 1 : 2);
        next.push_back(t[(k + 1) % 3]);
        prev.push_back(t[(k + 2) % 3]);
      }
      sn.assign(next.begin(), next.end());
      sp.assign(prev.begin(), prev.end());
      std::sort(sn.begin(), sn.end());
      std::sort(sp.begin(), sp.end());
      if (std::adjacent_find(sn.begin(), sn.end()) != sn.end() ||
          std::adjacent_find(sp.begin(), sp.end()) != sp.end()) {
        bad[v] = 1;
        open[v] = 1;
        continue;
      }
      if (sn != sp) open[v] = 1;
      if (open[v]) continue;
      // Single fan: walk face to face through shared edges (face with prev == current next).
      const std::size_t n = next.size();
      std::size_t cur = 0, steps = 0;
      do {
        const std::uint32_t target = next[cur];
        std::size_t found = n;
        for (std::size_t j = 0; j < n; ++j)
          if (prev[j] == target) {
            found = j;
            break;
          }
        cur = found;
        ++steps;
      } while (cur != 0 && cur < n && steps <= n);
      if (steps != n) bad[v] = 1;
    }
  });
  m.closed = std::none_of(open.begin(), open.end(), [](std::uint8_t x) { return x != 0; });
  m.manifold = std::none_of(bad.begin(), bad.end(), [](std::uint8_t x) { return x != 0; });

  // Connected components by union-find over face edges.
  std::vector<std::uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0u);
  for (const auto& t : mesh.triangles) {
    const std::uint32_t r0 = find_root(parent, t[0]);
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t r = find_root(parent, t[k]);
      if (r != r0) parent[r] = r0;
    }
  }
  std::size_t components = 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (start[v] != start[v + 1] && find_root(parent, static_cast<std::uint32_t>(v)) == v)
      ++components;
  m.components = components;
  return m;
}

} // namespace tait::reconstruct
