// NMEA 0183 decoder: GGA, RMC, ZDA, GST, HDT, THS and the attitude form of $PASHR.
//
// Sources (docs/protocols.md lists them per protocol): gpsd www/NMEA.adoc ("NMEA Revealed", E. S.
// Raymond) for the framing and the standard sentences; gpsd gpsd/packet.c nmea_checksum (8-bit XOR
// of the characters between '$'/'!' and '*', two hex digits, lower case accepted) and
// include/gpsd.h (NMEA_MAX, real sentences up to 130 characters); gpsd drivers/driver_nmea0183.c
// processPASHR (Ashtech $PASHR,<alpha>... versus attitude $PASHR,<time>,<heading>,T,...: field 3 ==
// "T"); Trimble help "NMEA-0183 message: PASHR" (fields 1-11, GNSS quality 0-6, IMU alignment 0-4)
// and NovAtel OEM7 "PASHR" log (GPS quality 0 none / 1 non-RTK / 2 RTK fixed, INS flag 0/1).
//
// Framing. A sentence runs from '$' (or '!') to the first CR or LF and must end in "*hh"; at most
// NmeaConfig::max_sentence_bytes bytes including the start character and the terminator (the
// standard says 82, real receivers exceed it). A sentence without a checksum is rejected and
// counted as a checksum failure (NMEA allows the checksum to be optional, but without it a line
// error would be accepted). The CR/LF after an accepted sentence counts as part of its frame.
// Since '$' and '!' never occur inside a sentence, a new start character ends a candidate: it is
// rejected and the scan restarts at that character, which is "skip one byte and rescan" here.
// A rejected candidate counts as a checksum failure (or as oversize) only if it has the shape of
// a sentence: printable ASCII after the start character, beginning with an address of at least
// two letters or digits followed by ',' or '*'. Otherwise its start character was just a '$' or
// '!' byte among binary data -- on a u-blox port every UBX frame holding a 0x24 byte starts one --
// and its bytes are skipped as garbage (a resync only if the decoder was in sync), so that the
// failures count damaged sentences, not the binary protocol interleaved with them.
// After the checksum, a frame whose characters or fields are impossible is counted malformed and
// its bytes are skipped; a frame of another type (GSV, GSA, VTG, PSTI, AIS '!' ...) or of another
// talker is counted as unknown. Talkers decoded: GP, GL, GA, GB, BD, GQ, GN, GI (NavIC/IRNSS),
// IN (integrated navigation) and HE/HC (gyro compasses, which send HDT/THS); proprietary:
// $PASHR.
//
// Records (one per sentence, only the fields the sentence has; the assembler merges them):
//   GGA   -> NavRecord kPosition | kStatus. h_ell = MSL altitude + geoid separation (field 11); a
//            GGA without geoid separation uses NmeaConfig::fallback_geoid_separation_m, and if that
//            is NaN (the default) h_ell_m is NaN: this decoder has no geoid model.
//            Status from the quality field (fix_status.hpp): 4 RTK fixed -> kGood; 1 SPS, 2 DGPS, 3
//            PPS, 5 RTK float, 6 dead reckoning, 9 SBAS -> kDegraded; 0 invalid, 7 manual, 8
//            simulator -> kInvalid. receiver_status = quality.
//   RMC   -> NavRecord kVelocity (only with status A, and a course or zero speed) | kStatus:
//            v_n = (SOG cos COG, SOG sin COG, NaN): NMEA gives no vertical velocity, so v_d is NaN.
//            RMC carries no height, so it gives no position (GGA does). Status (kStatus only where
//            the RMC says its fix class, fix_status.hpp): V -> kInvalid; A with FAA mode R ->
//            kGood, A/P/F/E -> kDegraded, N/M/S -> kInvalid; mode D (NMEA 2.3 receivers send it
//            for RTK too) or none -> no kStatus, the epoch's GGA says. receiver_status = status
//            char << 8 | mode char. Its date (ddmmyy, years 80-99 -> 1980-1999, 00-79 -> 2000-2079)
//            becomes the decoder's date (see Time).
//   ZDA   -> TimeFix (utc_offset_valid = false: the offset is this decoder's LeapSeconds table,
//            not the receiver's) and the decoder's date.
//   GST   -> NavRecord kPositionSigma: north/east/down = latitude/longitude/altitude 1-sigma [m].
//   HDT   -> NavRecord kHeading (true heading).
//   THS   -> NavRecord kHeading (modes A, E) | kStatus: A -> kGood, E (estimated) -> kDegraded,
//            M/S/V -> kInvalid (no heading). receiver_status = mode char.
//   PASHR -> NavRecord kRoll | kPitch | kHeading, kAttitudeSigma where the roll/pitch/heading
//            standard deviations are present, kStatus where fields 10 and 11 are (see
//            PashrDialect). receiver_status = GNSS quality << 8 | IMU status. Roll and pitch are
//            taken as the aerospace convention (roll positive right side down, pitch positive nose
//            up); no source read states the PASHR signs (UNVERIFIED). Heave is not decoded.
// Angles in radians, heights ellipsoidal in metres, velocity NED m/s. A value a sentence does not
// give is NaN (sigmas of every record start as NaN, as NavSigmas documents).
//
// Time. NMEA gives UTC time of day; the date comes from RMC (status A) or ZDA. A sentence's time
// of day is combined with the last known date, crossing midnight when the time of day moves by
// more than 12 h from the previous one. GPS time = UTC + (GPS - UTC) from the core::LeapSeconds
// table the decoder holds (built-in table; the host may update it through leap_seconds() with a
// receiver's value, e.g. from a u-blox or NovAtel decoder). Before any date (and without
// NmeaConfig::initial_date) records have time_valid = false and t_gps = 0. A date that disagrees
// with the running one is adopted only when the next date sentence confirms it (a corrupted
// sentence that passed the weak checksum must not re-date the flight). HDT and THS carry no time:
// they are stamped with the time of the last timed sentence (the receiver's epoch) if the stream
// has been intact since it (no skipped byte, no rejected frame); otherwise no record is emitted,
// since the heading's epoch is unknown. out_of_order_times counts records of one sentence type
// whose time is not after the previous one of that type (several types share an epoch).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "georef/core/capacities.hpp"
#include "georef/core/decode/decoder.hpp"
#include "georef/core/utc.hpp"

