// Rank-deficiency diagnostics, by name, before and during the solve; never NaN.
#include <gtest/gtest.h>

#include "bundle_test_block.hpp"
#include "georef/host/bundle/diagnostics.hpp"
#include "georef/host/bundle/solver.hpp"

namespace gb = georef::host::bundle;
namespace gt = georef::host::bundle::testing;

namespace {

bool has(const std::vector<gb::Diagnostic>& d, gb::DiagnosticKind kind, const std::string& text) {
  for (const auto& x : d) {
    if (x.kind == kind && x.message.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string all(const std::vector<gb::Diagnostic>& d) {
  std::string s;
  for (const auto& x : d) s += x.message + "\n";
  return s;
}

void expect_finite(const gb::Solution& s) {
  for (const auto& p : s.poses) EXPECT_TRUE(p.p_c_L.allFinite() && p.R_L_c.allFinite());
  for (const auto& p : s.points_L) EXPECT_TRUE(p.allFinite());
  EXPECT_TRUE(std::isfinite(s.sigma0));
}

// Adds block b to the problem with names prefixed and every coordinate shifted by offset (no
// control).
void add_shifted(gb::Problem* problem, const gt::Block& b, const std::string& prefix,
                 const Eigen::Vector3d& offset) {
  for (std::size_t i = 0; i < b.truth_poses.size(); ++i) {
    gb::Pose p = b.truth_poses[i];
    p.p_c_L += offset;
    problem->add_image(prefix + b.image_names[i], p);
  }
  for (const auto& o : b.observations) {
    problem->add_image_observation(prefix + b.image_names[o.image], prefix + b.point_names[o.point],
                                   o.x_mm, o.y_mm, 5.0);
  }
}

}  // namespace

TEST(BundleDiagnostics, CleanBlockHasNone) {
  const gt::Block b = gt::make_block({});
  EXPECT_TRUE(gb::diagnose(gt::to_problem(b, b.truth_poses)).empty());
}

TEST(BundleDiagnostics, TiePointSeenInOneImage) {
  const gt::Block b = gt::make_block({});
  gb::Problem problem = gt::to_problem(b, b.truth_poses);
  problem.add_image_observation("img_1_2", "1234", 10.0, 20.0, 5.0);
  const auto d = gb::diagnose(problem);
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].kind, gb::DiagnosticKind::kPointTooFewRays);
  EXPECT_EQ(d[0].message, "point 1234: seen in 1 image (img_1_2), needs >= 2");
  const gb::Solution s = gb::solve(problem);
  EXPECT_EQ(s.termination, gb::Termination::kRankDeficient);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message.find("point 1234"), std::string::npos) << s.message;
  expect_finite(s);
}

TEST(BundleDiagnostics, ImageWithTooFewPoints) {
  const gt::Block b = gt::make_block({});
  gb::Problem problem = gt::to_problem(b, b.truth_poses);
  problem.add_image("lonely", b.truth_poses[0]);
  problem.add_image_observation("lonely", b.point_names[0], 1.0, 1.0, 5.0);
  problem.add_image_observation("lonely", b.point_names[1], 2.0, 1.0, 5.0);
  const auto d = gb::diagnose(problem);
  EXPECT_TRUE(has(d, gb::DiagnosticKind::kImageTooFewPoints,
                  "image lonely: 2 points observed, needs >= 3 (or a pose prior)"))
      << all(d);
  // A pose prior holds it.
  gb::Matrix6d cov = gb::Matrix6d::Identity() * 1e-2;
  problem.add_pose_prior("lonely", b.truth_poses[0], cov);
  EXPECT_FALSE(has(gb::diagnose(problem), gb::DiagnosticKind::kImageTooFewPoints, "lonely"));
}

