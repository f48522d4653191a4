// u-blox UBX binary decoder (NEO-M8L/M8U ADR/UDR, ZED-F9P/F9R and relatives).
//
// Documents followed (docs/protocols.md lists them per protocol):
//  * Framing and checksum: B5 62 | class | id | length u16 LE | payload | CK_A CK_B, 8-bit
//    Fletcher over class..payload (u-blox ZED-F9P Interface Description UBX-18010854 R04;
//    KumarRobotics/ublox `checksum.h`).
//  * NAV-PVT 0x01 0x07 and TIM-TM2 0x0D 0x03: UBX-18010854 R04 tables (pp. 150-151, 182-183).
//  * NAV-ATT 0x01 0x05, NAV-TIMEGPS 0x01 0x20, ESF-INS 0x10 0x15, HNR-PVT 0x28 0x00, HNR-ATT 0x28
//    0x01, HNR-INS 0x28 0x02: u-blox 8 / M8 Receiver Description incl. Protocol Specification
//    UBX-13003221, field tables as given by KumarRobotics/ublox `ublox_msgs/msg/{NavATT,
//    NavTIMEGPS,EsfINS,HnrPVT}.msg` and cross-checked on the gpsd NEO-M8L/M8U captures.
//  * NAV-PVAT 0x01 0x17 (F9R sensor fusion, 116 B): semuconsulting/pyubx2 `ubxtypes_get.py`
//    "NAV-PVAT", cross-checked on the pyubx2 SF-calibration capture (its iTOW, UTC date and
//    attitude agree with the NAV-ATT of the same epoch).
//
// What each message becomes (angles in rad, heights ellipsoidal, velocity NED m/s):
//  * NAV-PVT, NAV-PVAT, HNR-PVT -> NavRecord: position (lat, lon, height above ellipsoid) when
//    fixType is 1..4; NAV-PVT / NAV-PVAT also velocity N/E/D; sigmas north = east = hAcc,
//    down = vAcc, vn = ve = vd = sAcc (u-blox gives one horizontal figure; used per axis, as the
//    KumarRobotics ROS driver does: conservative). NAV-PVAT also roll / pitch / heading of the
//    vehicle where its flags say valid, sigmas accRoll/accPitch/accHeading. HNR-PVT has no NED
//    velocity (only 2-D ground speed, 3-D speed and course: the sign of the vertical component
//    is not in the frame), so its records carry no kVelocity.
//  * NAV-ATT, HNR-ATT -> NavRecord with roll, pitch, heading and their sigmas; an angle whose
//    accuracy is 0 is "not available" and left out. The angles refer to the receiver's vehicle
//    frame (ADR) or body frame (UDR) after its own IMU-mount alignment, x forward, y right,
//    z down, R_n_b = Rz(heading) Ry(pitch) Rx(roll).
//  * NAV-TIMEGPS -> TimeFix: week, iTOW + fTOW (ns), valid = towValid && weekValid,
//    gps_minus_utc_s = leapS, utc_offset_valid = leapSValid.
//  * TIM-TM2 -> EventMark per new edge (see UbxDecoderConfig::mark_edge): input = ch + 1, time =
//    wn + towMs ms + towSubMs ns, count = the rising-edge counter. An edge is dropped (counted in
//    UbxMessageCounts::marks_without_time) when flags say the time is not valid, or the time
//    base is receiver time, or it is UTC before a valid leapS is known: an EventMark has no
//    validity flag and an unusable time must not look like a good one. The time base "GNSS"
//    is taken to be GPS (CFG-TP5 must select GPS, the default); "UTC" is converted with the
//    last valid NAV-TIMEGPS leapS. Jumps of `count` are added to marks_missed (the receiver
//    reports only the last edge per navigation epoch).
//  * ESF-INS, HNR-INS: known and length-checked, but nothing is emitted (rates and
//    accelerations have no place in a NavRecord). Everything else (MON, ESF-MEAS/STATUS/ALG,
//    NAV-COV, zero-length polls, ...) is accepted and counted in unknown_messages.
//
// Status (NavRecord::status, with kStatus): fix_status::ubx_fix (the one table of every protocol,
// docs/protocols.md) from fixType, flags bit 0 gnssFixOK and flags bits 6-7 carrSoln:
//    gnssFixOK clear, or fixType 0 (no fix), 5 (time only) or > 5  -> kInvalid
//    fixType 1 (dead reckoning only) or 2 (2-D)                  -> kDegraded
//    fixType 3 (3-D) or 4 (GNSS + dead reckoning), carrSoln fixed -> kGood, else kDegraded
//  HNR-PVT has no carrSoln: it takes that of the last NAV-PVT / NAV-PVAT within 2 s of its own
//  time (none: not fixed). u-blox has no alignment state in these messages; kAligning is never
//  produced. receiver_status = fixType | flags << 8 (the raw bytes).
//
// Time: every record is tagged with iTOW (ms, the GPS time of week of the navigation epoch)
// in the full GPS week. iTOW is what ties the messages of one epoch together (NAV-PVT, NAV-ATT,
// ESF-INS, HNR-*), so the NavAssembler can merge them; the exact epoch differs from iTOW by
// fTOW (NAV-TIMEGPS, |fTOW| <= 0.5 ms; -0.42 ms in the NEO-M8L capture), which is not applied.
// iTOW carries no week. The week is taken, in this order, from:
//   1. the message's own UTC date and time (NAV-PVT, NAV-PVAT, HNR-PVT; used when validDate
//      and validTime are set): UTC + GPS-UTC gives GPS time to within seconds, and the week
//      that puts iTOW nearest to it is taken -- iTOW gives the exact time, the UTC fields only
//      the week, so a stale leap second count does no harm;
//   2. the last GPS time resolved (from NAV-TIMEGPS with towValid and weekValid, or from 1.):
//      the week that puts iTOW nearest to it (this also follows week rollovers).
// A navigation message whose week cannot be resolved yet (nothing of the above seen) is not
// emitted, and is counted in UbxMessageCounts::without_week. time_valid is then NAV-PVT /
// NAV-PVAT valid.validTime, HNR-PVT flags WKNSET && TOWSET, and true for NAV-ATT / HNR-ATT.
//
// Framing: non-UBX bytes (interleaved NMEA, garbage) are skipped and counted; a candidate frame
// that fails (checksum, oversize, or a known message whose declared length is impossible for
// its type -- rejected at the header, counted malformed, so a corrupted length does not hold up
// the stream while up to 4 KiB arrive) gives up ONE byte and the rest is scanned again.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "georef/core/capacities.hpp"
#include "georef/core/decode/decoder.hpp"

