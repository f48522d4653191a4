// georefd under faults, the real binary through the pty: the cable pulled and put back, a gap
// in the navigation, garbage on the line, a burst of pulses beyond the event queue, the PPS
// lost, a GPS week rollover, and the receiver's time jumping forward and back. The daemon keeps
// running, every exposure still gets exactly one EO record, every affected record is flagged, and
// its counters agree with what the player injected.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstring>

#include "daemon/georefd_harness.hpp"
#include "georef/firmware/recording_reader.hpp"
#include "georef/firmware/recording_writer.hpp"
#include "sim/novatel_encoder.hpp"

namespace georef::test {
namespace {

// The EO row whose pulse time is within 1 ms of `t_s` (seconds of week), or -1.
long row_at_pulse(const Table& eo, double t_s) {
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    if (!eo.at(r, "pulse_time_s").empty() && std::abs(eo.number(r, "pulse_time_s") - t_s) < 1e-3) {
      return static_cast<long>(r);
    }
  }
  return -1;
}

TEST(GeorefdFaults, UnplugGapGarbageBurstAndLostPps) {
  DaemonSetup setup;
  setup.dir = fresh_dir("faults");
  setup.status_interval_s = 100.0;
  ASSERT_TRUE(simulate(setup.dir, 60.0)) << slurp(setup.dir + "/simstream.log");
  setup.write_config();

  Process daemon;
  ASSERT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  // Fault times are seconds after the recording's first event (the flight's start, to ~1 ms).
  const int burst = 150;
  Process player;
  ASSERT_TRUE(player.start({kPlayer,
                            setup.dir + "/sim/flight.grec",
                            "--pty",
                            setup.pty(),
                            "--edges",
                            setup.edges(),
                            "--start-delay-ms",
                            "300",
                            "--report",
                            setup.dir + "/play.json",
                            "--max-block-ms",
                            "10000",
                            "--unplug-at",
                            "12",
                            "--unplug-for",
                            "2",  // pulse 7 (13.0 s) has no navigation
                            "--garbage-at",
                            "20",
                            "--garbage-bytes",
                            "5000",  // between frames
                            "--burst-at",
                            "26.3",
                            "--burst-count",
                            std::to_string(burst),
                            "--burst-spacing-ms",
                            "0.02",
                            "--gap-at",
                            "32.9",
                            "--gap-for",
                            "0.3",  // pulse 17 (33.0 s) is in the gap
                            "--drop-pps-after",
                            "40.5"},  // last PPS at 40 s: holdover from 43 s
                           setup.dir + "/play.log"));
  ASSERT_TRUE(player.wait_for(200.0));
  ASSERT_EQ(player.exit_code(), 0) << slurp(setup.dir + "/play.log");
  usleep(300'000);
  ASSERT_TRUE(daemon.signal(SIGUSR1));  // a status line on request
  usleep(200'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  const std::string log = slurp(setup.dir + "/georefd.log");
  const nlohmann::json report = nlohmann::json::parse(slurp(setup.dir + "/play.json"));

  const Table eo = Table::read(setup.eo_path());
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_EQ(truth.rows.size(), 30u);
  EXPECT_EQ(eo.rows.size(), truth.rows.size() + burst) << "one EO per edge, faults or not";

  const double t_start = truth.number(0, "pulse_time_s") - 1.000123457;  // the span's start
  for (std::size_t t = 0; t < truth.rows.size(); ++t) {
    const double pulse = truth.number(t, "pulse_time_s");
    const double at = pulse - t_start;
    const long r = row_at_pulse(eo, pulse);
    ASSERT_GE(r, 0) << "exposure at " << at << " s has no EO record";
    const std::string& flags = eo.at(static_cast<std::size_t>(r), "flags");
    SCOPED_TRACE("exposure at " + std::to_string(at) + " s, flags " + flags);
    if ((at > 12 && at < 14.5) || (at > 32.9 && at < 33.3)) {
      EXPECT_TRUE(flags.find("gap") != std::string::npos ||
                  flags.find("no-pose") != std::string::npos);
    } else if (at > 43.0) {
      EXPECT_NE(flags.find("clock-holdover"), std::string::npos);
    } else if (at > 17) {  // locked by then (16 PPS pairs), no fault around it
      EXPECT_EQ(flags, "");
    }
  }
  // The burst: 150 edges in 3 ms cannot all wait in the 64-event queue; the policy resolves the
  // oldest early, each one flagged queue-overflow, and the daemon's drop counter says as many.
  const std::size_t overflows = count_flag(eo, "queue-overflow");
  EXPECT_GE(overflows, static_cast<std::size_t>(burst - 64));
  EXPECT_EQ(status_number(log, "no pose"), static_cast<long>(count_flag(eo, "no-pose")));
  const std::size_t queue_at = log.rfind("drops: queue ");
  ASSERT_NE(queue_at, std::string::npos);
  EXPECT_EQ(std::stoul(log.substr(queue_at + 13)), overflows);

  // The injected faults in the daemon's counters.
  EXPECT_GE(status_number(log, "reopens"), 1) << "the pty was reopened after the unplug";
  EXPECT_GE(status_number(log, "bytes skipped"), 5000) << "the garbage was skipped";
  EXPECT_EQ(report["injected"]["garbage"]["bytes"].get<long>(), 5000);
  // Every byte the player got into the pty reached the decoders (the player counts what a
  // hang-up discarded unread).
  const long delivered = report["bytes_written"].get<long>() -
                         report["bytes_unread_at_end"].get<long>() -
                         report["injected"]["unplug"]["bytes_unread_at_unplug"].get<long>();
  const std::size_t port_at = log.rfind("; port ");
  ASSERT_NE(port_at, std::string::npos);
  const std::size_t comma = log.find(", ", port_at);
  EXPECT_EQ(std::stol(log.substr(comma + 2)), delivered) << log.substr(port_at, 80);
  const long pps_sent = report["edges_written"].get<long>() - 30 - burst;
  const nlohmann::json plan = nlohmann::json::parse(slurp(setup.dir + "/sim/plan.json"));
  EXPECT_EQ(report["injected"]["drop_pps"]["edges_dropped"].get<long>(),
            plan["pps_edges"].get<long>() - pps_sent);
  EXPECT_EQ(status_number(log, "PPS"), pps_sent);
  EXPECT_NE(log.find("clock holdover"), std::string::npos) << "the status says the PPS is gone";
  EXPECT_GE(std::count(log.begin(), log.end(), '\n'), 3) << log;  // start, SIGUSR1, stop
}

}  // namespace
}  // namespace georef::test

namespace georef::test {
namespace {

// A flight across the end of a GPS week (604800 s): the NovAtel headers and marks carry week and
// milliseconds of week, the EO log week and seconds of week; nothing may jump by a week.
TEST(GeorefdFaults, FlightAcrossAGpsWeekRollover) {
  DaemonSetup setup;
  setup.dir = fresh_dir("week_rollover");
  setup.camera_source = "marks";
  setup.pps_source = "none";
  ASSERT_TRUE(simulate(setup.dir, 30.0, {"--start-week", "2238", "--start-tow-s", "604785"}))
      << slurp(setup.dir + "/simstream.log");
  setup.write_config();
  Process daemon;
  ASSERT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  ASSERT_EQ(run({kPlayer, setup.dir + "/sim/flight.grec", "--pty", setup.pty(), "--speed", "4",
                 "--start-delay-ms", "300", "--max-block-ms", "10000"},
                setup.dir + "/play.log"),
            0);
  usleep(300'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  const Table eo = Table::read(setup.eo_path());
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_EQ(truth.rows.size(), 15u);
  EXPECT_EQ(eo.rows.size(), truth.rows.size());
  std::size_t before = 0, after = 0;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    const long week = std::stol(eo.at(r, "gps_week"));
    EXPECT_TRUE(week == 2238 || week == 2239) << week;
    (week == 2238 ? before : after) += 1;
    EXPECT_EQ(eo.at(r, "gps_week"), truth.at(r, "mid_gps_week"));
    EXPECT_EQ(eo.at(r, "flags"), "") << "row " << r;
  }
  EXPECT_GE(before, 5u);
  EXPECT_GE(after, 5u);
  const TruthComparison c = compare_with_truth(eo, truth);
  EXPECT_EQ(c.compared, truth.rows.size());
  EXPECT_LT(c.worst_position_m, 1e-3);
  EXPECT_LT(c.worst_attitude_mgon, 0.1);
  EXPECT_LT(c.worst_mid_time_ns, 1.0) << "marks: exact times";
}

}  // namespace
}  // namespace georef::test

namespace georef::test {
namespace {

// What rewrite_receiver_time() did.
struct TimeJumpInjection {
  long frames = 0;           // receiver frames whose time was moved
  long samples = 0;          // of which INSPVAX (one navigation sample each)
  long marks = 0;            // of which MARK1TIME
  long all_samples = 0;      // INSPVAX in the whole recording
  double first_nav_s = 0.0;  // seconds of week of the first INSPVAX (the flight's start, to 5 ms)
};

// Copies a NovAtel recording (georef-simstream: one bytes record per frame) to `out`, every frame
// whose GPS time is in [from_s, to_s) after the first INSPVAX moved by `shift_ms`: the long
// header's milliseconds of week and, for MARK1TIME, the body's seconds, with a new CRC. So the
// receiver's time jumps by +shift at `from_s` and back at `to_s` (a receiver whose clock steps and
// is corrected); the bytes' host times, the edges and everything else are as recorded.
TimeJumpInjection rewrite_receiver_time(const std::string& in, const std::string& out,
                                        double from_s, double to_s, std::int32_t shift_ms) {
  TimeJumpInjection inj;
  firmware::rec::RecordingReader reader;
  std::string error;
  EXPECT_TRUE(reader.open(in, &error)) << error;
  firmware::rec::RecordingWriter writer;
  firmware::rec::WriterOptions o;
  o.fsync = false;
  EXPECT_EQ(
      writer.open(out, o, reader.header().created_realtime_ns, reader.header().created_mono_ns),
      firmware::rec::Status::kOk);
  bool have_start = false;
  std::int32_t start_ms = 0;
  firmware::rec::Record r;
  while (reader.next(r)) {
    switch (r.kind) {
      case firmware::rec::RecordKind::kBytes: {
        std::vector<std::uint8_t>& b = r.bytes;
        if (b.size() >= sim::novatel::kLongHeaderBytes + 4 && b[0] == 0xAA && b[1] == 0x44 &&
            b[2] == 0x12) {
          std::uint16_t id = 0, body = 0;
          std::int32_t ms = 0;
          std::memcpy(&id, &b[4], 2);
          std::memcpy(&body, &b[8], 2);
          std::memcpy(&ms, &b[16], 4);
          EXPECT_EQ(b.size(), sim::novatel::kLongHeaderBytes + body + 4u) << "one frame a record";
          if (!have_start && id == sim::novatel::id::kInspvax) {
            have_start = true;
            start_ms = ms;
            inj.first_nav_s = 1e-3 * ms;
          }
          inj.all_samples += id == sim::novatel::id::kInspvax ? 1 : 0;
          const double at_s = 1e-3 * (ms - start_ms);
          if (have_start && at_s >= from_s && at_s < to_s) {
            ms += shift_ms;
            std::memcpy(&b[16], &ms, 4);
            if (id == sim::novatel::id::kMark1Time) {  // week H, seconds H+4
              double seconds = 0.0;
              std::memcpy(&seconds, &b[28 + 4], 8);
              seconds += 1e-3 * shift_ms;
              std::memcpy(&b[28 + 4], &seconds, 8);
              ++inj.marks;
            }
            inj.samples += id == sim::novatel::id::kInspvax ? 1 : 0;
            ++inj.frames;
            const std::size_t n = sim::novatel::kLongHeaderBytes + body;
            const std::uint32_t crc = sim::novatel::crc32(b.data(), n);
            std::memcpy(&b[n], &crc, 4);
          }
        }
        writer.append_bytes(r.channel, r.t_mono_ns, b.data(), b.size());
        break;
      }
      case firmware::rec::RecordKind::kEdge:
        writer.append_edge(r.edge);
        break;
      case firmware::rec::RecordKind::kBlob:
        writer.append_blob(r.t_mono_ns, static_cast<firmware::rec::BlobKind>(r.channel), r.name,
                           r.text);
        break;
      case firmware::rec::RecordKind::kNote:
        writer.append_note(r.t_mono_ns, r.channel, r.text);
        break;
      default:
        break;
    }
  }
  EXPECT_TRUE(reader.report().clean());
  EXPECT_EQ(writer.close(r.t_mono_ns), firmware::rec::Status::kOk);
  return inj;
}

// The receiver's GPS time jumps forward by 3 s and back by 3 s ten seconds later (receiver marks,
// so every time in the EO log is the receiver's), each jump 2 ms after a pulse:
//  - forward, between the mark at 11 s and its mid-exposure: that mark is resolved at the jump
//    (`forced`, extrapolated a few ms from the old time line's last sample), whichever read the
//    jump's messages came in. After the jump the stream is consistent again, 3 s ahead: the EO
//    carry the true pose at the receiver's time.
//  - back, between the mark at 21 s (stamped +3 s) and its mid-exposure: the mark waits for a
//    sample the receiver never sends on its old time line, and the new time line reaches its time
//    3 s later -- 210 m of flight away. It must be resolved at the jump (`forced`, a pose from its
//    own time line) and the re-sent span's samples must not be refused: the marks after the jump
//    back are interpolated in the new samples, never in the old ones (210 m, unflagged).
// Every exposure still gets one EO record; the status line counts one jump each way, no refusals.
TEST(GeorefdFaults, ReceiverTimeJumpsForwardAndBack) {
  DaemonSetup setup;
  setup.dir = fresh_dir("time_jump");
  setup.camera_source = "marks";
  setup.pps_source = "none";
  setup.status_interval_s = 100.0;
  ASSERT_TRUE(simulate(setup.dir, 30.0)) << slurp(setup.dir + "/simstream.log");
  const std::string jumped = setup.dir + "/jumped.grec";
  const std::int32_t shift_ms = 3000;
  const TimeJumpInjection inj =
      rewrite_receiver_time(setup.dir + "/sim/flight.grec", jumped, 11.002, 21.002, shift_ms);
  ASSERT_GT(inj.samples, 1900);  // 10 s at 200 Hz
  setup.write_config();
  Process daemon;
  ASSERT_TRUE(
      daemon.start({setup.binary, "--config", setup.config_path()}, setup.dir + "/georefd.log"));
  ASSERT_EQ(run({kPlayer, jumped, "--pty", setup.pty(), "--speed", "4", "--start-delay-ms", "300",
                 "--max-block-ms", "10000"},
                setup.dir + "/play.log"),
            0)
      << slurp(setup.dir + "/play.log");
  usleep(300'000);
  ASSERT_TRUE(daemon.signal(SIGTERM));
  ASSERT_TRUE(daemon.wait_for(30.0));
  EXPECT_EQ(daemon.exit_code(), 0);
  const std::string log = slurp(setup.dir + "/georefd.log");

  const Table eo = Table::read(setup.eo_path());
  const Table truth = Table::read(setup.dir + "/sim/truth.csv");
  ASSERT_EQ(truth.rows.size(), 15u);
  ASSERT_EQ(eo.rows.size(), truth.rows.size()) << "one EO per mark, jumps or not\n" << log;
  EXPECT_EQ(inj.marks, 5);  // the pulses at 11, 13, ..., 19 s
  long shifted = 0, flagged = 0, right = 0;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) {
    ASSERT_EQ(eo.at(r, "image"), truth.at(r, "number"));
    const double at = truth.number(r, "pulse_time_s") - inj.first_nav_s;
    const std::string& flags = eo.at(r, "flags");
    SCOPED_TRACE("exposure at " + std::to_string(at) + " s, flags '" + flags + "'");
    const bool in_shift = at >= 11.002 && at < 21.002;
    const double dt = eo.number(r, "time_s") - truth.number(r, "mid_time_s");
    EXPECT_NEAR(dt, in_shift ? 1e-3 * shift_ms : 0.0, 1e-6) << "the receiver's mark time";
    shifted += in_shift ? 1 : 0;
    if (eo.at(r, "lat_deg").empty()) {
      EXPECT_NE(flags, "") << "an EO without a pose is flagged";
      ++flagged;
      continue;
    }
    const core::Geodetic p{core::deg_to_rad(eo.number(r, "lat_deg")),
                           core::deg_to_rad(eo.number(r, "lon_deg")), eo.number(r, "h_m")};
    const core::Geodetic q{core::deg_to_rad(truth.number(r, "lat_deg")),
                           core::deg_to_rad(truth.number(r, "lon_deg")), truth.number(r, "h_m")};
    const double dp = (core::ecef_from_geodetic(p) - core::ecef_from_geodetic(q)).norm();
    if (flags.empty()) {
      EXPECT_LT(dp, 1e-3) << "an unflagged EO is right";
      right += dp < 1e-3 ? 1 : 0;
    } else {
      EXPECT_LT(dp, 0.01) << "a flagged EO with a pose is right (its own time line)";
      ++flagged;
    }
    if (at > 10.9 && at < 11.1) {
      EXPECT_EQ(flags, "extrapolated|forced") << "the mark across the forward jump";
    } else if (at > 20.9 && at < 21.1) {
      EXPECT_NE(flags.find("forced"), std::string::npos) << "the mark waiting at the jump back";
    } else {
      EXPECT_EQ(flags, "") << "away from the jumps";
    }
  }
  EXPECT_EQ(shifted, 5);
  EXPECT_EQ(right, 13);
  EXPECT_EQ(flagged, 2);
  // The counters: every sample and mark decoded (nothing skipped or failed); one jump back, and
  // none of the re-sent span's samples refused (the history followed the receiver's time).
  EXPECT_EQ(status_number(log, "checksum failures"), 0) << log;
  EXPECT_EQ(status_number(log, "bytes skipped"), 0) << log;
  EXPECT_EQ(status_number(log, "samples"), inj.all_samples) << log;
  EXPECT_EQ(status_number(log, "rejected,"), 0) << log;
  EXPECT_EQ(status_number(log, "time jumps back"), 1) << log;
  EXPECT_EQ(status_number(log, "forward)"), 1) << log;
  const std::size_t marks_at = log.rfind(", marks ");
  ASSERT_NE(marks_at, std::string::npos);
  EXPECT_EQ(std::stol(log.substr(marks_at + 8)), 15) << log;
  EXPECT_EQ(status_number(log, "no pose"), static_cast<long>(count_flag(eo, "no-pose")));
  EXPECT_EQ(status_number(log, "flagged)"), flagged);
}

}  // namespace
}  // namespace georef::test
