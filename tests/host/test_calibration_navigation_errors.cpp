// The shared navigation error model (calibration/navigation_errors.hpp) and the navigation
// observation of the adjustment (bundle/navigation.hpp): whitening against the dense
// Gauss-Markov covariance exp(-|dt| / T), chain breaks, the per-row sigmas, invalid input; the
// navigation error's Jacobians against central differences.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "georef/core/rotation.hpp"
#include "georef/core/units.hpp"
#include "georef/host/bundle/navigation.hpp"
#include "georef/host/bundle/pose.hpp"
#include "georef/host/calibration/at.hpp"
#include "georef/host/calibration/navigation_errors.hpp"

namespace hc = georef::host::calibration;
namespace hp = georef::host::project;
namespace gb = georef::host::bundle;
namespace core = georef::core;

namespace {

// Irregular exposure times (s), deliberately not sorted, with a 70 s gap between 12.5 and 82.5.
const std::vector<double> kTimes{3.1, 0.0, 12.5, 0.7, 3.2, 82.5, 8.0, 84.0, 95.0};
// Per-item sigmas (one scalar component): the whitening divides each item by its own sigma.
const std::vector<double> kSigmas{0.06, 0.05, 0.08, 0.07, 0.06, 0.09, 0.04, 0.06, 0.05};

// The dense covariance of the scalars: sigma_i sigma_j exp(-|t_i - t_j| / T) inside a recording
// (chain id from the caller), 0 across.
Eigen::MatrixXd dense_covariance(const std::vector<double>& t, const std::vector<double>& s,
                                 const std::vector<int>& chain, double T) {
  const int n = static_cast<int>(t.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (chain[i] != chain[j]) continue;
      C(i, j) = s[i] * s[j] * std::exp(-std::abs(t[i] - t[j]) / T);
    }
  }
  return C;
}

// The whitening matrix of the links: row k is r_k = scale (u_item - rho u_previous), u = e / sigma.
Eigen::MatrixXd whitening(const std::vector<hc::ChainLink>& links, const std::vector<double>& s) {
  const int n = static_cast<int>(links.size());
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    const hc::ChainLink& l = links[k];
    W(k, static_cast<int>(l.item)) = l.scale / s[l.item];
    if (l.previous != hc::ChainLink::npos) {
      W(k, static_cast<int>(l.previous)) = -l.scale * l.rho / s[l.previous];
    }
  }
  return W;
}

}  // namespace

// Position and attitude groups with their own T: each link's rho per group, exp(-dt / T) of its
// own T; a white group (T = 0) links with rho 0 (the chain goes on for the other group).
TEST(NavigationErrors, GroupsWithCorrelationTimesOfTheirOwn) {
  hc::NavigationErrorModel m;
  m.correlation_time_s = 100.0;
  m.attitude_correlation_time_s = 300.0;
  const std::vector<hc::ChainLink> links = hc::navigation_chains(kTimes, m);
  for (std::size_t k = 1; k < links.size(); ++k) {
    const double dt = kTimes[links[k].item] - kTimes[links[k].previous];
    EXPECT_NEAR(links[k].rho_of(0), std::exp(-dt / 100.0), 1e-15);
    EXPECT_NEAR(links[k].rho_of(5), std::exp(-dt / 300.0), 1e-15);
    EXPECT_NEAR(links[k].scale_of(4), 1.0 / std::sqrt(1.0 - std::exp(-2.0 * dt / 300.0)),
                1e-12 * links[k].scale_of(4));
    EXPECT_EQ(hc::rho_of_link(links[k])[2], links[k].rho);
    EXPECT_EQ(hc::rho_of_link(links[k])[3], links[k].attitude_rho);
  }
  EXPECT_NEAR(hc::navigation_correlation(30.0, m, 1), std::exp(-0.3), 1e-15);
  EXPECT_NEAR(hc::navigation_correlation(30.0, m, 4), std::exp(-0.1), 1e-15);
  // White positions, correlated attitude: still one chain, positions with rho 0.
  m.correlation_time_s = 0.0;
  const std::vector<hc::ChainLink> half = hc::navigation_chains(kTimes, m);
  for (std::size_t k = 1; k < half.size(); ++k) {
    EXPECT_NE(half[k].previous, hc::ChainLink::npos);
    EXPECT_EQ(half[k].rho, 0.0);
    EXPECT_EQ(half[k].scale, 1.0);
    EXPECT_GT(half[k].attitude_rho, 0.0);
  }
  m.attitude_correlation_time_s = -1.0;
  EXPECT_NE(hc::check(m).find("attitude_correlation_time_s"), std::string::npos);
}

