#include "georef/host/tagging/tag_writer.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <exiv2/exiv2.hpp>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <mutex>
#include <string_view>
#include <system_error>

namespace georef::host::tagging {
namespace fs = std::filesystem;
namespace {

// exiv2's XMP toolkit must be initialised once before threads use it; the two namespaces are
// registered with it (exiv2 knows neither Pix4D's nor georef's).
void init_exiv2() {
  static std::once_flag once;
  std::call_once(once, [] {
    Exiv2::XmpParser::initialize();
    Exiv2::XmpProperties::registerNs(kPix4dCameraXmpNamespace, "Camera");
    Exiv2::XmpProperties::registerNs(kGeorefXmpNamespace, "georef");
    // exiv2 warns on stderr about makernotes it does not understand (DJI's) and reports XMP it
    // cannot parse; the first are kept as they are, the second is detected and reported here
    // (embed), so its own lines would only confuse.
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);
  });
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// Degrees -> EXIF "d/1 m/1 s/1000000" (micro-arcseconds: 3e-10 deg, below anything measured).
std::string dms_rational(double deg) {
  const auto total = static_cast<std::int64_t>(std::llround(std::fabs(deg) * 3600.0e6));
  const std::int64_t d = total / 3'600'000'000LL;
  const std::int64_t m = (total % 3'600'000'000LL) / 60'000'000LL;
  const std::int64_t us = total % 60'000'000LL;
  return std::to_string(d) + "/1 " + std::to_string(m) + "/1 " + std::to_string(us) + "/1000000";
}

std::string decimal_rational(double v, std::int64_t denominator) {
  return std::to_string(std::llround(v * static_cast<double>(denominator))) + "/" +
         std::to_string(denominator);
}

// The EXIF GPS tags (GPS IFD, EXIF 2.32). The IFD describes one position fix: what the camera's
// own receiver wrote there (track, speed, its satellites) would contradict the EO, so it goes.
void set_exif_gps(Exiv2::ExifData& exif, const ImageTags& t) {
  for (auto it = exif.begin(); it != exif.end();) {
    it = it->groupName() == "GPSInfo" ? exif.erase(it) : std::next(it);
  }
  exif["Exif.GPSInfo.GPSVersionID"] = "2 3 0 0";
  exif["Exif.GPSInfo.GPSMapDatum"] = "WGS-84";
  exif["Exif.GPSInfo.GPSLatitudeRef"] = t.lat_deg < 0.0 ? "S" : "N";
  exif["Exif.GPSInfo.GPSLatitude"] = dms_rational(t.lat_deg);
  exif["Exif.GPSInfo.GPSLongitudeRef"] = t.lon_deg < 0.0 ? "W" : "E";
  exif["Exif.GPSInfo.GPSLongitude"] = dms_rational(t.lon_deg);
  // 0: above the reference, 1: below (EXIF's "sea level"; which level it is, the georef
  // namespace says: the geoid of the altitude CRS, or the ellipsoid).
  exif["Exif.GPSInfo.GPSAltitudeRef"] = t.altitude_m < 0.0 ? "1" : "0";
  exif["Exif.GPSInfo.GPSAltitude"] = decimal_rational(std::fabs(t.altitude_m), 10000);
  double direction = t.camera_angles.yaw_deg;
  if (std::llround(direction * 1e4) >= 3'600'000) direction = 0.0;
  exif["Exif.GPSInfo.GPSImgDirectionRef"] = "T";
  exif["Exif.GPSInfo.GPSImgDirection"] = decimal_rational(direction, 10000);
  if (t.utc) {
    const core::UtcDateTime& u = *t.utc;
    char date[16];
    std::snprintf(date, sizeof date, "%04d:%02d:%02d", u.year, u.month, u.day);
    exif["Exif.GPSInfo.GPSDateStamp"] = std::string(date);
    const std::int64_t us = std::int64_t{u.second} * 1'000'000 + u.nanosecond / 1000;
    exif["Exif.GPSInfo.GPSTimeStamp"] = std::to_string(u.hour) + "/1 " + std::to_string(u.minute) +
                                        "/1 " + std::to_string(us) + "/1000000";
  }
  if (t.xy_accuracy_m) {
    // EXIF's horizontal positioning error (m), 2.31 and later.
    exif["Exif.GPSInfo.GPSHPositioningError"] = decimal_rational(*t.xy_accuracy_m, 10000);
  }
}

void set_xmp(Exiv2::XmpData& xmp, const ImageTags& t) {
  const auto camera = [&](const char* key, const std::string& value) {
    xmp[std::string("Xmp.Camera.") + key] = value;
  };
  camera("Yaw", fixed(t.camera_angles.yaw_deg, 9));
  camera("Pitch", fixed(t.camera_angles.pitch_deg, 9));
  camera("Roll", fixed(t.camera_angles.roll_deg, 9));
  if (t.xy_accuracy_m) camera("GPSXYAccuracy", fixed(*t.xy_accuracy_m, 4));
  if (t.z_accuracy_m) camera("GPSZAccuracy", fixed(*t.z_accuracy_m, 4));

  const auto own = [&](const char* key, const std::string& value) {
    xmp[std::string("Xmp.georef.") + key] = value;
  };
  own("Image", t.image_id);
  if (t.gps_week) own("GpsWeek", std::to_string(*t.gps_week));
  own("GpsTimeOfWeek", fixed(t.gps_time_s, 9));
  own("Latitude", fixed(t.lat_deg, 10));
  own("Longitude", fixed(t.lon_deg, 10));
  own("EllipsoidalHeight", fixed(t.h_ell_m, 4));
  own("Altitude", fixed(t.altitude_m, 4));
  own("AltitudeReference", t.altitude_reference);
  own("Omega", fixed(t.opk_L_deg.x(), 9));
  own("Phi", fixed(t.opk_L_deg.y(), 9));
  own("Kappa", fixed(t.opk_L_deg.z(), 9));
  own("OpkFrame", t.opk_frame);
  own("Flags", t.flags);
  if (t.sigma_enu_m) {
    own("SigmaEast", fixed(t.sigma_enu_m->x(), 4));
    own("SigmaNorth", fixed(t.sigma_enu_m->y(), 4));
    own("SigmaUp", fixed(t.sigma_enu_m->z(), 4));
  }
  if (t.sigma_opk_mgon) {
    own("SigmaOmegaMgon", fixed(t.sigma_opk_mgon->x(), 4));
    own("SigmaPhiMgon", fixed(t.sigma_opk_mgon->y(), 4));
    own("SigmaKappaMgon", fixed(t.sigma_opk_mgon->z(), 4));
  }
  own("EoSource", t.eo_source);
  if (!t.calibration.empty()) own("Calibration", t.calibration);
}

// A temporary file beside `target`, so that the rename stays on one file system.
fs::path temporary_beside(const fs::path& target) {
  return target.parent_path() /
         ("." + target.filename().string() + ".georef-tmp-" + std::to_string(::getpid()));
}

void fsync_path(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) throw TagError(path.string() + ": cannot open to sync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw TagError(path.string() + ": fsync: " + std::strerror(err));
}

// The tagged temporary file takes the target's place (fsync first: the rename must not reach the
// disk before the data).
void commit(const fs::path& tmp, const fs::path& target) {
  std::error_code ec;
  try {
    fsync_path(tmp, false);
  } catch (const TagError&) {
    fs::remove(tmp, ec);  // its data may not be on disk: it must not take the target's place
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw TagError(target.string() + ": cannot replace: " + ec.message());
  }
  fsync_path(target.parent_path().empty() ? fs::path(".") : target.parent_path(), true);
}

// Runs `work` on the temporary file; on any failure the temporary file goes, the target stays.
template <typename Work>
void through_temporary(const fs::path& target, const fs::path& tmp, Work&& work) {
  try {
    work();
  } catch (const TagError&) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw TagError(target.string() + ": " + e.what());
  }
  commit(tmp, target);
}

}  // namespace

fs::path sidecar_path(const fs::path& image) {
  fs::path p = image;
  p.replace_extension(".xmp");
  return p;
}

void write_sidecar(const fs::path& image, const ImageTags& tags) {
  init_exiv2();
  if (!fs::is_regular_file(image)) throw TagError(image.string() + ": not a file");
  const fs::path target = sidecar_path(image);
  const fs::path tmp = temporary_beside(target);
  through_temporary(target, tmp, [&] {
    Exiv2::XmpData xmp;
    if (fs::exists(target)) {
      auto old = Exiv2::ImageFactory::open(target.string());
      old->readMetadata();
      xmp = old->xmpData();
    }
    // Our tags replace those of an earlier run; other properties stay.
    for (auto it = xmp.begin(); it != xmp.end();) {
      const std::string& key = it->key();
      const bool ours = key.rfind("Xmp.georef.", 0) == 0 || key.rfind("Xmp.exif.GPS", 0) == 0;
      it = ours ? xmp.erase(it) : std::next(it);
    }
    Exiv2::ExifData gps;
    set_exif_gps(gps, tags);
    Exiv2::copyExifToXmp(gps, xmp);
    set_xmp(xmp, tags);
    {
      std::error_code ec;
      fs::remove(tmp, ec);
    }
    auto sidecar = Exiv2::ImageFactory::create(Exiv2::ImageType::xmp, tmp.string());
    sidecar->setXmpData(xmp);
    sidecar->writeMetadata();
  });
}

EmbedResult embed(const fs::path& image, const ImageTags& tags) {
  init_exiv2();
  if (!fs::is_regular_file(image)) throw TagError(image.string() + ": not a file");
  const fs::path tmp = temporary_beside(image);
  std::error_code ec;
  fs::copy_file(image, tmp, fs::copy_options::overwrite_existing, ec);
  if (ec) {
    // A copy cut short (a full disk) is no use to anyone: it goes.
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw TagError(image.string() + ": cannot make a temporary copy: " + ec.message());
  }
  EmbedResult result;
  through_temporary(image, tmp, [&] {
    auto img = Exiv2::ImageFactory::open(tmp.string());
    img->readMetadata();
    // An XMP packet exiv2 cannot parse (a property twice, a namespace declared twice) would be
    // replaced by what little it could read: keep it byte for byte instead.
    if (!img->xmpPacket().empty()) {
      Exiv2::XmpData probe;
      result.xmp_unparsable = Exiv2::XmpParser::decode(probe, img->xmpPacket()) != 0;
    }
    set_exif_gps(img->exifData(), tags);
    if (result.xmp_unparsable) {
      img->writeXmpFromPacket(true);
    } else {
      set_xmp(img->xmpData(), tags);
    }
    img->writeMetadata();
  });
  if (result.xmp_unparsable) {
    write_sidecar(image, tags);
    result.note = image.string() +
                  ": its XMP cannot be parsed (not well-formed): EXIF GPS embedded, its XMP kept "
                  "as it was, the XMP tags written to " +
                  sidecar_path(image).string();
  }
  return result;
}

std::size_t remove_stale_temporaries(const fs::path& dir) {
  constexpr std::string_view kMark = ".georef-tmp-";
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const std::size_t at = name.rfind(kMark);
    if (name.empty() || name[0] != '.' || at == std::string::npos || !entry.is_regular_file()) {
      continue;
    }
    const std::string pid_text = name.substr(at + kMark.size());
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const auto pid = static_cast<pid_t>(std::stol(pid_text));
    // A live process (ours or another run's) may still be writing it.
    if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    if (fs::remove(entry.path(), rm)) ++removed;
  }
  return removed;
}

