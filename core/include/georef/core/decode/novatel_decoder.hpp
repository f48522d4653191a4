// NovAtel OEM6 / OEM7 (SPAN) logs: binary (long header AA 44 12, short header AA 44 13) and
// ASCII (long '#', short '%'), as a receiver port sends them, interleaved with other output.
//
// Sources (docs/protocols.md lists them per protocol): OEM7 Commands and Logs Reference Manual at
// docs.novatel.com/OEM7 -- Messages/Binary, ASCII, 32_Bit_CRC, GPS_Reference_Time_Statu,
// Message_Time_Stamps; SPAN_Logs/INSPVAX, INSPVA, INSPVAS, INSSTDEV, MARKxPVA; Logs/TIME,
// MARKxTIME, MARKxPOS; the OEM7 SPAN Installation and Operation manual ("Inertial Solution
// Status" table); NovAtel APN-030 (CRC); SPAN-SE User Manual p.235 (MARKxPVA offsets); body sizes
// cross-checked with novatel/novatel_oem7_driver oem7_messages.h (static_assert sizes) and
// swri-robotics/novatel_gps_driver; verified on the real OEM7 and ProPak6 captures in
// ../shared/fixtures/novatel and on the ASCII examples of the docs.
//
// Framing. Binary long: sync AA 44 12, header length byte (28 on OEM6/7, used as given, >= 28),
// ushort id, message type (bit 7 = response: counted unknown), port, ushort body length, ...,
// uchar time status, ushort week, GPSec ms of week, ulong receiver status; body; CRC-32 LE.
// Binary short: AA 44 13, uchar body length, ushort id, ushort week, GPSec ms; body; CRC-32.
// ASCII long: "#NAMEA,port,seq,idle,time status,week,seconds,rx status,reserved,version;" body
// "*" 8 hex digits; ASCII short: "%NAMEA,week,seconds;" body "*crc". The CRC (novatel_crc.hpp)
// covers sync through body (binary) or the characters between '#'/'%' and '*' (ASCII); a CR/LF
// right after an ASCII log belongs to it. Enumerations are numbers in binary and names in ASCII.
// A candidate whose CRC fails counts as a checksum failure; a binary header length < 28, or an
// ASCII candidate with a non-printable character before '*' or without 8 hex digits after it,
// is broken; a frame longer than capacity::kDecoderFrameBytes is oversize; a frame whose CRC
// passes but whose body length / field count is not the documented one, or whose values are
// impossible (time out of range, non-finite or out-of-range position), is malformed. Each of
// these releases one byte and the rest is rescanned. Anything else whose CRC passes is counted
// in unknown_messages (BESTPOS, CORRIMUS, INSCONFIG, responses, ...).
//
// Time. A long header carries the GPS reference week and ms of week with a time status; the time
// is valid from COARSE (100) up (and for SPAN-SE's "EXACT"); UNKNOWN (20, receiver counting from
// week 0), APPROXIMATE and COARSEADJUSTING are not valid. A short header has no time status: its
// time is taken as valid when the week is not 0. Logs with their own week and seconds (INSPVA,
// INSPVAS, MARKxPVA, MARKxTIME) are timed by those (full resolution; they must also not be week
// 0); the others by the header. All times are GPS reference time as the receiver gives it; the
// MARKxTIME clock offset (GPS system time = reference time - offset, ~1e-9 s when steering) is
// not applied, so that marks and navigation stay on the same scale.
//
// Logs decoded (message_id = the NovAtel id, also for ASCII):
//  * INSPVAX (1465, 126 B) -> NavRecord: lat, lon [deg -> rad], height = "height above mean sea
//    level" + undulation -> ellipsoidal; N/E/Up velocity -> NED (vd = -up); roll, pitch, azimuth
//    [deg -> rad]; the nine sigmas (lat/lon/height m -> north/east/down, velocity m/s, attitude
//    deg -> rad); INS status; time from the header.
//  * INSPVA (507) / INSPVAS (508, short header), 88 B -> NavRecord: as INSPVAX but the height is
//    already ellipsoidal and no sigmas; time from the body's week and seconds.
//  * INSSTDEV (2051) / INSSTDEVS (2052, short header), 52 B -> NavRecord with only the three
//    sigma fields; time from the header.
//  * TIME (101, 44 B) -> TimeFix: header time; gps_minus_utc_s = -utc_offset rounded to the
//    second (utc_offset -18.000000002 -> 18), utc_offset_valid when utc_status is VALID (1).
//  * MARKTIME (231, deprecated) / MARK1TIME (1130), MARK2TIME (616), MARK3TIME (1075),
//    MARK4TIME (1076), 40 B -> EventMark input 1..4 at the body's week + seconds (10 ns).
//  * MARKPOS (181), MARK2POS (615), MARK3POS (1738), MARK4POS (1739), BESTPOS layout 72 B ->
//    EventMark with solution: antenna position (MSL + undulation), position sigmas, status
//    from the solution status and position type (fix_status::novatel_position: RTK fixed types
//    kGood, other computed types kDegraded, NONE / FIXEDPOS / not computed kInvalid; raw solution
//    status in receiver_status); time from the header (the mark time, to 1 ms).
//  * MARK1PVA (1067), MARK2PVA (1068), MARK3PVA (1118), MARK4PVA (1119), INSPVA layout 88 B ->
//    EventMark with solution (position, velocity, attitude, INS status) at the body's time.
//    The solution is at the IMU unless SETINSTRANSLATION/SETINSROTATION MARKx were given.
// EventMark::count is 0 (NovAtel marks carry no counter). A mark whose time is not valid is not
// an EventMark (it has no validity flag) but a StatusNote saying so, never silently shifted.
//
// Attitude. NovAtel gives roll (right-handed about the vehicle y = forward axis), pitch (about
// x = right) and azimuth (left-handed about z = up, clockwise from north) in the order -Z X Y from
// local level (ENU) to the vehicle frame (x right, y forward, z up). Re-expressed in NED and
// body x forward / y right / z down, that rotation is exactly Rz(azimuth) Ry(pitch) Rx(roll), the
// aerospace sequence of docs/frames.md, so the three angles are taken over as they are. They
// refer to the SPAN vehicle frame (or the IMU body frame when no vehicle rotation is set).
//
// INS status -> NavStatus (fix_status::novatel_ins; raw code in receiver_status):
//   3 INS_SOLUTION_GOOD                                                   -> kGood
//   2 INS_HIGH_VARIANCE, 6 INS_SOLUTION_FREE, 7 INS_ALIGNMENT_COMPLETE    -> kDegraded
//   1 INS_ALIGNING, 8 DETERMINING_ORIENTATION, 9 WAITING_INITIALPOS,
//   10 WAITING_AZIMUTH, 11 INITIALIZING_BIASES, 12 MOTION_DETECT          -> kAligning
//   0 INS_INACTIVE and anything else (ASCII: unknown name, raw 0xFFFF)    -> kInvalid
//
// out_of_order_times counts, per message id, nav records with a valid time not after the previous
// valid one of the same id. reset() forgets the partial frame only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "georef/core/capacities.hpp"
#include "georef/core/decode/decoder.hpp"
#include "georef/core/decode/novatel_log.hpp"

