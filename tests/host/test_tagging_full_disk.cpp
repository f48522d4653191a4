// Tagging on a full disk and on a read-only folder (docs/tagging.md, "Errors"): a one-line
// TagError naming the image, no temporary file left, the image untouched. The folder is a small
// tmpfs mounted for the test (root only, as the CI runs; skipped loudly where mount is refused):
// as root a read-only folder cannot be made with file modes, which root ignores.
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "georef/host/tagging/tag_writer.hpp"
#include "support/file_bytes.hpp"

namespace {

namespace fs = std::filesystem;
namespace ht = georef::host::tagging;
using georef::test::read_file_bytes;

ht::ImageTags some_tags() {
  ht::ImageTags t;
  t.image_id = "7";
  t.lat_deg = 45.2;
  t.lon_deg = 9.15;
  t.altitude_m = 812.5;
  t.h_ell_m = 812.5;
  t.altitude_reference = "WGS 84 ellipsoid";
  t.opk_frame = "L";
  t.eo_source = "eo.csv";
  return t;
}

class TaggingFullDisk : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to mount a small tmpfs";
    dir_ = fs::temp_directory_path() / ("georef_full_disk_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=64k") != 0) {
      const std::string why = std::strerror(errno);
      fs::remove(dir_);
      GTEST_SKIP() << "mount tmpfs refused (" << why << "): full disk not tested here";
    }
    mounted_ = true;
    // A small real JPEG (cjpeg of a 16x16 PPM), made outside the tmpfs and copied in.
    const fs::path ppm =
        fs::temp_directory_path() / ("georef_full_disk_" + std::to_string(::getpid()) + ".ppm");
    {
      std::ofstream f(ppm, std::ios::binary);
      f << "P6\n16 16\n255\n";
      for (int i = 0; i < 16 * 16 * 3; ++i) f.put(static_cast<char>(i * 7));
    }
    image_ = dir_ / "IMG_0001.JPG";
    ASSERT_EQ(
        std::system(("cjpeg -outfile '" + image_.string() + "' '" + ppm.string() + "'").c_str()), 0)
        << "cjpeg (libjpeg-turbo-progs)";
    fs::remove(ppm);
    original_ = read_file_bytes(image_);
    ASSERT_FALSE(original_.empty());
  }
  void TearDown() override {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Fills the tmpfs to the last byte.
  void fill() {
    std::ofstream f(dir_ / "filler", std::ios::binary);
    const std::string block(4096, 'x');
    while (f.write(block.data(), static_cast<std::streamsize>(block.size()))) {
    }
    std::ofstream g(dir_ / "filler2", std::ios::binary);
    while (g.put('x')) {
    }
  }
  // Nothing but the image and the filler: no temporary, no sidecar.
  void expect_nothing_left() {
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      EXPECT_TRUE(name == "IMG_0001.JPG" || name.rfind("filler", 0) == 0) << name << " left";
    }
    EXPECT_EQ(read_file_bytes(image_), original_) << "the image is untouched";
  }

  fs::path dir_, image_;
  std::string original_;
  bool mounted_ = false;
};

TEST_F(TaggingFullDisk, SidecarAndEmbedFailWithOneLineAndLeaveNothing) {
  fill();
  try {
    ht::write_sidecar(image_, some_tags());
    ADD_FAILURE() << "a sidecar was written on a full disk";
  } catch (const ht::TagError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("IMG_0001"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  expect_nothing_left();
  try {
    ht::embed(image_, some_tags());
    ADD_FAILURE() << "embedded on a full disk";
  } catch (const ht::TagError& e) {
    EXPECT_NE(std::string(e.what()).find("IMG_0001"), std::string::npos) << e.what();
  }
  expect_nothing_left();
  // Space again: the same calls succeed (nothing was left in a state that blocks them).
  fs::remove(dir_ / "filler");
  fs::remove(dir_ / "filler2");
  ht::write_sidecar(image_, some_tags());
  EXPECT_TRUE(fs::exists(ht::sidecar_path(image_)));
}

TEST_F(TaggingFullDisk, ReadOnlyFolder) {
  ASSERT_EQ(::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, "size=64k"), 0)
      << std::strerror(errno);
  try {
    ht::write_sidecar(image_, some_tags());
    ADD_FAILURE() << "a sidecar was written into a read-only folder";
  } catch (const ht::TagError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("IMG_0001"), std::string::npos) << what;
    EXPECT_NE(what.find("Read-only"), std::string::npos) << what;
  }
  EXPECT_THROW(ht::embed(image_, some_tags()), ht::TagError);
  expect_nothing_left();
}

}  // namespace