// One chain (no gap limit): W C W^T = I, links in time order, each link's previous the item just
// before it in time.
TEST(NavigationErrors, WhitenedChainHasUnitCovariance) {
  for (const double T : {0.5, 5.0, 600.0}) {
    hc::NavigationErrorModel m;
    m.correlation_time_s = T;
    const std::vector<hc::ChainLink> links = hc::navigation_chains(kTimes, m);
    ASSERT_EQ(links.size(), kTimes.size());
    for (std::size_t k = 1; k < links.size(); ++k) {
      EXPECT_LT(kTimes[links[k - 1].item], kTimes[links[k].item]);
      EXPECT_EQ(links[k].previous, links[k - 1].item);
      const double dt = kTimes[links[k].item] - kTimes[links[k].previous];
      EXPECT_NEAR(links[k].rho, std::exp(-dt / T), 1e-15);
      EXPECT_NEAR(links[k].scale, 1.0 / std::sqrt(1.0 - links[k].rho * links[k].rho),
                  1e-12 * links[k].scale);
    }
    EXPECT_EQ(links[0].previous, hc::ChainLink::npos);
    EXPECT_EQ(links[0].rho, 0.0);
    EXPECT_EQ(links[0].scale, 1.0);
    const Eigen::MatrixXd C =
        dense_covariance(kTimes, kSigmas, std::vector<int>(kTimes.size(), 0), T);
    const Eigen::MatrixXd W = whitening(links, kSigmas);
    const double err = (W * C * W.transpose() - Eigen::MatrixXd::Identity(C.rows(), C.cols()))
                           .cwiseAbs()
                           .maxCoeff();
    std::printf("T = %g s: max |W C W^T - I| = %.2e\n", T, err);
    // The largest scale is 1/sqrt(1 - exp(-0.2 / 600)) ~ 55 at T = 600 s (items 0.1 s apart):
    // rounding in W C W^T grows with scale^2 ~ 3e3, so 1e-12 is ~1e3 ulps.
    EXPECT_LT(err, 1e-12);
  }
}

// A gap longer than max_gap_s starts a new chain; the whitening is then the identity's square
// root of the block-diagonal covariance.
TEST(NavigationErrors, GapStartsNewChain) {
  hc::NavigationErrorModel m;
  m.correlation_time_s = 30.0;
  m.max_gap_s = 60.0;  // the 70 s gap (12.5 -> 82.5) breaks, the 11 s one (84 -> 95) does not
  const std::vector<hc::ChainLink> links = hc::navigation_chains(kTimes, m);
  std::vector<int> chain(kTimes.size(), 0);
  int starts = 0;
  for (const hc::ChainLink& l : links) {
    if (l.previous == hc::ChainLink::npos) {
      ++starts;
      EXPECT_EQ(l.rho, 0.0);
      EXPECT_EQ(l.scale, 1.0);
    }
    chain[l.item] = starts - 1;
  }
  EXPECT_EQ(starts, 2);
  EXPECT_EQ(chain[5], 1);  // 82.5 s starts the second chain
  EXPECT_EQ(chain[2], 0);  // 12.5 s ends the first
  const Eigen::MatrixXd C = dense_covariance(kTimes, kSigmas, chain, m.correlation_time_s);
  const Eigen::MatrixXd W = whitening(links, kSigmas);
  EXPECT_LT(
      (W * C * W.transpose() - Eigen::MatrixXd::Identity(C.rows(), C.cols())).cwiseAbs().maxCoeff(),
      1e-12);
  // Exactly at the limit the chain holds (dt > max_gap_s breaks it).
  m.max_gap_s = 70.0;
  int starts_at_limit = 0;
  for (const hc::ChainLink& l : hc::navigation_chains(kTimes, m)) {
    starts_at_limit += l.previous == hc::ChainLink::npos ? 1 : 0;
  }
  EXPECT_EQ(starts_at_limit, 1);
}