namespace georef::core::decode {

/// What the two NovAtel decoders share: the frame buffer and its resynchronisation, and the
/// conversion of parsed logs into records. Not used directly.
class NovatelDecoderBase : public Decoder {
 public:
  void feed(const std::uint8_t* data, std::size_t size, RecordSink& sink) final;
  void reset() final;
  [[nodiscard]] std::size_t buffered() const final { return size_; }

 protected:
  /// The verdict on the candidate frame at the start of the buffer.
  enum class Scan : std::uint8_t {
    kNeedMore,      ///< could be a frame, wait for more bytes
    kNotStart,      ///< the first byte cannot start a frame (garbage)
    kBroken,        ///< started like a frame, cannot be one
    kChecksumFail,  ///< complete, CRC wrong
    kOversize,      ///< longer than the buffer
    kFrame,         ///< complete, CRC right; `length` bytes
    kTrailer,       ///< one byte that belongs to the frame before it (ASCII CR/LF)
  };
  struct ScanResult {
    Scan kind = Scan::kNeedMore;
    std::size_t length = 0;
  };
  enum class Parse : std::uint8_t { kOk, kUnknown, kMalformed };
  /// A parsed log: `kind` says which member is filled.
  struct ParsedLog {
    novatel::LogKind kind = novatel::LogKind::kUnknown;
    novatel::LogHeader header;
    novatel::InsPva pva;  ///< INSPVA(S), MARKxPVA
    novatel::InsPvax pvax;
    novatel::Sigmas sigmas;  ///< INSSTDEV(S)
    novatel::TimeLog time;
    novatel::MarkTime mark_time;
    novatel::MarkPos mark_pos;
  };

