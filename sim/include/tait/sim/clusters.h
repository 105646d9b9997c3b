// Clusters of particles (union-find), for the fronts that leave spray out: the solver's front
// probe (probe_sampling.h) and the study's dam-break front link particles closer than a support
// radius and take the largest cluster.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tait::sim {

/// Union-find over particle indices (the front's clusters); the root of a set is its smallest
/// member, so the result does not depend on the order of the unions.
class ParticleClusters {
public:
  explicit ParticleClusters(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i)
      parent_[i] = std::uint32_t(i);
  }
  std::uint32_t find(std::uint32_t i) {
    while (parent_[i] != i)
      i = parent_[i] = parent_[parent_[i]];
    return i;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

private:
  std::vector<std::uint32_t> parent_;
};

} // namespace tait::sim
