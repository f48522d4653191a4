// kill -9 of georefd while it tags (docs/tagging.md, "In flight"): a flight plays into the
// daemon's pty (receiver marks, 5x real time), a batch of camera-sized JPEGs is renamed into the
// watched folder, and the daemon is killed at a random moment while it embeds their tags (even
// lives) or writes their sidecars (odd lives); a new daemon is started after each kill, as
// systemd would. After every kill each image must decode with its compressed pixels byte for
// byte as the camera wrote them, and each sidecar must be whole (exiv2 reads it) or absent; at
// the end a daemon's start must have removed the temporaries that the killed ones left.
#include <gtest/gtest.h>

#include <exiv2/exiv2.hpp>

#include <cstdlib>
#include <random>

#include "daemon/georefd_harness.hpp"
#include "host/support/file_bytes.hpp"

namespace georef::test {
namespace {

namespace fs = std::filesystem;

constexpr int kImagesPerLife = 16;

// A 3000 x 2000 frame of noise (a 4-5 MB JPEG: long enough to embed that a kill lands inside).
bool make_frame(const fs::path& jpeg) {
  const fs::path ppm = jpeg.parent_path() / "frame.ppm";
  {
    std::ofstream f(ppm, std::ios::binary);
    f << "P6\n3000 2000\n255\n";
    std::mt19937 rng(5);
    std::string row(3000 * 3, '\0');
    for (int y = 0; y < 2000; ++y) {
      for (char& c : row) c = static_cast<char>(rng() & 0xFF);
      f.write(row.data(), static_cast<std::streamsize>(row.size()));
    }
  }
  const int rc = std::system(
      ("cjpeg -quality 90 -outfile '" + jpeg.string() + "' '" + ppm.string() + "' 2> /dev/null")
          .c_str());
  fs::remove(ppm);
  return rc == 0;
}

bool sidecar_whole(const fs::path& xmp) {
  try {
    auto image = Exiv2::ImageFactory::open(xmp.string());
    image->readMetadata();
    return image->xmpData().findKey(Exiv2::XmpKey("Xmp.georef.Image")) != image->xmpData().end();
  } catch (const std::exception&) {
    return false;
  }
}

TEST(GeorefdImagesKill, FiftyKillsWhileTaggingLeaveEveryImageAndSidecarWholeOrAbsent) {
  if (std::system("cjpeg -version > /dev/null 2>&1 < /dev/null") != 0 &&
      std::system("command -v cjpeg > /dev/null") != 0) {
    GTEST_SKIP() << "no cjpeg (libjpeg-turbo-progs)";
  }
  // Under ASan the test pass runs fewer (scripts/test.sh sets GEOREF_POWER_CUTS for it).
  const int kills = std::min(
      50, std::getenv("GEOREF_POWER_CUTS") ? std::atoi(std::getenv("GEOREF_POWER_CUTS")) : 50);
  const double speed = 4.0;
  DaemonSetup base;
  base.dir = fresh_dir("images_kill");
  base.camera_source = "marks";
  base.pps_source = "none";
  const fs::path images = fs::path(base.dir) / "images";
  const fs::path staging = fs::path(base.dir) / "staging";
  fs::create_directories(images);
  fs::create_directories(staging);
  const fs::path master = staging / "master.jpg";
  ASSERT_TRUE(make_frame(master));
  const std::string master_bytes = read_file_bytes(master);
  const std::string master_scan = jpeg_scan_data(master_bytes);
  ASSERT_FALSE(master_scan.empty());
  // Sequence pairing (the frames carry no time stamp); the EO of a mark comes within a few
  // milliseconds, so a short max_wait lets the files settle after 0.7 s instead of 2.5 s.
  const auto extra = [&](bool embed) {
    return "\n[navigation]\nmax_wait_ms = 200\n\n[images]\ndirectory = \"" + images.string() +
           "\"\nmatch = \"sequence\"\nembed = " + (embed ? "true" : "false") + "\n";
  };

  // A life takes about 2 s of wall time; the simulator's flight lasts at most 651 s (160 s at
  // this speed), so the player is started again whenever it has played it all.
  ASSERT_TRUE(simulate(base.dir, 640.0, {"--pulse-interval-s", "0.2"}))
      << slurp(base.dir + "/simstream.log");
  Process player;
  const auto play = [&] {
    return player.start({kPlayer, base.dir + "/sim/flight.grec", "--pty", base.pty(), "--speed",
                         std::to_string(speed), "--start-delay-ms", "200", "--max-block-ms", "50"},
                        base.dir + "/play.log");
  };
  ASSERT_TRUE(play());
  std::mt19937_64 rng(20261221);
  std::uniform_int_distribution<int> kill_after_ms(750, 1250);
  std::size_t lives_with_temporaries = 0, lives_with_tags = 0, lives_interrupted = 0;
  std::size_t images_checked = 0;
  for (int life = 0; life < kills; ++life) {
    SCOPED_TRACE("life " + std::to_string(life));
    if (player.wait_for(0.0)) {
      ASSERT_TRUE(play());
    }
    const bool embed = life % 2 == 0;
    // The frames of the previous life go; a fresh batch is staged.
    for (const auto& e : fs::directory_iterator(images)) {
      if (e.path().filename().string().find(".georef-tmp-") == std::string::npos) {
        fs::remove(e.path());
      }
    }
    for (int k = 0; k < kImagesPerLife; ++k) {
      fs::copy_file(master, staging / ("IMG_" + std::to_string(k) + ".JPG"),
                    fs::copy_options::overwrite_existing);
    }
    DaemonSetup s = base;
    s.dir = base.dir + "/run" + std::to_string(life);
    fs::create_directories(s.dir + "/rec");
    s.extra = extra(embed);
    s.write_config();
    {
      std::string text = slurp(s.config_path());
      const std::string from = "path = \"" + s.pty() + "\"";
      text.replace(text.find(from), from.size(), "path = \"" + base.pty() + "\"");
      std::ofstream(s.config_path()) << text;
    }
    Process daemon;
    ASSERT_TRUE(
        daemon.start({kGeorefd, "--config", s.config_path(), "-q"}, s.dir + "/georefd.log"));
    usleep(300'000);  // watching by now (the tagger starts before the EO log is opened)
    for (int k = 0; k < kImagesPerLife; ++k) {
      const std::string name = "IMG_" + std::to_string(k) + ".JPG";
      fs::rename(staging / name, images / name);
    }
    usleep(static_cast<useconds_t>(kill_after_ms(rng)) * 1000);
    ASSERT_TRUE(daemon.signal(SIGKILL));
    ASSERT_TRUE(daemon.wait_for(10.0));
    EXPECT_EQ(daemon.exit_code(), 128 + SIGKILL) << slurp(s.dir + "/georefd.log");

    bool temporaries = false;
    std::size_t tagged = 0;
    for (const auto& e : fs::directory_iterator(images)) {
      const std::string name = e.path().filename().string();
      if (name.find(".georef-tmp-") != std::string::npos) {
        temporaries = true;
        continue;
      }
      if (e.path().extension() == ".xmp") {
        EXPECT_TRUE(sidecar_whole(e.path())) << name << ": a sidecar half written";
        ++tagged;
        continue;
      }
      const std::string bytes = read_file_bytes(e.path());
      EXPECT_EQ(jpeg_scan_data(bytes), master_scan) << name << ": pixels changed";
      tagged += bytes != master_bytes ? 1 : 0;
      ++images_checked;
    }
    lives_with_temporaries += temporaries ? 1 : 0;
    lives_with_tags += tagged > 0 ? 1 : 0;
    // Killed in the middle of the batch: some images tagged, others not yet.
    lives_interrupted += tagged > 0 && tagged < kImagesPerLife ? 1 : 0;
  }
  // One more start: the temporaries of the killed daemons go.
  {
    DaemonSetup s = base;
    s.dir = base.dir + "/last";
    fs::create_directories(s.dir + "/rec");
    s.extra = extra(true);
    s.write_config();
    Process daemon;
    ASSERT_TRUE(
        daemon.start({kGeorefd, "--config", s.config_path(), "-q"}, s.dir + "/georefd.log"));
    usleep(500'000);
    daemon.signal(SIGTERM);
    ASSERT_TRUE(daemon.wait_for(30.0));
    for (const auto& e : fs::directory_iterator(images)) {
      EXPECT_EQ(e.path().filename().string().find(".georef-tmp-"), std::string::npos)
          << e.path() << " left after a restart";
    }
  }
  player.signal(SIGTERM);
  player.wait_for(10.0);
  std::printf(
      "%d kills while tagging: %zu images checked, %zu lives had tags written, %zu were "
      "killed in the middle of their batch, %zu left a temporary file (removed at the "
      "next start)\n",
      kills, images_checked, lives_with_tags, lives_interrupted, lives_with_temporaries);
  EXPECT_EQ(images_checked, static_cast<std::size_t>(kills) * kImagesPerLife);
  // The kills must land while tagging goes on, not before or after all of it.
  EXPECT_GE(lives_with_tags, static_cast<std::size_t>(kills) / 2);
  EXPECT_GE(lives_interrupted, static_cast<std::size_t>(kills) / 5);
}

}  // namespace
}  // namespace georef::test
