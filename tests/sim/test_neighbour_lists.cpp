// The per-step neighbour lists (sim/src/neighbour_lists.h) against brute force: every point's
// fluid and wall neighbours within the radius, itself left out, across chunk boundaries, with
// empty and single-point sets, and the same lists for any thread count.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include <tbb/global_control.h>

#include "neighbour_lists.h"

using namespace tait::sim;

namespace {

// Points sorted by the grid they own (as the solver keeps its particles).
struct Sorted {
  std::vector<float> x, y, z;
  NeighbourGrid<float> grid;
  Sorted(const std::vector<std::array<float, 3>>& points, float radius)
      : grid({-0.2f, -0.2f, -0.2f}, {1.2f, 1.2f, 1.2f}, radius, 1u << 20) {
    const std::size_t n = points.size();
    std::vector<std::uint32_t> keys(n), order(n);
    for (std::size_t i = 0; i < n; ++i)
      keys[i] = grid.key_of(points[i][0], points[i][1], points[i][2]);
    grid.sort(keys.data(), n, order.data());
    for (std::size_t i = 0; i < n; ++i) {
      x.push_back(points[order[i]][0]);
      y.push_back(points[order[i]][1]);
      z.push_back(points[order[i]][2]);
    }
    // Padding past the end, as the solver's columns carry it: the lane blocks read it.
    for (int k = 0; k < 16; ++k)
      x.push_back(0), y.push_back(0), z.push_back(0);
    grid.attach(x.data(), y.data(), z.data(), radius);
  }
  SortedPoints<float> view() const { return {&grid, x.data(), y.data(), z.data(), x.size() - 16}; }
};

std::vector<std::array<float, 3>> random_points(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<std::array<float, 3>> p(n);
  for (auto& q : p)
    q = {u(rng), 0.4f * u(rng), 0.6f * u(rng)};
  return p;
}

std::vector<std::uint32_t> brute(const Sorted& from, std::size_t i, const Sorted& to, float radius,
                                 bool same) {
  std::vector<std::uint32_t> out;
  for (std::size_t j = 0; j < to.x.size() - 16; ++j) {
    if (same && j == i) continue;
    const float dx = from.x[i] - to.x[j], dy = from.y[i] - to.y[j], dz = from.z[i] - to.z[j];
    if (dx * dx + dy * dy + dz * dz < radius * radius) out.push_back(std::uint32_t(j));
  }
  return out;
}

std::vector<std::uint32_t> listed(const NeighbourList& list, std::size_t i) {
  std::vector<std::uint32_t> out = list.indices(i);
  std::sort(out.begin(), out.end());
  return out;
}

void expect_lists_match_brute_force(std::size_t n, float radius) {
  const Sorted fluid(random_points(n, 17 + unsigned(n)), radius);
  // A floor of wall points one radius / 2 apart at y = 0.
  std::vector<std::array<float, 3>> floor;
  for (float a = 0; a <= 1.0f; a += 0.5f * radius)
    for (float c = 0; c <= 0.6f; c += 0.5f * radius)
      floor.push_back({a, 0.0f, c});
  const Sorted walls(floor, radius);
  NeighbourLists lists;
  const SortedPoints<float> w = walls.view();
  build_neighbour_lists(fluid.view(), &w, radius, lists);
  std::size_t with_walls = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(listed(lists.fluid, i), brute(fluid, i, fluid, radius, true)) << "point " << i;
    const auto expected_walls = brute(fluid, i, walls, radius, false);
    ASSERT_EQ(listed(lists.walls, i), expected_walls) << "point " << i;
    with_walls += !expected_walls.empty();
  }
  if (n > 100) {
    EXPECT_GT(with_walls, 0u); // the test reaches the wall lists at all
  }
}

} // namespace

TEST(NeighbourLists, MatchBruteForceAcrossChunks) {
  // 3 chunks and a partial one; radius as the solver's support at ~8 points per cell.
  expect_lists_match_brute_force(3 * kListChunk + 37, 0.06f);
}

TEST(NeighbourLists, SmallAndEmptySets) {
  expect_lists_match_brute_force(0, 0.06f);
  expect_lists_match_brute_force(1, 0.06f);
  expect_lists_match_brute_force(kListChunk, 0.06f);
  expect_lists_match_brute_force(kListChunk + 1, 0.2f);
}

TEST(NeighbourLists, CoincidentPointsListEachOther) {
  std::vector<std::array<float, 3>> p(40, {0.5f, 0.2f, 0.3f});
  const Sorted fluid(p, 0.05f);
  NeighbourLists lists;
  build_neighbour_lists<float>(fluid.view(), nullptr, 0.05f, lists);
  for (std::size_t i = 0; i < p.size(); ++i)
    EXPECT_EQ(lists.fluid.of(i).count, 39u);
  EXPECT_TRUE(lists.walls.chunks.empty());
}

TEST(NeighbourLists, SameListsForAnyThreadCount) {
  const Sorted fluid(random_points(5000, 99), 0.05f);
  NeighbourLists one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    build_neighbour_lists<float>(fluid.view(), nullptr, 0.05f, one);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    build_neighbour_lists<float>(fluid.view(), nullptr, 0.05f, two);
  }
  EXPECT_EQ(one.fluid.ends, two.fluid.ends);
  ASSERT_EQ(one.fluid.chunks.size(), two.fluid.chunks.size());
  for (std::size_t i = 0; i < 5000; ++i)
    ASSERT_EQ(one.fluid.indices(i), two.fluid.indices(i)) << "point " << i;
  EXPECT_GT(one.fluid.entries(), 5000u);
}

TEST(NeighbourLists, ChunksWhoseNeighboursSpanMoreThan16BitsStoreThemIn32) {
  // Two neighbours across a cell face in z (cells 0.05 m from -0.2 m: layers 14 and 15), with
  // 70,000 points of layer 14 sorted between them (larger y, the same layer).
  std::vector<std::array<float, 3>> p = {{0.5f, 0.1f, 0.549f}, {0.5f, 0.1f, 0.551f}};
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int k = 0; k < 70000; ++k)
    p.push_back({u(rng), 0.5f + 0.5f * u(rng), 0.505f + 0.04f * u(rng)});
  const Sorted fluid(p, 0.05f);
  NeighbourLists lists;
  build_neighbour_lists<float>(fluid.view(), nullptr, 0.05f, lists);
  // The first of the pair in sorted order, and its neighbour set against brute force.
  std::size_t a = 0;
  while (!(fluid.y[a] == 0.1f && fluid.z[a] == 0.549f))
    ++a;
  EXPECT_TRUE(lists.fluid.chunks[a / kListChunk].wide);
  EXPECT_EQ(listed(lists.fluid, a), brute(fluid, a, fluid, 0.05f, true));
  ASSERT_EQ(lists.fluid.of(a).count, 1u);
  // The chunks of the filler alone keep 16 bits, and their lists are right too.
  std::size_t narrow = 0;
  for (const ListChunk& c : lists.fluid.chunks)
    narrow += !c.wide;
  EXPECT_GT(narrow, lists.fluid.chunks.size() / 2);
  for (std::size_t i = 0; i < p.size(); i += 997)
    ASSERT_EQ(listed(lists.fluid, i), brute(fluid, i, fluid, 0.05f, true)) << "point " << i;
}
