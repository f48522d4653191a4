// Forward intersection against hand-derived geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "bundle_test_block.hpp"
#include "georef/core/rotation.hpp"
#include "georef/host/bundle/errors.hpp"
#include "georef/host/bundle/forward_intersection.hpp"

namespace gb = georef::host::bundle;
namespace gt = georef::host::bundle::testing;

namespace {

georef::host::InteriorOrientation camera() {
  georef::host::InteriorOrientation io;
  io.focal_mm = 300.0;
  io.format_w_mm = io.format_h_mm = 230.0;
  io.pixel_um = 14.0;
  return io;
}

}  // namespace

// Two nadir cameras (R_L_c = I: image x east, y north, looking down) at (0, 0, H) and (B, 0, H).
// With D = H - Z, a point (X, Y, Z) images at x1 = f X / D, x2 = f (X - B) / D, y = f Y / D.
// So the x-parallax p = x1 - x2 = f B / D gives D = f B / p, then X = x1 D / f, Y = y D / f.
// Precision (each coordinate sigma s, weight 1/s^2), at X = B/2, Y = 0 where x1 = -x2 = f B / 2D:
//   dx_k/dX = f/D, dx_k/dD = -x_k/D;  dy_k/dY = f/D, dy_k/dD = -y/D = 0.
//   For (X, D): A = (f/D) [1, -B/2D; 1, +B/2D], A^T A = (f/D)^2 diag(2, B^2 / 2D^2), so
//   sigma_X = s D / (f sqrt 2), sigma_Z = sigma_D = sqrt(2) s D^2 / (f B); and sigma_Y = sigma_X.
// With f = 300 mm, H = 2500 m, Z = 100 m (D = 2400 m), B = 1000 m, s = 5 um = 0.005 mm:
//   sigma_X = sigma_Y = 0.005 * 2400 / (300 sqrt 2) = 0.028284 m,
//   sigma_Z = sqrt(2) * 0.005 * 2400^2 / (300 * 1000) = 0.135765 m.
TEST(ForwardIntersection, TwoNadirRaysMatchHandDerivation) {
  const auto io = camera();
  const double f = 300.0, H = 2500.0, B = 1000.0, Z = 100.0, D = H - Z;
  const Eigen::Vector3d truth(B / 2.0, 0.0, Z);
  std::vector<gb::RayObservation> rays(2);
  rays[0].image = "left";
  rays[0].pose.p_c_L = {0.0, 0.0, H};
  rays[1].image = "right";
  rays[1].pose.p_c_L = {B, 0.0, H};
  rays[0].x_mm = f * truth.x() / D;
  rays[1].x_mm = f * (truth.x() - B) / D;
  for (auto& r : rays) r.sigma_um = 5.0;
  const gb::Intersection x = gb::intersect_point(io, "P1", rays);
  ASSERT_TRUE(x.ok()) << x.message;
  EXPECT_LT((x.p_L - truth).norm(), 1e-9);
  EXPECT_EQ(x.redundancy, 1);
  EXPECT_EQ(x.rays, 2);
  EXPECT_NEAR(x.sigma0, 0.0, 1e-6);
  EXPECT_NEAR(std::sqrt(x.cov_apriori_L_m2(0, 0)), 0.028284, 1e-6);
  EXPECT_NEAR(std::sqrt(x.cov_apriori_L_m2(1, 1)), 0.028284, 1e-6);
  EXPECT_NEAR(std::sqrt(x.cov_apriori_L_m2(2, 2)), 0.135765, 1e-6);
  // Intersection angle: 2 atan(B / 2D) = 23.54 deg.
  EXPECT_NEAR(x.max_intersection_angle_deg, 2.0 * std::atan(B / (2.0 * D)) * 180.0 / M_PI, 1e-9);

  // A y-parallax of +-d: Y is their mean (0), the residuals are -+d, so v^T P v = 2 d^2 / s^2
  // and sigma0 = sqrt(2) d / s (redundancy 1). d = 10 um, s = 5 um: sigma0 = 2 sqrt 2.
  rays[0].y_mm = 0.010;
  rays[1].y_mm = -0.010;
  const gb::Intersection y = gb::intersect_point(io, "P1", rays);
  ASSERT_TRUE(y.ok()) << y.message;
  EXPECT_NEAR(y.p_L.y(), 0.0, 1e-9);
  EXPECT_NEAR(y.sigma0, 2.0 * std::sqrt(2.0), 1e-6);
}

// Many rays of a simulated block (tilted cameras, distortion): the exact photo coordinates give
// the point back.
TEST(ForwardIntersection, BlockPointsWithDistortion) {
  gt::BlockSpec spec;
  spec.distortion.k1 = 1.5e-8;
  spec.distortion.p2 = 1e-7;
  const gt::Block b = gt::make_block(spec);
  std::vector<std::vector<gb::RayObservation>> rays(b.truth_points.size());
  for (const gt::SimObservation& o : b.observations) {
    rays[o.point].push_back({b.image_names[o.image], b.truth_poses[o.image], o.x_mm, o.y_mm, 5.0});
  }
  for (std::size_t j = 0; j < rays.size(); ++j) {
    const gb::Intersection x = gb::intersect_point(b.io, b.point_names[j], rays[j]);
    ASSERT_TRUE(x.ok()) << x.message;
    EXPECT_LT((x.p_L - b.truth_points[j]).norm(), 1e-7) << b.point_names[j];
    EXPECT_EQ(x.redundancy, 2 * static_cast<int>(rays[j].size()) - 3);
  }
}

TEST(ForwardIntersection, DiagnosesTooFewAndNearParallelRaysByName) {
  const auto io = camera();
  std::vector<gb::RayObservation> rays(1);
  rays[0].image = "img_17";
  rays[0].pose.p_c_L = {0.0, 0.0, 2500.0};
  gb::Intersection x = gb::intersect_point(io, "1234", rays);
  EXPECT_EQ(x.status, gb::IntersectionStatus::kTooFewRays);
  EXPECT_EQ(x.message, "point '1234': seen in 1 image ('img_17'), needs >= 2");
  EXPECT_TRUE(x.p_L.allFinite());

  // Two cameras 10 m apart at 2400 m: 0.24 deg, below the 1 deg default.
  rays.push_back(rays[0]);
  rays[1].image = "img_18";
  rays[1].pose.p_c_L.x() = 10.0;
  rays[1].x_mm = -300.0 * 10.0 / 2400.0;
  x = gb::intersect_point(io, "1234", rays);
  EXPECT_EQ(x.status, gb::IntersectionStatus::kNearParallelRays);
  EXPECT_NE(x.message.find("point '1234': rays near-parallel"), std::string::npos) << x.message;
  EXPECT_TRUE(x.p_L.allFinite());
  gb::IntersectionOptions loose;
  loose.min_intersection_angle_deg = 0.1;
  x = gb::intersect_point(io, "1234", rays, loose);
  EXPECT_TRUE(x.ok()) << x.message;
  EXPECT_NEAR(x.p_L.z(), 100.0, 1e-6);

  rays[0].sigma_um = 0.0;
  EXPECT_THROW(gb::intersect_point(io, "1234", rays), gb::InputError);
}
