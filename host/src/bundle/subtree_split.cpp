#include "subtree_split.hpp"

#include <algorithm>
#include <numeric>

namespace georef::host::bundle::detail {

namespace {

SubtreeSplit everything_on_top(std::size_t n) {
  SubtreeSplit out;
  out.top.resize(n);
  std::iota(out.top.rbegin(), out.top.rend(), 0);
  return out;
}

// The largest load of packing `weights` (largest first) onto `workers` bins.
double packed_max(std::vector<double> weights, int workers) {
  std::sort(weights.begin(), weights.end(), std::greater<>());
  std::vector<double> bin(static_cast<std::size_t>(workers), 0.0);
  for (const double w : weights) *std::min_element(bin.begin(), bin.end()) += w;
  return *std::max_element(bin.begin(), bin.end());
}

}  // namespace

SubtreeSplit split_subtrees(const std::vector<int>& parent, const std::vector<double>& work,
                            int workers, double balance) {
  const std::size_t n = parent.size();
  if (workers < 2 || n == 0 || work.size() != n) return everything_on_top(n);
  std::vector<double> sub(work);
  std::vector<int> size(n, 1);  // nodes in the subtree
  std::vector<int> first(n);
  std::iota(first.begin(), first.end(), 0);
  std::vector<std::vector<int>> children(n);
  std::vector<int> frontier;
  for (std::size_t s = 0; s < n; ++s) {
    const int p = parent[s];
    if (p < 0) {
      frontier.push_back(static_cast<int>(s));
      continue;
    }
    if (p <= static_cast<int>(s) || p >= static_cast<int>(n)) return everything_on_top(n);
    sub[p] += sub[s];
    size[p] += size[s];
    first[p] = std::min(first[p], first[s]);
    children[p].push_back(static_cast<int>(s));
  }
  const double total = std::accumulate(work.begin(), work.end(), 0.0);
  SubtreeSplit out;
  double top_work = 0.0;
  while (!frontier.empty()) {
    std::vector<double> weights;
    for (const int r : frontier) weights.push_back(sub[r]);
    const double rest = total - top_work;
    if (packed_max(weights, workers) <= balance * rest || top_work >= 0.5 * total) break;
    const auto heaviest = std::max_element(frontier.begin(), frontier.end(),
                                           [&](int a, int b) { return sub[a] < sub[b]; });
    const int h = *heaviest;
    if (children[h].empty()) break;
    frontier.erase(heaviest);
    out.top.push_back(h);
    top_work += work[h];
    frontier.insert(frontier.end(), children[h].begin(), children[h].end());
  }
  // Descending order: an ancestor (higher index in postorder) before its descendants.
  std::sort(out.top.begin(), out.top.end(), std::greater<>());
  std::sort(frontier.begin(), frontier.end(), [&](int a, int b) { return sub[a] > sub[b]; });
  out.subtrees.resize(static_cast<std::size_t>(workers));
  std::vector<double> load(static_cast<std::size_t>(workers), 0.0);
  for (const int r : frontier) {
    // Not postordered after all: a subtree's nodes are not one range.
    if (first[r] != r - size[r] + 1) return everything_on_top(n);
    const auto k =
        static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    load[k] += sub[r];
    out.subtrees[k].emplace_back(first[r], r);
  }
  return out;
}

}  // namespace georef::host::bundle::detail
