// Tagging in flight: georefd's [images] (docs/tagging.md, "In flight").
//
// A thread of its own, at a lower priority than the event loop, watches the image folder with
// inotify (a file counts once it is closed after writing, or renamed into the folder), reads each
// new file's capture time (exiv2), pairs files with exposures (host/tagging/live_pairing.hpp) and
// writes the tags (sidecar or embedded, host/tagging/tag_writer.hpp); a file re-paired later gets
// its tags rewritten. The event loop only hands over each EO record through a fixed-size
// single-producer single-consumer queue: offer() copies the record and publishes it, with no lock,
// no system call and no allocation; a full queue counts the record and its image stays untagged.
// The EO log, the recorder and the core never wait for the tagger.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "georef/core/eo_record.hpp"
#include "georef/firmware/daemon_config.hpp"

namespace georef::firmware {

/// What the tagger has done so far (readable from any thread; each count on its own).
struct ImageTaggerCounts {
  std::uint64_t files = 0;        ///< image files seen in the folder (by extension)
  std::uint64_t tagged = 0;       ///< files that carry their exposure's tags now
  std::uint64_t retagged = 0;     ///< tag writes after a re-pairing
  std::uint64_t no_exposure = 0;  ///< files without an exposure (test shots; no time stamp)
  std::uint64_t no_file = 0;      ///< exposures without a file (skipped frames)
  std::uint64_t no_pose = 0;      ///< files paired with an exposure that has no pose
  std::uint64_t errors = 0;       ///< files that could not be read or tagged
  std::uint64_t queue_full = 0;   ///< EO records the full queue refused
  std::uint64_t exposures = 0;    ///< EO records the tagger took
};

/// Where the tags say the EO came from.
struct ImageTaggerContext {
  std::string eo_log_path;    ///< recorded as the EO source
  std::string calibration;    ///< the calibration file (or "inline mount")
  double origin_lat_deg = 0;  ///< L's origin (omega, phi, kappa are of R_L_c)
  double origin_lon_deg = 0;
  /// How long a new file waits before it is paired (ns): until its exposure's EO must have
  /// come (live_pairing.hpp, settle_ns).
  std::int64_t settle_ns = 2'500'000'000;
};

class ImageTagger {
 public:
  ImageTagger();
  ~ImageTagger();
  ImageTagger(const ImageTagger&) = delete;
  ImageTagger& operator=(const ImageTagger&) = delete;

  /// Checks the folder and the CRS, allocates the queue, starts watching and the thread. False
  /// with a one-line reason ("images.directory: /x: not a folder").
  bool start(const ImagesConfig& config, const ImageTaggerContext& context, std::string& error);
  /// From the event loop: hands over one EO record (wait-free; see the file comment).
  void offer(const core::EoRecord& record);
  /// Takes what is still queued and the files already written, pairs and tags them, writes the
  /// report, and joins the thread. At most `deadline_s` of work after the call (what is left is
  /// counted as not tagged). Idempotent.
  void stop(double deadline_s = 10.0);

  [[nodiscard]] bool running() const;
  [[nodiscard]] ImageTaggerCounts counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether this georefd was built with image tagging (GEOREF_DAEMON_IMAGES).
bool image_tagging_available();

}  // namespace georef::firmware