namespace georef::core::decode {

/// Longest sentence buffered, '$' to line end inclusive (gpsd accepts 130; 256 leaves room).
inline constexpr std::size_t kNmeaMaxSentenceBytes = 256;
static_assert(kNmeaMaxSentenceBytes <= capacity::kDecoderFrameBytes);

/// NavRecord/TimeFix message_id of a sentence: its formatter without the talker ("GGA") or, for a
/// proprietary sentence, the characters after 'P' ("ASHR"), packed big-endian (up to 4 chars).
constexpr std::uint32_t nmea_message_id(const char* formatter) {
  std::uint32_t id = 0;
  for (int i = 0; i < 4 && formatter[i] != '\0'; ++i) {
    id = (id << 8) | static_cast<std::uint8_t>(formatter[i]);
  }
  return id;
}

/// How the two status fields of an attitude $PASHR read.
enum class PashrDialect : std::uint8_t {
  /// NovAtel OEM7 (>= 7.03), POS MV and OxTS: field 10 GPS quality 0 none / 1 non-RTK / 2 RTK
  /// fixed, field 11 INS flag 0 not aligned / 1 aligned. INS 1 with quality 2 -> kGood, INS 1
  /// otherwise -> kDegraded, INS 0 -> kAligning. (NovAtel documents it; OxTS's own definition
  /// was not found: UNVERIFIED for the OxTS fixture.)
  kTwoLevel,
  /// Trimble: field 10 GNSS quality as GGA, field 11 IMU alignment 0 GPS only, 1 coarse
  /// leveling, 2 degraded, 3 aligned, 4 full navigation -> kDegraded, kAligning, kDegraded,
  /// kDegraded, kGood.
  kTrimble,
};

/// A UTC calendar date; year 0 means none.
struct NmeaDate {
  std::int32_t year = 0;
  std::int32_t month = 0;
  std::int32_t day = 0;
};

struct NmeaConfig {
  /// Longest sentence accepted, bytes from '$' through the line end; clamped to [16, 256].
  std::size_t max_sentence_bytes = kNmeaMaxSentenceBytes;
  /// Geoid separation (ellipsoid height - MSL height, m) for GGA sentences that leave it empty,
  /// e.g. the project area's undulation. NaN: such a GGA gives h_ell_m = NaN.
  double fallback_geoid_separation_m = std::numeric_limits<double>::quiet_NaN();
  /// UTC date of the first sentence, when the host knows it (mission plan, host clock): times
  /// are valid from the first sentence instead of from the first RMC/ZDA. A different date from
  /// two RMC/ZDA sentences replaces it.
  NmeaDate initial_date{};
  PashrDialect pashr_dialect = PashrDialect::kTwoLevel;
};

struct NmeaFields;  // the fields of one sentence (nmea_fields.hpp)

class NmeaDecoder final : public Decoder {
 public:
  explicit NmeaDecoder(const NmeaConfig& config = {});

