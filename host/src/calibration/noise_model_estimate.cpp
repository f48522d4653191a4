#include "georef/host/calibration/noise_model_estimate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numeric>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/calibration/report.hpp"

namespace georef::host::calibration {

namespace hp = host::project;

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Block = Eigen::Matrix<double, 6, 7>;  // [y X] of one image
using Params = std::vector<double>;         // log sigma of the six components

// The data in time order: node k is linked to k - 1 when `linked[k]`. The AT's errors a_k are
// modelled as a vector Gauss-Markov chain in time, a_k = Phi_k a_(k-1) + w_k, which reproduces
// each image's 6x6 covariance and the cross-covariance of consecutive images exactly; its inverse
// covariance is block-tridiagonal: D_diag (k, k) and D_off (k, k-1).
struct NoiseData {
  std::vector<double> time_s;
  std::vector<bool> linked;
  std::vector<Block> yX;  // y_k and X_k
  std::vector<Matrix6> D_diag;
  std::vector<Matrix6> D_off;  // zero where the AT's consecutive errors are taken as independent
  std::vector<Eigen::Matrix<double, 6, 1>> at_variance;  // diagonal of each image's 6x6
};

// REML log likelihood (constants dropped) of sigma (6, > 0) and the groups' T (s, >= 0).
class Likelihood {
 public:
  explicit Likelihood(const NoiseData& data) : d_(data) {
    const std::size_t n = d_.yX.size();
    L_.resize(n);
    C_.resize(n);
    W_.resize(n);
    Z_.resize(n);
    rho_.resize(n);
    sc2_.resize(n);
    // P = D^-1 [y X] and [y X]^T D^-1 [y X] do not depend on the parameters.
    P_.resize(n);
    G0_.setZero();
    for (std::size_t k = 0; k < n; ++k) {
      P_[k] = d_.D_diag[k] * d_.yX[k];
      if (k > 0) P_[k] += d_.D_off[k] * d_.yX[k - 1];
      if (k + 1 < n) P_[k] += d_.D_off[k + 1].transpose() * d_.yX[k + 1];
      G0_ += d_.yX[k].transpose() * P_[k];
    }
    off_.resize(n);
    for (std::size_t k = 0; k < n; ++k) off_[k] = k > 0 && !d_.D_off[k].isZero(0.0);
  }

