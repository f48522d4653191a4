#include "georef/decode_command.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "common/capture_file.hpp"
#include "georef/cli_errors.hpp"
#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/text_row.hpp"

namespace georef::tools {
namespace {

using core::decode::EventMark;
using core::decode::NavRecord;
using core::decode::StatusNote;
using core::decode::TimeFix;
using firmware::TextRow;
namespace nav_field = core::decode::nav_field;

struct DecodeOptions {
  std::string file;
  std::string protocol = "auto";
  std::string format = "csv";
  int port = 0;
  bool counters_only = false;
};

// stdout in large blocks: records are formatted straight into one buffer, allocated once, and
// written with fwrite when it is full. No allocation, no flush per record; a write error stops
// the output once (failed(), error()).
class BlockOutput {
 public:
  explicit BlockOutput(std::FILE* out) : out_(out), buffer_(kBlockBytes + kRecordRoomBytes) {}

  /// Formats one record with `format(TextRow&)` at the end of the buffer. The room left is never
  /// below kRecordRoomBytes; should a record not fit it, it is formatted again into the emptied
  /// buffer.
  template <typename Format>
  void record(Format&& format) {
    if (failed_) return;
    TextRow row(buffer_.data() + used_, buffer_.size() - used_);
    format(row);
    if (row.overflowed()) {
      flush();
      if (failed_) return;
      TextRow again(buffer_.data(), buffer_.size());
      format(again);
      used_ = again.length();  // 0 (dropped) only for a record above 1 MiB: none can be
    } else {
      used_ += row.length();
    }
    if (used_ >= kBlockBytes) flush();
  }

  /// Writes what is buffered and flushes the stream; false on a write error.
  bool finish() {
    flush();
    if (!failed_ && std::fflush(out_) != 0) fail();
    return !failed_;
  }
  [[nodiscard]] bool failed() const { return failed_; }
  [[nodiscard]] int error() const { return errno_; }

 private:
  // 1 MiB writes: few system calls, and a buffer that stays in L2/L3 while it is filled.
  static constexpr std::size_t kBlockBytes = 1024 * 1024;
  // Above the longest record there can be: 20 values of at most 330 characters (%.10f of
  // 1.8e308), or a 96-byte status text escaped to 6 bytes a byte.
  static constexpr std::size_t kRecordRoomBytes = 64 * 1024;

  void flush() {
    if (failed_ || used_ == 0) return;
    if (std::fwrite(buffer_.data(), 1, used_, out_) != used_) fail();
    used_ = 0;
  }
  void fail() {
    failed_ = true;
    errno_ = errno;
  }

  std::FILE* out_;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  bool failed_ = false;
  int errno_ = 0;
};

// JSON object members in the order written: '{' before the first, ',' before the others.
class JsonMembers {
 public:
  explicit JsonMembers(TextRow& row) : row_(row) {}
  /// `key` is the member's name already quoted, with its colon: "\"lat_deg\":".
  template <std::size_t N>
  TextRow& key(const char (&key)[N]) {
    row_.character(first_ ? '{' : ',');
    first_ = false;
    row_.literal(key);
    return row_;
  }
  void close() { row_.literal("}\n"); }