std::optional<CaptureTime> read_capture_time(const fs::path& image) {
  init_exiv2();
  Exiv2::ExifData exif;
  try {
    auto img = Exiv2::ImageFactory::open(image.string());
    img->readMetadata();
    exif = img->exifData();
  } catch (const std::exception& e) {
    throw TagError(image.string() + ": " + e.what());
  }
  const auto text = [&](const char* key) -> std::string {
    const auto it = exif.findKey(Exiv2::ExifKey(key));
    return it == exif.end() ? std::string() : it->toString();
  };
  std::string date = text("Exif.Photo.DateTimeOriginal");
  std::string subsec = text("Exif.Photo.SubSecTimeOriginal");
  std::string offset = text("Exif.Photo.OffsetTimeOriginal");
  if (date.empty()) {
    date = text("Exif.Image.DateTime");
    subsec = text("Exif.Photo.SubSecTime");
    offset = text("Exif.Photo.OffsetTime");
  }
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  if (std::sscanf(date.c_str(), "%d:%d:%d %d:%d:%d", &y, &mo, &d, &h, &mi, &s) != 6 || y < 1970 ||
      mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || s > 60) {
    return std::nullopt;
  }
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = s;
  CaptureTime out;
  out.seconds = static_cast<double>(::timegm(&tm));
  // SubSecTime holds the digits after the decimal point ("123" = 0.123 s).
  while (!subsec.empty() && subsec.back() == ' ') subsec.pop_back();
  if (!subsec.empty() && subsec.find_first_not_of("0123456789") == std::string::npos) {
    out.seconds += std::stod("0." + subsec);
    out.has_subseconds = true;
  }
  int oh = 0, om = 0;
  char sign = 0;
  if (std::sscanf(offset.c_str(), "%c%d:%d", &sign, &oh, &om) == 3 &&
      (sign == '+' || sign == '-') && oh <= 14 && om < 60) {
    const double off_s = (oh * 3600.0 + om * 60.0) * (sign == '-' ? -1.0 : 1.0);
    out.seconds -= off_s;
    out.has_utc_offset = true;
  }
  return out;
}

}  // namespace georef::host::tagging