  double operator()(const std::array<double, 6>& sigma, const std::array<double, 2>& T_s) {
    ++evaluations;
    constexpr double kMinusInf = -std::numeric_limits<double>::infinity();
    const std::size_t n = d_.yX.size();
    Vector6 inv_var;
    double log_det_S = 0.0;
    for (int c = 0; c < 6; ++c) {
      inv_var[c] = 1.0 / (sigma[c] * sigma[c]);
      log_det_S += 2.0 * static_cast<double>(n) * std::log(sigma[c]);
    }
    // Per node the links' rho and 1 / (1 - rho^2), per component (its group's T).
    for (std::size_t k = 0; k < n; ++k) {
      rho_[k].setZero();
      sc2_[k].setOnes();
      if (k == 0 || !d_.linked[k]) continue;
      const double dt = d_.time_s[k] - d_.time_s[k - 1];
      for (int g = 0; g < 2; ++g) {
        if (T_s[g] <= 0.0) continue;
        const double one_minus = std::max(-std::expm1(-2.0 * dt / T_s[g]), 1e-300);
        rho_[k].segment<3>(3 * g).setConstant(std::exp(-dt / T_s[g]));
        sc2_[k].segment<3>(3 * g).setConstant(1.0 / one_minus);
        log_det_S += 3.0 * std::log(one_minus);
      }
    }
    // M = S^-1 + D^-1, block-tridiagonal: factored block by block (Cholesky).
    double log_det_M = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      Matrix6 A = d_.D_diag[k];
      Vector6 diag = sc2_[k];
      if (k + 1 < n) diag += rho_[k + 1].cwiseProduct(rho_[k + 1]).cwiseProduct(sc2_[k + 1]);
      A.diagonal() += diag.cwiseProduct(inv_var);
      if (k > 0 && (off_[k] || rho_[k].any())) {
        // C_k = B_k L_(k-1)^-T, B_k = D_off_k - diag(rho_k sc_k^2 / sigma^2).
        Matrix6 B = d_.D_off[k];
        B.diagonal() -= rho_[k].cwiseProduct(sc2_[k]).cwiseProduct(inv_var);
        C_[k] = L_[k - 1].triangularView<Eigen::Lower>().solve(B.transpose()).transpose();
        A -= C_[k] * C_[k].transpose();
      } else {
        C_[k].setZero();
      }
      Eigen::LLT<Matrix6> llt(A);
      if (llt.info() != Eigen::Success) return kMinusInf;
      L_[k] = llt.matrixL();
      for (int c = 0; c < 6; ++c) log_det_M += 2.0 * std::log(L_[k](c, c));
    }
    // [y X]^T V^-1 [y X] = R^T D^-1 R - P^T M^-1 P, P = D^-1 R.
    for (std::size_t k = 0; k < n; ++k) {
      Block r = P_[k];
      if (k > 0) r -= C_[k] * W_[k - 1];
      W_[k] = L_[k].triangularView<Eigen::Lower>().solve(r);
    }
    for (std::size_t k = n; k-- > 0;) {
      Block w = W_[k];
      if (k + 1 < n) w -= C_[k + 1].transpose() * Z_[k + 1];
      Z_[k] = L_[k].transpose().triangularView<Eigen::Upper>().solve(w);
    }
    Eigen::Matrix<double, 7, 7> G = G0_;
    for (std::size_t k = 0; k < n; ++k) G -= P_[k].transpose() * Z_[k];
    const Matrix6 Q = 0.5 * (G.bottomRightCorner<6, 6>() + G.bottomRightCorner<6, 6>().transpose());
    const Vector6 q = G.block<6, 1>(1, 0);
    Eigen::LLT<Matrix6> qf(Q);
    if (qf.info() != Eigen::Success) return kMinusInf;
    double log_det_Q = 0.0;
    for (int c = 0; c < 6; ++c) log_det_Q += 2.0 * std::log(qf.matrixL()(c, c));
    const double yPy = G(0, 0) - q.dot(qf.solve(q));
    const double l = -0.5 * (log_det_S + log_det_M + log_det_Q + yPy);
    return std::isfinite(l) ? l : kMinusInf;
  }

  int evaluations = 0;

 private:
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  const NoiseData& d_;
  std::vector<Matrix6> L_, C_;
  std::vector<Block> W_, Z_, P_;
  std::vector<Vector6> rho_, sc2_;
  std::vector<bool> off_;
  Eigen::Matrix<double, 7, 7> G0_;
};

// Nelder-Mead maximisation of f over x, from x0 with initial steps `step`.
Params maximise(const std::function<double(const Params&)>& f, const Params& x0, double step,
                double* best_value) {
  const std::size_t d = x0.size();
  std::vector<Params> x(d + 1, x0);
  std::vector<double> v(d + 1);
  for (std::size_t i = 0; i < d; ++i) x[i + 1][i] += step;
  for (std::size_t i = 0; i <= d; ++i) v[i] = f(x[i]);
  const auto combine = [d](const Params& a, const Params& b, double t) {
    Params out(d);
    for (std::size_t i = 0; i < d; ++i) out[i] = a[i] + t * (b[i] - a[i]);
    return out;
  };
  std::vector<std::size_t> order(d + 1);
  for (int iteration = 0; iteration < 400 * static_cast<int>(d); ++iteration) {
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return v[a] > v[b]; });
    const std::size_t best = order[0], worst = order[d];
    double size = 0.0;
    for (std::size_t i = 0; i <= d; ++i) {
      for (std::size_t j = 0; j < d; ++j) size = std::max(size, std::abs(x[i][j] - x[best][j]));
    }
    if (v[best] - v[worst] < 1e-6 && size < 1e-3) break;
    Params centroid(d, 0.0);
    for (std::size_t i = 0; i <= d; ++i) {
      if (i == worst) continue;
      for (std::size_t j = 0; j < d; ++j) centroid[j] += x[i][j] / static_cast<double>(d);
    }
    const Params reflected = combine(centroid, x[worst], -1.0);
    const double vr = f(reflected);
    if (vr > v[best]) {
      const Params expanded = combine(centroid, x[worst], -2.0);
      const double ve = f(expanded);
      if (ve > vr) {
        x[worst] = expanded, v[worst] = ve;
      } else {
        x[worst] = reflected, v[worst] = vr;
      }
    } else if (vr > v[order[d - 1]]) {
      x[worst] = reflected, v[worst] = vr;
    } else {
      const Params contracted = combine(centroid, x[worst], vr > v[worst] ? -0.5 : 0.5);
      const double vc = f(contracted);
      if (vc > std::max(vr, v[worst])) {
        x[worst] = contracted, v[worst] = vc;
      } else {
        for (std::size_t i = 0; i <= d; ++i) {
          if (i == best) continue;
          x[i] = combine(x[best], x[i], 0.5);
          v[i] = f(x[i]);
        }
      }
    }
  }
  const auto best = static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
  *best_value = v[best];
  return x[best];
}