 private:
  TextRow& row_;
  bool first_ = true;
};

// The CSV fields of a record: ",v" per value, or "," per value when the record has none.
void csv_fixed(TextRow& row, bool present, double value, int decimals) {
  row.character(',');
  if (present) row.fixed(value, decimals);
}

// CSV week and seconds of week, or two empty fields.
void csv_week_time(TextRow& row, core::GpsTime t, bool valid) {
  if (valid) {
    row.week_time(t);
  } else {
    row.character(',');
  }
}

// A name from the program's tables as a JSON string (lower-case words: escaped all the same, so
// that no new name can break a line).
void json_name(TextRow& row, const char* name) {
  row.json_string(name, std::strlen(name));
}

void csv_text(TextRow& row, const char* text) {
  // Commas and line ends would break the table: blanks instead.
  for (const char* c = text; *c != '\0'; ++c) {
    row.character(*c == ',' || *c == '\n' || *c == '\r' ? ' ' : *c);
  }
}

// One line per record, CSV or JSON lines; fields a record does not carry are left empty/out.
// JSON members are in the alphabetical order nlohmann::json wrote them in before (its objects
// are sorted maps), so that the lines stay those of earlier versions.
class Printer : public core::decode::RecordSink {
 public:
  Printer(bool json, std::FILE* out) : json_(json), out_(out) {
    if (!json_) {
      out_.record([](TextRow& row) {
        row.literal(
            "record,protocol,message_id,gps_week,time_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,"
            "roll_deg,pitch_deg,heading_deg,sigma_north_m,sigma_east_m,sigma_down_m,"
            "sigma_roll_mgon,sigma_pitch_mgon,sigma_heading_mgon,status,receiver_status,"
            "event_input,event_count,gps_minus_utc_s,text\n");
      });
    }
  }
  void on_nav(const NavRecord& r) override { print_nav("nav", r, nullptr); }
  void on_event(const EventMark& m) override {
    if (m.has_position) {
      print_nav("event", m.solution, &m);
    } else {
      NavRecord empty;
      empty.protocol = m.protocol;
      empty.message_id = m.message_id;
      empty.t_gps = m.t_gps;
      empty.time_valid = true;
      print_nav("event", empty, &m);
    }
  }
  void on_time(const TimeFix& f) override {
    out_.record([&](TextRow& row) { json_ ? time_json(row, f) : time_csv(row, f); });
  }
  void on_status(const StatusNote& n) override {
    out_.record([&](TextRow& row) { json_ ? status_json(row, n) : status_csv(row, n); });
  }

  [[nodiscard]] bool finish() { return out_.finish(); }
  [[nodiscard]] bool failed() const { return out_.failed(); }
  [[nodiscard]] int error() const { return out_.error(); }

 private:
  static void time_json(TextRow& row, const TimeFix& f) {
    JsonMembers j(row);
    if (f.utc_offset_valid) j.key("\"gps_minus_utc_s\":").signed_integer(f.gps_minus_utc_s);
    const core::GpsWeekTime wt = core::to_week_time(f.t_gps);
    if (f.time_valid) j.key("\"gps_week\":").signed_integer(wt.week);
    j.key("\"message_id\":").unsigned_integer(f.message_id);
    json_name(j.key("\"protocol\":"), core::decode::to_string(f.protocol));
    j.key("\"record\":").literal("\"time\"");
    if (f.time_valid) j.key("\"time_s\":").shortest(seconds_of_week(wt));
    j.close();
  }
  static void time_csv(TextRow& row, const TimeFix& f) {
    row.literal("time,");
    row.text(core::decode::to_string(f.protocol));
    row.character(',');
    row.unsigned_integer(f.message_id);
    row.character(',');
    csv_week_time(row, f.t_gps, f.time_valid);
    row.literal(",,,,,,,,,,,,,,,,,,,,");
    if (f.utc_offset_valid) row.signed_integer(f.gps_minus_utc_s);
    row.literal(",\n");
  }
  static void status_json(TextRow& row, const StatusNote& n) {
    JsonMembers j(row);
    j.key("\"message_id\":").unsigned_integer(n.message_id);
    json_name(j.key("\"protocol\":"), core::decode::to_string(n.protocol));
    j.key("\"record\":").literal("\"status\"");
    j.key("\"text\":").json_string(n.text, ::strnlen(n.text, sizeof n.text));
    j.close();
  }
  static void status_csv(TextRow& row, const StatusNote& n) {
    row.literal("status,");
    row.text(core::decode::to_string(n.protocol));
    row.character(',');
    row.unsigned_integer(n.message_id);
    row.literal(",,,,,,,,,,,,,,,,,,,,,,,");
    char text[sizeof n.text + 1];
    std::memcpy(text, n.text, sizeof n.text);
    text[sizeof n.text] = '\0';
    csv_text(row, text);
    row.character('\n');
  }

