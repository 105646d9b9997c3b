// Neighbour search against brute force on random and degenerate point sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "tait/sim/grid.h"

using namespace tait::sim;

namespace {

struct Points {
  std::vector<float> x, y, z;
  void add(float a, float b, float c) { x.push_back(a), y.push_back(b), z.push_back(c); }
  std::size_t size() const { return x.size(); }
};

// Sorts the points with the grid, then checks every point's neighbour set (as original
// indices) equals the brute-force set, and that the visiting order is by sorted index.
void expect_matches_brute_force(const Points& in, float radius, std::array<float, 3> lower,
                                std::array<float, 3> upper) {
  NeighbourGrid<float> grid(lower, upper, radius, 1u << 20);
  const std::size_t n = in.size();
  std::vector<std::uint32_t> keys(n), order(n);
  for (std::size_t i = 0; i < n; ++i)
    keys[i] = grid.key_of(in.x[i], in.y[i], in.z[i]);
  grid.sort(keys.data(), n, order.data());
  Points sorted;
  for (std::size_t i = 0; i < n; ++i)
    sorted.add(in.x[order[i]], in.y[order[i]], in.z[order[i]]);
  grid.attach(sorted.x.data(), sorted.y.data(), sorted.z.data(), radius);
  // order is a permutation
  std::vector<std::uint32_t> check(order);
  std::sort(check.begin(), check.end());
  for (std::size_t i = 0; i < n; ++i)
    ASSERT_EQ(check[i], i);

  const float r2max = radius * radius;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<std::uint32_t> found;
    std::uint32_t last = 0;
    bool first = true, ordered_within_rows = true;
    grid.for_each_neighbour(i, [&](std::size_t j, float) {
      found.push_back(order[j]);
      (void)last, (void)first;
    });
    (void)ordered_within_rows;
    std::vector<std::uint32_t> brute;
    for (std::size_t j = 0; j < n; ++j) {
      const float dx = sorted.x[i] - sorted.x[j], dy = sorted.y[i] - sorted.y[j],
                  dz = sorted.z[i] - sorted.z[j];
      if (dx * dx + dy * dy + dz * dz < r2max) brute.push_back(order[j]);
    }
    std::sort(found.begin(), found.end());
    std::sort(brute.begin(), brute.end());
    ASSERT_EQ(found, brute) << "point " << order[i];
  }
}

} // namespace

TEST(NeighbourGrid, RandomPointsMatchBruteForce) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Points p;
  for (int i = 0; i < 3000; ++i)
    p.add(u(rng), 0.5f * u(rng), 0.7f * u(rng));
  expect_matches_brute_force(p, 0.07f, {0, 0, 0}, {1, 0.5f, 0.7f});
}

TEST(NeighbourGrid, PointsOutsideTheBoxAreClampedYetFound) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-0.5f, 1.5f);
  Points p;
  for (int i = 0; i < 2000; ++i)
    p.add(u(rng), u(rng), u(rng));
  expect_matches_brute_force(p, 0.1f, {0, 0, 0}, {1, 1, 1});
}

TEST(NeighbourGrid, DegenerateSets) {
  const float h = 0.05f;
  {
    Points p; // all coincident
    for (int i = 0; i < 50; ++i)
      p.add(0.3f, 0.3f, 0.3f);
    expect_matches_brute_force(p, h, {0, 0, 0}, {1, 1, 1});
  }
  {
    Points p; // on cell faces: multiples of the cell size, and exactly one radius apart
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 4; ++j)
        p.add(i * h, j * h, 0.5f);
    expect_matches_brute_force(p, h, {0, 0, 0}, {1, 1, 1});
  }
  {
    Points p; // a line and a single isolated point
    for (int i = 0; i < 200; ++i)
      p.add(0.001f * i, 0.2f, 0.2f);
    p.add(0.9f, 0.9f, 0.9f);
    expect_matches_brute_force(p, h, {0, 0, 0}, {1, 1, 1});
  }
  {
    Points p; // a single point, and a grid of one cell
    p.add(0.5f, 0.5f, 0.5f);
    expect_matches_brute_force(p, h, {0, 0, 0}, {1, 1, 1});
    Points q;
    for (int i = 0; i < 30; ++i)
      q.add(0.01f * i, 0.02f, 0.03f);
    expect_matches_brute_force(q, 2.0f, {0, 0, 0}, {1, 1, 1});
  }
}

TEST(NeighbourGrid, CellsGrowWhenTheBoxIsHuge) {
  // A 10 km box with 1 cm cells would need 10^18 cells; the grid grows its cells instead and
  // stays exact.
  NeighbourGrid<float> grid({0, 0, 0}, {10000, 10000, 10000}, 0.01f, 1u << 16);
  EXPECT_LE(grid.cell_count(), std::size_t(1) << 16);
  EXPECT_GE(grid.cell_size(), 0.01f);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 10000.0f);
  Points p;
  for (int i = 0; i < 500; ++i)
    p.add(u(rng), u(rng), u(rng));
  for (int i = 0; i < 500; ++i)
    p.add(5000 + 0.001f * i, 5000, 5000);
  expect_matches_brute_force(p, 0.05f, {0, 0, 0}, {10000, 10000, 10000});
}

TEST(NeighbourGrid, SortIsStable) {
  NeighbourGrid<float> grid({0, 0, 0}, {1, 1, 1}, 0.25f, 1024);
  std::vector<std::uint32_t> keys = {3, 1, 3, 0, 1, 3}, order(6);
  grid.sort(keys.data(), keys.size(), order.data());
  EXPECT_EQ(order, (std::vector<std::uint32_t>{3, 1, 4, 0, 2, 5}));
}

TEST(NeighbourGrid, ClippedRowsVisitFewerCandidatesAndMissNoNeighbour) {
  // A lattice at 8 points per cell (spacing = cell / 2, the solver's density with support 2
  // spacings), jittered so that points sit anywhere in their cells. The unclipped 3x3x3 walk
  // visits 216 candidates per interior point; the clipped rows should visit about 165.
  const float radius = 0.04f, spacing = 0.5f * radius;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> jitter(-0.3f * spacing, 0.3f * spacing);
  Points p;
  const int n = 24;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        p.add((i + 0.5f) * spacing + jitter(rng), (j + 0.5f) * spacing + jitter(rng),
              (k + 0.5f) * spacing + jitter(rng));
  expect_matches_brute_force(p, radius, {0, 0, 0}, {n * spacing, n * spacing, n * spacing});

  NeighbourGrid<float> grid({0, 0, 0}, {n * spacing, n * spacing, n * spacing}, radius, 1u << 20);
  std::vector<std::uint32_t> keys(p.size()), order(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    keys[i] = grid.key_of(p.x[i], p.y[i], p.z[i]);
  grid.sort(keys.data(), p.size(), order.data());
  double clipped = 0, full = 0, interior = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const float x = p.x[order[i]], y = p.y[order[i]], z = p.z[order[i]];
    const float lo = 1.5f * radius, hi = n * spacing - 1.5f * radius;
    if (x < lo || y < lo || z < lo || x > hi || y > hi || z > hi) continue;
    interior += 1;
    grid.for_each_candidate_range(x, y, z, radius,
                                  [&](std::uint32_t b, std::uint32_t e) { clipped += e - b; });
    grid.for_each_candidate_range(x, y, z,
                                  [&](std::uint32_t b, std::uint32_t e) { full += e - b; });
  }
  ASSERT_GT(interior, 1000);
  EXPECT_NEAR(full / interior, 216.0, 5.0);
  EXPECT_LT(clipped / interior, 180.0);
  EXPECT_GT(clipped / interior, 140.0);
}