// T = 0: white errors, every link a chain start, identical times allowed.
TEST(NavigationErrors, UncorrelatedEveryLinkStarts) {
  hc::NavigationErrorModel m;  // correlation_time_s = 0 by default
  std::vector<double> t = kTimes;
  t.push_back(3.1);  // the same time as item 0
  const std::vector<hc::ChainLink> links = hc::navigation_chains(t, m);
  ASSERT_EQ(links.size(), t.size());
  for (const hc::ChainLink& l : links) {
    EXPECT_EQ(l.previous, hc::ChainLink::npos);
    EXPECT_EQ(l.rho, 0.0);
    EXPECT_EQ(l.scale, 1.0);
  }
  EXPECT_EQ(hc::navigation_correlation(5.0, m), 0.0);
  EXPECT_EQ(hc::navigation_correlation(0.0, m), 1.0);
  m.correlation_time_s = 100.0;
  EXPECT_DOUBLE_EQ(hc::navigation_correlation(-50.0, m), std::exp(-0.5));
  EXPECT_EQ(hc::navigation_correlation(0.0, m), 1.0);
}

TEST(NavigationErrors, InvalidInput) {
  hc::NavigationErrorModel m;
  EXPECT_EQ(hc::check(m), "");
  m.correlation_time_s = 600.0;
  // Identical times in a correlated chain: rho = 1, the whitening does not exist.
  std::vector<double> t{0.0, 2.0, 2.0, 4.0};
  try {
    hc::navigation_chains(t, m);
    FAIL() << "expected CalibrationError";
  } catch (const hc::CalibrationError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("same time"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
  // (dt = 0 is never a gap, so no max_gap_s separates them.) A non-finite time:
  t = {0.0, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_THROW(hc::navigation_chains(t, m), hc::CalibrationError);

  hc::NavigationErrorModel bad = m;
  bad.sigma[2] = 0.0;
  EXPECT_NE(hc::check(bad).find("sigma up"), std::string::npos) << hc::check(bad);
  EXPECT_THROW(hc::navigation_chains({0.0, 1.0}, bad), hc::CalibrationError);
  bad = m;
  bad.sigma[4] = std::numeric_limits<double>::infinity();
  EXPECT_NE(hc::check(bad).find("sigma pitch"), std::string::npos);
  bad = m;
  bad.sigma[0] = -0.06;
  EXPECT_NE(hc::check(bad), "");
  bad = m;
  bad.correlation_time_s = -1.0;
  EXPECT_NE(hc::check(bad).find("correlation_time_s"), std::string::npos);
  bad = m;
  bad.correlation_time_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(hc::check(bad), "");
  bad = m;
  bad.max_gap_s = 0.0;
  EXPECT_NE(hc::check(bad).find("max_gap_s"), std::string::npos);
  bad.max_gap_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(hc::check(bad), "");
}

// nav.csv's NED sigmas map to east, north, up; without row sigmas (or with row_sigmas off) the
// model's sigmas.
TEST(NavigationErrors, RowSigmas) {
  hp::Image im;
  hc::NavigationErrorModel m;
  EXPECT_EQ(hc::navigation_sigma(im, m), m.sigma);
  im.sigmas = hp::NavSigmas{0.11, 0.22, 0.33, 1e-4, 2e-4, 3e-4};  // north, east, down, r, p, h
  const std::array<double, 6> s = hc::navigation_sigma(im, m);
  const std::array<double, 6> expected{0.22, 0.11, 0.33, 1e-4, 2e-4, 3e-4};
  EXPECT_EQ(s, expected);
  m.row_sigmas = false;
  EXPECT_EQ(hc::navigation_sigma(im, m), m.sigma);
}

// bundle::navigation_error: eps vanishes at the pose the navigation and the mount give; its
// Jacobians (pose increment of pose.hpp, mount increment of navigation.hpp) against central
// differences of eps itself.
TEST(NavigationErrors, NavigationErrorJacobians) {
  gb::NavigationFix fix;
  fix.p_imu_L = Eigen::Vector3d(1520.3, -2210.7, 2480.2);
  fix.R_L_n = core::rot_x(0.001) * core::rot_y(-0.0007) *  // R_L_n a few km from the origin:
              (Eigen::Matrix3d() << 0, 1, 0, 1, 0, 0, 0, 0, -1).finished();  // NED -> ENU
  gb::Mount mount;
  mount.lever_b = Eigen::Vector3d(-0.187, -0.050, 0.275);
  mount.R_b_c = core::R_from_opk(
      {core::deg_to_rad(180.6665), core::deg_to_rad(-0.1365), core::deg_to_rad(179.9778)});
  // Attitudes: level, and banked/pitched (exercises the body-rate matrix E), two headings.
  const core::RollPitchHeading attitudes[] = {{0.01, -0.02, 1.3}, {0.35, 0.25, -2.1}};
  for (const core::RollPitchHeading& rph : attitudes) {
    fix.rph = rph;
    const gb::Pose nav_pose = gb::camera_pose_from_navigation(fix, mount);
    const gb::NavigationError at_nav = gb::navigation_error(fix, nav_pose, mount);
    // p ~ 3e3 m: rounding 1e-12 m; angles ~1e-15 rad.
    EXPECT_LT(at_nav.eps.head<3>().cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(at_nav.eps.tail<3>().cwiseAbs().maxCoeff(), 1e-12);

    // Evaluate away from eps = 0 (a pose 0.4 m / 30 mgon off), so that the Jacobians are not
    // only checked at a special point.
    gb::Vector6d off;
    off << 0.3, -0.2, 0.15, 4e-4, -3e-4, 5e-4;
    const gb::Pose pose = gb::apply_increment(nav_pose, off);
    const gb::NavigationError e = gb::navigation_error(fix, pose, mount);
    EXPECT_GT(e.eps.norm(), 1e-4);
    const double h = 1e-6;  // m and rad: truncation ~1e-12, rounding ~1e-12 m / 2e-6 ~ 5e-7 rel
    gb::Matrix6d Jp, Jm;
    for (int k = 0; k < 6; ++k) {
      gb::Vector6d d = gb::Vector6d::Zero();
      d[k] = h;
      Jp.col(k) = (gb::navigation_error(fix, gb::apply_increment(pose, d), mount, false).eps -
                   gb::navigation_error(fix, gb::apply_increment(pose, -d), mount, false).eps) /
                  (2 * h);
      Jm.col(k) = (gb::navigation_error(fix, pose, gb::apply_increment(mount, d), false).eps -
                   gb::navigation_error(fix, pose, gb::apply_increment(mount, -d), false).eps) /
                  (2 * h);
    }
    const double ep = (Jp - e.J_pose).cwiseAbs().maxCoeff();
    const double em = (Jm - e.J_mount).cwiseAbs().maxCoeff();
    std::printf("rph (%.2f, %.2f, %.2f): max |J_pose - numeric| %.2e, |J_mount - numeric| %.2e\n",
                rph.roll_rad, rph.pitch_rad, rph.heading_rad, ep, em);
    // Entries are O(1) (identity, rotations, E^-1) and O(0.3) (lever): the position rows differ
    // by the rounding of p ~ 3e3 m over 2 h: 3e3 * 1e-16 / 2e-6 ~ 2e-7.
    EXPECT_LT(ep, 1e-6);
    EXPECT_LT(em, 1e-6);
    // The attitude rows have no such rounding: tighter.
    EXPECT_LT((Jp - e.J_pose).bottomRows<3>().cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((Jm - e.J_mount).bottomRows<3>().cwiseAbs().maxCoeff(), 1e-8);
  }
}