  // The double the JSON lines always carried (a product, not a quotient: the same bits as before).
  static double seconds_of_week(const core::GpsWeekTime& wt) {
    return static_cast<double>(wt.ns_of_week) * 1e-9;
  }

  void print_nav(const char* kind, const NavRecord& r, const EventMark* mark) {
    out_.record(
        [&](TextRow& row) { json_ ? nav_json(row, kind, r, mark) : nav_csv(row, kind, r, mark); });
  }

  static void nav_json(TextRow& row, const char* kind, const NavRecord& r, const EventMark* mark) {
    using core::rad_to_deg;
    using core::rad_to_mgon;
    const std::uint32_t f = r.fields;
    const bool position = (f & nav_field::kPosition) != 0;
    const bool velocity = (f & nav_field::kVelocity) != 0;
    const bool position_sigma = (f & nav_field::kPositionSigma) != 0;
    const bool attitude_sigma = (f & nav_field::kAttitudeSigma) != 0;
    const bool status = (f & nav_field::kStatus) != 0;
    const core::GpsWeekTime wt = core::to_week_time(r.t_gps);
    JsonMembers j(row);
    if (mark != nullptr) {
      j.key("\"event_count\":").unsigned_integer(mark->count);
      j.key("\"event_input\":").unsigned_integer(mark->input);
    }
    if (r.time_valid) j.key("\"gps_week\":").signed_integer(wt.week);
    if (position) j.key("\"h_m\":").shortest(r.position.h_ell_m);
    if (f & nav_field::kHeading) {
      j.key("\"heading_deg\":").shortest(rad_to_deg(r.attitude.heading_rad));
    }
    if (position) {
      j.key("\"lat_deg\":").shortest(rad_to_deg(r.position.lat_rad));
      j.key("\"lon_deg\":").shortest(rad_to_deg(r.position.lon_rad));
    }
    j.key("\"message_id\":").unsigned_integer(r.message_id);
    if (f & nav_field::kPitch) j.key("\"pitch_deg\":").shortest(rad_to_deg(r.attitude.pitch_rad));
    json_name(j.key("\"protocol\":"), core::decode::to_string(r.protocol));
    if (status) j.key("\"receiver_status\":").unsigned_integer(r.receiver_status);
    json_name(j.key("\"record\":"), kind);
    if (f & nav_field::kRoll) j.key("\"roll_deg\":").shortest(rad_to_deg(r.attitude.roll_rad));
    if (position_sigma) {
      j.key("\"sigma_down_m\":").shortest(r.sigmas.down_m);
      j.key("\"sigma_east_m\":").shortest(r.sigmas.east_m);
    }
    if (attitude_sigma) {
      j.key("\"sigma_heading_mgon\":").shortest(rad_to_mgon(r.sigmas.heading_rad));
    }
    if (position_sigma) j.key("\"sigma_north_m\":").shortest(r.sigmas.north_m);
    if (attitude_sigma) {
      j.key("\"sigma_pitch_mgon\":").shortest(rad_to_mgon(r.sigmas.pitch_rad));
      j.key("\"sigma_roll_mgon\":").shortest(rad_to_mgon(r.sigmas.roll_rad));
    }
    if (status) json_name(j.key("\"status\":"), core::to_string(r.status));
    if (r.time_valid) j.key("\"time_s\":").shortest(seconds_of_week(wt));
    if (velocity) {
      j.key("\"vd_mps\":").shortest(r.v_n_mps.z());
      j.key("\"ve_mps\":").shortest(r.v_n_mps.y());
      j.key("\"vn_mps\":").shortest(r.v_n_mps.x());
    }
    j.close();
  }

