#include "reduced_system.hpp"

#include "subtree_split.hpp"

#include <amd.h>
#include <cholmod.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

namespace georef::host::bundle::detail {

namespace {
// A pivot below this fraction of the image's own information (the diagonal of its normal block
// before the points are eliminated) is a rank defect: that combination of its parameters would
// have a sigma > 3000 times the one its observations alone give. Exact defects do not show up as
// exact zeros: forming S and factorising a 6x6 whose other directions are weak (narrow bundles)
// leaves pivots of 1e-9 .. 1e-7 (measured: an image seeing 3 collinear points); the images of
// regular blocks have pivots > 1e-4 (measured on the test and benchmark blocks).
constexpr double kPivotTolerance = 1e-7;

// The block pattern of S as set_pattern stores it: block column k holds the sorted block rows
// slot_row[col_start[k] .. col_start[k + 1]), the diagonal last.
struct BlockPattern {
  const std::vector<std::size_t>& col_start;
  const std::vector<std::uint32_t>& slot_row;
  [[nodiscard]] std::size_t blocks() const { return col_start.size() - 1; }
};

// The candidates are compared on the block graph: the scalar factor is the block one with every
// block expanded to a dense 6x6, so block column j with cb blocks (the diagonal included) gives
// the 6 scalar columns of 6 cb - c entries, c = 0..5. The flops of the supernodal factorisation
// are taken as the sum over columns of (column count)^2. Keeps the cheapest candidate alone.
void keep_cheapest_ordering(cholmod_sparse* block_upper, std::size_t n, cholmod_common* common,
                            std::vector<std::vector<int>>* candidates) {
  common->nmethods = 1;
  common->method[0].ordering = CHOLMOD_GIVEN;
  common->postorder = 1;
  common->supernodal = CHOLMOD_SIMPLICIAL;
  std::size_t best = 0;
  double best_flops = std::numeric_limits<double>::infinity();
  for (std::size_t cand = 0; cand < candidates->size(); ++cand) {
    cholmod_factor* Lb =
        cholmod_analyze_p(block_upper, (*candidates)[cand].data(), nullptr, 0, common);
    if (Lb == nullptr) continue;
    double flops = 0.0;
    const auto* ColCount = static_cast<const int*>(Lb->ColCount);
    for (std::size_t j = 0; j < n; ++j) {
      for (int c = 0; c < 6; ++c) {
        const double count = 6.0 * ColCount[j] - c;
        flops += count * count;
      }
    }
    cholmod_free_factor(&Lb, common);
    if (flops < best_flops) {
      best_flops = flops;
      best = cand;
    }
  }
  common->supernodal = CHOLMOD_SUPERNODAL;
  if (best != 0) std::swap((*candidates)[0], (*candidates)[best]);
  candidates->resize(1);
}

// METIS nested dissection of the block graph (bp, bi: its upper triangle in CSC) as a further
// candidate, and the cheaper of the candidates kept.
void add_nested_dissection(const std::vector<int>& bp, const std::vector<int>& bi, std::size_t n,
                           cholmod_common* common, std::vector<std::vector<int>>* candidates) {
  // cholmod_metis wants the symmetric pattern with both triangles.
  cholmod_sparse* block_upper =
      cholmod_allocate_sparse(n, n, bi.size(), 1, 1, 1, CHOLMOD_PATTERN, common);
  if (block_upper == nullptr) return;
  std::copy(bp.begin(), bp.end(), static_cast<int*>(block_upper->p));
  std::copy(bi.begin(), bi.end(), static_cast<int*>(block_upper->i));
  std::vector<int> metis_perm(n);
  if (cholmod_metis(block_upper, nullptr, 0, 1, metis_perm.data(), common) &&
      common->status == CHOLMOD_OK) {
    candidates->push_back(std::move(metis_perm));
  }
  if (candidates->size() > 1) keep_cheapest_ordering(block_upper, n, common, candidates);
  cholmod_free_sparse(&block_upper, common);
}

// Fill-reducing ordering on the block graph (36x smaller than the scalar one), expanded later so
// that each image's 6 columns stay together. AMD always; from 1000 images on, METIS nested
// dissection too, and the one with fewer factorisation flops is kept (measured: equal at 2000
// images, nested dissection half the flops of AMD at 10,000; below 1000 images trying it costs
// more than it can save).
std::vector<int> block_ordering(const BlockPattern& s, cholmod_common* common) {
  const std::size_t n = s.blocks();
  std::vector<int> bp(n + 1), bi(s.slot_row.size());
  for (std::size_t k = 0; k <= n; ++k) bp[k] = static_cast<int>(s.col_start[k]);
  for (std::size_t t = 0; t < s.slot_row.size(); ++t) bi[t] = static_cast<int>(s.slot_row[t]);
  std::vector<std::vector<int>> candidates;
  std::vector<int> amd_perm(n);
  if (n > 0 && amd_order(static_cast<int>(n), bp.data(), bi.data(), amd_perm.data(), nullptr,
                         nullptr) >= AMD_OK) {
    candidates.push_back(std::move(amd_perm));
  }
  if (n >= 1000) add_nested_dissection(bp, bi, n, common, &candidates);
  if (candidates.empty()) throw std::runtime_error("bundle: no fill-reducing ordering");
  return std::move(candidates[0]);
}

// Entries of the scalar upper (or lower) triangle of S: 36 per off-diagonal block, 21 per
// diagonal one.
std::size_t scalar_triangle_nonzeros(const BlockPattern& s) {
  std::size_t nnz = 0;
  for (std::size_t k = 0; k < s.blocks(); ++k) {
    const std::size_t off = s.col_start[k + 1] - s.col_start[k] - 1;
    nnz += 36 * off + 21;
  }
  return nnz;
}

// Scalar upper-triangular CSC pattern of S, for the symbolic analysis only: column 6k+c holds
// the 6 rows of every block row i < k, then rows 6k..6k+c of the diagonal block.
cholmod_sparse* scalar_upper_pattern(const BlockPattern& s, std::size_t nnz,
                                     cholmod_common* common) {
  const std::size_t n = 6 * s.blocks();
  cholmod_sparse* upper = cholmod_allocate_sparse(n, n, nnz, /*sorted=*/1, /*packed=*/1,
                                                  /*stype=*/1, CHOLMOD_PATTERN, common);
  if (upper == nullptr) throw std::runtime_error("bundle: out of memory for the reduced system");
  auto* Up = static_cast<int*>(upper->p);
  auto* Ui = static_cast<int*>(upper->i);
  std::size_t q = 0;
  for (std::size_t k = 0; k < s.blocks(); ++k) {
    for (int c = 0; c < 6; ++c) {
      Up[6 * k + c] = static_cast<int>(q);
      for (std::size_t t = s.col_start[k]; t + 1 < s.col_start[k + 1]; ++t) {
        for (int r = 0; r < 6; ++r) Ui[q++] = static_cast<int>(6 * s.slot_row[t] + r);
      }
      for (int r = 0; r <= c; ++r) Ui[q++] = static_cast<int>(6 * k + r);
    }
  }
  Up[n] = static_cast<int>(q);
  return upper;
}

// The symbolic factorisation of S with the block ordering expanded to the scalar columns.
cholmod_factor* symbolic_factor(const BlockPattern& s, const std::vector<int>& block_perm,
                                std::size_t nnz, cholmod_common* common) {
  cholmod_sparse* upper = scalar_upper_pattern(s, nnz, common);
  common->nmethods = 1;
  common->method[0].ordering = CHOLMOD_GIVEN;
  common->postorder = 1;
  std::vector<int> perm(6 * s.blocks());
  for (std::size_t k = 0; k < s.blocks(); ++k) {
    for (int c = 0; c < 6; ++c) perm[6 * k + c] = 6 * block_perm[k] + c;
  }
  cholmod_factor* L = cholmod_analyze_p(upper, perm.data(), nullptr, 0, common);
  cholmod_free_sparse(&upper, common);
  if (L == nullptr) throw std::runtime_error("bundle: symbolic factorisation failed");
  return L;
}

// The factorisation's flops, taken as the sum over its columns of (column count)^2.
double factorization_flops(const cholmod_factor& L) {
  double flops = 0.0;
  const auto* ColCount = static_cast<const int*>(L.ColCount);
  for (std::size_t j = 0; j < L.n; ++j) flops += static_cast<double>(ColCount[j]) * ColCount[j];
  return flops;
}

// The position of every block in the factor's ordering, which keeps the 6 columns of a block
// together (L->Perm[6p + c] = 6 block(p) + c, postordering included).
std::vector<int> block_positions(const cholmod_factor& L, std::size_t n_blocks) {
  const auto* Perm = static_cast<const int*>(L.Perm);
  std::vector<int> pos(n_blocks);
  for (std::size_t p = 0; p < n_blocks; ++p) {
    for (int c = 0; c < 6; ++c) {
      if (Perm[6 * p + c] != Perm[6 * p] + c || Perm[6 * p] % 6 != 0) {
        throw std::logic_error("bundle: CHOLMOD split a block of the ordering");
      }
    }
    pos[static_cast<std::size_t>(Perm[6 * p] / 6)] = static_cast<int>(p);
  }
  return pos;
}

// The work (supernode flops, as split_subtrees weighs them) from which two workers are used.
std::atomic<double> g_min_parallel_work{ReducedCameraSystem::kDefaultMinParallelWork};

}  // namespace

void ReducedCameraSystem::set_min_parallel_work(double work) {
  g_min_parallel_work = work;
}

struct ReducedCameraSystem::Impl {
  cholmod_common common{};
  // A = tril(P S P^T), scaled: the lower triangle of the permuted matrix in CSC, the form the
  // supernodal factorisation consumes (cholmod_factorize used to transpose and permute an
  // upper-triangular S into it on every call, and allocate it anew).
  cholmod_sparse* A = nullptr;
  cholmod_factor* L = nullptr;
  std::vector<double> scale;   // S_scaled = D S D, D = diag(scale)
  std::vector<int> iperm;      // original scalar index -> position in the factor
  std::vector<int> col_super;  // factor column -> supernode
  const double* z = nullptr;   // the selected inverse (in L->x, L's supernodal layout), or null
  // Slot t = (i, k) of S lands in A's block column slot_col[t] (a permuted block index); in
  // column c of that block column its 6 rows start slot_off[t] entries after the diagonal
  // block's 6 - c (unused for a diagonal slot). slot_transposed[t]: stored as block (k, i), the
  // ordering having put block i before block k.
  std::vector<int> slot_col;
  std::vector<int> slot_off;
  std::vector<unsigned char> slot_transposed;
  // Workspace of the numeric factorisation (sized in set_pattern).
  std::vector<int> map;   // factor row -> its position in the current supernode
  std::vector<int> head;  // supernode -> first descendant that updates it next
  std::vector<int> next;  // descendant -> the next one in the same list
  std::vector<int> lpos;  // descendant -> its first row not yet used in updates
  std::vector<int> rel;   // update rows -> positions in the target supernode
  std::vector<double> C;  // one update
  double flops = 0.0;     // of the chosen ordering's factorisation
  /// The tree's split for two workers (subtree_split.hpp), computed with the symbolic factor.
  SubtreeSplit split;
  /// A worker's scratch: factor row -> position in its current supernode, update rows ->
  /// positions in the target, one update.
  struct FactorWorkspace {
    std::vector<int>& map;
    std::vector<int>& rel;
    std::vector<double>& C;
  };
  struct SecondWorkspace {
    std::vector<int> map, rel;
    std::vector<double> C;
  } second_storage;
  FactorWorkspace second_work{second_storage.map, second_storage.rel, second_storage.C};
  std::vector<int> second_head;  // the second worker's lists (supernode -> first descendant)
  /// L = chol(A) into L's supernodal layout; the factor column of a non-positive pivot, or -1.
  long numeric_factorize();
  /// Assembles supernode s from A and its descendants' updates (lists in head_of), factorises it
  /// and links it into the list of the next supernode it updates. The column of a non-positive
  /// pivot, or -1.
  long factor_supernode(int s, FactorWorkspace& w, int* head_of);
  /// A's pattern and the slots' places in it, from the blocks' positions in the ordering.
  void set_permuted_lower(const BlockPattern& s, const std::vector<int>& pos, std::size_t nnz);
  /// L's values (written by numeric_factorize) and the factorisation's workspace.
  void allocate_factor_values();
  Impl() {
    cholmod_start(&common);
    common.supernodal = CHOLMOD_SUPERNODAL;
    common.print = 0;
    common.error_handler = nullptr;
  }
  ~Impl() {
    if (L != nullptr) cholmod_free_factor(&L, &common);
    if (A != nullptr) cholmod_free_sparse(&A, &common);
    cholmod_finish(&common);
  }
};

// Left-looking supernodal Cholesky on CHOLMOD's symbolic factor (its supernodes, their rows and
// the layout of L->x), the scheme of cholmod_super_numeric without its per-supernode overhead
// (BLAS and OpenMP calls, a transposed copy of A per call): the reduced systems of two-step-corr
// (block tridiagonal plus the mount's border) are mostly 6-column supernodes of 12-18 rows, where
// that overhead was most of the time; Eigen's products (no fixed-size kernels needed) are as fast
// as the system's BLAS on the large fronts of a bundle block too.
// Supernode s is assembled from A's columns, updated by every earlier supernode d with rows in
// s's columns (d is kept in the list head[s] until then, lpos[d] its first such row), then
// factorised: L_D = chol(A_D), L_R = A_R L_D^-T.
long ReducedCameraSystem::Impl::factor_supernode(int s, FactorWorkspace& w, int* head_of) {
  using MatrixXdC = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
  using Block = Eigen::Map<MatrixXdC>;
  cholmod_factor& F = *L;
  const auto* super = static_cast<const int*>(F.super);
  const auto* pi = static_cast<const int*>(F.pi);
  const auto* px = static_cast<const int*>(F.px);
  const auto* Ls = static_cast<const int*>(F.s);
  auto* Lx = static_cast<double*>(F.x);
  const auto* Ap = static_cast<const int*>(A->p);
  const auto* Ai = static_cast<const int*>(A->i);
  const auto* Ax = static_cast<const double*>(A->x);
  const int k1 = super[s], k2 = super[s + 1], nscol = k2 - k1;
  const int nsrow = pi[s + 1] - pi[s];
  const int* rows = Ls + pi[s];
  double* Lsx = Lx + px[s];
  for (int q = 0; q < nsrow; ++q) w.map[rows[q]] = q;
  std::fill(Lsx, Lsx + static_cast<std::ptrdiff_t>(nsrow) * nscol, 0.0);
  for (int j = k1; j < k2; ++j) {
    double* col = Lsx + static_cast<std::ptrdiff_t>(j - k1) * nsrow;
    for (int p = Ap[j]; p < Ap[j + 1]; ++p) col[w.map[Ai[p]]] = Ax[p];
  }
  int d = head_of[s];
  head_of[s] = -1;
  while (d >= 0) {
    const int dnext = next[d];
    const int ndcol = super[d + 1] - super[d];
    const int ndrow = pi[d + 1] - pi[d];
    const int* drows = Ls + pi[d];
    const int p1 = lpos[d];
    int p2 = p1;
    while (p2 < ndrow && drows[p2] < k2) ++p2;
    const int ndrow1 = p2 - p1, ndrow2 = ndrow - p1;
    // C = L_d(p1:, :) L_d(p1:p2, :)^T, ndrow2 x ndrow1; only its lower trapezoid is used.
    const Eigen::Map<const MatrixXdC, 0, Eigen::OuterStride<>> Ld(Lx + px[d] + p1, ndrow2, ndcol,
                                                                  Eigen::OuterStride<>(ndrow));
    const auto c_size = static_cast<std::size_t>(ndrow2) * static_cast<std::size_t>(ndrow1);
    if (w.C.size() < c_size) w.C.resize(c_size);
    Block Cm(w.C.data(), ndrow2, ndrow1);
    Cm.topRows(ndrow1).triangularView<Eigen::Lower>() =
        Ld.topRows(ndrow1) * Ld.topRows(ndrow1).transpose();
    if (ndrow2 > ndrow1) {
      Cm.bottomRows(ndrow2 - ndrow1).noalias() =
          Ld.bottomRows(ndrow2 - ndrow1) * Ld.topRows(ndrow1).transpose();
    }
    if (w.rel.size() < static_cast<std::size_t>(ndrow2)) w.rel.resize(ndrow2);
    for (int i = 0; i < ndrow2; ++i) w.rel[i] = w.map[drows[p1 + i]];
    for (int j = 0; j < ndrow1; ++j) {
      double* col = Lsx + static_cast<std::ptrdiff_t>(drows[p1 + j] - k1) * nsrow;
      const double* c = w.C.data() + static_cast<std::ptrdiff_t>(j) * ndrow2;
      for (int i = j; i < ndrow2; ++i) col[w.rel[i]] -= c[i];
    }
    lpos[d] = p2;
    if (p2 < ndrow) {
      const int a = col_super[drows[p2]];
      next[d] = head_of[a];
      head_of[a] = d;
    }
    d = dnext;
  }
  Eigen::Map<MatrixXdC> Lsn(Lsx, nsrow, nscol);
  auto LD = Lsn.topRows(nscol);
  const Eigen::Index info = Eigen::internal::llt_inplace<double, Eigen::Lower>::blocked(LD);
  if (info >= 0) return k1 + static_cast<long>(info);
  if (nsrow > nscol) {
    auto LR = Lsn.bottomRows(nsrow - nscol);
    LD.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(LR);
    lpos[s] = nscol;
    const int a = col_super[rows[nscol]];
    next[s] = head_of[a];
    head_of[a] = s;
  }
  return -1;
}

// The disjoint subtrees of `split` first, on two workers (a supernode is updated by its
// descendants only: the subtrees need nothing from each other), then the top of the tree. A
// subtree's supernode that updates the top is left in its worker's lists, which are then merged
// into the top's. The merge orders a top supernode's updates differently from one worker's
// run: its sums agree to rounding.
long ReducedCameraSystem::Impl::numeric_factorize() {
  cholmod_factor& F = *L;
  const auto nsuper = static_cast<int>(F.nsuper);
  std::fill(head.begin(), head.end(), -1);
  FactorWorkspace main{map, rel, C};
  long minor = -1;
  if (split.subtrees.size() >= 2) {
    second_head.assign(static_cast<std::size_t>(nsuper), -1);
    long second_minor = -1;
    const auto run = [&](const std::vector<std::pair<int, int>>& ranges, FactorWorkspace& w,
                         int* head_of) {
      for (const auto& [first, root] : ranges) {
        for (int s = first; s <= root; ++s) {
          const long bad = factor_supernode(s, w, head_of);
          if (bad >= 0) return bad;
        }
      }
      return -1L;
    };
    std::thread helper([&] {
      second_work.map.assign(map.size(), -1);
      second_minor = run(split.subtrees[1], second_work, second_head.data());
    });
    minor = run(split.subtrees[0], main, head.data());
    helper.join();
    // The lowest failing column, as one worker going up the supernodes would have found first.
    if (second_minor >= 0 && (minor < 0 || second_minor < minor)) minor = second_minor;
    if (minor < 0) {
      for (int t = 0; t < nsuper; ++t) {
        for (int d = second_head[t]; d >= 0;) {
          const int dnext = next[d];
          next[d] = head[t];
          head[t] = d;
          d = dnext;
        }
      }
    }
  }
  if (minor < 0) {
    // The top in ascending order (split.top is descending): descendants before ancestors.
    for (auto it = split.top.rbegin(); it != split.top.rend(); ++it) {
      minor = factor_supernode(*it, main, head.data());
      if (minor >= 0) break;
    }
  }
  if (minor >= 0) {
    F.minor = static_cast<std::size_t>(minor);
    return minor;
  }
  F.minor = F.n;
  return -1;
}

ReducedCameraSystem::ReducedCameraSystem() : impl_(std::make_unique<Impl>()) {}
ReducedCameraSystem::~ReducedCameraSystem() = default;

void ReducedCameraSystem::set_pattern(std::vector<std::vector<std::uint32_t>> rows_of_column) {
  Impl& m = *impl_;
  m.z = nullptr;  // a new factor layout: no selected inverse any more
  factor_overwritten_ = false;
  n_ = rows_of_column.size();
  col_start_.assign(n_ + 1, 0);
  for (std::size_t k = 0; k < n_; ++k) col_start_[k + 1] = col_start_[k] + rows_of_column[k].size();
  slot_row_.resize(col_start_[n_]);
  for (std::size_t k = 0; k < n_; ++k) {
    std::copy(rows_of_column[k].begin(), rows_of_column[k].end(),
              slot_row_.begin() + static_cast<std::ptrdiff_t>(col_start_[k]));
  }
  rows_of_column.clear();
  values_.assign(slot_row_.size(), Matrix6d::Zero());

  if (m.A != nullptr) cholmod_free_sparse(&m.A, &m.common);
  if (m.L != nullptr) cholmod_free_factor(&m.L, &m.common);
  const BlockPattern pattern{col_start_, slot_row_};
  const std::size_t nnz = scalar_triangle_nonzeros(pattern);
  m.L = symbolic_factor(pattern, block_ordering(pattern, &m.common), nnz, &m.common);
  m.flops = factorization_flops(*m.L);
  m.set_permuted_lower(pattern, block_positions(*m.L, n_), nnz);
  m.allocate_factor_values();
}

// A = tril(P S P^T) with the chosen ordering: block (i, k) of S lands in block column
// min(pos(i), pos(k)) of A, transposed when pos(i) < pos(k). Block column b: each of its 6
// columns holds first the rows of the diagonal block on and below the diagonal, then the 6 rows
// of every off-diagonal block, in increasing block row -- sorted rows.
void ReducedCameraSystem::Impl::set_permuted_lower(const BlockPattern& s,
                                                   const std::vector<int>& pos, std::size_t nnz) {
  const std::size_t n_blocks = s.blocks(), n = 6 * n_blocks;
  const std::size_t slots = s.slot_row.size();
  slot_col.assign(slots, 0);
  slot_off.assign(slots, 0);
  slot_transposed.assign(slots, 0);
  // Off-diagonal blocks per block column of A, as (block row, slot), sorted.
  std::vector<std::size_t> count(n_blocks + 1, 0);
  for (std::size_t k = 0; k < n_blocks; ++k) {
    for (std::size_t t = s.col_start[k]; t + 1 < s.col_start[k + 1]; ++t) {
      const int pi_ = pos[s.slot_row[t]], pk = pos[k];
      ++count[static_cast<std::size_t>(std::min(pi_, pk)) + 1];
    }
  }
  for (std::size_t b = 0; b < n_blocks; ++b) count[b + 1] += count[b];
  std::vector<std::pair<int, std::size_t>> entries(count[n_blocks]);
  {
    std::vector<std::size_t> fill(count.begin(), count.end() - 1);
    for (std::size_t k = 0; k < n_blocks; ++k) {
      for (std::size_t t = s.col_start[k]; t + 1 < s.col_start[k + 1]; ++t) {
        const int pi_ = pos[s.slot_row[t]], pk = pos[k];
        const auto col = static_cast<std::size_t>(std::min(pi_, pk));
        entries[fill[col]++] = {std::max(pi_, pk), t};
        slot_col[t] = static_cast<int>(col);
        slot_transposed[t] = pi_ < pk ? 1 : 0;
      }
      slot_col[s.col_start[k + 1] - 1] = pos[k];
    }
  }
  A = cholmod_allocate_sparse(n, n, nnz, /*sorted=*/1, /*packed=*/1, /*stype=*/-1, CHOLMOD_REAL,
                              &common);
  if (A == nullptr) throw std::runtime_error("bundle: out of memory for the reduced system");
  auto* Ap = static_cast<int*>(A->p);
  auto* Ai = static_cast<int*>(A->i);
  std::size_t q = 0;
  for (std::size_t b = 0; b < n_blocks; ++b) {
    const auto first = entries.begin() + static_cast<std::ptrdiff_t>(count[b]);
    const auto last = entries.begin() + static_cast<std::ptrdiff_t>(count[b + 1]);
    std::sort(first, last);
    int off = 0;
    for (auto e = first; e != last; ++e, off += 6) slot_off[e->second] = off;
    for (int c = 0; c < 6; ++c) {
      Ap[6 * b + c] = static_cast<int>(q);
      for (int r = c; r < 6; ++r) Ai[q++] = static_cast<int>(6 * b + r);
      for (auto e = first; e != last; ++e) {
        for (int r = 0; r < 6; ++r) Ai[q++] = 6 * e->first + r;
      }
    }
  }
  Ap[n] = static_cast<int>(q);
  scale.assign(n, 1.0);
  iperm.assign(n, 0);
}

void ReducedCameraSystem::Impl::allocate_factor_values() {
  // The numeric factorisation writes L's values itself (numeric_factorize): allocate them.
  if (!cholmod_change_factor(CHOLMOD_REAL, /*to_ll=*/1, /*to_super=*/1, /*to_packed=*/1,
                             /*to_monotonic=*/1, L, &common) ||
      L->xtype != CHOLMOD_REAL || L->is_super == 0) {
    throw std::runtime_error("bundle: out of memory for the factor");
  }
  L->is_ll = 1;
  const std::size_t n = L->n;
  const auto nsuper = static_cast<std::size_t>(L->nsuper);
  const auto* super = static_cast<const int*>(L->super);
  col_super.assign(n, 0);
  for (std::size_t sn = 0; sn < nsuper; ++sn) {
    for (int j = super[sn]; j < super[sn + 1]; ++j)
      col_super[static_cast<std::size_t>(j)] = static_cast<int>(sn);
  }
  // The supernodal tree (a supernode's parent holds its first row below the diagonal block)
  // and its split for two workers, weighted by each supernode's flops (factorisation and
  // selected inversion alike: its triangle, its rows times its columns, its updates).
  {
    const auto* pi = static_cast<const int*>(L->pi);
    const auto* Ls = static_cast<const int*>(L->s);
    std::vector<int> parent(nsuper, -1);
    std::vector<double> work(nsuper, 0.0);
    for (std::size_t sn = 0; sn < nsuper; ++sn) {
      const int nc = super[sn + 1] - super[sn];
      const int nsrow = pi[sn + 1] - pi[sn];
      const double c = nc, r = nsrow - nc;
      work[sn] = c * (c * c + r * c + r * r);
      if (nsrow > nc) parent[sn] = col_super[static_cast<std::size_t>(Ls[pi[sn] + nc])];
    }
    // A second worker costs a thread start per call (tens of us): only for systems whose
    // factorisation takes milliseconds (the many small solves of two-step-corr's noise-model
    // estimate, of a 144-image block's Monte Carlo runs, stay on one).
    double total = 0.0;
    for (const double w : work) total += w;
    const int workers =
        total >= g_min_parallel_work.load() && std::thread::hardware_concurrency() >= 2 ? 2 : 1;
    split = split_subtrees(parent, work, workers);
  }
  map.assign(n, -1);
  head.assign(nsuper, -1);
  next.assign(nsuper, -1);
  lpos.assign(nsuper, 0);
  rel.assign(static_cast<std::size_t>(L->maxesize) + 1, 0);
  C.assign(static_cast<std::size_t>(L->maxcsize) + 1, 0.0);
}

std::size_t ReducedCameraSystem::slot(std::uint32_t i, std::uint32_t k) const {
  const auto first = slot_row_.begin() + static_cast<std::ptrdiff_t>(col_start_[k]);
  const auto last = slot_row_.begin() + static_cast<std::ptrdiff_t>(col_start_[k + 1]);
  const auto it = std::lower_bound(first, last, i);
  return static_cast<std::size_t>(it - slot_row_.begin());
}

void ReducedCameraSystem::set_zero() {
  for (Matrix6d& b : values_) b.setZero();
}

long ReducedCameraSystem::factorize(const Eigen::VectorXd* reference_diagonal) {
  Impl& m = *impl_;
  // Jacobi scaling to unit diagonal: pivots become relative, the units (m vs rad) drop out.
  for (std::size_t k = 0; k < n_; ++k) {
    const Matrix6d& d = values_[diagonal_slot(static_cast<std::uint32_t>(k))];
    for (int c = 0; c < 6; ++c) {
      if (!(d(c, c) > 0.0) || !std::isfinite(d(c, c))) return static_cast<long>(k);
      m.scale[6 * k + c] = 1.0 / std::sqrt(d(c, c));
    }
  }
  auto* Ax = static_cast<double*>(m.A->x);
  const auto* Ap = static_cast<const int*>(m.A->p);
  for (std::size_t k = 0; k < n_; ++k) {
    const std::size_t last = col_start_[k + 1] - 1;
    const double* sk = &m.scale[6 * k];
    for (std::size_t t = col_start_[k]; t < last; ++t) {
      // Entry (r, c) of block (i, k) is S(6i + r, 6k + c), scaled as in D S D.
      const Matrix6d& b = values_[t];
      const double* si = &m.scale[6 * slot_row_[t]];
      const int* col = Ap + 6 * m.slot_col[t];
      const int off = m.slot_off[t];
      if (m.slot_transposed[t] == 0) {  // A(6 pos(i) + r, 6 pos(k) + c)
        for (int c = 0; c < 6; ++c) {
          double* x = Ax + col[c] + (6 - c) + off;
          for (int r = 0; r < 6; ++r) x[r] = b(r, c) * si[r] * sk[c];
        }
      } else {  // A(6 pos(k) + c, 6 pos(i) + r)
        for (int r = 0; r < 6; ++r) {
          double* x = Ax + col[r] + (6 - r) + off;
          for (int c = 0; c < 6; ++c) x[c] = b(r, c) * si[r] * sk[c];
        }
      }
    }
    // Diagonal block: its upper triangle (r <= c) holds the values.
    const Matrix6d& b = values_[last];
    const int* col = Ap + 6 * m.slot_col[last];
    for (int r = 0; r < 6; ++r) {
      double* x = Ax + col[r];
      for (int c = r; c < 6; ++c) x[c - r] = b(r, c) * sk[r] * sk[c];
    }
  }
  const int* Perm = static_cast<const int*>(m.L->Perm);
  // The factorisation rewrites all of L->x: the selected inverse there is gone.
  factor_overwritten_ = false;
  m.z = nullptr;
  const long minor = m.numeric_factorize();
  if (minor >= 0) return Perm[minor] / 6;
  min_relative_pivot_ = std::numeric_limits<double>::infinity();
  // Vanishing pivots: L_jj^2 is the part of variable j's (unit) diagonal not explained by the
  // variables before it.
  const auto* super = static_cast<const int*>(m.L->super);
  const auto* pi = static_cast<const int*>(m.L->pi);
  const auto* px = static_cast<const int*>(m.L->px);
  const auto* Lx = static_cast<const double*>(m.L->x);
  for (std::size_t s = 0; s < m.L->nsuper; ++s) {
    const int nsrow = pi[s + 1] - pi[s];
    for (int j = super[s]; j < super[s + 1]; ++j) {
      const int c = j - super[s];
      const double l = Lx[px[s] + c * nsrow + c];
      // Unscaled pivot l^2 / scale^2 against the information the image had before the points
      // were eliminated: rounding in forming S is relative to that, not to S's own diagonal.
      const double sj = m.scale[Perm[j]];
      const double ref =
          reference_diagonal != nullptr ? (*reference_diagonal)[Perm[j]] : 1.0 / (sj * sj);
      const double relative = l * l / (sj * sj) / ref;
      min_relative_pivot_ = std::min(min_relative_pivot_, relative);
      if (!(relative > kPivotTolerance)) return Perm[j] / 6;
    }
  }
  for (std::size_t j = 0; j < m.L->n; ++j) m.iperm[Perm[j]] = static_cast<int>(j);
  return -1;
}

Eigen::VectorXd ReducedCameraSystem::solve(const Eigen::VectorXd& rhs) {
  Impl& m = *impl_;
  if (factor_overwritten_) {
    // A (the scaled S of the last factorize()) is intact: the same factor again, which the
    // selected inverse had overwritten; the inverse is then gone.
    if (m.numeric_factorize() >= 0) throw std::logic_error("bundle: refactorisation failed");
    factor_overwritten_ = false;
    m.z = nullptr;
  }
  const std::size_t n = 6 * n_;
  cholmod_dense* b = cholmod_allocate_dense(n, 1, n, CHOLMOD_REAL, &m.common);
  auto* bx = static_cast<double*>(b->x);
  for (std::size_t j = 0; j < n; ++j) bx[j] = rhs[static_cast<Eigen::Index>(j)] * m.scale[j];
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, m.L, b, &m.common);
  Eigen::VectorXd out(static_cast<Eigen::Index>(n));
  const auto* xx = static_cast<const double*>(x->x);
  for (std::size_t j = 0; j < n; ++j) out[static_cast<Eigen::Index>(j)] = xx[j] * m.scale[j];
  cholmod_free_dense(&x, &m.common);
  cholmod_free_dense(&b, &m.common);
  return out;
}