std::array<double, 6> sigma_of(const Params& log_sigma) {
  std::array<double, 6> s{};
  for (std::size_t c = 0; c < 6; ++c) s[c] = std::exp(log_sigma[c]);
  return s;
}

// The fit (see the header): the profile likelihood over each group's T in turn, the sigmas
// maximised at each T.
class Fit {
 public:
  using Progress = std::function<void(const std::string& line)>;
  Fit(const NoiseData& data, Progress progress)
      : data_(data), likelihood_(data), progress_(std::move(progress)) {
    const std::size_t n = data.yX.size();
    // Start: per component the RMS of the least-squares residuals, less the AT's mean variance.
    Matrix6 N = Matrix6::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t k = 0; k < n; ++k) {
      N += data.yX[k].rightCols<6>().transpose() * data.yX[k].rightCols<6>();
      b += data.yX[k].rightCols<6>().transpose() * data.yX[k].col(0);
    }
    const Eigen::Matrix<double, 6, 1> fixed = N.ldlt().solve(b);
    warm_.assign(6, 0.0);
    for (int c = 0; c < 6; ++c) {
      double ss = 0.0, at = 0.0;
      for (std::size_t k = 0; k < n; ++k) {
        const double r = data.yX[k](c, 0) - data.yX[k].row(c).tail<6>().dot(fixed);
        ss += r * r;
        at += data.at_variance[k][c];
      }
      const double var = ss / static_cast<double>(n - 6);
      const double nav = std::max(var - at / static_cast<double>(n), 0.1 * var);
      warm_[static_cast<std::size_t>(c)] = 0.5 * std::log(std::max(nav, 1e-30));
    }
    std::vector<double> spacing;
    for (std::size_t k = 1; k < n; ++k) {
      if (data.linked[k]) spacing.push_back(data.time_s[k] - data.time_s[k - 1]);
    }
    std::sort(spacing.begin(), spacing.end());
    const double median_dt = spacing.empty() ? 1.0 : spacing[spacing.size() / 2];
    const double span = std::max(data.time_s.back() - data.time_s.front(), median_dt);
    chained_ = !spacing.empty();
    T_lo_ = 0.25 * median_dt;
    T_hi_ = 3.0 * span;
  }

  // The best sigmas at T (warm-started from the last ones).
  double profile(const std::array<double, 2>& T_s, Params* log_sigma = nullptr) {
    double value = 0.0;
    const Params x = maximise([&](const Params& ls) { return likelihood_(sigma_of(ls), T_s); },
                              warm_, 0.15, &value);
    warm_ = x;
    if (log_sigma != nullptr) *log_sigma = x;
    // At most a line a second (and the first): a small block's whole fit takes a second or two.
    const auto now = std::chrono::steady_clock::now();
    if (progress_ && (!printed_ || now - last_print_ >= std::chrono::seconds(1))) {
      printed_ = true;
      last_print_ = now;
      char line[160];
      std::snprintf(line, sizeof line,
                    "noise model: T position %.1f s, attitude %.1f s: log L %.3f (%.1f s)", T_s[0],
                    T_s[1], value, std::chrono::duration<double>(now - t0_).count());
      progress_(line);
    }
    return value;
  }

  // Group g's T maximising the profile with the other group's T fixed; fills the grid.
  void search(int g) {
    grid_T_[g].clear();
    grid_value_[g].clear();
    std::array<double, 2> T = T_;
    const Params start = warm_;
    T[g] = 0.0;
    grid_T_[g].push_back(0.0);
    grid_value_[g].push_back(profile(T));
    if (chained_) {
      for (int i = 0; i < kGrid; ++i) {
        T[g] = T_lo_ * std::pow(T_hi_ / T_lo_, i / double(kGrid - 1));
        grid_T_[g].push_back(T[g]);
        grid_value_[g].push_back(profile(T));
      }
    }
    const std::vector<double>& v = grid_value_[g];
    const std::size_t best =
        static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
    double best_T = grid_T_[g][best];
    double best_value = v[best];
    if (best >= 2) {
      // Golden section on log T between the neighbours.
      double a = std::log(grid_T_[g][best - 1]);
      double c = std::log(grid_T_[g][std::min(best + 1, v.size() - 1)]);
      const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
      warm_ = start;
      for (int it = 0; it < 8 && c - a > 1e-2; ++it) {
        const double x1 = c - phi * (c - a), x2 = a + phi * (c - a);
        T[g] = std::exp(x1);
        const double v1 = profile(T);
        T[g] = std::exp(x2);
        const double v2 = profile(T);
        if (std::max(v1, v2) > best_value) {
          best_value = std::max(v1, v2);
          best_T = v1 > v2 ? std::exp(x1) : std::exp(x2);
        }
        if (v1 > v2) {
          c = x2;
        } else {
          a = x1;
        }
      }
    } else {
      best_T = 0.0;  // at the first positive T rho is exp(-4) at the median spacing: white
      best_value = v[0];
    }
    T_[g] = best_T;
    value_ = best_value;
  }

  NoiseModelEstimate run() {
    // Coordinate ascent: each group's T at the other's, the position's again at the attitude's.
    search(0);
    search(1);
    search(0);
    std::array<double, 2> T = T_;
    Params log_sigma;
    value_ = profile(T, &log_sigma);
    best_log_sigma_ = log_sigma;
    NoiseModelEstimate e;
    const std::array<double, 6> sigma = sigma_of(log_sigma);
    for (int g = 0; g < 2; ++g) {
      NoiseGroupEstimate& ge = g == 0 ? e.position : e.attitude;
      for (std::size_t c = 0; c < 3; ++c) ge.sigma[c] = sigma[3 * g + c];
      ge.correlation_time_s = T_[g];
      ge.log_likelihood = value_;
      T[g] = 0.0;
      warm_ = best_log_sigma_;
      ge.white_log_likelihood = profile(T);
      T[g] = T_[g];
      const double lr = 2.0 * (value_ - ge.white_log_likelihood);
      ge.p_white = T_[g] > 0.0 ? 0.5 * std::erfc(std::sqrt(std::max(lr, 0.0) / 2.0)) : 1.0;
      interval(g, &ge);
    }
    information(log_sigma, &e);
    e.position.evaluations = e.attitude.evaluations = likelihood_.evaluations;
    return e;
  }

 private:
  static constexpr int kGrid = 9;

  // Group g's 95 % interval of T: where the profile is within 1.92 of the maximum (the other
  // group's T at its estimate).
  void interval(int g, NoiseGroupEstimate* ge) {
    const double cut = value_ - 0.5 * 3.841458820694124;
    const std::vector<double>& Tg = grid_T_[g];
    std::array<double, 2> T = T_;
    // Each profile from the optimum's sigmas: the grid's own values, warm-started along the
    // grid, can stop short of the maximum and end the interval early.
    const auto inside = [&](double T_s) {
      T[g] = T_s;
      warm_ = best_log_sigma_;
      return profile(T) > cut;
    };
    const auto crossing = [&](double inside_T, double outside_T) {
      double a = std::log(inside_T), c = std::log(outside_T);
      for (int it = 0; it < 7; ++it) {
        const double m = 0.5 * (a + c);
        if (inside(std::exp(m))) {
          a = m;
        } else {
          c = m;
        }
      }
      return std::exp(0.5 * (a + c));
    };
    constexpr double kInf = std::numeric_limits<double>::infinity();
    // Upwards from the estimate along the grid to the first point outside.
    const double from = std::max(T_[g], Tg.size() > 1 ? Tg[1] : 0.0);
    std::size_t up = 1;
    while (up < Tg.size() && Tg[up] <= from) ++up;
    double last_in = from;
    while (up < Tg.size() && inside(Tg[up])) last_in = Tg[up++];
    ge->correlation_time_high_s = up >= Tg.size() ? kInf : crossing(last_in, Tg[up]);
    if (T_[g] <= 0.0 || inside(0.0)) {
      ge->correlation_time_low_s = 0.0;
      return;
    }
    // Downwards; below the first positive grid T the errors are white (inside(0) was not).
    std::size_t down = up;
    while (down > 1 && Tg[down - 1] >= T_[g]) --down;
    last_in = T_[g];
    while (down > 1 && inside(Tg[down - 1])) last_in = Tg[--down];
    ge->correlation_time_low_s = down <= 1 ? Tg[1] : crossing(last_in, Tg[down - 1]);
  }

  // Standard deviations from the observed information in (log sigma, log T of a correlated
  // group), by central differences.
  void information(const Params& log_sigma, NoiseModelEstimate* e) {
    std::vector<int> t_index;
    for (int g = 0; g < 2; ++g) {
      if (T_[g] > 0.0) t_index.push_back(g);
    }
    const int m = 6 + static_cast<int>(t_index.size());
    Eigen::VectorXd x0(m);
    for (int c = 0; c < 6; ++c) x0[c] = log_sigma[static_cast<std::size_t>(c)];
    for (std::size_t j = 0; j < t_index.size(); ++j) {
      x0[6 + static_cast<int>(j)] = std::log(T_[t_index[j]]);
    }
    const auto f = [&](const Eigen::VectorXd& x) {
      Params ls(6);
      for (int c = 0; c < 6; ++c) ls[static_cast<std::size_t>(c)] = x[c];
      std::array<double, 2> T{0.0, 0.0};
      for (std::size_t j = 0; j < t_index.size(); ++j) {
        T[t_index[j]] = std::exp(x[6 + static_cast<int>(j)]);
      }
      return likelihood_(sigma_of(ls), T);
    };
    const double h = 1e-3, f0 = f(x0);
    Eigen::MatrixXd H(m, m);
    for (int i = 0; i < m; ++i) {
      for (int j = i; j < m; ++j) {
        Eigen::VectorXd pp = x0, pm = x0, mp = x0, mm = x0;
        pp[i] += h, pp[j] += h;
        pm[i] += h, pm[j] -= h;
        mp[i] -= h, mp[j] += h;
        mm[i] -= h, mm[j] -= h;
        H(i, j) = i == j ? (f(pp) - 2.0 * f0 + f(mm)) / (4.0 * h * h)
                         : (f(pp) - f(pm) - f(mp) + f(mm)) / (4.0 * h * h);
        H(j, i) = H(i, j);
      }
    }
    // A sigma that REML put at ~0 (the AT's error of that component dwarfs the navigation's)
    // has a flat likelihood in log sigma: it is left out of the inversion and its standard
    // deviation is not determined (NaN).
    std::vector<int> kept;
    for (int i = 0; i < m; ++i) {
      if (-H(i, i) > 1e-6) kept.push_back(i);
    }
    const int mk = static_cast<int>(kept.size());
    Eigen::MatrixXd info(mk, mk);
    for (int a = 0; a < mk; ++a) {
      for (int b = 0; b < mk; ++b) info(a, b) = -H(kept[a], kept[b]);
    }
    Eigen::VectorXd var = Eigen::VectorXd::Constant(m, std::numeric_limits<double>::quiet_NaN());
    Eigen::LDLT<Eigen::MatrixXd> fi(info);
    if (mk > 0 && fi.info() == Eigen::Success && fi.isPositive()) {
      const Eigen::MatrixXd cov = fi.solve(Eigen::MatrixXd::Identity(mk, mk));
      for (int a = 0; a < mk; ++a) var[kept[a]] = std::max(cov(a, a), 0.0);
    }
    for (int c = 0; c < 6; ++c) {
      NoiseGroupEstimate& ge = c < 3 ? e->position : e->attitude;
      const auto k = static_cast<std::size_t>(c % 3);
      ge.sigma_sd[k] = ge.sigma[k] * std::sqrt(var[c]);
    }
    for (std::size_t j = 0; j < t_index.size(); ++j) {
      NoiseGroupEstimate& ge = t_index[j] == 0 ? e->position : e->attitude;
      const int i = 6 + static_cast<int>(j);
      ge.correlation_time_sd_s = ge.correlation_time_s * std::sqrt(var[i]);
    }
  }

  const NoiseData& data_;
  Likelihood likelihood_;
  Params warm_;
  Params best_log_sigma_;
  bool chained_ = false;
  double T_lo_ = 1.0, T_hi_ = 1.0;
  std::array<double, 2> T_{0.0, 0.0};
  double value_ = 0.0;
  std::array<std::vector<double>, 2> grid_T_, grid_value_;
  Progress progress_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_print_;
  bool printed_ = false;
};

}  // namespace

