#include "georef/recorded_setup.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <stdexcept>

#include "georef/firmware/recording_format.hpp"
#include "georef/firmware/recording_reader.hpp"

namespace georef::tools {
namespace {

// The configuration georefd recorded at its start (and the calibration file beside it): a replay
// runs with exactly what the daemon ran with.
struct RecordedSetup {
  std::string config_name, config_text;
  std::string calibration_name, calibration_text;
};

// The daemon's configuration names its calibration file by path; a replay takes the recorded
// text instead (the file may have changed since, or be on another machine).
firmware::CalibrationText recorded_calibration(const std::string& path, void* context) {
  const auto& setup = *static_cast<const RecordedSetup*>(context);
  firmware::CalibrationText out;
  if (setup.calibration_text.empty()) {
    out.error = path + ": not in the recording (the daemon recorded no calibration file)";
    return out;
  }
  out.ok = true;
  out.text = setup.calibration_text;
  return out;
}

RecordedSetup read_recorded_setup(const std::string& path) {
  firmware::rec::RecordingReader reader;
  std::string error;
  if (!reader.open(path, &error)) throw std::runtime_error(path + ": " + error);
  RecordedSetup setup;
  firmware::rec::Record record;
  // The blobs come first; stop at the first input record.
  while (reader.next(record)) {
    if (record.kind == firmware::rec::RecordKind::kBlob) {
      if (record.channel == static_cast<std::uint16_t>(firmware::rec::BlobKind::kConfig) &&
          setup.config_text.empty()) {
        setup.config_name = record.name;
        setup.config_text = record.text;
      } else if (record.channel ==
                 static_cast<std::uint16_t>(firmware::rec::BlobKind::kCalibration)) {
        setup.calibration_name = record.name;
        setup.calibration_text = record.text;
      }
    } else if (record.kind != firmware::rec::RecordKind::kNote) {
      break;
    }
  }
  return setup;
}

}  // namespace

bool is_recording(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  unsigned char magic[firmware::rec::kFileMagic.size()] = {};
  const bool ok = std::fread(magic, 1, sizeof magic, f) == sizeof magic;
  std::fclose(f);
  return ok && std::equal(std::begin(magic), std::end(magic), firmware::rec::kFileMagic.begin());
}

std::optional<firmware::DaemonConfig> recorded_daemon_config(const std::string& path) {
  RecordedSetup setup = read_recorded_setup(path);
  if (setup.config_text.empty()) return std::nullopt;
  const firmware::ConfigResult parsed = firmware::parse_daemon_config(
      setup.config_text, path + ": recorded " + setup.config_name, &recorded_calibration, &setup);
  if (!parsed.config) throw std::runtime_error(parsed.error);
  return parsed.config;
}

}  // namespace georef::tools
