// The disjoint sets behind the particle clusters: the same partition as a graph search,
// the sizes, and the representative rule that keeps the preconditioner's blocks in one
// order whatever else changes.
#include <doctest/doctest.h>

#include <mrfluid/bem/disjoint_sets.hpp>
#include <random>
#include <utility>
#include <vector>

using mrf::bem::DisjointSets;

TEST_CASE("random joins give the connected components of the same edges") {
  std::mt19937_64 rng(3);
  for (std::size_t n : {1u, 2u, 17u, 300u}) {
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    std::vector<std::pair<std::size_t, std::size_t>> edges(n / 2 + 1);
    for (auto& e : edges) e = {pick(rng), pick(rng)};
    DisjointSets sets(n);
    for (const auto& [a, b] : edges) sets.join(a, b);
    // Labels by a depth-first search over the same edges.
    std::vector<std::vector<std::size_t>> adjacent(n);
    for (const auto& [a, b] : edges) adjacent[a].push_back(b), adjacent[b].push_back(a);
    std::vector<int> label(n, -1);
    std::vector<std::size_t> count;
    for (std::size_t s = 0; s < n; ++s) {
      if (label[s] >= 0) continue;
      std::vector<std::size_t> stack{s};
      label[s] = int(count.size()), count.push_back(0);
      while (!stack.empty()) {
        const std::size_t i = stack.back();
        stack.pop_back(), ++count[label[s]];
        for (auto j : adjacent[i])
          if (label[j] < 0) label[j] = label[s], stack.push_back(j);
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      CHECK(sets.size_of(i) == count[label[i]]);
      for (std::size_t j = 0; j < n; ++j)
        CHECK((sets.find(i) == sets.find(j)) == (label[i] == label[j]));
    }
  }
}

TEST_CASE("the larger set's representative wins, the first one's on a tie") {
  DisjointSets sets(6);
  CHECK(sets.join(4, 1) == 4);  // a tie: the first
  CHECK(sets.join(0, 1) == 4);  // {0} joins {1, 4}: the larger
  CHECK(sets.join(2, 3) == 2);
  CHECK(sets.join(3, 0) == 4);  // {2, 3} joins {0, 1, 4}
  CHECK(sets.join(1, 2) == 4);  // already one set
  CHECK(sets.size_of(3) == 5);
  CHECK(sets.size_of(5) == 1);
  CHECK(sets.find(5) == 5);
}
