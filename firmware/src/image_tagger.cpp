// The image tagger's thread (see image_tagger.hpp). Everything here runs off the event loop: it
// may allocate, block on the disk and take its time; the loop only sees offer() and the counts.
#include "georef/firmware/image_tagger.hpp"

#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "georef/core/gps_week.hpp"
#include "georef/core/units.hpp"
#include "georef/core/utc.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/hal/clock.hpp"
#include "georef/host/interchange/crs.hpp"
#include "georef/host/project/atomic_write.hpp"
#include "georef/host/tagging/image_tags.hpp"
#include "georef/host/tagging/live_pairing.hpp"
#include "georef/host/tagging/tag_writer.hpp"

namespace georef::firmware {
namespace {

namespace fs = std::filesystem;
namespace hi = host::interchange;
namespace ht = host::tagging;

constexpr int kPollMs = 100;               // how often the thread looks at the queue
constexpr std::size_t kLoggedErrors = 20;  // error lines on stderr; beyond, only the count

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// The EO of one record, as the EO log's reader makes it of the same row (eo_source.hpp), so
// that tags written in flight equal those `georef tag` writes from the EO log.
hi::CameraEo camera_eo_of(const core::EoRecord& r, const Eigen::Matrix3d& R_G_L) {
  hi::CameraEo eo;
  eo.image = std::to_string(r.event_number);
  const core::GpsWeekTime wt = core::to_week_time(r.t_mid);
  eo.gps_week = wt.week;
  eo.time_s = core::seconds_of_week(r.t_mid);
  eo.position = r.camera;
  eo.R_G_c = R_G_L * r.R_L_c;
  if (r.has_sigmas) {
    eo.sigma_enu_m = Eigen::Vector3d(r.sigmas.east_m, r.sigmas.north_m, std::abs(r.sigmas.down_m));
  }
  char flags[256];
  format_eo_flags(r.flags, flags, sizeof flags);
  eo.flags = flags;
  return eo;
}

}  // namespace

bool image_tagging_available() {
  return true;
}

struct ImageTagger::Impl {
  ImagesConfig config;
  ImageTaggerContext context;
  hi::EoSource source;  // the EO source the tags name (no rows: the records come one by one)
  Eigen::Matrix3d R_G_L = Eigen::Matrix3d::Identity();
  std::optional<hi::Crs> altitude_crs;
  ht::TagContext tag_context;

  // The queue: written by offer() (event loop), read by the thread.
  std::unique_ptr<core::EoRecord[]> ring;
  std::size_t capacity = 0;
  std::atomic<std::size_t> head{0};  // next slot offer() fills
  std::atomic<std::size_t> tail{0};  // next slot the thread takes

  int inotify_fd = -1;
  std::map<int, fs::path> watched;  // watch descriptor -> folder
  std::thread thread;
  std::atomic<bool> stopping{false};
  std::atomic<bool> alive{false};
  double deadline_s = 10.0;

  // The thread's own state.
  struct Exposure {
    core::EoRecord record;
  };
  struct File {
    fs::path path;
    std::optional<double> time_s;
    bool tagged = false;
  };
  std::vector<Exposure> exposures;  // by pairing index
  std::vector<File> files;          // by pairing index
  std::set<fs::path> known;         // every file taken (our own renames come back as events)
  std::unique_ptr<ht::LivePairing> pairing;
  const core::LeapSeconds leaps;
  std::size_t errors_logged = 0;

  // Counts (the thread writes, anyone reads).
  std::atomic<std::uint64_t> c_files{0}, c_tagged{0}, c_retagged{0}, c_no_exposure{0}, c_no_file{0},
      c_no_pose{0}, c_errors{0}, c_queue_full{0}, c_exposures{0};

  void error(const std::string& line) {
    c_errors.fetch_add(1, std::memory_order_relaxed);
    if (errors_logged++ < kLoggedErrors) {
      std::fprintf(stderr, "georefd: images: %s%s\n", line.c_str(),
                   errors_logged == kLoggedErrors ? " (further errors only counted)" : "");
    }
  }

  bool add_watch(const fs::path& dir, std::string* failure) {
    std::uint32_t mask = IN_CLOSE_WRITE | IN_MOVED_TO;
    if (config.recursive) mask |= IN_CREATE;
    const int wd = inotify_add_watch(inotify_fd, dir.c_str(), mask | IN_ONLYDIR);
    if (wd < 0) {
      const std::string why = dir.string() + ": cannot watch: " + std::strerror(errno);
      if (failure != nullptr)
        *failure = why;
      else
        error(why);
      return false;
    }
    watched[wd] = dir;
    return true;
  }