  static void nav_csv(TextRow& row, const char* kind, const NavRecord& r, const EventMark* mark) {
    using core::rad_to_deg;
    using core::rad_to_mgon;
    const std::uint32_t f = r.fields;
    row.text(kind);
    row.character(',');
    row.text(core::decode::to_string(r.protocol));
    row.character(',');
    row.unsigned_integer(r.message_id);
    row.character(',');
    csv_week_time(row, r.t_gps, r.time_valid);
    const bool position = (f & nav_field::kPosition) != 0;
    csv_fixed(row, position, rad_to_deg(r.position.lat_rad), 10);
    csv_fixed(row, position, rad_to_deg(r.position.lon_rad), 10);
    csv_fixed(row, position, r.position.h_ell_m, 4);
    const bool velocity = (f & nav_field::kVelocity) != 0;
    csv_fixed(row, velocity, r.v_n_mps.x(), 4);
    csv_fixed(row, velocity, r.v_n_mps.y(), 4);
    csv_fixed(row, velocity, r.v_n_mps.z(), 4);
    csv_fixed(row, (f & nav_field::kRoll) != 0, rad_to_deg(r.attitude.roll_rad), 9);
    csv_fixed(row, (f & nav_field::kPitch) != 0, rad_to_deg(r.attitude.pitch_rad), 9);
    csv_fixed(row, (f & nav_field::kHeading) != 0, rad_to_deg(r.attitude.heading_rad), 9);
    const bool position_sigma = (f & nav_field::kPositionSigma) != 0;
    csv_fixed(row, position_sigma, r.sigmas.north_m, 4);
    csv_fixed(row, position_sigma, r.sigmas.east_m, 4);
    csv_fixed(row, position_sigma, r.sigmas.down_m, 4);
    const bool attitude_sigma = (f & nav_field::kAttitudeSigma) != 0;
    csv_fixed(row, attitude_sigma, rad_to_mgon(r.sigmas.roll_rad), 3);
    csv_fixed(row, attitude_sigma, rad_to_mgon(r.sigmas.pitch_rad), 3);
    csv_fixed(row, attitude_sigma, rad_to_mgon(r.sigmas.heading_rad), 3);
    row.character(',');
    if (f & nav_field::kStatus) row.text(core::to_string(r.status));
    row.character(',');
    if (f & nav_field::kStatus) row.unsigned_integer(r.receiver_status);
    row.character(',');
    if (mark != nullptr) row.unsigned_integer(mark->input);
    row.character(',');
    if (mark != nullptr) row.unsigned_integer(mark->count);
    row.literal(",,\n");  // gps_minus_utc_s, text
  }