// Takahashi's recursion on the supernodal factor, S = L L^T, Z = S^-1 (permuted and scaled).
// For supernode s with diagonal block L_D (nc x nc) and the rows below it L_R (nr x nc, rows R):
//   Y = L_R L_D^-1,  Z_RD = -Z_RR Y,  Z_DD = L_D^-T L_D^-1 - Y^T Z_RD.
// Z_RR is in the pattern of later supernodes (the rows of s that fall into an ancestor s' are
// rows of s' -- the property the supernodal factorisation itself relies on), so processing the
// supernodes from last to first has it ready. The cost is of the order of the factorisation's.
// In place, supernode s's Z overwrites its L once L_D and L_R are copied (LD, Y): the supernodes
// after it, whose Z it reads, hold Z already, and nothing reads their L any more.
void ReducedCameraSystem::compute_selected_inverse() {
  Impl& m = *impl_;
  const cholmod_factor& L = *m.L;
  const auto nsuper = static_cast<int>(L.nsuper);
  const auto* super = static_cast<const int*>(L.super);
  const auto* pi = static_cast<const int*>(L.pi);
  const auto* px = static_cast<const int*>(L.px);
  const auto* Ls = static_cast<const int*>(L.s);
  const auto* Lx = static_cast<const double*>(L.x);
  if (factor_overwritten_) throw std::logic_error("bundle: selected inversion without a factor");
  // The gather and inverse_block's search rely on CHOLMOD's sorted supernode rows.
  for (int s = 0; s < nsuper; ++s) {
    const int* rows = Ls + pi[s];
    if (!std::is_sorted(rows, rows + (pi[s + 1] - pi[s]))) {
      throw std::logic_error("bundle: CHOLMOD supernode rows not sorted");
    }
  }
  // Every entry of Z is written below (each supernode's Z_DD and Z_RD).
  auto* z = static_cast<double*>(L.x);
  factor_overwritten_ = true;
  m.z = z;

  using MatrixXdC = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
  // Workspace for Z_RR, Y and Z_RD, allocated once per worker (large supernodes' temporaries
  // were each a fresh mmap and its page faults), sized for the supernodes it gets.
  struct Workspace {
    std::vector<double> zrr, y, zrd;
    std::vector<int> map;
    void fit(std::size_t nr, std::size_t nc) {
      if (zrr.size() < nr * nr) zrr.resize(nr * nr);
      if (y.size() < nr * nc) y.resize(nr * nc);
      if (zrd.size() < nr * nc) zrd.resize(nr * nc);
      if (map.size() < nr + 1) map.resize(nr + 1);
    }
  };
  const auto fit_for = [&](Workspace& w, int s) {
    const int nc = super[s + 1] - super[s];
    w.fit(static_cast<std::size_t>(pi[s + 1] - pi[s] - nc), static_cast<std::size_t>(nc));
  };
  const auto invert = [&](int s, Workspace& w) {
    const int nc = super[s + 1] - super[s];
    const int nsrow = pi[s + 1] - pi[s];
    const int nr = nsrow - nc;
    const int* rows = Ls + pi[s];
    const Eigen::Map<const MatrixXdC> Lsn(Lx + px[s], nsrow, nc);
    Eigen::Map<MatrixXdC> Zs(z + px[s], nsrow, nc);
    const MatrixXdC LD = Lsn.topRows(nc);
    const MatrixXdC Linv = LD.triangularView<Eigen::Lower>().solve(MatrixXdC::Identity(nc, nc));
    MatrixXdC ZDD = Linv.transpose() * Linv;
    if (nr > 0) {
      Eigen::Map<MatrixXdC> Y(w.y.data(), nr, nc);
      Y = Lsn.bottomRows(nr);
      LD.triangularView<Eigen::Lower>().solveInPlace<Eigen::OnTheRight>(Y);
      // Gather the lower triangle of Z_RR (symmetric) from the supernodes holding R's columns:
      // the rows R[b..] are rows of the supernode sp holding column R[b] (and sorted, like sp's
      // rows), so their positions there are found once for all of R's columns in sp.
      Eigen::Map<MatrixXdC> ZRR(w.zrr.data(), nr, nr);
      const int* R = rows + nc;
      int b = 0;
      while (b < nr) {
        const int sp = m.col_super[R[b]];
        const int k1 = super[sp], k2 = super[sp + 1];
        const int nsrow_p = pi[sp + 1] - pi[sp];
        const int* rows_p = Ls + pi[sp];
        int q = R[b] - k1;
        for (int a = b; a < nr; ++a) {
          q = static_cast<int>(std::lower_bound(rows_p + q, rows_p + nsrow_p, R[a]) - rows_p);
          w.map[a] = q;
        }
        const double* Zp = z + px[sp];
        int e = b;
        while (e < nr && R[e] < k2) {
          const double* zcol = Zp + static_cast<std::ptrdiff_t>(R[e] - k1) * nsrow_p;
          for (int a = e; a < nr; ++a) ZRR(a, e) = zcol[w.map[a]];
          ++e;
        }
        b = e;
      }
      Eigen::Map<MatrixXdC> ZRD(w.zrd.data(), nr, nc);
      ZRD.setZero();
      ZRD.noalias() -= ZRR.selfadjointView<Eigen::Lower>() * Y;
      ZDD.noalias() -= Y.transpose() * ZRD;
      Zs.bottomRows(nr) = ZRD;
    }
    Zs.topRows(nc) = 0.5 * (ZDD + ZDD.transpose());
  };

  // The top of the tree first, then its disjoint subtrees on two workers: a supernode reads the
  // Z of its ancestors only, so the subtrees need nothing from each other. Each supernode's
  // arithmetic is the same whichever worker does it: the result does not depend on the split.
  const SubtreeSplit& split = m.split;
  Workspace main;
  for (const int s : split.top) fit_for(main, s);
  for (const int s : split.top) invert(s, main);
  const auto run_subtrees = [&](const std::vector<std::pair<int, int>>& ranges, Workspace& w) {
    for (const auto& [first, root] : ranges) {
      for (int s = first; s <= root; ++s) fit_for(w, s);
    }
    for (const auto& [first, root] : ranges) {
      for (int s = root; s >= first; --s) invert(s, w);
    }
  };
  if (split.subtrees.size() < 2) return;
  Workspace second;
  std::thread helper([&] { run_subtrees(split.subtrees[1], second); });
  run_subtrees(split.subtrees[0], main);
  helper.join();
}

