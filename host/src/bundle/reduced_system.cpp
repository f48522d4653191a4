#include "reduced_system.hpp"

#include <amd.h>
#include <cholmod.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace georef::host::bundle::detail {

namespace {
// A pivot below this fraction of the image's own information (the diagonal of its normal block
// before the points are eliminated) is a rank defect: that combination of its parameters would
// have a sigma > 3000 times the one its observations alone give. Exact defects do not show up as
// exact zeros: forming S and factorising a 6x6 whose other directions are weak (narrow bundles)
// leaves pivots of 1e-9 .. 1e-7 (measured: an image seeing 3 collinear points); the images of
// regular blocks have pivots > 1e-4 (measured on the test and benchmark blocks).
constexpr double kPivotTolerance = 1e-7;
}  // namespace

struct ReducedCameraSystem::Impl {
  cholmod_common common{};
  cholmod_sparse* A = nullptr;
  cholmod_factor* L = nullptr;
  std::vector<double> scale;   // S_scaled = D S D, D = diag(scale)
  std::vector<int> iperm;      // original scalar index -> position in the factor
  std::vector<int> col_super;  // factor column -> supernode
  std::vector<double> Z;       // selected inverse, in L's supernodal layout
  double flops = 0.0;          // of the chosen ordering's factorisation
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

ReducedCameraSystem::ReducedCameraSystem() : impl_(std::make_unique<Impl>()) {}
ReducedCameraSystem::~ReducedCameraSystem() = default;

void ReducedCameraSystem::set_pattern(std::vector<std::vector<std::uint32_t>> rows_of_column) {
  Impl& m = *impl_;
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

  // Scalar upper-triangular CSC pattern: column 6k+c holds the 6 rows of every block row i < k,
  // then rows 6k..6k+c of the diagonal block.
  const std::size_t n = 6 * n_;
  std::size_t nnz = 0;
  for (std::size_t k = 0; k < n_; ++k) {
    const std::size_t off = col_start_[k + 1] - col_start_[k] - 1;
    nnz += 36 * off + 21;
  }
  if (m.A != nullptr) cholmod_free_sparse(&m.A, &m.common);
  if (m.L != nullptr) cholmod_free_factor(&m.L, &m.common);
  m.A = cholmod_allocate_sparse(n, n, nnz, /*sorted=*/1, /*packed=*/1, /*stype=*/1, CHOLMOD_REAL,
                                &m.common);
  if (m.A == nullptr) throw std::runtime_error("bundle: out of memory for the reduced system");
  auto* Ap = static_cast<int*>(m.A->p);
  auto* Ai = static_cast<int*>(m.A->i);
  std::size_t q = 0;
  for (std::size_t k = 0; k < n_; ++k) {
    for (int c = 0; c < 6; ++c) {
      Ap[6 * k + c] = static_cast<int>(q);
      for (std::size_t t = col_start_[k]; t + 1 < col_start_[k + 1]; ++t) {
        for (int r = 0; r < 6; ++r) Ai[q++] = static_cast<int>(6 * slot_row_[t] + r);
      }
      for (int r = 0; r <= c; ++r) Ai[q++] = static_cast<int>(6 * k + r);
    }
  }
  Ap[n] = static_cast<int>(q);

  // Fill-reducing ordering on the block graph (36x smaller than the scalar one), expanded so
  // that each image's 6 columns stay together. AMD always; from 1000 images on, METIS nested
  // dissection too, and the one with fewer factorisation flops is kept (measured: equal at 2000
  // images, nested dissection half the flops of AMD at 10,000; below 1000 images trying it costs
  // more than it can save).
  std::vector<int> bp(n_ + 1), bi(slot_row_.size());
  for (std::size_t k = 0; k <= n_; ++k) bp[k] = static_cast<int>(col_start_[k]);
  for (std::size_t t = 0; t < slot_row_.size(); ++t) bi[t] = static_cast<int>(slot_row_[t]);
  std::vector<std::vector<int>> candidates;
  std::vector<int> amd_perm(n_);
  if (n_ > 0 && amd_order(static_cast<int>(n_), bp.data(), bi.data(), amd_perm.data(), nullptr,
                          nullptr) >= AMD_OK) {
    candidates.push_back(std::move(amd_perm));
  }
  if (n_ >= 1000) {
    // cholmod_metis wants the symmetric pattern with both triangles.
    cholmod_sparse* upper =
        cholmod_allocate_sparse(n_, n_, slot_row_.size(), 1, 1, 1, CHOLMOD_PATTERN, &m.common);
    if (upper != nullptr) {
      std::copy(bp.begin(), bp.end(), static_cast<int*>(upper->p));
      std::copy(bi.begin(), bi.end(), static_cast<int*>(upper->i));
      std::vector<int> metis_perm(n_);
      if (cholmod_metis(upper, nullptr, 0, 1, metis_perm.data(), &m.common) &&
          m.common.status == CHOLMOD_OK) {
        candidates.push_back(std::move(metis_perm));
      }
      cholmod_free_sparse(&upper, &m.common);
    }
  }
  if (candidates.empty()) throw std::runtime_error("bundle: no fill-reducing ordering");
  m.common.nmethods = 1;
  m.common.method[0].ordering = CHOLMOD_GIVEN;
  m.common.postorder = 1;
  double best_flops = std::numeric_limits<double>::infinity();
  std::vector<int> perm(n);
  for (const std::vector<int>& block_perm : candidates) {
    for (std::size_t k = 0; k < n_; ++k) {
      for (int c = 0; c < 6; ++c) perm[6 * k + c] = 6 * block_perm[k] + c;
    }
    cholmod_factor* L = cholmod_analyze_p(m.A, perm.data(), nullptr, 0, &m.common);
    if (L == nullptr) continue;
    // Flops of the supernodal factorisation: sum over columns of (column count)^2.
    double flops = 0.0;
    const auto* ColCount = static_cast<const int*>(L->ColCount);
    for (std::size_t j = 0; j < n; ++j) flops += static_cast<double>(ColCount[j]) * ColCount[j];
    if (flops < best_flops) {
      best_flops = flops;
      if (m.L != nullptr) cholmod_free_factor(&m.L, &m.common);
      m.L = L;
      m.flops = flops;
    } else {
      cholmod_free_factor(&L, &m.common);
    }
  }
  if (m.L == nullptr) throw std::runtime_error("bundle: symbolic factorisation failed");
  m.scale.assign(n, 1.0);
  m.iperm.assign(n, 0);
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
    const std::size_t first = col_start_[k], last = col_start_[k + 1];
    for (int c = 0; c < 6; ++c) {
      const double sc = m.scale[6 * k + c];
      double* x = Ax + Ap[6 * k + c];
      for (std::size_t t = first; t + 1 < last; ++t) {
        const Matrix6d& b = values_[t];
        const double* sr = &m.scale[6 * slot_row_[t]];
        for (int r = 0; r < 6; ++r) *x++ = b(r, c) * sr[r] * sc;
      }
      const Matrix6d& b = values_[last - 1];
      const double* sr = &m.scale[6 * k];
      for (int r = 0; r <= c; ++r) *x++ = b(r, c) * sr[r] * sc;
    }
  }
  cholmod_factorize(m.A, m.L, &m.common);
  const int* Perm = static_cast<const int*>(m.L->Perm);
  if (m.common.status == CHOLMOD_NOT_POSDEF || m.L->minor < m.L->n) {
    return Perm[m.L->minor] / 6;
  }
  if (m.common.status < CHOLMOD_OK)
    throw std::runtime_error("bundle: CHOLMOD factorisation failed");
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
void ReducedCameraSystem::compute_selected_inverse() {
  Impl& m = *impl_;
  const cholmod_factor& L = *m.L;
  const auto nsuper = static_cast<int>(L.nsuper);
  const auto* super = static_cast<const int*>(L.super);
  const auto* pi = static_cast<const int*>(L.pi);
  const auto* px = static_cast<const int*>(L.px);
  const auto* Ls = static_cast<const int*>(L.s);
  const auto* Lx = static_cast<const double*>(L.x);
  m.Z.assign(L.xsize, 0.0);
  m.col_super.assign(L.n, 0);
  for (int s = 0; s < nsuper; ++s) {
    for (int j = super[s]; j < super[s + 1]; ++j) m.col_super[j] = s;
  }
  std::vector<int> map(L.n, -1);
  using MatrixXdC = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
  for (int s = nsuper - 1; s >= 0; --s) {
    const int nc = super[s + 1] - super[s];
    const int nsrow = pi[s + 1] - pi[s];
    const int nr = nsrow - nc;
    const int* rows = Ls + pi[s];
    // The gather and inverse_block's search rely on CHOLMOD's sorted supernode rows.
    if (!std::is_sorted(rows, rows + nsrow)) {
      throw std::logic_error("bundle: CHOLMOD supernode rows not sorted");
    }
    const Eigen::Map<const MatrixXdC> Lsn(Lx + px[s], nsrow, nc);
    Eigen::Map<MatrixXdC> Zs(m.Z.data() + px[s], nsrow, nc);
    const MatrixXdC LD = Lsn.topRows(nc);
    const MatrixXdC Linv = LD.triangularView<Eigen::Lower>().solve(MatrixXdC::Identity(nc, nc));
    MatrixXdC ZDD = Linv.transpose() * Linv;
    if (nr > 0) {
      MatrixXdC Y = Lsn.bottomRows(nr);
      LD.triangularView<Eigen::Lower>().solveInPlace<Eigen::OnTheRight>(Y);
      // Gather Z_RR (symmetric) from the supernodes holding R's columns.
      MatrixXdC ZRR(nr, nr);
      const int* R = rows + nc;
      int b = 0;
      while (b < nr) {
        const int sp = m.col_super[R[b]];
        const int k1 = super[sp], k2 = super[sp + 1];
        const int nsrow_p = pi[sp + 1] - pi[sp];
        const int* rows_p = Ls + pi[sp];
        for (int q = 0; q < nsrow_p; ++q) map[rows_p[q]] = q;
        const double* Zp = m.Z.data() + px[sp];
        int e = b;
        while (e < nr && R[e] < k2) {
          const double* zcol = Zp + static_cast<std::ptrdiff_t>(R[e] - k1) * nsrow_p;
          for (int a = e; a < nr; ++a) {
            const double v = zcol[map[R[a]]];
            ZRR(a, e) = v;
            ZRR(e, a) = v;
          }
          ++e;
        }
        for (int q = 0; q < nsrow_p; ++q) map[rows_p[q]] = -1;
        b = e;
      }
      MatrixXdC ZRD = -(ZRR * Y);
      ZDD.noalias() -= Y.transpose() * ZRD;
      Zs.bottomRows(nr) = ZRD;
    }
    Zs.topRows(nc) = 0.5 * (ZDD + ZDD.transpose());
  }
}

Matrix6d ReducedCameraSystem::inverse_block(std::uint32_t i, std::uint32_t k) const {
  const Impl& m = *impl_;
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
    return m.Z[px[s] + static_cast<std::size_t>(b - super[s]) * nsrow + pos];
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
