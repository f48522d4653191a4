// The reduced camera system S (6N x 6N, the normal matrix after the points are eliminated), its
// supernodal sparse Cholesky factor (CHOLMOD) and the selected inverse of S on the factor's
// pattern (private to the library; see docs/adjustment.md).
//
// Storage: S is block-sparse with 6x6 blocks; block column k holds the sorted block rows i <= k
// (the upper triangle, diagonal last) -- the "slots". The caller fills the slots, then
// factorize() scales S to unit diagonal, copies it into the lower triangle of the permuted matrix
// (CSC, places computed once) and factorises it with a left-looking supernodal Cholesky on
// CHOLMOD's symbolic factor, with a fill-reducing ordering computed once (AMD on the block graph,
// and METIS from 1000 blocks on).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "georef/host/bundle/pose.hpp"

namespace georef::host::bundle::detail {

class ReducedCameraSystem {
 public:
  ReducedCameraSystem();
  ~ReducedCameraSystem();
  ReducedCameraSystem(const ReducedCameraSystem&) = delete;
  ReducedCameraSystem& operator=(const ReducedCameraSystem&) = delete;

  /// rows_of_column[k]: the block rows i <= k of block column k, sorted, including k itself.
  /// Computes the ordering and the symbolic factorisation.
  void set_pattern(std::vector<std::vector<std::uint32_t>> rows_of_column);

  [[nodiscard]] std::size_t blocks() const { return n_; }
  /// Slot of block (i, k), i <= k, which must be in the pattern.
  [[nodiscard]] std::size_t slot(std::uint32_t i, std::uint32_t k) const;
  [[nodiscard]] std::size_t diagonal_slot(std::uint32_t k) const { return col_start_[k + 1] - 1; }
  Matrix6d& block(std::size_t slot) { return values_[slot]; }
  void set_zero();

  /// Factorises the current S. Returns -1 on success, else the block (image) whose pivot is
  /// non-positive or vanishes: below kPivotTolerance of reference_diagonal (the image's own
  /// information before the points were eliminated; S's diagonal when null).
  long factorize(const Eigen::VectorXd* reference_diagonal = nullptr);
  /// Solves S x = rhs with the last factorisation (factorised again from the same S first when a
  /// selected inversion has overwritten it).
  [[nodiscard]] Eigen::VectorXd solve(const Eigen::VectorXd& rhs);

  /// Selected inversion (Takahashi recursion, supernodal) of the last factorisation: every entry of
  /// S^-1 on the pattern of the factor, which contains every block of S. It overwrites the factor
  /// (the two are as large: 0.3 GB each at 10,000 images); a later solve() factorises S again.
  void compute_selected_inverse();
  /// Block (i, k) of S^-1 (rows of block i, columns of block k); (i, k) must be in S's pattern.
  [[nodiscard]] Matrix6d inverse_block(std::uint32_t i, std::uint32_t k) const;

  /// Systems whose factorisation weighs at least this (supernode flops) use two workers when the
  /// machine has two cores (set_pattern decides); below it a thread start would cost more than
  /// it saves. Tests lower it to run the two-worker path on small blocks. Process-wide.
  static constexpr double kDefaultMinParallelWork = 2e7;
  static void set_min_parallel_work(double work);

  /// Figures of the factor, for the benchmark and the docs.
  [[nodiscard]] double factor_nonzeros() const;
  [[nodiscard]] double factor_flops() const;
  /// Smallest pivot of the last factorisation relative to its reference diagonal.
  [[nodiscard]] double min_relative_pivot() const { return min_relative_pivot_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t n_ = 0;
  std::vector<std::size_t> col_start_;
  std::vector<std::uint32_t> slot_row_;
  std::vector<Matrix6d> values_;
  double min_relative_pivot_ = 0.0;
  bool factor_overwritten_ = false;  ///< by the selected inverse
};

}  // namespace georef::host::bundle::detail
