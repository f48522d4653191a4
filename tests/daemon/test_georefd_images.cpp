// Tagging in flight ([images], docs/tagging.md "In flight"), hardware in the loop: georef-play
// plays a simulated flight into georefd's pty and, through georef-fake-camera, its edge FIFO;
// the fake camera writes a JPEG into the watched folder at each camera pulse, stamped by its own
// clock (two hours and 3.25 s off), skips two frames and adds one test shot. Every image must end
// with its own exposure's EO (read back by exiftool, the independent reader, and compared with the
// EO log's row), the mismatches must be counted in the status line, the report and the feed,
// and the EO log must stay what the recording replays.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "daemon/georefd_harness.hpp"

namespace georef::test {
namespace {

namespace fs = std::filesystem;

const std::string kFakeCamera = GEOREF_FAKE_CAMERA_PATH;

// What `command` writes on its standard output.
std::string shell_output(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  pclose(pipe);
  return out;
}

// exiftool's reading of every sidecar in `dir`, by image file name (IMG_0001.JPG <- IMG_0001.xmp).
std::map<std::string, nlohmann::json> read_sidecars(const std::string& dir) {
  std::map<std::string, nlohmann::json> out;
  const std::string text = shell_output("exiftool -q -j -n -ext xmp '" + dir + "' 2>/dev/null");
  if (text.empty() || text[0] != '[') return out;
  for (const nlohmann::json& j : nlohmann::json::parse(text)) {
    const std::string source = j.at("SourceFile").get<std::string>();
    out[fs::path(source).stem().string() + ".JPG"] = j;
  }
  return out;
}

struct CameraLogRow {
  std::string file;
  long pulse = 0;  // 0: a test shot
};

std::vector<CameraLogRow> read_camera_log(const std::string& path) {
  const Table t = Table::read(path);
  std::vector<CameraLogRow> rows;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const std::string& pulse = t.at(r, "pulse");
    rows.push_back({t.at(r, "file"), pulse.empty() ? 0 : std::stol(pulse)});
  }
  return rows;
}

class GeorefdImages : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::system("exiftool -ver > /dev/null 2>&1") != 0) GTEST_SKIP() << "no exiftool";
    // A short folder name: the feed socket's path must stay within sun_path's 108 bytes in any
    // checkout (the test's own name made it 120 in a sanitizer build tree).
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    setup_.dir = fresh_dir("images-" + name.substr(0, 10));
    images_ = setup_.dir + "/images";
    fs::create_directories(images_);
    ASSERT_TRUE(simulate(setup_.dir, 40.0)) << slurp(setup_.dir + "/simstream.log");
  }

  // One flight: player -> fake camera -> georefd. Returns the daemon's log.
  std::string fly(const std::vector<std::string>& camera_options, int* daemon_exit) {
    setup_.write_config();
    const std::string trigger = setup_.dir + "/trigger.fifo";
    // Both FIFOs exist before anyone opens them (the daemon would create its own, but the camera
    // may open it first).
    for (const std::string& fifo : {trigger, setup_.edges()}) {
      fs::remove(fifo);
      EXPECT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << fifo;
    }
    Process daemon;
    EXPECT_TRUE(daemon.start({setup_.binary, "--config", setup_.config_path()},
                             setup_.dir + "/georefd.log"));
    std::vector<std::string> camera_args = {
        kFakeCamera, "--trigger",    trigger,
        "--forward", setup_.edges(), "--dir",
        images_,     "--log",        setup_.dir + "/camera.csv"};
    camera_args.insert(camera_args.end(), camera_options.begin(), camera_options.end());
    Process camera;
    EXPECT_TRUE(camera.start(camera_args, setup_.dir + "/camera.log"));
    Process player;
    EXPECT_TRUE(player.start({kPlayer, setup_.dir + "/sim/flight.grec", "--pty", setup_.pty(),
                              "--edges", trigger, "--start-delay-ms", "300"},
                             setup_.dir + "/play.log"));
    EXPECT_TRUE(player.wait_for(300.0)) << "player did not finish";
    EXPECT_EQ(player.exit_code(), 0) << slurp(setup_.dir + "/play.log");
    // The camera writes its last file a write delay after the last pulse, then exits.
    EXPECT_TRUE(camera.wait_for(30.0)) << "fake camera did not finish";
    EXPECT_EQ(camera.exit_code(), 0) << slurp(setup_.dir + "/camera.log");
    usleep(300'000);
    daemon.signal(SIGTERM);
    EXPECT_TRUE(daemon.wait_for(60.0)) << "georefd did not stop on SIGTERM";
    *daemon_exit = daemon.exit_code();
    return slurp(setup_.dir + "/georefd.log");
  }

  DaemonSetup setup_;
  std::string images_;
};

