#include "georef/decode_command.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/capture_file.hpp"
#include "georef/cli_errors.hpp"
#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"

namespace georef::tools {
namespace {

using core::decode::EventMark;
using core::decode::NavRecord;
using core::decode::StatusNote;
using core::decode::TimeFix;
namespace nav_field = core::decode::nav_field;

struct DecodeOptions {
  std::string file;
  std::string protocol = "auto";
  std::string format = "csv";
  int port = 0;
  bool counters_only = false;
};

std::string week_time(core::GpsTime t, bool valid) {
  if (!valid) return ",";
  const core::GpsWeekTime wt = core::to_week_time(t);
  char b[48];
  std::snprintf(b, sizeof b, "%" PRId32 ",%" PRId64 ".%09" PRId64, wt.week,
                wt.ns_of_week / core::kNsPerSecond, wt.ns_of_week % core::kNsPerSecond);
  return b;
}

// One line per record, CSV or JSON lines; fields a record does not carry are left empty/out.
class Printer : public core::decode::RecordSink {
 public:
  explicit Printer(bool json) : json_(json) {
    if (!json_) {
      std::printf(
          "record,protocol,message_id,gps_week,time_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,"
          "roll_deg,pitch_deg,heading_deg,sigma_north_m,sigma_east_m,sigma_down_m,"
          "sigma_roll_mgon,sigma_pitch_mgon,sigma_heading_mgon,status,receiver_status,"
          "event_input,event_count,gps_minus_utc_s,text\n");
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
    if (json_) {
      nlohmann::json j = {{"record", "time"},
                          {"protocol", core::decode::to_string(f.protocol)},
                          {"message_id", f.message_id}};
      add_time(j, f.t_gps, f.time_valid);
      if (f.utc_offset_valid) j["gps_minus_utc_s"] = f.gps_minus_utc_s;
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf("time,%s,%" PRIu32 ",%s,,,,,,,,,,,,,,,,,,,,%s,\n",
                  core::decode::to_string(f.protocol), f.message_id,
                  week_time(f.t_gps, f.time_valid).c_str(),
                  f.utc_offset_valid ? std::to_string(f.gps_minus_utc_s).c_str() : "");
    }
  }
  void on_status(const StatusNote& n) override {
    if (json_) {
      nlohmann::json j = {{"record", "status"},
                          {"protocol", core::decode::to_string(n.protocol)},
                          {"message_id", n.message_id},
                          {"text", n.text}};
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::string text = n.text;
      for (char& c : text) {
        if (c == ',' || c == '\n' || c == '\r') c = ' ';
      }
      std::printf("status,%s,%" PRIu32 ",,,,,,,,,,,,,,,,,,,,,,,%s\n",
                  core::decode::to_string(n.protocol), n.message_id, text.c_str());
    }
  }

 private:
  static void add_time(nlohmann::json& j, core::GpsTime t, bool valid) {
    if (!valid) return;
    const core::GpsWeekTime wt = core::to_week_time(t);
    j["gps_week"] = wt.week;
    j["time_s"] = static_cast<double>(wt.ns_of_week) * 1e-9;
  }

  void print_nav(const char* kind, const NavRecord& r, const EventMark* mark) {
    using core::rad_to_deg;
    using core::rad_to_mgon;
    const std::uint32_t f = r.fields;
    if (json_) {
      nlohmann::json j = {{"record", kind},
                          {"protocol", core::decode::to_string(r.protocol)},
                          {"message_id", r.message_id}};
      add_time(j, r.t_gps, r.time_valid);
      if (f & nav_field::kPosition) {
        j["lat_deg"] = rad_to_deg(r.position.lat_rad);
        j["lon_deg"] = rad_to_deg(r.position.lon_rad);
        j["h_m"] = r.position.h_ell_m;
      }
      if (f & nav_field::kVelocity) {
        j["vn_mps"] = r.v_n_mps.x();
        j["ve_mps"] = r.v_n_mps.y();
        j["vd_mps"] = r.v_n_mps.z();
      }
      if (f & nav_field::kRoll) j["roll_deg"] = rad_to_deg(r.attitude.roll_rad);
      if (f & nav_field::kPitch) j["pitch_deg"] = rad_to_deg(r.attitude.pitch_rad);
      if (f & nav_field::kHeading) j["heading_deg"] = rad_to_deg(r.attitude.heading_rad);
      if (f & nav_field::kPositionSigma) {
        j["sigma_north_m"] = r.sigmas.north_m;
        j["sigma_east_m"] = r.sigmas.east_m;
        j["sigma_down_m"] = r.sigmas.down_m;
      }
      if (f & nav_field::kAttitudeSigma) {
        j["sigma_roll_mgon"] = rad_to_mgon(r.sigmas.roll_rad);
        j["sigma_pitch_mgon"] = rad_to_mgon(r.sigmas.pitch_rad);
        j["sigma_heading_mgon"] = rad_to_mgon(r.sigmas.heading_rad);
      }
      if (f & nav_field::kStatus) {
        j["status"] = core::to_string(r.status);
        j["receiver_status"] = r.receiver_status;
      }
      if (mark != nullptr) {
        j["event_input"] = mark->input;
        j["event_count"] = mark->count;
      }
      std::printf("%s\n", j.dump().c_str());
      return;
    }
    std::string line = std::string(kind) + "," + core::decode::to_string(r.protocol) + "," +
                       std::to_string(r.message_id) + "," + week_time(r.t_gps, r.time_valid);
    char b[256];
    auto add = [&](bool present, const char* format, auto... values) {
      if (present) {
        std::snprintf(b, sizeof b, format, values...);
        line += b;
      } else {
        // one empty field per value
        for (std::size_t i = 0; i < sizeof...(values); ++i) line += ",";
      }
    };
    add(f & nav_field::kPosition, ",%.10f,%.10f,%.4f", rad_to_deg(r.position.lat_rad),
        rad_to_deg(r.position.lon_rad), r.position.h_ell_m);
    add(f & nav_field::kVelocity, ",%.4f,%.4f,%.4f", r.v_n_mps.x(), r.v_n_mps.y(), r.v_n_mps.z());
    add(f & nav_field::kRoll, ",%.9f", rad_to_deg(r.attitude.roll_rad));
    add(f & nav_field::kPitch, ",%.9f", rad_to_deg(r.attitude.pitch_rad));
    add(f & nav_field::kHeading, ",%.9f", rad_to_deg(r.attitude.heading_rad));
    add(f & nav_field::kPositionSigma, ",%.4f,%.4f,%.4f", static_cast<double>(r.sigmas.north_m),
        static_cast<double>(r.sigmas.east_m), static_cast<double>(r.sigmas.down_m));
    add(f & nav_field::kAttitudeSigma, ",%.3f,%.3f,%.3f", rad_to_mgon(r.sigmas.roll_rad),
        rad_to_mgon(r.sigmas.pitch_rad), rad_to_mgon(r.sigmas.heading_rad));
    add(f & nav_field::kStatus, ",%s,%u", core::to_string(r.status),
        static_cast<unsigned>(r.receiver_status));
    add(mark != nullptr, ",%u,%" PRIu32, mark ? static_cast<unsigned>(mark->input) : 0u,
        mark ? mark->count : 0u);
    line += ",,";  // gps_minus_utc_s, text
    std::printf("%s\n", line.c_str());
  }

  bool json_;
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
  if (!options.counters_only) printer = std::make_unique<Printer>(options.format == "jsonl");
  core::decode::RecordSink& sink =
      printer ? static_cast<core::decode::RecordSink&>(*printer) : silent;
  if (packets) {
    for (const CaptureChunk& chunk : capture.chunks) {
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
    while ((n = std::fread(block.data(), 1, block.size(), in)) > 0)
      set->feed(block.data(), n, sink);
    const bool failed = std::ferror(in) != 0;
    std::fclose(in);
    if (failed) {
      std::fprintf(stderr, "georef decode: %s: read error\n", options.file.c_str());
      return 1;
    }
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
