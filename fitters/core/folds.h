#pragma once
// Cross-validation folds: the fold (0 .. folds-1) of each of n rows, from a Fisher-Yates
// permutation drawn with std::mt19937_64(seed) and dealt round robin, so fold sizes differ by
// at most one and the same seed gives the same folds on every platform (std::shuffle's
// algorithm is not specified; this one is).

#include <cstddef>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

namespace mvemcal {

inline std::vector<int> FoldAssignment(size_t n, int folds, unsigned long seed) {
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::mt19937_64 rng(seed);
  for (size_t i = n; i > 1; --i) {
    const size_t j = static_cast<size_t>(rng() % i);  // modulo bias below 2^-40 for n < 2^24
    std::swap(order[i - 1], order[j]);
  }
  std::vector<int> fold(n);
  for (size_t r = 0; r < n; ++r) fold[order[r]] = static_cast<int>(r % static_cast<size_t>(folds));
  return fold;
}

}  // namespace mvemcal