  bool json_;
  BlockOutput out_;
};

struct Silent : core::decode::RecordSink {};

int run_decode(const DecodeOptions& options) {
  core::decode::ProtocolSelection selection;
  if (!core::decode::parse_protocol_selection(options.protocol, selection)) {
    std::fprintf(stderr, "georef decode: --protocol '%s': expected one of %s\n",
                 options.protocol.c_str(), core::decode::protocol_selection_names());
    return 2;
  }
  if (options.port < 0 || options.port > 65535) {
    std::fprintf(stderr, "georef decode: --port %d: expected 0..65535\n", options.port);
    return 2;
  }
  auto set = std::make_unique<core::decode::DecoderSet>(selection);
  Capture capture;
  const bool packets = is_packet_capture(options.file);
  try {
    if (packets) capture = read_capture(options.file, static_cast<std::uint16_t>(options.port));
  } catch (const CaptureError& e) {
    std::fprintf(stderr, "georef decode: %s\n", e.what());
    return 1;
  }
  // A damaged capture is decoded up to the damage (a killed tcpdump, a full disk): one warning,
  // and the exit code says whether any frame came out of what was read.
  if (capture.damage) {
    std::fprintf(stderr, "georef decode: warning: %s: %s\n", options.file.c_str(),
                 describe_damage(*capture.damage).c_str());
  }
  Silent silent;
  std::unique_ptr<Printer> printer;
  if (!options.counters_only) {
    printer = std::make_unique<Printer>(options.format == "jsonl", stdout);
  }
  core::decode::RecordSink& sink =
      printer ? static_cast<core::decode::RecordSink&>(*printer) : silent;
  // A write error (a full disk, a closed pipe) ends the decoding: one line, exit 1.
  const auto output_failed = [&]() { return printer && printer->failed(); };
  bool read_failed = false;
  if (packets) {
    for (const CaptureChunk& chunk : capture.chunks) {
      if (output_failed()) break;
      set->feed(chunk.bytes.data(), chunk.bytes.size(), sink);
    }
  } else {
    // A plain byte file is streamed in blocks, as a serial port delivers it: constant memory
    // whatever the size of the recording.
    std::FILE* in = std::fopen(options.file.c_str(), "rb");
    if (in == nullptr) {
      std::fprintf(stderr, "georef decode: %s: cannot open for reading\n", options.file.c_str());
      return 1;
    }
    std::vector<std::uint8_t> block(64 * 1024);
    std::size_t n = 0;
    while (!output_failed() && (n = std::fread(block.data(), 1, block.size(), in)) > 0)
      set->feed(block.data(), n, sink);
    read_failed = std::ferror(in) != 0;
    std::fclose(in);
  }
  // The records decoded before a read error are written all the same, as they were when each
  // line was printed at once.
  if (printer && !printer->finish()) {
    std::fprintf(stderr, "georef decode: stdout: cannot write: %s\n",
                 std::strerror(printer->error()));
    return 1;
  }
  if (read_failed) {
    std::fprintf(stderr, "georef decode: %s: read error\n", options.file.c_str());
    return 1;
  }

  // The counters, on stderr so that stdout stays a clean table.
  if (packets) {
    const std::string damaged =
        capture.damage ? ", damaged at byte " + std::to_string(capture.damage->offset) + " (" +
                             std::to_string(capture.damage->bytes_unread) + " bytes unread)"
                       : "";
    std::fprintf(stderr, "%s: %zu packets, %zu without a UDP/TCP payload%s%s\n",
                 options.file.c_str(), capture.packets, capture.packets_skipped,
                 options.port ? " or on other ports" : "", damaged.c_str());
  }
  std::uint64_t frames = 0;
  const auto& multi = set->decoders();
  std::fprintf(stderr, "%-15s %10s %10s %8s %8s %8s %8s %8s %8s %10s %10s\n", "decoder", "bytes",
               "skipped", "frames", "badsum", "resyncs", "unknown", "malformed", "oversize",
               "records", "ooo-times");
  for (std::size_t i = 0; i < multi.size(); ++i) {
    const auto& d = multi.decoder(i);
    const auto& c = d.counters();
    frames += c.frames_accepted;
    std::fprintf(stderr,
                 "%-15s %10" PRIu64 " %10" PRIu64 " %8" PRIu64 " %8" PRIu64 " %8" PRIu64
                 " %8" PRIu64 " %8" PRIu64 " %8" PRIu64 " %10" PRIu64 " %10" PRIu64 "%s\n",
                 core::decode::to_string(d.protocol()), c.bytes_in, c.bytes_skipped,
                 c.frames_accepted, c.checksum_failures, c.resyncs, c.unknown_messages, c.malformed,
                 c.oversize, c.records, c.out_of_order_times,
                 multi.active(i) ? "" : "  (dropped by auto)");
  }
  if (frames == 0) {
    std::fprintf(stderr, "georef decode: %s: no valid frame of %s found\n", options.file.c_str(),
                 options.protocol.c_str());
    return 3;
  }
  return 0;
}

}  // namespace

void add_decode_command(CLI::App& app) {
  auto options = std::make_shared<DecodeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "decode",
      "Decode a receiver capture (raw bytes, or the UDP/TCP payloads of a pcap/pcapng file) and "
      "print its records (stdout) and the decoders' counters (stderr). Exit 3 if no valid frame "
      "was found.");
  cmd->add_option("file", options->file, "capture file")->required()->check(input_file());
  cmd->add_option("--protocol,-p", options->protocol,
                  std::string("protocol: ") + core::decode::protocol_selection_names())
      ->capture_default_str();
  cmd->add_option("--format,-f", options->format, "output format")
      ->check(CLI::IsMember({"csv", "jsonl"}))
      ->capture_default_str();
  cmd->add_option("--port", options->port, "pcap/pcapng: only packets from or to this port");
  cmd->add_flag("--counters-only", options->counters_only, "print only the counters");
  cmd->callback([options]() { throw CLI::RuntimeError(run_decode(*options)); });
}

}  // namespace georef::tools
