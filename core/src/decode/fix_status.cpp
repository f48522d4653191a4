// The one table of fix types -> NavStatus (fix_status.hpp for the rule, docs/protocols.md for the
// table with its sources).
#include "georef/core/decode/fix_status.hpp"

namespace georef::core::decode::fix_status {

NavStatus nmea_gga_quality(std::uint32_t quality) {
  switch (quality) {
    case 4:
      return NavStatus::kGood;  // RTK fixed
    case 1:                     // autonomous (SPS)
    case 2:                     // DGPS
    case 3:                     // PPS (precise code)
    case 5:                     // RTK float
    case 6:                     // dead reckoning (estimated)
    case 9:                     // SBAS (NMEA 4.1 and some receivers)
      return NavStatus::kDegraded;
    default:
      return NavStatus::kInvalid;  // 0 invalid, 7 manual input, 8 simulator
  }
}

bool nmea_rmc(char status, char faa_mode, NavStatus& out) {
  if (status != 'A') {
    out = NavStatus::kInvalid;  // V: the receiver's warning
    return true;
  }
  switch (faa_mode) {
    case 'R':
      out = NavStatus::kGood;  // RTK fixed (GGA 4)
      return true;
    case 'A':  // autonomous (GGA 1)
    case 'P':  // precise (GGA 3)
    case 'F':  // RTK float (GGA 5)
    case 'E':  // estimated, dead reckoning (GGA 6)
      out = NavStatus::kDegraded;
      return true;
    case 'N':  // not valid
    case 'M':  // manual input
    case 'S':  // simulator
      out = NavStatus::kInvalid;
      return true;
    default:
      // D: DGPS, SBAS or (NMEA 2.3) RTK; no mode, or one not in NMEA's list: the GGA says.
      return false;
  }
}

NavStatus nmea_ths_mode(char mode) {
  switch (mode) {
    case 'A':
      return NavStatus::kGood;  // autonomous: the heading is valid
    case 'E':
      return NavStatus::kDegraded;  // estimated (dead reckoning)
    default:
      return NavStatus::kInvalid;  // M manual, S simulator, V not valid
  }
}

NavStatus nmea_pashr_two_level(std::uint32_t gnss_quality, std::uint32_t ins_status) {
  if (ins_status == 0) return NavStatus::kAligning;
  if (ins_status == 1) return gnss_quality == 2 ? NavStatus::kGood : NavStatus::kDegraded;
  return NavStatus::kInvalid;
}

NavStatus nmea_pashr_trimble(std::uint32_t imu_alignment) {
  switch (imu_alignment) {
    case 4:
      return NavStatus::kGood;  // full navigation
    case 1:
      return NavStatus::kAligning;  // coarse leveling
    case 0:                         // GPS only
    case 2:                         // degraded
    case 3:                         // aligned, not yet full navigation
      return NavStatus::kDegraded;
    default:
      return NavStatus::kInvalid;
  }
}

NavStatus ubx_fix(std::uint8_t fix_type, bool gnss_fix_ok, std::uint8_t carrier_solution) {
  // gnssFixOK clear: the receiver says the fix is outside its masks (DOP, accuracy); its own NMEA
  // then reports "no fix", and so does this table.
  if (!gnss_fix_ok) return NavStatus::kInvalid;
  switch (fix_type) {
    case 3:  // 3-D
    case 4:  // GNSS + dead reckoning
      return carrier_solution == kUbxCarrierFixed ? NavStatus::kGood : NavStatus::kDegraded;
    case 1:  // dead reckoning only
    case 2:  // 2-D
      return NavStatus::kDegraded;
    default:
      return NavStatus::kInvalid;  // 0 no fix, 5 time only, undefined
  }
}

NavStatus novatel_ins(std::uint32_t ins_status) {
  switch (ins_status) {
    case 3:
      return NavStatus::kGood;  // INS_SOLUTION_GOOD
    case 2:                     // INS_HIGH_VARIANCE
    case 6:                     // INS_SOLUTION_FREE
    case 7:                     // INS_ALIGNMENT_COMPLETE
      return NavStatus::kDegraded;
    case 1:   // INS_ALIGNING
    case 8:   // DETERMINING_ORIENTATION
    case 9:   // WAITING_INITIALPOS
    case 10:  // WAITING_AZIMUTH
    case 11:  // INITIALIZING_BIASES
    case 12:  // MOTION_DETECT
      return NavStatus::kAligning;
    default:
      return NavStatus::kInvalid;  // 0 INS_INACTIVE, anything unknown
  }
}

namespace {

struct PositionType {
  std::string_view name;
  std::uint32_t code;
  NavStatus status;
};

// OEM7 "Position or Velocity Type" (BESTPOS), with the OEM4 legacy codes 4-6.
constexpr PositionType kPositionTypes[] = {
    {"NONE", 0, NavStatus::kInvalid},
    {"FIXEDPOS", 1, NavStatus::kInvalid},     // entered by command (GGA 7, manual)
    {"FIXEDHEIGHT", 2, NavStatus::kInvalid},  // height entered by command
    {"FLOATCONV", 4, NavStatus::kDegraded},
    {"WIDELANE", 5, NavStatus::kGood},    // wide-lane integer ambiguities
    {"NARROWLANE", 6, NavStatus::kGood},  // narrow-lane integer ambiguities
    {"DOPPLER_VELOCITY", 8, NavStatus::kDegraded},
    {"SINGLE", 16, NavStatus::kDegraded},
    {"PSRDIFF", 17, NavStatus::kDegraded},
    {"WAAS", 18, NavStatus::kDegraded},
    {"PROPAGATED", 19, NavStatus::kDegraded},
    {"OMNISTAR", 20, NavStatus::kDegraded},
    {"L1_FLOAT", 32, NavStatus::kDegraded},
    {"IONOFREE_FLOAT", 33, NavStatus::kDegraded},
    {"NARROW_FLOAT", 34, NavStatus::kDegraded},
    {"L1_INT", 48, NavStatus::kGood},
    {"WIDE_INT", 49, NavStatus::kGood},
    {"NARROW_INT", 50, NavStatus::kGood},
    {"RTK_DIRECT_INS", 51, NavStatus::kDegraded},  // RTK filter seeded by the INS, not fixed
    {"INS_SBAS", 52, NavStatus::kDegraded},
    {"INS_PSRSP", 53, NavStatus::kDegraded},
    {"INS_PSRDIFF", 54, NavStatus::kDegraded},
    {"INS_RTKFLOAT", 55, NavStatus::kDegraded},
    {"INS_RTKFIXED", 56, NavStatus::kGood},
    {"INS_OMNISTAR", 57, NavStatus::kDegraded},
    {"INS_OMNISTAR_HP", 58, NavStatus::kDegraded},
    {"INS_OMNISTAR_XP", 59, NavStatus::kDegraded},
    {"OMNISTAR_HP", 64, NavStatus::kDegraded},
    {"OMNISTAR_XP", 65, NavStatus::kDegraded},
    {"PPP_CONVERGING", 68, NavStatus::kDegraded},
    {"PPP", 69, NavStatus::kDegraded},  // float ambiguities: not the RTK-fixed class
    {"OPERATIONAL", 70, NavStatus::kDegraded},
    {"WARNING", 71, NavStatus::kDegraded},
    {"OUT_OF_BOUNDS", 72, NavStatus::kInvalid},
    {"INS_PPP_CONVERGING", 73, NavStatus::kDegraded},
    {"INS_PPP", 74, NavStatus::kDegraded},
    {"PPP_BASIC_CONVERGING", 77, NavStatus::kDegraded},
    {"PPP_BASIC", 78, NavStatus::kDegraded},
    {"INS_PPP_BASIC_CONVERGING", 79, NavStatus::kDegraded},
    {"INS_PPP_BASIC", 80, NavStatus::kDegraded},
};

}  // namespace

NavStatus novatel_position(std::uint32_t solution_status, std::uint32_t position_type) {
  if (solution_status != 0) return NavStatus::kInvalid;  // anything but SOL_COMPUTED
  for (const PositionType& t : kPositionTypes) {
    if (t.code == position_type) return t.status;
  }
  return NavStatus::kInvalid;
}

bool novatel_position_type_from_name(std::string_view name, std::uint32_t& out) {
  for (const PositionType& t : kPositionTypes) {
    if (t.name == name) {
      out = t.code;
      return true;
    }
  }
  return false;
}

NavStatus applanix_alignment(std::uint8_t alignment) {
  switch (alignment) {
    case 0:
      return NavStatus::kGood;  // full navigation, user accuracies met
    case 1:
      return NavStatus::kDegraded;  // fine alignment, RMS heading < 15 deg
    case 2:                         // GC CHI 2
    case 3:                         // PC CHI 2
    case 4:                         // GC CHI 1
    case 5:                         // PC CHI 1
    case 6:                         // coarse leveling
    case 7:                         // initial solution assigned
      return NavStatus::kAligning;
    default:
      return NavStatus::kInvalid;  // 8 no valid solution, 0xFF invalid, undefined
  }
}

}  // namespace georef::core::decode::fix_status
