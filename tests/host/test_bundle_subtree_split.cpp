// The split of the elimination tree for the two workers of the factorisation and the selected
// inversion (host/src/bundle/subtree_split.hpp): what makes running them in parallel correct is
// that the subtrees are disjoint, whole and below the top part. Checked on hand trees with a
// known answer and on random postordered trees against those invariants.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "subtree_split.hpp"

namespace gd = georef::host::bundle::detail;

namespace {

// Every node once (in the top or one subtree range); the top in descending order and made of
// ancestors of subtree nodes only; a subtree range is a whole subtree (its root's descendants).
void expect_valid(const std::vector<int>& parent, const gd::SubtreeSplit& split) {
  const auto n = static_cast<int>(parent.size());
  std::vector<int> owner(parent.size(), -2);  // -1 top, k worker
  for (const int t : split.top) {
    ASSERT_EQ(owner[t], -2) << "node " << t << " twice";
    owner[t] = -1;
  }
  EXPECT_TRUE(std::is_sorted(split.top.rbegin(), split.top.rend()));
  for (std::size_t k = 0; k < split.subtrees.size(); ++k) {
    for (const auto& [first, root] : split.subtrees[k]) {
      for (int s = first; s <= root; ++s) {
        ASSERT_EQ(owner[s], -2) << "node " << s << " twice";
        owner[s] = static_cast<int>(k);
        // Inside the range, every node's path up reaches the root without leaving it.
        int a = s;
        while (a != root) {
          a = parent[a];
          ASSERT_GE(a, first);
          ASSERT_LE(a, root);
        }
      }
      // The root's ancestors are all in the top part.
      for (int a = parent[root]; a >= 0; a = parent[a]) {
        EXPECT_EQ(owner[a], -1) << "ancestor " << a << " of subtree " << root;
      }
    }
  }
  for (int s = 0; s < n; ++s) EXPECT_NE(owner[s], -2) << "node " << s << " missing";
}

}  // namespace

TEST(SubtreeSplit, BalancedBinaryTreeSplitsAtTheRoot) {
  //        6
  //    2       5
  //  0   1   3   4
  const std::vector<int> parent{2, 2, 6, 5, 5, 6, -1};
  const std::vector<double> work(7, 1.0);
  const gd::SubtreeSplit split = gd::split_subtrees(parent, work, 2);
  expect_valid(parent, split);
  EXPECT_EQ(split.top, (std::vector<int>{6}));
  ASSERT_EQ(split.subtrees.size(), 2u);
  ASSERT_EQ(split.subtrees[0].size(), 1u);
  ASSERT_EQ(split.subtrees[1].size(), 1u);
  // Equal subtrees: the first packed is the first in the frontier of equal weight.
  std::vector<std::pair<int, int>> both{split.subtrees[0][0], split.subtrees[1][0]};
  std::sort(both.begin(), both.end());
  EXPECT_EQ(both[0], (std::pair<int, int>{0, 2}));
  EXPECT_EQ(both[1], (std::pair<int, int>{3, 5}));
}

TEST(SubtreeSplit, UnbalancedTreeGoesDeeperOnTheHeavySide) {
  //          8
  //      6       7
  //    2   5
  //  0 1  3 4       work: 7 is light, 6's subtree heavy
  const std::vector<int> parent{2, 2, 6, 5, 5, 6, 8, 8, -1};
  const std::vector<double> work{4, 4, 1, 4, 4, 1, 1, 0.5, 1};
  const gd::SubtreeSplit split = gd::split_subtrees(parent, work, 2);
  expect_valid(parent, split);
  // 8 then 6 into the top: the frontier {2, 5, 7} packs into 9 and 9.5 of 18.5.
  EXPECT_EQ(split.top, (std::vector<int>{8, 6}));
}

TEST(SubtreeSplit, OneWorkerOrNoPostorderKeepsEverythingInTheTop) {
  const std::vector<int> parent{2, 2, 6, 5, 5, 6, -1};
  const std::vector<double> work(7, 1.0);
  const gd::SubtreeSplit one = gd::split_subtrees(parent, work, 1);
  EXPECT_EQ(one.top, (std::vector<int>{6, 5, 4, 3, 2, 1, 0}));
  EXPECT_TRUE(one.subtrees.empty());
  // A parent before its child: not a postorder the ranges could describe.
  const std::vector<int> bad{-1, 0, 0};
  const gd::SubtreeSplit b = gd::split_subtrees(bad, std::vector<double>(3, 1.0), 2);
  EXPECT_EQ(b.top, (std::vector<int>{2, 1, 0}));
  // Topologically ordered but not postordered: 2's subtree is {0, 2}, with 1 (a child of 3)
  // between them; 1 is heavy, so 2's subtree stays whole in the frontier and is no range.
  const std::vector<int> interleaved{2, 3, 3, -1};
  const gd::SubtreeSplit c = gd::split_subtrees(interleaved, {1.0, 5.0, 1.0, 1.0}, 2);
  EXPECT_EQ(c.top, (std::vector<int>{3, 2, 1, 0}));
  EXPECT_TRUE(c.subtrees.empty());
}

TEST(SubtreeSplit, RandomPostorderedTreesGiveValidSplits) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    // A random tree built by postorder: each new node adopts some of the current roots.
    const int n = 1 + static_cast<int>(rng() % 200);
    std::vector<int> parent(static_cast<std::size_t>(n), -1);
    std::vector<int> roots;
    for (int s = 0; s < n; ++s) {
      const int adopt = roots.empty() ? 0 : static_cast<int>(rng() % (roots.size() + 1));
      for (int k = 0; k < adopt; ++k) {
        parent[roots.back()] = s;
        roots.pop_back();
      }
      roots.push_back(s);
    }
    std::vector<double> work(static_cast<std::size_t>(n));
    for (double& w : work) w = std::uniform_real_distribution<double>(0.0, 10.0)(rng);
    expect_valid(parent, gd::split_subtrees(parent, work, 2));
  }
}