TEST(BundleDiagnostics, DisconnectedBlockWithoutItsOwnDatum) {
  const gt::Block b = gt::make_block({});
  gb::Problem problem = gt::to_problem(b, b.truth_poses);
  add_shifted(&problem, b, "far_", Eigen::Vector3d(50000.0, 0.0, 0.0));
  int parts = 0;
  gb::image_components(problem, &parts);
  EXPECT_EQ(parts, 2);
  const auto d = gb::diagnose(problem);
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].kind, gb::DiagnosticKind::kDisconnectedBlock);
  EXPECT_NE(d[0].message.find("block part 2 of 2 (24 images)"), std::string::npos) << d[0].message;
  EXPECT_NE(d[0].message.find("starts at image far_img_0_0"), std::string::npos) << d[0].message;
  const gb::Solution s = gb::solve(problem);
  EXPECT_EQ(s.termination, gb::Termination::kRankDeficient);
  expect_finite(s);
}

TEST(BundleDiagnostics, TooLittleControl) {
  gt::Block b = gt::make_block({});
  b.control.resize(2);
  b.control_observed.resize(2);
  const auto d = gb::diagnose(gt::to_problem(b, b.truth_poses));
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].kind, gb::DiagnosticKind::kTooLittleControl);
  EXPECT_EQ(d[0].message,
            "too little control in block (24 images): 6 datum constraints, needs >= 7 (or pose "
            "priors)");
  // No control at all and no priors.
  b.control.clear();
  b.control_observed.clear();
  EXPECT_TRUE(has(gb::diagnose(gt::to_problem(b, b.truth_poses)),
                  gb::DiagnosticKind::kTooLittleControl, "0 datum constraints"));
}

TEST(BundleDiagnostics, ControlAllCollinear) {
  gt::Block b = gt::make_block({});
  // Keep only the control along the southern edge (y = 0): a line.
  gt::Block line = b;
  line.control.clear();
  line.control_observed.clear();
  for (std::size_t c = 0; c < b.control.size(); ++c) {
    if (std::abs(b.truth_points[b.control[c]].y()) < 1.0) {
      line.control.push_back(b.control[c]);
      line.control_observed.push_back(b.control_observed[c]);
    }
  }
  ASSERT_GE(line.control.size(), 3u);
  const auto d = gb::diagnose(gt::to_problem(line, line.truth_poses));
  ASSERT_EQ(d.size(), 1u) << all(d);
  EXPECT_EQ(d[0].kind, gb::DiagnosticKind::kControlCollinear);
  EXPECT_NE(d[0].message.find("lie on a line"), std::string::npos) << d[0].message;
}

// Structurally fine but singular: an extra image that sees only three collinear points (it can
// rotate about their line without changing its photo coordinates). The solve names the image.
TEST(BundleDiagnostics, VanishingPivotNamedByImage) {
  const gt::Block b = gt::make_block({});
  gb::Problem problem = gt::to_problem(b, b.truth_poses);
  // Three points on a line on the ground in the overlap of images 8 and 9, spread over the
  // format of the extra image above their middle (so only the rotation about the line is free).
  const gb::Pose& a = b.truth_poses[8];
  const gb::Pose& c = b.truth_poses[9];
  const Eigen::Vector3d middle = 0.5 * (a.p_c_L + c.p_c_L);
  gb::Pose weak = a;
  weak.p_c_L = middle;
  problem.add_image("weak", weak);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d p(middle.x() + 100.0 * (k - 1), middle.y() + 400.0 * (k - 1), 120.0);
    const std::string name = "line_" + std::to_string(k);
    for (const auto& [img, pose] : {std::pair<std::string, gb::Pose>{b.image_names[8], a},
                                    {b.image_names[9], c},
                                    {"weak", weak}}) {
      const Eigen::Vector2d xy = georef::host::project_mm(b.io, pose.R_L_c, pose.p_c_L, p);
      problem.add_image_observation(img, name, xy.x(), xy.y(), 5.0);
    }
  }
  EXPECT_TRUE(gb::diagnose(problem).empty()) << all(gb::diagnose(problem));
  const gb::Solution s = gb::solve(problem);
  EXPECT_EQ(s.termination, gb::Termination::kNotPositiveDefinite) << s.message;
  EXPECT_TRUE(has(s.diagnostics, gb::DiagnosticKind::kNotPositivePivot, "image weak: vanishing"))
      << all(s.diagnostics);
  expect_finite(s);
}