TEST_F(GeorefdImages, FakeCameraOffClockWithSkippedFramesAndATestShot) {
  setup_.feed = true;
  setup_.extra =
      "\n[images]\ndirectory = \"" + images_ + "\"\nreport = \"" + setup_.dir + "/images.csv\"\n";
  // A feed client throughout: it must see the images' counts.
  std::string feed_text;
  std::thread client;
  const auto connect_feed = [&] {
    client = std::thread([&] {
      const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
      sockaddr_un addr{};
      addr.sun_family = AF_UNIX;
      std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", setup_.socket().c_str());
      for (int i = 0;
           i < 100 && ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0; ++i) {
        usleep(50'000);
      }
      char buf[4096];
      ssize_t n = 0;
      while ((n = ::read(fd, buf, sizeof buf)) > 0)
        feed_text.append(buf, static_cast<std::size_t>(n));
      ::close(fd);
    });
  };
  connect_feed();
  int daemon_exit = -1;
  const std::string log =
      fly({"--clock-offset-s", "7203.25", "--skip", "4,13", "--extra-after", "8"}, &daemon_exit);
  client.join();
  ASSERT_EQ(daemon_exit, 0) << log;

  const Table eo = Table::read(setup_.eo_path());
  ASSERT_EQ(eo.rows.size(), 20u) << "every exposure, with or without its image";
  std::map<std::string, std::size_t> row_of_image;
  for (std::size_t r = 0; r < eo.rows.size(); ++r) row_of_image[eo.at(r, "image")] = r;

  const std::vector<CameraLogRow> shots = read_camera_log(setup_.dir + "/camera.csv");
  ASSERT_EQ(shots.size(), 19u) << "20 pulses, 2 skipped, 1 test shot";
  const auto sidecars = read_sidecars(images_);
  std::size_t checked = 0;
  double worst_deg = 0.0, worst_m = 0.0;
  for (const CameraLogRow& shot : shots) {
    const auto it = sidecars.find(shot.file);
    if (shot.pulse == 0) {
      EXPECT_EQ(it, sidecars.end()) << shot.file << ": a test shot gets no tags";
      continue;
    }
    ASSERT_NE(it, sidecars.end()) << shot.file << " (pulse " << shot.pulse << ") has no sidecar";
    const nlohmann::json& j = it->second;
    // The event number of the pulse: the daemon numbers camera edges 1, 2, ... as they come.
    EXPECT_EQ(j.at("Image").get<long>(), shot.pulse) << shot.file;
    const std::size_t r = row_of_image.at(std::to_string(shot.pulse));
    const double d_lat = std::abs(j.at("GPSLatitude").get<double>() - eo.number(r, "cam_lat_deg"));
    const double d_lon = std::abs(j.at("GPSLongitude").get<double>() - eo.number(r, "cam_lon_deg"));
    const double d_h = std::abs(j.at("GPSAltitude").get<double>() - eo.number(r, "cam_h_m"));
    worst_deg = std::max({worst_deg, d_lat, d_lon});
    worst_m = std::max(worst_m, d_h);
    EXPECT_NEAR(j.at("Omega").get<double>(), eo.number(r, "omega_deg"), 1e-7) << shot.file;
    EXPECT_NEAR(j.at("Phi").get<double>(), eo.number(r, "phi_deg"), 1e-7) << shot.file;
    EXPECT_NEAR(j.at("Kappa").get<double>(), eo.number(r, "kappa_deg"), 1e-7) << shot.file;
    ++checked;
  }
  EXPECT_EQ(checked, 18u);
  // The EO log prints 1e-9 deg and 1 mm; the tags 1e-7 deg or better.
  EXPECT_LT(worst_deg, 1e-7);
  EXPECT_LT(worst_m, 1e-3);

  // The counts: in the last status line, in the report, on the feed.
  EXPECT_EQ(status_number(log, "files,"), 19) << log;
  EXPECT_EQ(status_number(log, "tagged,"), 18) << log;
  EXPECT_EQ(status_number(log, "without exposure"), 1) << log;
  EXPECT_EQ(status_number(log, "exposures without file"), 2) << log;
  EXPECT_EQ(status_number(log, "tag errors"), 0) << log;
  EXPECT_EQ(status_number(log, "tag queue full"), 0) << log;
  // Each image written once: a file is paired once its exposure's EO must have come, and never
  // with an exposure whose pulse came after it (the time stamps alone would allow either).
  EXPECT_EQ(status_number(log, "re-tagged"), 0) << log;
  const Table report = Table::read(setup_.dir + "/images.csv");
  std::map<std::string, std::size_t> statuses;
  for (std::size_t r = 0; r < report.rows.size(); ++r) ++statuses[report.at(r, "status")];
  EXPECT_EQ(statuses["tagged"], 18u);
  EXPECT_EQ(statuses["no-exposure"], 1u);
  EXPECT_EQ(statuses["no-file"], 2u);
  EXPECT_NE(feed_text.find("# images 19 files, 18 tagged"), std::string::npos) << feed_text;

  // The same images tagged on the ground from the EO log: the same pairs. (`georef tag` comes
  // with the calibration build, which the sanitizer build leaves out.)
  // (Without the subcommand CLI11 answers `tag --help` with the main help, exit 0.)
  run({kGeoref, "tag", "--help"}, setup_.dir + "/tag-help.log");
  if (slurp(setup_.dir + "/tag-help.log").find("IMAGES_DIR") == std::string::npos) return;
  const std::string ground = setup_.dir + "/ground";
  fs::create_directories(ground);
  for (const CameraLogRow& shot : shots)
    fs::copy_file(images_ + "/" + shot.file, ground + "/" + shot.file);
  ASSERT_EQ(run({kGeoref, "tag", ground, "--eo", setup_.eo_path(), "-q"}, setup_.dir + "/tag.log"),
            0)
      << slurp(setup_.dir + "/tag.log");
  const auto on_ground = read_sidecars(ground);
  EXPECT_EQ(on_ground.size(), 18u);
  for (const auto& [file, j] : on_ground) {
    ASSERT_EQ(sidecars.count(file), 1u) << file;
    EXPECT_EQ(j.at("Image").get<long>(), sidecars.at(file).at("Image").get<long>()) << file;
  }

  // Tagging changed nothing of the EO: the recording replays to the same log.
  const std::string replayed = setup_.dir + "/replayed.csv";
  ASSERT_EQ(
      run({kGeoref, "replay", setup_.recording(), "-o", replayed}, setup_.dir + "/replay.log"), 0)
      << slurp(setup_.dir + "/replay.log");
  EXPECT_EQ(slurp(replayed), slurp(setup_.eo_path()));
}

TEST_F(GeorefdImages, EmbeddedByRenameWithANonImageAmongThem) {
  setup_.extra = "\n[images]\ndirectory = \"" + images_ + "\"\nembed = true\n";
  // A file that is not an image, written while the daemon runs: one line, counted, no harm.
  std::thread intruder([&] {
    usleep(5'000'000);
    std::ofstream(images_ + "/NOTES.JPG") << "not a JPEG\n";
  });
  int daemon_exit = -1;
  const std::string log = fly({"--clock-offset-s", "-3600.5", "--rename"}, &daemon_exit);
  intruder.join();
  ASSERT_EQ(daemon_exit, 0) << log;
  EXPECT_EQ(status_number(log, "tagged,"), 20) << log;
  EXPECT_EQ(status_number(log, "tag errors"), 1) << log;
  EXPECT_NE(log.find("NOTES.JPG"), std::string::npos) << log;
  // Embedded: no sidecars, the tags in the images; no temporary left behind.
  for (const auto& e : fs::directory_iterator(images_)) {
    const std::string name = e.path().filename().string();
    EXPECT_NE(name[0], '.') << name;
    EXPECT_NE(e.path().extension(), ".xmp") << name;
  }
  const Table eo = Table::read(setup_.eo_path());
  const std::string text = shell_output("exiftool -q -j -n '" + images_ + "/IMG_0007.JPG'");
  const nlohmann::json j = nlohmann::json::parse(text).at(0);
  std::size_t r = 0;
  while (r < eo.rows.size() && eo.at(r, "image") != "7") ++r;
  ASSERT_LT(r, eo.rows.size());
  EXPECT_NEAR(j.at("GPSLatitude").get<double>(), eo.number(r, "cam_lat_deg"), 1e-7);
  EXPECT_NEAR(j.at("GPSLongitude").get<double>(), eo.number(r, "cam_lon_deg"), 1e-7);
  EXPECT_EQ(j.at("Model").get<std::string>(), "fake camera") << "the camera's own tags kept";
  EXPECT_EQ(std::system(("djpeg '" + images_ + "/IMG_0007.JPG' > /dev/null").c_str()), 0);
}

TEST_F(GeorefdImages, AMissingFolderIsRefusedAtStart) {
  setup_.extra = "\n[images]\ndirectory = \"" + setup_.dir + "/nowhere\"\n";
  setup_.write_config();
  const int rc =
      run({setup_.binary, "--config", setup_.config_path()}, setup_.dir + "/georefd.log");
  const std::string log = slurp(setup_.dir + "/georefd.log");
  EXPECT_NE(rc, 0) << log;
  EXPECT_NE(log.find("images.directory: " + setup_.dir + "/nowhere: not a folder"),
            std::string::npos)
      << log;
}

}  // namespace
}  // namespace georef::test