  // A folder created under a recursive watch: watched, and what was written into it before the
  // watch existed taken as new files.
  void add_folder(const fs::path& dir) {
    if (!add_watch(dir, nullptr)) return;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
      if (e.is_directory(ec)) {
        add_watch(e.path(), nullptr);
      } else if (e.is_regular_file(ec)) {
        take_file(e.path());
      }
    }
  }

  void take_file(const fs::path& path) {
    const std::string name = path.filename().string();
    if (name.empty() || name[0] == '.') return;  // hidden: our temporaries, a tool's partial file
    const std::string ext = lower_extension(path);
    if (std::find(config.extensions.begin(), config.extensions.end(), ext) ==
        config.extensions.end()) {
      return;
    }
    if (!known.insert(path).second) return;  // ours (embed renames over it) or seen already
    c_files.fetch_add(1, std::memory_order_relaxed);
    File f;
    f.path = path;
    try {
      if (const auto t = ht::read_capture_time(path)) f.time_s = t->seconds;
    } catch (const ht::TagError& e) {
      error(std::string(e.what()) + " (not tagged)");
      return;
    }
    pairing->add_file(f.time_s, hal::monotonic_ns());  // when we saw it: at or after it appeared
    files.push_back(std::move(f));
  }

  void read_events() {
    alignas(inotify_event) char buf[16384];
    for (;;) {
      const ssize_t n = ::read(inotify_fd, buf, sizeof buf);
      if (n <= 0) return;  // EAGAIN: nothing more
      for (char* p = buf; p < buf + n;) {
        const auto* ev = reinterpret_cast<const inotify_event*>(p);
        p += sizeof(inotify_event) + ev->len;
        if ((ev->mask & IN_Q_OVERFLOW) != 0) {
          error("inotify queue overflow: files written meanwhile were not seen");
          continue;
        }
        const auto dir = watched.find(ev->wd);
        if (dir == watched.end() || ev->len == 0) continue;
        const fs::path path = dir->second / ev->name;
        if ((ev->mask & IN_ISDIR) != 0) {
          if (config.recursive && (ev->mask & (IN_CREATE | IN_MOVED_TO)) != 0) add_folder(path);
          continue;
        }
        if ((ev->mask & (IN_CLOSE_WRITE | IN_MOVED_TO)) != 0) take_file(path);
      }
    }
  }

  bool take_records() {
    bool any = false;
    std::size_t t = tail.load(std::memory_order_relaxed);
    const std::size_t h = head.load(std::memory_order_acquire);
    for (; t != h; ++t) {
      const core::EoRecord& r = ring[t % capacity];
      c_exposures.fetch_add(1, std::memory_order_relaxed);
      if ((r.flags & core::eo_flag::kClockNone) == 0) {
        const double utc_s = static_cast<double>(core::to_unix_ns(r.t_mid, leaps)) * 1e-9;
        // The pulse's host time bounds which files can be its (host edges; marks have none).
        std::optional<std::int64_t> pulse_ns;
        if (r.source == core::EventSource::kHostEdge && r.t_mono_ns != 0) pulse_ns = r.t_mono_ns;
        if (pairing->add_exposure(utc_s, pulse_ns)) {
          exposures.push_back({r});
          any = true;
        }
      }
      tail.store(t + 1, std::memory_order_release);
    }
    return any;
  }

  void write_tags(File& f, const Exposure& x) {
    try {
      const ht::ImageTags tags =
          ht::tags_from_eo(camera_eo_of(x.record, R_G_L), source, tag_context);
      if (config.embed) {
        const ht::EmbedResult e = ht::embed(f.path, tags);
        if (e.xmp_unparsable) std::fprintf(stderr, "georefd: images: %s\n", e.note.c_str());
      } else {
        ht::write_sidecar(f.path, tags);
      }
      if (f.tagged) c_retagged.fetch_add(1, std::memory_order_relaxed);
      f.tagged = true;
    } catch (const std::exception& e) {
      error(f.path.string() + ": " + e.what());
    }
  }

  // A file that lost its exposure: its tags no longer hold. A sidecar is ours and goes; tags
  // embedded stay until the file is paired again (said once per file).
  void untag(File& f) {
    if (!f.tagged) return;
    f.tagged = false;
    if (config.embed) {
      std::fprintf(stderr,
                   "georefd: images: %s: unpaired after re-pairing; its embedded tags "
                   "are those of its former exposure\n",
                   f.path.c_str());
      return;
    }
    std::error_code ec;
    fs::remove(ht::sidecar_path(f.path), ec);
  }