namespace georef::core::decode {

struct UbxDecoderConfig {
  /// Which TIM-TM2 edge is the camera's exposure pulse.
  enum class MarkEdge : std::uint8_t { kRising, kFalling, kBoth };
  MarkEdge mark_edge = MarkEdge::kRising;
};

/// Accepted frames per decoded message type, and what was withheld.
struct UbxMessageCounts {
  std::uint64_t nav_pvt = 0;
  std::uint64_t nav_pvat = 0;
  std::uint64_t nav_att = 0;
  std::uint64_t nav_timegps = 0;
  std::uint64_t hnr_pvt = 0;
  std::uint64_t hnr_att = 0;
  std::uint64_t hnr_ins = 0;  ///< known, nothing emitted
  std::uint64_t esf_ins = 0;  ///< known, nothing emitted
  std::uint64_t tim_tm2 = 0;
  std::uint64_t without_week = 0;        ///< nav messages withheld: GPS week not known yet
  std::uint64_t marks_without_time = 0;  ///< TIM-TM2 edges dropped: no usable GPS time
  std::uint64_t marks_missed = 0;        ///< edges the receiver did not report (count jumps)
};

class UbxDecoder final : public Decoder {
 public:
  explicit UbxDecoder(const UbxDecoderConfig& config = {});

