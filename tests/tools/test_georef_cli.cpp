// `georef` end to end (the built program): damaged pcap/pcapng captures are decoded and replayed
// up to the damage; no command destroys an earlier output when it fails; option-parser errors
// and unreadable inputs end with one line and the documented exit code (docs/protocols.md,
// "Exit codes").
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "support/fixtures.hpp"
#include "tools/capture_builder.hpp"

namespace {

namespace fs = std::filesystem;
using georef::test::Bytes;

struct Result {
  int rc = -1;
  std::string out, err;
};

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The lines of `err` that start with `prefix`.
std::size_t count_lines(const std::string& err, const std::string& prefix) {
  std::size_t n = 0;
  for (const std::string& line : lines_of(err)) n += line.rfind(prefix, 0) == 0 ? 1 : 0;
  return n;
}

class GeorefCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("georef_cli_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `georef ARGS` (the paths in ARGS are the tests' own: no quoting needed).
  Result georef(const std::string& args) const { return run(GEOREF_GEOREF_EXE, args); }
  Result georef_simstream(const std::string& args) const { return run(GEOREF_SIMSTREAM_EXE, args); }

  Result run(const std::string& program, const std::string& args) const {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string command = program + " " + args + " > " + out.string() + " 2> " + err.string();
    const int status = std::system(command.c_str());
    Result r;
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write(const std::string& name, const Bytes& bytes) const {
    georef::test::write_bytes(dir_ / name, bytes);
    return path(name);
  }

  std::string write(const std::string& name, const std::string& text) const {
    return write(name, Bytes(text.begin(), text.end()));
  }

  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// Damaged captures: every packet before the damage decoded, one warning, exit 0.

// `damaged` gives the records of `prefix` (the intact file up to the damaged packet), exit 0 and
// one warning line naming the file and the byte where the damage is.
void expect_decoded_up_to_damage(const Result& damaged, const Result& prefix,
                                 const std::string& file, std::size_t offset, std::size_t packets) {
  EXPECT_EQ(damaged.rc, 0) << damaged.err;
  EXPECT_EQ(prefix.rc, 0) << prefix.err;
  EXPECT_EQ(damaged.out, prefix.out);
  EXPECT_EQ(count_lines(damaged.err, "georef decode: warning: "), 1u) << damaged.err;
  const std::string where = "georef decode: warning: " + file + ": damaged at byte " +
                            std::to_string(offset) + " (after packet " + std::to_string(packets) +
                            "): ";
  EXPECT_NE(damaged.err.find(where), std::string::npos) << damaged.err;
  EXPECT_NE(damaged.err.find(std::to_string(packets) + " packets, 0 without a UDP/TCP payload, " +
                             "damaged at byte " + std::to_string(offset)),
            std::string::npos)
      << damaged.err;
}

TEST_F(GeorefCli, DecodeOfADamagedHandBuiltCaptureKeepsThePacketsBefore) {
  for (const bool pcapng : {false, true}) {
    SCOPED_TRACE(pcapng ? "pcapng" : "pcap");
    const std::string ext = pcapng ? ".pcapng" : ".pcap";
    const georef::test::BuiltCapture built = georef::test::nmea_capture(12, pcapng);
    const std::size_t k = 7, at = built.packet_offsets[k];
    const Result whole = georef("decode " + write("whole" + ext, built.bytes));
    ASSERT_EQ(whole.rc, 0) << whole.err;
    ASSERT_EQ(lines_of(whole.out).size(), 1u + 12u);  // header + one record per sentence
    const Result prefix =
        georef("decode " + write("prefix" + ext, georef::test::prefix(built.bytes, at)));
    ASSERT_EQ(lines_of(prefix.out).size(), 1u + k);

    // Cut off inside packet k (a killed tcpdump), and packet k's length damaged.
    const std::string cut = write("cut" + ext, georef::test::prefix(built.bytes, at + 30));
    expect_decoded_up_to_damage(georef("decode " + cut), prefix, cut, at, k);
    Bytes damaged = built.bytes;
    georef::test::put32le(damaged, at + (pcapng ? 4 : 8), 0x7FFF0000u);
    const std::string bad = write("bad" + ext, damaged);
    expect_decoded_up_to_damage(georef("decode " + bad), prefix, bad, at, k);
  }
}

TEST_F(GeorefCli, DecodeOfACaptureDamagedInItsFirstPacketFindsNoFrame) {
  const georef::test::BuiltCapture built = georef::test::nmea_capture(3, false);
  const std::string cut = write("cut.pcap", georef::test::prefix(built.bytes, 24 + 20));
  const Result r = georef("decode " + cut);
  EXPECT_EQ(r.rc, 3) << r.err;  // the contract's "no valid frame"
  EXPECT_EQ(count_lines(r.err, "georef decode: warning: " + cut + ": damaged at byte 24 "), 1u)
      << r.err;
}

TEST_F(GeorefCli, DecodeOfADamagedFixturePcap) {
  REQUIRE_FIXTURE(bytes, "applanix/clearpath_basic_data_smoke.pcap");
  const std::vector<std::size_t> starts = georef::test::pcap_record_offsets(bytes);
  ASSERT_EQ(starts.size(), 241u);
  const std::size_t k = 160, at = starts[k];
  const Result prefix =
      georef("decode --protocol applanix " + write("prefix.pcap", georef::test::prefix(bytes, at)));
  ASSERT_GT(lines_of(prefix.out).size(), 100u);
  const std::string cut = write("cut.pcap", georef::test::prefix(bytes, at + 16 + 500));
  expect_decoded_up_to_damage(georef("decode --protocol applanix " + cut), prefix, cut, at, k);
  Bytes damaged = bytes;
  georef::test::put32le(damaged, at + 8, 0x00F00000u);
  const std::string bad = write("bad.pcap", damaged);
  expect_decoded_up_to_damage(georef("decode --protocol applanix " + bad), prefix, bad, at, k);
}

TEST_F(GeorefCli, DecodeOfADamagedFixturePcapng) {
  REQUIRE_FIXTURE(bytes, "novatel/swri_corrimudata.pcapng");
  const std::vector<std::size_t> starts = georef::test::pcapng_packet_offsets(bytes);
  ASSERT_EQ(starts.size(), 100u);
  const std::size_t k = 47, at = starts[k];
  const Result prefix =
      georef("decode --port 3001 " + write("prefix.pcapng", georef::test::prefix(bytes, at)));
  ASSERT_GT(lines_of(prefix.out).size(), 10u);
  const std::string cut = write("cut.pcapng", georef::test::prefix(bytes, at + 40));
  const Result r = georef("decode --port 3001 " + cut);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(r.out, prefix.out);
  EXPECT_EQ(count_lines(r.err, "georef decode: warning: " + cut + ": damaged at byte " +
                                   std::to_string(at) + " (after packet 47): "),
            1u)
      << r.err;
}

// The replay of a damaged capture: the EO log of the packets before the damage, exit 0.
TEST_F(GeorefCli, ReplayOfADamagedFixturePcap) {
  REQUIRE_FIXTURE(bytes, "applanix/clearpath_basic_data_smoke.pcap");
  const std::vector<std::size_t> starts = georef::test::pcap_record_offsets(bytes);
  ASSERT_EQ(starts.size(), 241u);
  const std::size_t at = starts[160];
  const std::string events = write("events.csv", std::string("gps_week,time_s\n1694,152120.0\n"
                                                             "1694,152130.0\n1694,152170.0\n"));
  const std::string options = " --origin 45,9 --events " + events + " --max-gap-ms 1100 -o ";
  const Result prefix = georef("replay " + write("prefix.pcap", georef::test::prefix(bytes, at)) +
                               options + path("prefix_eo.csv"));
  ASSERT_EQ(prefix.rc, 0) << prefix.err;
  const std::string cut = write("cut.pcap", georef::test::prefix(bytes, at + 16 + 500));
  const Result r = georef("replay " + cut + options + path("cut_eo.csv"));
  EXPECT_EQ(r.rc, 0) << r.err;
  const std::string eo = slurp(path("cut_eo.csv"));
  EXPECT_EQ(eo, slurp(path("prefix_eo.csv")));
  EXPECT_EQ(lines_of(eo).size(), 1u + 3u);
  EXPECT_EQ(count_lines(r.err, "georef replay: warning: " + cut + ": damaged at byte " +
                                   std::to_string(at) + " (after packet 160): "),
            1u)
      << r.err;
}

// A damaged recording (cut inside a chunk: a power cut) is replayed as far as it is valid, with
// one warning, as a damaged capture is.
TEST_F(GeorefCli, ReplayOfADamagedRecordingWarnsInOneLine) {
  const Result made = georef_simstream("--begin-s 20 --duration-s 20 --out " + path("sim"));
  ASSERT_EQ(made.rc, 0) << made.err;
  const Bytes whole = georef::test::read_bytes(dir_ / "sim" / "flight.grec");
  const std::string cut = write("cut.grec", georef::test::prefix(whole, whole.size() * 2 / 3));
  const Result r = georef("replay " + cut + " --origin 45.2,9.15 -o " + path("eo.csv"));
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(count_lines(r.err, "georef replay: warning: " + cut + ": damaged from byte "), 1u)
      << r.err;
  EXPECT_GT(lines_of(slurp(path("eo.csv"))).size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// No command destroys an earlier output when it fails.

const std::string kEarlier = "an earlier output\nthat a failing command must leave alone\n";

// The folder's files and their contents.
std::string folder_listing(const fs::path& dir) {
  std::string out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    out += e.path().lexically_relative(dir).string() + "\n";
    if (e.is_regular_file()) out += slurp(e.path());
  }
  return out;
}

TEST_F(GeorefCli, ReplayWithoutAnEoRecordKeepsTheEarlierLog) {
  // NMEA navigation without any event: nothing to georeference.
  const std::string capture = write("nav.pcap", georef::test::nmea_capture(12, false).bytes);
  const std::string out = write("eo.csv", kEarlier);
  const Result r = georef("replay " + capture + " --origin 48,11 -o " + out);
  EXPECT_EQ(r.rc, 3);
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("georef replay: " + capture + ": no EO record (", 0), 0u) << r.err;
  EXPECT_EQ(slurp(out), kEarlier);
  // Nothing left beside it (the temporary file is removed).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

TEST_F(GeorefCli, ReplayThatFailsKeepsTheEarlierLog) {
  const std::string capture = write("nav.pcap", georef::test::nmea_capture(12, false).bytes);
  const std::string out = write("eo.csv", kEarlier);
  const std::string broken = write("calibration.json", std::string("{ not json"));
  const Result bad_input =
      georef("replay " + capture + " --origin 48,11 --calibration " + broken + " -o " + out);
  EXPECT_EQ(bad_input.rc, 1);
  EXPECT_EQ(lines_of(bad_input.err).size(), 1u) << bad_input.err;
  EXPECT_EQ(slurp(out), kEarlier);
  const Result usage = georef("replay " + capture + " -o " + out);  // no --origin
  EXPECT_EQ(usage.rc, 2);
  EXPECT_EQ(lines_of(usage.err).size(), 1u) << usage.err;
  EXPECT_EQ(slurp(out), kEarlier);
}

TEST_F(GeorefCli, EoWithoutAPoseKeepsTheEarlierLog) {
  std::string trajectory = "gps_week,time_s,lat,lon,height,roll,pitch,heading\n";
  for (int i = 0; i < 10; ++i) {
    trajectory += "2238," + std::to_string(1000 + i) + ",45.0,9.0,500.0,0.0,0.0,90.0\n";
  }
  const std::string traj = write("trajectory.csv", trajectory);
  const std::string events = write("events.csv", std::string("gps_week,time_s\n2238,5000.0\n"));
  const std::string out = write("eo.csv", kEarlier);
  const Result r = georef("eo --trajectory " + traj + " --events " + events + " -o " + out);
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("no event has a pose"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out), kEarlier);
}

#if GEOREF_CLI_CALIBRATION
// The commands that write a folder or a file from a project or an EO: a failure (bad input, a
// bad value, a non-empty folder without --force) leaves what was there.
TEST_F(GeorefCli, CalibrationCommandsThatFailKeepTheEarlierOutput) {
  fs::create_directories(dir_ / "out");
  write("out/eo.csv", kEarlier);
  fs::create_directories(dir_ / "project");  // an empty project folder: every reader refuses it
  const std::string out = path("out"), project = path("project");
  const std::string file = write("earlier.txt", kEarlier);
  const std::string bad_eo = write("bad_eo.csv", std::string("not,an,eo\n1,2,3\n"));
  const std::string before = folder_listing(dir_ / "out");
  struct Case {
    std::string args;
    int rc;
  };
  for (const Case& c : {
           Case{"simulate --out " + out, 1},                            // not empty, no --force
           Case{"simulate --out " + out + " --force --blunders 2", 2},  // a bad value
           Case{"at " + project + " -o " + out + " --force", 1},
           Case{"calibrate " + project + " -o " + out + " --force", 1},
           Case{"evaluate " + project + " --calibration " + file + " -o " + out + " --force", 1},
           Case{"import odm " + bad_eo + " --pixel-um 3 -o " + out + " --force", 1},
           // colmap without --camera: a usage error, before anything is read
           Case{"export colmap --eo " + bad_eo + " --crs EPSG:32632 -o " + out + " --force", 2},
           Case{"export csv --eo " + bad_eo + " --crs EPSG:32632 -o " + file, 1},
           Case{"tag " + project + " --eo " + bad_eo + " --report " + file, 1},
           Case{"montecarlo " + project + " --runs-csv " + file, 1},
       }) {
    const Result r = georef(c.args);
    EXPECT_EQ(r.rc, c.rc) << c.args << "\n" << r.err;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << c.args << "\n" << r.err;
    EXPECT_EQ(folder_listing(dir_ / "out"), before) << c.args;
    EXPECT_EQ(slurp(file), kEarlier) << c.args;
  }
}
#endif

// ---------------------------------------------------------------------------------------------
// Errors of the command line: one line, "georef CMD: FILE: WHAT", exit 1 for an input that cannot
// be read, 2 for usage.

void expect_one_line(const Result& r, int rc, const std::string& starts_with,
                     const std::string& args) {
  EXPECT_EQ(r.rc, rc) << args << "\n" << r.err;
  EXPECT_EQ(lines_of(r.err).size(), 1u) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind(starts_with, 0), 0u) << args << "\n" << r.err;
}

TEST_F(GeorefCli, MissingOrFolderInputIsOneLineExit1) {
  fs::create_directories(dir_ / "folder");
  const std::string capture = write("nav.pcap", georef::test::nmea_capture(4, false).bytes);
  const std::string csv = write("events.csv", std::string("gps_week,time_s\n2238,1000.0\n"));
  for (const std::string& input : {path("missing.pcap"), path("folder")}) {
    const std::string what =
        input + (fs::exists(input) ? ": is a folder, expected a file" : ": no such file");
    struct Case {
      std::string command, args;
    };
    for (const Case& c : {
             Case{"decode", input},
             Case{"replay", input + " --origin 45,9 -o " + path("eo.csv")},
             Case{"replay", capture + " --origin 45,9 --events " + input},
             Case{"replay", capture + " --origin 45,9 --calibration " + input},
             // (An SBET, by its name: --gps-week, or the usage error comes first.)
             Case{"eo", "--trajectory " + input + " --gps-week 2238 --events " + csv},
             Case{"eo", "--trajectory " + csv + " --events " + input},
             Case{"eo", "--trajectory " + csv + " --events " + csv + " --calibration " + input},
         }) {
      const std::string args = c.command + " " + c.args;
      expect_one_line(georef(args), 1, "georef " + c.command + ": " + what, args);
    }
  }
  EXPECT_FALSE(fs::exists(path("eo.csv")));
}

#if GEOREF_CLI_CALIBRATION
TEST_F(GeorefCli, MissingInputOfTheCalibrationCommandsIsOneLineExit1) {
  const std::string missing = path("missing");
  for (const std::string& args : {
           "at " + missing,
           "calibrate " + missing,
           "montecarlo " + missing,
           "evaluate " + missing + " --calibration " + missing,
           "import odm " + missing + " -o " + path("out"),
           "import metashape " + path("") + " -o " + path("out"),
           "export csv --eo " + missing + " --crs EPSG:32632 -o " + path("out.csv"),
           "tag " + missing + " --eo " + missing,
       }) {
    const std::string command = args.substr(0, args.find(' '));
    expect_one_line(georef(args), 1, "georef " + command + ": ", args);
  }
}
#endif

TEST_F(GeorefCli, UsageErrorsAreOneLineExit2) {
  const std::string capture = write("nav.pcap", georef::test::nmea_capture(4, false).bytes);
  std::vector<std::string> commands = {"decode " + capture, "replay " + capture, "eo"};
#if GEOREF_CLI_CALIBRATION
  // With their required arguments: CLI11 reports a missing one first.
  const std::string dir = dir_.string();
  for (const std::string& c :
       {std::string("simulate"), "at " + dir, "calibrate " + dir, "evaluate " + dir,
        "experiment " + dir, "montecarlo " + dir, "import odm " + capture + " -o " + dir,
        "export csv --eo " + capture + " -o " + dir, "tag " + dir + " --eo " + capture}) {
    commands.push_back(c);
  }
#endif
  for (const std::string& c : commands) {
    const std::string command = c.substr(0, c.find(' '));
    const std::string args = c + " --no-such-option";
    expect_one_line(georef(args), 2,
                    "georef " + command +
                        ": the following argument was not expected: "
                        "--no-such-option",
                    args);
  }
  expect_one_line(georef("decode " + capture + " --port x"), 2,
                  "georef decode: could not convert: --port = x", "--port x");
  expect_one_line(georef("decode " + capture + " --format xml"), 2,
                  "georef decode: --format: ", "--format xml");
  expect_one_line(georef("decode"), 2, "georef decode: file is required", "decode");
  expect_one_line(georef("nosuch"), 2, "georef: nosuch: unknown command; expected one of decode, ",
                  "nosuch");
  expect_one_line(georef(""), 2, "georef: a subcommand is required", "(nothing)");
  // Help and version are not errors.
  const Result help = georef("decode --help");
  EXPECT_EQ(help.rc, 0);
  EXPECT_NE(help.out.find("decode"), std::string::npos);
  EXPECT_EQ(georef("--version").rc, 0);
}

}  // namespace