NavigationErrorModel NoiseModelEstimate::model(const NavigationErrorModel& base) const {
  NavigationErrorModel m = base;
  // Each sigma one standard deviation up: a sigma estimated low makes the method trust the
  // navigation too much, and the plug-in carries no uncertainty of its own (measured on pavia:
  // the horizontal sigmas, whose AT share is ~30 cm against 6 cm of GNSS error, scatter by
  // 2-4 cm). Where the likelihood is flat (a sigma at ~0: the data cannot tell the navigation's
  // error from the AT's) the base model's sigma stays; never below a quarter of it.
  const auto used = [&](double sigma, double sd, double base_sigma) {
    const double up = std::isfinite(sd) ? sigma + sd : std::max(sigma, base_sigma);
    return std::max(up, kSigmaFloorFraction * base_sigma);
  };
  for (std::size_t c = 0; c < 3; ++c) {
    m.sigma[c] = used(position.sigma[c], position.sigma_sd[c], base.sigma[c]);
    m.sigma[3 + c] = used(attitude.sigma[c], attitude.sigma_sd[c], base.sigma[3 + c]);
  }
  m.row_sigmas = false;
  m.correlation_time_s = position.correlation_time_s;
  m.attitude_correlation_time_s = attitude.correlation_time_s;
  return m;
}