  void feed(const std::uint8_t* data, std::size_t size, RecordSink& sink) override;
  void reset() override;
  [[nodiscard]] std::size_t buffered() const override { return len_; }
  [[nodiscard]] Protocol protocol() const override { return Protocol::kNmea; }

  /// GPS - UTC used to turn NMEA's UTC into GPS time; update it with a receiver's report.
  [[nodiscard]] LeapSeconds& leap_seconds() { return leaps_; }
  [[nodiscard]] const LeapSeconds& leap_seconds() const { return leaps_; }
  /// True once a date is known (from the configuration, RMC or ZDA).
  [[nodiscard]] bool date_known() const { return date_known_; }

  /// A UTC time of day as a sentence gives it.
  struct TimeOfDay {
    std::int32_t hour = 0, minute = 0, second = 0, nanosecond = 0;
  };

 private:
  // What decoding one checksum-valid sentence gave.
  enum class Outcome : std::uint8_t { kDecoded, kUnknown, kMalformed };
  // Sentence types whose nav records are timed, for out_of_order_times.
  enum class Kind : std::uint8_t { kGga, kRmc, kGst, kHdt, kThs, kPashr, kCount };
  struct Stamp {
    GpsTime t;
    bool valid = false;
  };

  void consume(std::uint8_t byte, RecordSink& sink);
  void finish_candidate(RecordSink& sink);
  void reject(std::uint64_t& counter);
  /// A candidate that failed its checksum or ran too long: counted in `counter` only if it has
  /// the shape of a sentence (sentence_like), else its bytes are garbage like any other.
  void reject_candidate(std::uint64_t& counter);
  [[nodiscard]] bool sentence_like() const;
  void skip_bytes(std::size_t n);
  Outcome decode(const char* body, std::size_t size, RecordSink& sink);
  Outcome decode_gga(const NmeaFields& f, RecordSink& sink);
  Outcome decode_rmc(const NmeaFields& f, RecordSink& sink);
  Outcome decode_zda(const NmeaFields& f, RecordSink& sink);
  Outcome decode_gst(const NmeaFields& f, RecordSink& sink);
  Outcome decode_hdt(const NmeaFields& f, RecordSink& sink);
  Outcome decode_ths(const NmeaFields& f, RecordSink& sink);
  Outcome decode_pashr(const NmeaFields& f, RecordSink& sink);

  // Time keeping. time_of() gives the GPS time of a time of day on the running date (crossing
  // midnight as needed); commit() makes it the running time (anchor of the date, epoch of
  // HDT/THS) once the sentence has been validated; observe_date() feeds a sentence's own date.
  struct Timing {
    Stamp stamp;
    std::int64_t day = 0;     // the running date for this time of day, days since 1970-01-01
    std::int64_t tod_ns = 0;  // time of day
  };
  [[nodiscard]] bool utc_to_gps(std::int64_t days, const TimeOfDay& tod, GpsTime& out) const;
  [[nodiscard]] std::int64_t running_day(std::int64_t tod_ns) const;
  [[nodiscard]] bool time_of(const TimeOfDay& tod, Timing& out) const;
  void commit(const Timing& timing);
  void observe_date(std::int64_t days, const Timing& timing);
  static void stamp(NavRecord& record, const Stamp& s);
  void emit(NavRecord& record, Kind kind, RecordSink& sink);
  [[nodiscard]] NavRecord new_record(const char* formatter) const;

  NmeaConfig config_;
  LeapSeconds leaps_;

  std::array<std::uint8_t, kNmeaMaxSentenceBytes> buf_{};
  std::size_t len_ = 0;
  int trailing_terminators_ = 0;  // CR/LF after an accepted frame still counted in it
  bool in_sync_ = false;

  bool date_known_ = false;
  std::int64_t date_days_ = 0;  // running UTC date, days since 1970-01-01
  bool anchor_set_ = false;     // anchor_tod_ns_ is the time of day that date_days_ belongs to
  std::int64_t anchor_tod_ns_ = 0;
  bool pending_valid_ = false;  // a disagreeing date waiting for confirmation
  std::int64_t pending_delta_days_ = 0;

  bool epoch_known_ = false;  // a timed sentence was decoded and the stream is intact since
  Stamp epoch_;

  std::array<GpsTime, static_cast<std::size_t>(Kind::kCount)> last_time_{};
  std::array<bool, static_cast<std::size_t>(Kind::kCount)> have_last_time_{};
};

}  // namespace georef::core::decode
