// Truth-side helpers for the end-to-end tests: the expected attitude and camera pose of a
// simulated flight, built WITHOUT core's rotation and frame functions (R_n_b_from_rph, R_from_opk,
// R_G_n, LocalFrame), so that an error there -- an Euler order, a transposed R_G_n, a sign of the
// local frame -- cannot cancel between the code under test and its expectation:
//  - R_n_b = Rz(heading) Ry(pitch) Rx(roll) and R = Rx(omega) Ry(phi) Rz(kappa): the products of
//    docs/frames.md multiplied out by hand, element by element;
//  - the frames: GeographicLib's LocalCartesian (its matrix M maps ENU at a point to L: x east,
//    y north, z up at the origin, on the ellipsoid -- the definition of L in docs/frames.md) and
//    Geocentric (M maps ENU at a point to G), with the NED -> ENU swap written out.
// Core computes geodetic <-> ECEF with GeographicLib's Geocentric too; the rotations between the
// frames, which are the point here, come from GeographicLib's own matrices, not from core.
#pragma once

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <vector>

#include "georef/core/camera_mount.hpp"
#include "georef/core/geodetic.hpp"
#include "georef/core/rotation.hpp"
#include "sim/flight.hpp"

namespace georef::test {

/// Radians to degrees for GeographicLib's interface (not core's units.hpp: the truth stands alone).
inline double truth_deg(double rad) {
  return rad * (180.0 / std::numbers::pi);
}

/// R_n_b = Rz(heading) Ry(pitch) Rx(roll) (n = NED, b = forward, right wing, down), multiplied out.
inline Eigen::Matrix3d hand_R_n_b(const core::RollPitchHeading& rph) {
  const double cr = std::cos(rph.roll_rad), sr = std::sin(rph.roll_rad);
  const double cp = std::cos(rph.pitch_rad), sp = std::sin(rph.pitch_rad);
  const double ch = std::cos(rph.heading_rad), sh = std::sin(rph.heading_rad);
  Eigen::Matrix3d R;
  R << ch * cp, ch * sp * sr - sh * cr, ch * sp * cr + sh * sr,  //
      sh * cp, sh * sp * sr + ch * cr, sh * sp * cr - ch * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

/// R = Rx(omega) Ry(phi) Rz(kappa) (R_b_c of a boresight, R_L_c of an EO), multiplied out.
inline Eigen::Matrix3d hand_R_from_opk(const core::OmegaPhiKappa& opk) {
  const double co = std::cos(opk.omega_rad), so = std::sin(opk.omega_rad);
  const double cp = std::cos(opk.phi_rad), sp = std::sin(opk.phi_rad);
  const double ck = std::cos(opk.kappa_rad), sk = std::sin(opk.kappa_rad);
  Eigen::Matrix3d R;
  R << cp * ck, -cp * sk, sp,                                    //
      co * sk + so * sp * ck, co * ck - so * sp * sk, -so * cp,  //
      so * sk - co * sp * ck, so * ck + co * sp * sk, co * cp;
  return R;
}

/// NED -> ENU: east = NED y, north = NED x, up = -NED z.
inline Eigen::Matrix3d hand_R_enu_n() {
  Eigen::Matrix3d R;
  R << 0, 1, 0,  //
      1, 0, 0,   //
      0, 0, -1;
  return R;
}

/// A GeographicLib row-major 3x3 as an Eigen matrix.
inline Eigen::Matrix3d from_row_major(const std::vector<double>& M) {
  Eigen::Matrix3d R;
  R << M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8];
  return R;
}

/// R_G_n at a point: GeographicLib's ENU -> ECEF matrix at (lat, lon), then NED -> ENU.
inline Eigen::Matrix3d geographiclib_R_G_n(double lat_rad, double lon_rad) {
  std::vector<double> M(9);
  double X = 0.0, Y = 0.0, Z = 0.0;
  GeographicLib::Geocentric::WGS84().Forward(truth_deg(lat_rad), truth_deg(lon_rad), 0.0, X, Y, Z,
                                             M);
  return from_row_major(M) * hand_R_enu_n();
}

/// The project's local frame L of a simulated flight (origin on the ellipsoid at the plan's
/// origin), rebuilt from GeographicLib, with the truth of the attitude and the camera in it.
class TruthFrame {
 public:
  explicit TruthFrame(const sim::FlightPlan& plan)
      : local_(plan.origin_lat_deg, plan.origin_lon_deg, 0.0) {
    std::vector<double> M(9);
    GeographicLib::Geocentric::WGS84().Forward(plan.origin_lat_deg, plan.origin_lon_deg, 0.0,
                                               origin_G_.x(), origin_G_.y(), origin_G_.z(), M);
    // ENU at the origin is L, so GeographicLib's ENU -> ECEF matrix there is R_G_L.
    R_L_G_ = from_row_major(M).transpose();
  }
  explicit TruthFrame(const sim::Flight& flight) : TruthFrame(flight.plan()) {}

  [[nodiscard]] const Eigen::Matrix3d& R_L_G() const { return R_L_G_; }
  [[nodiscard]] Eigen::Vector3d local_from_ecef(const Eigen::Vector3d& p_G) const {
    return R_L_G_ * (p_G - origin_G_);
  }
  [[nodiscard]] Eigen::Vector3d local_from_geodetic(const core::Geodetic& g) const {
    Eigen::Vector3d p_L;
    local_.Forward(truth_deg(g.lat_rad), truth_deg(g.lon_rad), g.h_ell_m, p_L.x(), p_L.y(),
                   p_L.z());
    return p_L;
  }

  /// R_L_n of the local level frame at p_L: GeographicLib's ENU-at-the-point -> L, then NED -> ENU.
  [[nodiscard]] Eigen::Matrix3d R_L_n_at(const Eigen::Vector3d& p_L) const {
    std::vector<double> M(9);
    double lat_deg = 0.0, lon_deg = 0.0, h_m = 0.0;
    local_.Reverse(p_L.x(), p_L.y(), p_L.z(), lat_deg, lon_deg, h_m, M);
    return from_row_major(M) * hand_R_enu_n();
  }

  /// R_L_b of a truth state: the INS attitude (roll, pitch, heading in the aircraft's own local
  /// level frame) at the aircraft's position.
  [[nodiscard]] Eigen::Matrix3d R_L_b(const sim::TruthState& truth) const {
    return R_L_n_at(truth.p_L) * hand_R_n_b(truth.rph);
  }
  /// R_G_b of a truth state.
  [[nodiscard]] Eigen::Matrix3d R_G_b(const sim::TruthState& truth) const {
    return R_L_G_.transpose() * R_L_b(truth);
  }

  struct Camera {
    Eigen::Vector3d p_c_L;
    Eigen::Matrix3d R_L_c;
  };
  /// The camera of a truth state: p_c_L = p_imu_L + R_L_b lever_b, R_L_c = R_L_b R_b_c.
  [[nodiscard]] Camera camera(const sim::TruthState& truth, const core::CameraMount& mount) const {
    const Eigen::Matrix3d R_L_b_here = R_L_b(truth);
    return {truth.p_L + R_L_b_here * mount.lever_b, R_L_b_here * hand_R_from_opk(mount.boresight)};
  }

 private:
  GeographicLib::LocalCartesian local_;
  Eigen::Vector3d origin_G_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_L_G_ = Eigen::Matrix3d::Identity();
};

}  // namespace georef::test