NoiseModelEstimate estimate_noise_model(const hp::Project& project, const AtResult& at,
                                        const TwoStepResult& two_step,
                                        const NoiseModelEstimateOptions& options) {
  const bundle::Solution& s = at.solution;
  const std::size_t n = s.poses.size();
  if (n < 8) {
    throw CalibrationError("noise model estimate: the AT has " + std::to_string(n) +
                           " images; at least 8 are needed");
  }
  if (s.cov_pose.size() != n) {
    throw CalibrationError("noise model estimate: the AT has no EO covariances");
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  const auto time_of = [&](std::size_t i) { return project.images[at.at.project_image[i]].time_s; };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return time_of(a) < time_of(b); });

  NoiseData data;
  NoiseModelEstimate out;
  out.images = n;
  std::vector<Matrix6> T_of, Q_kk;  // per node: the map to y's coordinates, the AT's 6x6 there
  std::vector<const std::string*> ids;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    const std::size_t pi = at.at.project_image[i];
    const hp::Image& im = project.images[pi];
    const Matrix3d R_L_b =
        project.frame.R_L_n(im.imu.lat_rad, im.imu.lon_rad) * core::R_n_b_from_rph(im.rph);
    const double dt = k == 0 ? 0.0 : im.time_s - time_of(order[k - 1]);
    const bool linked = k > 0 && dt > 0.0 && dt <= options.max_gap_s;
    if (!linked) ++out.chains;
    data.time_s.push_back(im.time_s);
    data.linked.push_back(linked);
    const Matrix3d R_b_c_i = R_L_b.transpose() * s.poses[i].R_L_c;
    const Matrix3d M_inv = bundle::rph_rate_jacobian(im.rph) * R_b_c_i;
    Block yX = Block::Zero();
    yX.block<3, 1>(0, 0) = s.poses[i].p_c_L - project.imu_L(pi);
    yX.block<3, 1>(3, 0) = M_inv * bundle::rotation_log(two_step.R_b_c.transpose() * R_b_c_i);
    yX.block<3, 3>(0, 1) = R_L_b;
    yX.block<3, 3>(3, 4) = M_inv;
    data.yX.push_back(yX);
    Matrix6 T = Matrix6::Identity();
    T.bottomRightCorner<3, 3>() = M_inv;
    T_of.push_back(T);
    Matrix6 D = T * s.cov_pose[i] * T.transpose();
    Q_kk.push_back(0.5 * (D + D.transpose()));
    ids.push_back(&im.id);
  }
  // The AT's cross-covariance of consecutive images (6 solves per image with the AT's kept
  // factor); without the factor, or with use_at_cross_covariance off, independent images.
  std::vector<Matrix6> Q_k_prev(n, Matrix6::Zero());
  if (options.use_at_cross_covariance && s.pose_functional_covariance) {
    std::vector<std::pair<std::size_t, std::size_t>> pairs;
    for (std::size_t k = 1; k < n; ++k) {
      if (data.linked[k]) pairs.emplace_back(order[k], order[k - 1]);
    }
    if (options.progress) {
      options.progress("noise model: the AT's covariance of " + std::to_string(pairs.size()) +
                       " pairs of consecutive images");
    }
    const std::vector<Matrix6> blocks = s.pose_functional_covariance->blocks(pairs);
    std::size_t b = 0;
    for (std::size_t k = 1; k < n; ++k) {
      if (data.linked[k]) Q_k_prev[k] = T_of[k] * blocks[b++] * T_of[k - 1].transpose();
    }
    out.at_cross_covariance = true;
  }
  // The chain a_k = Phi_k a_(k-1) + w_k: Phi_k = Q(k, k-1) Q(k-1, k-1)^-1, Var(w_k) = W_k =
  // Q(k, k) - Phi_k Q(k-1, k-1) Phi_k^T; D^-1 = L^T W^-1 L, L = I - Phi below the diagonal.
  std::vector<Matrix6> Phi(n, Matrix6::Zero()), W_inv(n);
  for (std::size_t k = 0; k < n; ++k) {
    Matrix6 W = Q_kk[k];
    if (k > 0 && !Q_k_prev[k].isZero(0.0)) {
      const Matrix6 phi = Q_kk[k - 1].llt().solve(Q_k_prev[k].transpose()).transpose();
      const Matrix6 w = Q_kk[k] - phi * Q_kk[k - 1] * phi.transpose();
      Eigen::LLT<Matrix6> wf(0.5 * (w + w.transpose()));
      if (wf.info() == Eigen::Success) {
        Phi[k] = phi;
        W = 0.5 * (w + w.transpose());
      }
    }
    Eigen::LLT<Matrix6> llt(W);
    if (llt.info() != Eigen::Success) {
      throw CalibrationError("noise model estimate: the EO covariance of image '" + *ids[k] +
                             "' is not positive definite");
    }
    W_inv[k] = llt.solve(Matrix6::Identity());
    data.at_variance.push_back(Q_kk[k].diagonal());
  }
  data.D_diag.resize(n);
  data.D_off.assign(n, Matrix6::Zero());
  for (std::size_t k = 0; k < n; ++k) {
    data.D_diag[k] = W_inv[k];
    if (k + 1 < n) data.D_diag[k] += Phi[k + 1].transpose() * W_inv[k + 1] * Phi[k + 1];
    data.D_diag[k] = 0.5 * (data.D_diag[k] + data.D_diag[k].transpose()).eval();
    if (k > 0) data.D_off[k] = -W_inv[k] * Phi[k];
  }
  Fit fit(data, options.progress);
  const NoiseModelEstimate e = fit.run();
  out.position = e.position;
  out.attitude = e.attitude;
  return out;
}