Matrix6d ReducedCameraSystem::inverse_block(std::uint32_t i, std::uint32_t k) const {
  const Impl& m = *impl_;
  if (m.z == nullptr) throw std::logic_error("bundle: inverse_block() without a selected inverse");
  const cholmod_factor& L = *m.L;
  const auto* super = static_cast<const int*>(L.super);
  const auto* pi = static_cast<const int*>(L.pi);
  const auto* px = static_cast<const int*>(L.px);
  const auto* Ls = static_cast<const int*>(L.s);
  const auto value = [&](int a, int b) {  // Z(a, b) in factor positions
    if (a < b) std::swap(a, b);
    const int s = m.col_super[b];
    const int nc = super[s + 1] - super[s];
    const int nsrow = pi[s + 1] - pi[s];
    int pos;
    if (a < super[s + 1]) {
      pos = a - super[s];
    } else {
      const int* first = Ls + pi[s] + nc;
      const int* last = Ls + pi[s] + nsrow;
      pos = static_cast<int>(std::lower_bound(first, last, a) - (Ls + pi[s]));
    }
    return m.z[px[s] + static_cast<std::size_t>(b - super[s]) * nsrow + pos];
  };
  Matrix6d out;
  for (int c = 0; c < 6; ++c) {
    const int col = m.iperm[6 * k + c];
    for (int r = 0; r < 6; ++r) {
      const int row = m.iperm[6 * i + r];
      out(r, c) = value(row, col) * m.scale[6 * i + r] * m.scale[6 * k + c];
    }
  }
  return out;
}

double ReducedCameraSystem::factor_nonzeros() const {
  return impl_->L != nullptr ? static_cast<double>(impl_->L->xsize) : 0.0;
}
double ReducedCameraSystem::factor_flops() const {
  return impl_->flops;
}

}  // namespace georef::host::bundle::detail