  // now_ns: the host time (files settle first, see LivePairingOptions); nullopt at the end.
  void pair_and_tag(std::optional<std::int64_t> now_ns) {
    for (const ht::LiveChange& change : pairing->update(now_ns)) {
      File& f = files[change.file];
      if (!change.exposure) {
        untag(f);
        continue;
      }
      const Exposure& x = exposures[*change.exposure];
      if (!x.record.has_pose()) {
        untag(f);
        continue;
      }
      write_tags(f, x);
    }
    refresh_counts();
  }

  void refresh_counts() {
    const ht::LiveCounts lc = pairing->counts();
    std::uint64_t tagged = 0, no_pose = 0;
    for (std::size_t i = 0; i < files.size(); ++i) {
      tagged += files[i].tagged ? 1 : 0;
      const auto e = pairing->exposure_of_file(i);
      no_pose += e && !exposures[*e].record.has_pose() ? 1 : 0;
    }
    c_tagged.store(tagged, std::memory_order_relaxed);
    c_no_pose.store(no_pose, std::memory_order_relaxed);
    c_no_exposure.store(lc.files_without_exposure, std::memory_order_relaxed);
    c_no_file.store(lc.exposures_without_file, std::memory_order_relaxed);
  }

  void run() {
    // Below the event loop: a tag write competes with nothing that matters in flight.
    setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), 10);
    while (!stopping.load(std::memory_order_acquire)) {
      pollfd p{inotify_fd, POLLIN, 0};
      ::poll(&p, 1, kPollMs);
      const std::size_t files_before = files.size();
      read_events();
      const bool records = take_records();
      // Again when something came, or when a waiting file settles (not at every poll: an
      // update over a full window costs milliseconds).
      const std::int64_t now = hal::monotonic_ns();
      if (records || files.size() != files_before ||
          (pairing->waiting() > 0 && now >= pairing->next_settle_ns())) {
        pair_and_tag(now);
      }
    }
    // The drain: what is queued and written already, within the deadline.
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(deadline_s));
    read_events();
    take_records();
    if (std::chrono::steady_clock::now() < until) pair_and_tag(std::nullopt);
    write_report();
    alive.store(false, std::memory_order_release);
  }

  void write_report() {
    if (config.report.empty()) return;
    std::string text = "file,image,gps_week,time_s,status\n";
    char row[64];
    for (std::size_t i = 0; i < files.size(); ++i) {
      const File& f = files[i];
      const auto e = pairing->exposure_of_file(i);
      text += f.path.filename().string() + ",";
      if (e) {
        const core::EoRecord& r = exposures[*e].record;
        std::snprintf(row, sizeof row, "%u,%d,%.6f,", r.event_number,
                      core::to_week_time(r.t_mid).week, core::seconds_of_week(r.t_mid));
        text += row;
        text += f.tagged ? "tagged" : (r.has_pose() ? "error" : "no-pose");
      } else {
        text += ",,,";
        text += f.time_s ? "no-exposure" : "no-time-stamp";
      }
      text += "\n";
    }
    for (std::size_t i = 0; i < exposures.size(); ++i) {
      if (pairing->file_of_exposure(i)) continue;
      const core::EoRecord& r = exposures[i].record;
      std::snprintf(row, sizeof row, ",%u,%d,%.6f,no-file\n", r.event_number,
                    core::to_week_time(r.t_mid).week, core::seconds_of_week(r.t_mid));
      text += row;
    }
    try {
      host::project::write_file_atomically(config.report, text);
    } catch (const std::exception& e) {
      error(config.report + ": " + e.what());
    }
  }
};

ImageTagger::ImageTagger() : impl_(std::make_unique<Impl>()) {}

ImageTagger::~ImageTagger() {
  stop(0.0);
  if (impl_->inotify_fd >= 0) ::close(impl_->inotify_fd);
}

