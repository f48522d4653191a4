#include "georef/firmware/eo_csv.hpp"

#include <cstring>

#include "georef/core/units.hpp"
#include "georef/firmware/text_row.hpp"

namespace georef::firmware {
namespace {

using core::rad_to_deg;
using core::rad_to_mgon;

// ",v1,v2,v3" with `decimals` digits after the point each.
void add_fixed3(TextRow& row, double a, double b, double c, int decimals) {
  row.character(',');
  row.fixed(a, decimals);
  row.character(',');
  row.fixed(b, decimals);
  row.character(',');
  row.fixed(c, decimals);
}

void add_fixed(TextRow& row, double value, int decimals) {
  row.character(',');
  row.fixed(value, decimals);
}

void add_pose(TextRow& row, const core::EoRecord& r) {
  // 1e-10 deg of latitude is 11 um; 1e-9 deg of attitude is 1.1e-5 mgon.
  add_fixed(row, rad_to_deg(r.imu.lat_rad), 10);
  add_fixed(row, rad_to_deg(r.imu.lon_rad), 10);
  add_fixed(row, r.imu.h_ell_m, 4);
  add_fixed3(row, rad_to_deg(r.imu_attitude.roll_rad), rad_to_deg(r.imu_attitude.pitch_rad),
             rad_to_deg(r.imu_attitude.heading_rad), 9);
  add_fixed3(row, r.v_n_mps.x(), r.v_n_mps.y(), r.v_n_mps.z(), 4);
  add_fixed3(row, rad_to_deg(r.omega_b_radps.x()), rad_to_deg(r.omega_b_radps.y()),
             rad_to_deg(r.omega_b_radps.z()), 6);
  if (r.has_sigmas) {
    add_fixed3(row, r.sigmas.north_m, r.sigmas.east_m, r.sigmas.down_m, 4);
    add_fixed3(row, rad_to_mgon(r.sigmas.roll_rad), rad_to_mgon(r.sigmas.pitch_rad),
               rad_to_mgon(r.sigmas.heading_rad), 3);
  } else {
    row.literal(",,,,,,");
  }
  row.character(',');
  row.text(core::to_string(r.nav_status));
  add_fixed3(row, r.p_c_L.x(), r.p_c_L.y(), r.p_c_L.z(), 4);
  add_fixed(row, rad_to_deg(r.camera.lat_rad), 10);
  add_fixed(row, rad_to_deg(r.camera.lon_rad), 10);
  add_fixed(row, r.camera.h_ell_m, 4);
  add_fixed3(row, rad_to_deg(r.opk_L.omega_rad), rad_to_deg(r.opk_L.phi_rad),
             rad_to_deg(r.opk_L.kappa_rad), 9);
  if (r.has_grid) {
    add_fixed(row, r.camera_grid.easting_m, 4);
    add_fixed(row, r.camera_grid.northing_m, 4);
    add_fixed3(row, rad_to_deg(r.opk_M.omega_rad), rad_to_deg(r.opk_M.phi_rad),
               rad_to_deg(r.opk_M.kappa_rad), 9);
    add_fixed(row, rad_to_deg(r.camera_grid.convergence_rad), 9);
    add_fixed(row, r.camera_grid.point_scale, 9);
  } else {
    row.literal(",,,,,,,");
  }
}

}  // namespace

const char* eo_csv_header() {
  return "image,gps_week,time_s,source,lat_deg,lon_deg,h_m,roll_deg,pitch_deg,heading_deg,"
         "vn_mps,ve_mps,vd_mps,wx_dps,wy_dps,wz_dps,sigma_north_m,sigma_east_m,sigma_down_m,"
         "sigma_roll_mgon,sigma_pitch_mgon,sigma_heading_mgon,nav_status,"
         "x_L_m,y_L_m,z_L_m,cam_lat_deg,cam_lon_deg,cam_h_m,omega_deg,phi_deg,kappa_deg,"
         "easting_m,northing_m,grid_omega_deg,grid_phi_deg,grid_kappa_deg,convergence_deg,"
         "point_scale,pulse_gps_week,pulse_time_s,t_mono_ns,clock_status,flags";
}

std::size_t format_eo_flags(std::uint32_t flags, char* out, std::size_t capacity) {
  std::size_t length = 0;
  if (capacity == 0) return 0;
  out[0] = '\0';
  for (int bit = 0; bit < core::eo_flag::kCount; ++bit) {
    if ((flags & (1u << bit)) == 0) continue;
    const char* name = core::eo_flag::name(bit);
    const std::size_t separator = length ? 1 : 0;
    const std::size_t n = separator + std::strlen(name);
    if (n >= capacity - length) break;  // keeps the names that fit and the NUL
    if (separator) out[length] = '|';
    std::memcpy(out + length + separator, name, n - separator);
    length += n;
    out[length] = '\0';
  }
  return length;
}

std::size_t format_eo_csv_row(const core::EoRecord& r, char* out, std::size_t capacity) {
  TextRow row(out, capacity);
  const bool has_time = (r.flags & core::eo_flag::kClockNone) == 0;
  row.unsigned_integer(r.event_number);
  row.character(',');
  if (has_time) {
    row.week_time(r.t_mid);
  } else {
    row.character(',');  // an edge before any PPS has no GPS time at all
  }
  row.character(',');
  row.text(core::to_string(r.source));
  if (r.has_pose()) {
    add_pose(row, r);
  } else {
    // Unknown is empty (docs/project-folder.md), never "nan": 3+3+3+3 IMU, 6 sigmas, status, 3+3+3
    // camera, 7 grid fields.
    row.literal(",,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,,");
  }
  if (has_time) {
    row.character(',');
    row.week_time(r.t_pulse);
  } else {
    row.literal(",,");
  }
  row.character(',');
  row.signed_integer(r.t_mono_ns);
  row.character(',');
  row.text(core::to_string(r.clock_status));
  row.character(',');
  char flags[256];
  row.text(flags, format_eo_flags(r.flags, flags, sizeof flags));
  return row.length();
}

}  // namespace georef::firmware