std::string describe(const NoiseModelEstimate& e) {
  const auto p_text = [](double p) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2g", p);
    return std::string(buf);
  };
  const auto group = [&](const char* name, const NoiseGroupEstimate& g, bool angle) {
    const auto v = [&](double x) {
      if (std::isnan(x)) return std::string("?");
      return angle ? format_fixed(core::rad_to_mgon(x), 2) : format_fixed(x * 100.0, 2);
    };
    std::string s = std::string(name) + ": sigma " + v(g.sigma[0]) + " " + v(g.sigma[1]) + " " +
                    v(g.sigma[2]) + (angle ? " mgon" : " cm") + " (+-" + v(g.sigma_sd[0]) + " " +
                    v(g.sigma_sd[1]) + " " + v(g.sigma_sd[2]) + "), T ";
    const auto t = [](double x) {
      return std::isinf(x) ? std::string("inf") : format_fixed(x, x < 10.0 ? 1 : 0);
    };
    if (g.correlation_time_s > 0.0) {
      s += t(g.correlation_time_s) + " s (95 %: " + t(g.correlation_time_low_s) + "-" +
           t(g.correlation_time_high_s) + " s), white errors p = " + p_text(g.p_white);
    } else {
      s += "0 s, white (95 %: below " + t(g.correlation_time_high_s) + " s)";
    }
    return s;
  };
  return group("position E N U", e.position, false) + "; " +
         group("attitude roll pitch heading", e.attitude, true);
}

}  // namespace georef::host::calibration
