// Splits a postordered elimination tree into a top part and disjoint subtrees for parallel
// workers (private to the library). Used by the selected inversion, which runs from the root
// down: once the top part is done, the subtrees below it need nothing from each other.
#pragma once

#include <utility>
#include <vector>

namespace georef::host::bundle::detail {

struct SubtreeSplit {
  /// Nodes to process first, one after the other, in this order (descending: every node before
  /// its descendants). All of them are ancestors of the subtrees.
  std::vector<int> top;
  /// Per worker: its subtrees as node ranges [first, root] (postorder: a subtree is contiguous).
  std::vector<std::vector<std::pair<int, int>>> subtrees;
};

/// parent[s]: the parent of node s (> s: postorder), or -1 for a root. work[s] >= 0: node s's
/// cost. Expands the heaviest subtree into the top part until the subtrees, packed largest first
/// onto `workers` workers, give no worker more than `balance` of their total (or the top part
/// holds half the work). Not postordered (a parent <= its child): everything in `top`.
SubtreeSplit split_subtrees(const std::vector<int>& parent, const std::vector<double>& work,
                            int workers, double balance = 0.55);

}  // namespace georef::host::bundle::detail