  /// Judges the candidate at `p[0]` (`n` >= 1 bytes buffered). Called once per new byte, and
  /// again whenever the buffer start moves (after restart()). A kNotStart result may give in
  /// `length` how many bytes from p[0] certainly start no frame (0 counts as 1), so that a stream
  /// of another protocol is skipped a run at a time instead of a byte at a time.
  virtual ScanResult scan(const std::uint8_t* p, std::size_t n) = 0;
  /// Parses a frame whose CRC passed.
  virtual Parse parse(const std::uint8_t* frame, std::size_t n, ParsedLog& out) = 0;
  /// The buffer start moved: forget any state about the previous candidate.
  virtual void restart() {}
  /// A frame was accepted (for ASCII: expect its CR/LF).
  virtual void frame_accepted() {}

 private:
  void process(RecordSink& sink);
  void skip_one();
  void skip(std::size_t count);
  void consume(std::size_t count);
  /// Builds and emits the records of a parsed log; false if a value was impossible.
  bool emit(const ParsedLog& log, RecordSink& sink);
  void emit_nav(const NavRecord& record, RecordSink& sink);
  void emit_mark(const EventMark& mark, bool valid, RecordSink& sink);

  std::array<std::uint8_t, capacity::kDecoderFrameBytes> buffer_{};
  std::size_t head_ = 0;   // first byte of the candidate
  std::size_t size_ = 0;   // bytes held from head_
  bool skipping_ = false;  // the last byte given up was skipped (a resync is in progress)
  static constexpr std::size_t kOrderSlots = 5;  // INSPVAX, INSPVA, INSPVAS, INSSTDEV, INSSTDEVS
  std::array<GpsTime, kOrderSlots> last_nav_time_{};
  std::array<bool, kOrderSlots> last_nav_known_{};
};

/// Binary logs, long and short header. No configuration.
class NovatelBinaryDecoder final : public NovatelDecoderBase {
 public:
  [[nodiscard]] Protocol protocol() const override { return Protocol::kNovatelBinary; }

 private:
  ScanResult scan(const std::uint8_t* p, std::size_t n) override;
  Parse parse(const std::uint8_t* frame, std::size_t n, ParsedLog& out) override;
};

/// ASCII logs, long ('#') and short ('%') header. No configuration.
class NovatelAsciiDecoder final : public NovatelDecoderBase {
 public:
  [[nodiscard]] Protocol protocol() const override { return Protocol::kNovatelAscii; }

 private:
  ScanResult scan(const std::uint8_t* p, std::size_t n) override;
  Parse parse(const std::uint8_t* frame, std::size_t n, ParsedLog& out) override;
  void restart() override { checked_ = 0; }
  void frame_accepted() override { trailer_ = 2; }

  std::size_t checked_ = 0;  // bytes of the candidate known printable and not '*'
  int trailer_ = 0;          // CR/LF bytes still allowed to join the last accepted frame
};

}  // namespace georef::core::decode
