// Tagging speed (docs/performance.md, "Host: tagging"): a 20 MB JPEG made by cjpeg
// (libjpeg-turbo-progs) from noise, then per image: reading its capture time, writing an XMP
// sidecar (tags_from_eo + write_sidecar, fsync'ed), and embedding (temporary copy of the whole
// image, tag, fsync, rename); and the cost of one in-flight pairing update (live_pairing.hpp) with
// a full window. A program that prints its figures, not a unit test.
//   bench_tagging [SIDECARS=50] [EMBEDS=10] [DIR=/tmp]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <exiv2/exiv2.hpp>

#include "georef/core/geodetic.hpp"
#include "georef/core/units.hpp"
#include "georef/host/tagging/image_tags.hpp"
#include "georef/host/tagging/live_pairing.hpp"
#include "georef/host/tagging/tag_writer.hpp"

namespace {

namespace fs = std::filesystem;
namespace hi = georef::host::interchange;
namespace ht = georef::host::tagging;

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A 5472 x 3648 frame (a 20 MP survey camera) of noise, which JPEG barely compresses: ~20 MB at
// quality 95, the size of a survey camera's fine JPEG.
bool make_jpeg(const fs::path& out) {
  const fs::path ppm = out.parent_path() / "noise.ppm";
  {
    std::ofstream f(ppm, std::ios::binary);
    const int w = 5472, h = 3648;
    f << "P6\n" << w << " " << h << "\n255\n";
    std::mt19937 rng(1);
    std::vector<char> row(static_cast<std::size_t>(w) * 3);
    for (int y = 0; y < h; ++y) {
      for (char& c : row) c = static_cast<char>(rng() & 0xFF);
      f.write(row.data(), static_cast<std::streamsize>(row.size()));
    }
  }
  const std::string cmd = "cjpeg -quality 95 '" + ppm.string() + "' > '" + out.string() + "'";
  const int rc = std::system(cmd.c_str());
  fs::remove(ppm);
  if (rc != 0) return false;
  // What a camera writes: EXIF with the capture time, some XMP.
  auto image = Exiv2::ImageFactory::open(out.string());
  image->readMetadata();
  image->exifData()["Exif.Image.Make"] = "Bench";
  image->exifData()["Exif.Photo.DateTimeOriginal"] = "2022:11:28 09:11:43";
  image->exifData()["Exif.Photo.SubSecTimeOriginal"] = "238";
  image->xmpData()["Xmp.xmp.Rating"] = "3";
  image->writeMetadata();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const int sidecars = argc > 1 ? std::atoi(argv[1]) : 50;
  const int embeds = argc > 2 ? std::atoi(argv[2]) : 10;
  const fs::path base = argc > 3 ? fs::path(argv[3]) : fs::temp_directory_path();
  const fs::path dir = base / ("georef_bench_tagging_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path master = dir / "master.jpg";
  if (!make_jpeg(master)) {
    std::fprintf(stderr, "bench_tagging: cjpeg failed (apt-get install libjpeg-turbo-progs)\n");
    return 1;
  }
  const double mb = static_cast<double>(fs::file_size(master)) / 1e6;

  hi::CameraEo eo;
  eo.image = "1";
  eo.gps_week = 2238;
  eo.time_s = 119521.238;
  eo.position.lat_rad = georef::core::deg_to_rad(45.182);
  eo.position.lon_rad = georef::core::deg_to_rad(9.138);
  eo.position.h_ell_m = 2401.39;
  eo.R_G_c = georef::core::R_G_n(eo.position.lat_rad, eo.position.lon_rad) *
             ht::R_n_c_from_pix4d_angles({90.0, 1.0, -2.0});
  eo.sigma_enu_m = Eigen::Vector3d(0.02, 0.02, 0.04);
  hi::EoSource source;
  source.path = "eo.csv";
  source.origin_lat_lon_deg = {45.18, 9.14};

  // Sidecars: hard links of the master (a sidecar never reads the pixels).
  std::vector<fs::path> images;
  for (int i = 0; i < sidecars; ++i) {
    images.push_back(dir / ("IMG_" + std::to_string(1000 + i) + ".JPG"));
    fs::create_hard_link(master, images.back());
  }
  auto t0 = std::chrono::steady_clock::now();
  for (const fs::path& p : images) (void)ht::read_capture_time(p);
  const double read_s = since(t0);
  t0 = std::chrono::steady_clock::now();
  for (const fs::path& p : images) ht::write_sidecar(p, ht::tags_from_eo(eo, source, {}));
  const double sidecar_s = since(t0);

  std::vector<fs::path> copies;
  for (int i = 0; i < embeds; ++i) {
    copies.push_back(dir / ("EMB_" + std::to_string(1000 + i) + ".JPG"));
    fs::copy_file(master, copies.back());
  }
  t0 = std::chrono::steady_clock::now();
  for (const fs::path& p : copies) ht::embed(p, ht::tags_from_eo(eo, source, {}));
  const double embed_s = since(t0);

  std::printf("tagging %.1f MB JPEGs (5472 x 3648)\n", mb);
  std::printf("  capture time     %4d images  %7.3f s  %8.1f images/s\n", sidecars, read_s,
              sidecars / read_s);
  std::printf("  XMP sidecar      %4d images  %7.3f s  %8.1f images/s\n", sidecars, sidecar_s,
              sidecars / sidecar_s);
  std::printf("  embed (atomic)   %4d images  %7.3f s  %8.1f images/s  (%.0f MB/s)\n", embeds,
              embed_s, embeds / embed_s, embeds * mb / embed_s);
  fs::remove_all(dir);

  // In flight: each arrival re-pairs the window. A flight of 3000 exposures at 1 s with the
  // camera clock 2 h off, a file per exposure; the updates after the window has filled are timed.
  for (const std::size_t window : {150u, 300u, 600u, 2000u}) {
    ht::LivePairingOptions options;
    options.window = window;
    ht::LivePairing live(options);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-0.1, 0.1);
    double t = 1.7e9;
    double timed_s = 0.0;
    std::size_t timed = 0;
    for (std::size_t i = 0; i < window + 300; ++i) {
      const auto host_ns = static_cast<std::int64_t>((t - 1.7e9) * 1e9);
      live.add_exposure(t, host_ns);
      live.add_file(t + 7203.25 + jitter(rng) * 0.01, host_ns + 500'000'000);
      const auto u0 = std::chrono::steady_clock::now();
      live.update();
      if (i >= window) {
        timed_s += since(u0);
        ++timed;
      }
      t += 1.0 + jitter(rng);
    }
    std::printf("  live pairing     window %4zu  %7.3f ms per update (%zu updates, %zu paired)\n",
                window, 1e3 * timed_s / static_cast<double>(timed), timed, live.counts().paired);
  }
  return 0;
}
