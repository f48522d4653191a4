// Every receiver's fix type / solution status -> NavStatus, in one place, so that one epoch gets
// the same status whichever protocol (or message) carries it. docs/protocols.md ("Fix type to
// navigation status") has the table with the document each code comes from.
//
// The rule, the same for every protocol:
//   kGood     the receiver's best class of solution: a GNSS position with carrier-phase
//             ambiguities fixed (RTK fixed), or an inertial solution the INS itself declares
//             good / in full navigation (its accuracy is then in the sigmas it reports).
//   kDegraded a usable solution of a lower class: autonomous 2-D/3-D, DGPS, SBAS, precise code,
//             PPP, RTK float, dead reckoning; an INS that navigates but says it is not converged
//             (fine alignment, high variance, free, alignment complete).
//   kAligning an INS still aligning (u-blox and plain GNSS never say so).
//   kInvalid  no fix, time only, a position entered by hand or simulated, a fix the receiver
//             itself flags as not OK, and every code this table does not know.
// Autonomous 3-D is kDegraded: metres, where direct georeferencing needs centimetres, and that is
// what GGA quality 1 has always meant here; NAV-PVT now agrees with it.
//
// Pure functions of the raw codes: no state, no allocation (core/ stays freestanding).
#pragma once

#include <cstdint>
#include <string_view>

#include "georef/core/nav_sample.hpp"

namespace georef::core::decode::fix_status {

// --- NMEA 0183 ------------------------------------------------------------------------------

/// GGA field 6, GPS quality indicator 0..9.
NavStatus nmea_gga_quality(std::uint32_t quality);
/// RMC field 2 status ('A' valid, 'V' warning) and field 12 FAA mode ('\0' when absent, NMEA
/// before 2.3). False when the RMC does not say the class of its fix: mode D (differential) is
/// also what NMEA 2.3 receivers send for RTK (Trimble: GGA quality 4 with RMC mode D, in the
/// gpsd fixture), and no mode says only "valid"; the epoch's GGA, without which NMEA gives no
/// position, then says it. True with `out` otherwise.
bool nmea_rmc(char status, char faa_mode, NavStatus& out);
/// THS field 2 heading mode. 'A' here is "autonomous = valid heading", not a class of position.
NavStatus nmea_ths_mode(char mode);
/// Attitude $PASHR fields 10 (GNSS quality) and 11 (INS status), NovAtel / POS MV / OxTS form:
/// GNSS 0 none / 1 non-RTK / 2 RTK fixed, INS 0 not aligned / 1 aligned. "Aligned" is no
/// verdict on the solution, so good needs the RTK-fixed GNSS as well.
NavStatus nmea_pashr_two_level(std::uint32_t gnss_quality, std::uint32_t ins_status);
/// Attitude $PASHR, Trimble form: field 11 IMU alignment 0 GPS only, 1 coarse leveling,
/// 2 degraded, 3 aligned, 4 full navigation (field 10, GGA's quality, does not change it: "full
/// navigation" is the INS's own verdict, as NovAtel's INS_SOLUTION_GOOD).
NavStatus nmea_pashr_trimble(std::uint32_t imu_alignment);

// --- u-blox UBX ------------------------------------------------------------------------------

/// carrSoln (NAV-PVT / NAV-PVAT flags bits 6-7): 0 none, 1 float, 2 fixed.
inline constexpr std::uint8_t kUbxCarrierNone = 0;
inline constexpr std::uint8_t kUbxCarrierFloat = 1;
inline constexpr std::uint8_t kUbxCarrierFixed = 2;
/// The carrSoln bits of a NAV-PVT / NAV-PVAT flags byte.
constexpr std::uint8_t ubx_carrier_solution(std::uint8_t flags) {
  return static_cast<std::uint8_t>((flags >> 6) & 0x03u);
}
/// fixType (0 no fix, 1 dead reckoning only, 2 2-D, 3 3-D, 4 GNSS + dead reckoning, 5 time only),
/// gnssFixOK (flags bit 0) and carrSoln.
NavStatus ubx_fix(std::uint8_t fix_type, bool gnss_fix_ok, std::uint8_t carrier_solution);

// --- NovAtel OEM6/7 --------------------------------------------------------------------------

/// INS status (INSPVAX, INSPVA/INSPVAS, MARKxPVA), OEM7 "Inertial Solution Status" table.
NavStatus novatel_ins(std::uint32_t ins_status);
/// Solution status 0 SOL_COMPUTED and position type (BESTPOS layout, MARKxPOS), OEM7 "Position
/// or Velocity Type" table.
NavStatus novatel_position(std::uint32_t solution_status, std::uint32_t position_type);
/// The numeric position type of its ASCII name ("NARROW_INT" -> 50); false if not in the table.
bool novatel_position_type_from_name(std::string_view name, std::uint32_t& out);

// --- Applanix POS ----------------------------------------------------------------------------

/// Group 1 byte 134, alignment status (POS MV ICD Table 5).
NavStatus applanix_alignment(std::uint8_t alignment);

}  // namespace georef::core::decode::fix_status