bool ImageTagger::start(const ImagesConfig& config, const ImageTaggerContext& context,
                        std::string& error) {
  Impl& s = *impl_;
  s.config = config;
  s.context = context;
  std::error_code ec;
  if (!fs::is_directory(config.directory, ec)) {
    error = "images.directory: " + config.directory + ": not a folder";
    return false;
  }
  try {
    if (!config.altitude_crs.empty() || !config.geoid_grid.empty()) {
      std::optional<fs::path> grid;
      if (!config.geoid_grid.empty()) grid = config.geoid_grid;
      s.altitude_crs.emplace(
          config.altitude_crs.empty() ? std::string("EPSG:4326") : config.altitude_crs, grid);
      if (!s.altitude_crs->is_geographic() || !s.altitude_crs->has_vertical_datum()) {
        error = "images.altitude_crs: " + s.altitude_crs->describe() +
                ": expected a geographic CRS with a vertical datum (EPSG:4326+5773) or a "
                "geoid_grid";
        return false;
      }
    }
  } catch (const std::exception& e) {
    error = std::string("images.altitude_crs: ") + e.what();
    return false;
  }
  s.tag_context.altitude_crs = s.altitude_crs ? &*s.altitude_crs : nullptr;
  s.tag_context.calibration = context.calibration;
  s.source.path = context.eo_log_path;
  s.source.kind = "eo-log";
  s.source.origin_lat_lon_deg = {context.origin_lat_deg, context.origin_lon_deg};
  core::LocalFrame frame;
  frame.configure(core::deg_to_rad(context.origin_lat_deg),
                  core::deg_to_rad(context.origin_lon_deg));
  s.R_G_L = frame.R_L_G().transpose();

  ht::LivePairingOptions po;
  po.pairing.mode = config.match == ImagesMatch::kSequence ? ht::PairingMode::sequence
                    : config.match == ImagesMatch::kTime   ? ht::PairingMode::time
                                                           : ht::PairingMode::automatic;
  po.pairing.tolerance_s = config.tolerance_s;
  po.window = config.window;
  po.settle_ns = context.settle_ns;
  s.pairing = std::make_unique<ht::LivePairing>(po);
  s.capacity = config.queue;
  s.ring = std::make_unique<core::EoRecord[]>(s.capacity);

  if (const std::size_t stale = ht::remove_stale_temporaries(config.directory); stale > 0) {
    std::fprintf(stderr, "georefd: images: %zu temporary file(s) of an interrupted run removed\n",
                 stale);
  }
  s.inotify_fd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (s.inotify_fd < 0) {
    error = std::string("images: inotify: ") + std::strerror(errno);
    return false;
  }
  std::string failure;
  if (!s.add_watch(config.directory, &failure)) {
    error = "images.directory: " + failure;
    return false;
  }
  if (config.recursive) {
    for (const auto& e : fs::recursive_directory_iterator(config.directory, ec)) {
      if (e.is_directory(ec) && !s.add_watch(e.path(), &failure)) {
        error = "images.directory: " + failure;
        return false;
      }
    }
  }
  s.alive.store(true, std::memory_order_release);
  // The thread blocks every signal (it inherits the mask it is created with): SIGTERM, SIGHUP
  // and SIGUSR1 are the event loop's, through its signalfd.
  sigset_t all, previous;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &previous);
  s.thread = std::thread([&s] { s.run(); });
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  return true;
}

void ImageTagger::offer(const core::EoRecord& record) {
  Impl& s = *impl_;
  if (s.capacity == 0) return;
  const std::size_t h = s.head.load(std::memory_order_relaxed);
  if (h - s.tail.load(std::memory_order_acquire) >= s.capacity) {
    s.c_queue_full.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  s.ring[h % s.capacity] = record;
  s.head.store(h + 1, std::memory_order_release);
}

void ImageTagger::stop(double deadline_s) {
  Impl& s = *impl_;
  if (!s.thread.joinable()) return;
  s.deadline_s = deadline_s;
  s.stopping.store(true, std::memory_order_release);
  s.thread.join();
}

bool ImageTagger::running() const {
  return impl_->alive.load(std::memory_order_acquire);
}

ImageTaggerCounts ImageTagger::counts() const {
  const Impl& s = *impl_;
  ImageTaggerCounts c;
  c.files = s.c_files.load(std::memory_order_relaxed);
  c.tagged = s.c_tagged.load(std::memory_order_relaxed);
  c.retagged = s.c_retagged.load(std::memory_order_relaxed);
  c.no_exposure = s.c_no_exposure.load(std::memory_order_relaxed);
  c.no_file = s.c_no_file.load(std::memory_order_relaxed);
  c.no_pose = s.c_no_pose.load(std::memory_order_relaxed);
  c.errors = s.c_errors.load(std::memory_order_relaxed);
  c.queue_full = s.c_queue_full.load(std::memory_order_relaxed);
  c.exposures = s.c_exposures.load(std::memory_order_relaxed);
  return c;
}

}  // namespace georef::firmware