  void feed(const std::uint8_t* data, std::size_t size, RecordSink& sink) override;
  void reset() override;
  [[nodiscard]] std::size_t buffered() const override { return tail_ - head_; }
  [[nodiscard]] Protocol protocol() const override { return Protocol::kUbx; }
  [[nodiscard]] const UbxMessageCounts& message_counts() const { return counts_; }

 private:
  enum class Outcome : std::uint8_t { kDecoded, kIgnored, kUnknown, kMalformed };
  // Navigation record streams, for the out-of-order count (each message type on its own:
  // HNR-PVT runs ahead of the NAV-PVT of the same epoch).
  enum Stream : std::uint8_t {
    kNavPvtStream,
    kNavPvatStream,
    kNavAttStream,
    kHnrPvtStream,
    kHnrAttStream,
    kStreamCount
  };
  // The UTC date and time fields of NAV-PVT / NAV-PVAT / HNR-PVT.
  struct UtcFields {
    std::uint16_t year;
    std::uint8_t month, day, hour, minute, second;
    bool valid;  // validDate && validTime
  };
  struct TowTime {
    bool resolved = false;  // the week is known
    GpsTime t;
  };

  void parse(RecordSink& sink);
  void skip_one();
  [[nodiscard]] static bool length_possible(std::uint8_t cls, std::uint8_t id, std::size_t length);
  Outcome dispatch(std::uint8_t cls, std::uint8_t id, const std::uint8_t* p, std::size_t n,
                   RecordSink& sink);

  // Message handlers (ubx_messages.cpp): validate everything before emitting anything.
  Outcome on_nav_pvt(const std::uint8_t* p, RecordSink& sink);
  Outcome on_nav_pvat(const std::uint8_t* p, RecordSink& sink);
  Outcome on_attitude(const std::uint8_t* p, std::uint32_t message_id, Stream stream,
                      RecordSink& sink);
  Outcome on_nav_timegps(const std::uint8_t* p, RecordSink& sink);
  Outcome on_hnr_pvt(const std::uint8_t* p, RecordSink& sink);
  Outcome on_tim_tm2(const std::uint8_t* p, RecordSink& sink);

  // The UTC fields starting at payload offset `at` (year u16, month, day, hour, min, sec),
  // valid when the `valid` byte has validDate and validTime and the values are possible.
  static UtcFields utc_fields(const std::uint8_t* p, std::size_t at, std::uint8_t valid);
  TowTime resolve_tow(std::uint32_t itow_ms, const UtcFields* utc);
  void emit_nav(const NavRecord& record, Stream stream, RecordSink& sink);
  void remember_carrier(std::uint8_t flags, GpsTime t);
  [[nodiscard]] std::uint8_t carrier_at(GpsTime t) const;

  UbxDecoderConfig config_;
  UbxMessageCounts counts_;
  std::array<std::uint8_t, capacity::kDecoderFrameBytes> buf_{};
  std::size_t head_ = 0;  // first byte not yet consumed
  std::size_t tail_ = 0;  // one past the last byte received
  bool in_sync_ = false;  // the last thing seen was an accepted frame

  // Time state.
  bool have_reference_ = false;
  GpsTime reference_;  // last GPS time resolved with a known week
  bool leap_valid_ = false;
  std::int32_t leap_s_ = 18;  // last valid NAV-TIMEGPS leapS (18 s before one is seen)
  std::array<bool, kStreamCount> have_last_{};
  std::array<GpsTime, kStreamCount> last_{};
  bool have_mark_count_ = false;
  std::uint16_t mark_count_ = 0;
  // The carrier solution (carrSoln) of the last NAV-PVT / NAV-PVAT and its epoch: HNR-PVT, the
  // high-rate output of the same solution, has no carrSoln of its own.
  bool have_carrier_ = false;
  std::uint8_t carrier_ = 0;
  GpsTime carrier_t_;
};

}  // namespace georef::core::decode
