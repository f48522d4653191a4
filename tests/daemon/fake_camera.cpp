// georef-fake-camera: the hardware-in-the-loop twin of a camera for the daemon tests. It sits on
// the edge FIFO between georef-play and georefd like a camera wired to the trigger line: every
// edge line is forwarded unchanged, and at each camera pulse (rising edge on the camera line) a
// small JPEG appears in an image folder after a write delay, its EXIF time taken from the camera's
// own clock (CLOCK_REALTIME at the pulse plus an offset). Skipped frames and extra test shots
// make the folder disagree with the pulses as a real camera's does.
//
// Exit codes: 0 the trigger FIFO's writer closed and every file is written, 1 error (one line on
// stderr), CLI11's codes for bad usage.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

// Exiv2 0.27's handles are std::auto_ptr, deprecated in C++20 (still there in libstdc++).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#include <exiv2/exiv2.hpp>
#pragma GCC diagnostic pop

extern char** environ;

namespace {

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::int64_t kNsPerS = 1'000'000'000;
// The test shot after a pulse: this much later on the camera's clock and on the wall.
constexpr std::int64_t kExtraShotAfterNs = 400 * kNsPerMs;

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string errno_text(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

struct Options {
  std::string trigger_fifo;
  std::string forward_fifo;
  std::string image_dir;
  double clock_offset_s = 0.0;
  std::vector<int> skip_pulses;
  std::vector<int> extra_after_pulses;
  double write_delay_ms = 300.0;
  bool rename = false;
  int camera_line = 0;
  std::string log_path;
  int width_px = 64;  // --pixels: the frame's size (large ones for the benchmarks)
  int height_px = 48;
};

std::int64_t clock_ns(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

std::int64_t mono_now_ns() {
  return clock_ns(CLOCK_MONOTONIC);
}

// CLOCK_REALTIME - CLOCK_MONOTONIC: the realtime read between two monotonic reads, taken from the
// tightest of a few tries so that a preemption between the reads does not bias it.
std::int64_t realtime_minus_mono_ns() {
  std::int64_t best_span_ns = INT64_MAX;
  std::int64_t offset_ns = 0;
  for (int i = 0; i < 8; ++i) {
    const std::int64_t before_ns = mono_now_ns();
    const std::int64_t real_ns = clock_ns(CLOCK_REALTIME);
    const std::int64_t after_ns = mono_now_ns();
    if (after_ns - before_ns < best_span_ns) {
      best_span_ns = after_ns - before_ns;
      offset_ns = real_ns - (before_ns + (after_ns - before_ns) / 2);
    }
  }
  return offset_ns;
}

// --- The JPEG -----------------------------------------------------------------------------------

class TempDir {
 public:
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern =
        std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/georef-fake-camera.XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) throw Failure(errno_text("mkdtemp " + pattern));
    path_ = pattern;
  }
  ~TempDir() {
    for (const auto& f : files_) ::unlink(f.c_str());
    ::rmdir(path_.c_str());
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  // A path inside, removed with the folder.
  std::string file(const std::string& name) {
    files_.push_back(path_ + "/" + name);
    return files_.back();
  }

 private:
  std::string path_;
  std::vector<std::string> files_;
};

void write_whole_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw Failure(errno_text(path));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  if (std::fclose(f) != 0 || !ok) throw Failure(errno_text(path));
}

std::vector<std::uint8_t> read_whole_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw Failure(errno_text(path));
  std::vector<std::uint8_t> bytes;
  std::uint8_t buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + n);
  const bool ok = std::ferror(f) == 0;
  std::fclose(f);
  if (!ok) throw Failure(errno_text(path));
  return bytes;
}

// A binary PPM (P6) of a colour gradient: something a decoder shows as a picture. Frames larger
// than the default get noise on top (a xorshift), so that their JPEG is as large as a real
// camera's (a 20 MP frame about 10-15 MB) instead of a few kilobytes.
std::vector<std::uint8_t> gradient_ppm(int width, int height) {
  const bool noisy = width * height > 64 * 48;
  std::uint32_t state = 2463534242u;
  const auto noise = [&]() -> int {
    if (!noisy) return 0;
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    return static_cast<int>(state % 128) - 64;
  };
  const auto byte = [](int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); };
  const std::string header =
      "P6\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
  std::vector<std::uint8_t> ppm(header.begin(), header.end());
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      ppm.push_back(byte(255 * x / (width - 1) + noise()));
      ppm.push_back(byte(255 * y / (height - 1) + noise()));
      ppm.push_back(byte(128 + noise()));
    }
  }
  return ppm;
}

// Runs a program (searched in PATH) and waits for it; its output goes to ours.
void run_program(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    throw Failure(args[0] + ": " + std::strerror(rc) +
                  (rc == ENOENT ? " (Debian: apt-get install libjpeg-turbo-progs)" : ""));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw Failure(errno_text("waitpid " + args[0]));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Failure(args[0] + ": failed (status " + std::to_string(status) + ")");
}

// One small valid JPEG, made once by cjpeg (libjpeg-turbo) so that no JPEG encoder is linked.
std::vector<std::uint8_t> make_base_jpeg(int width_px, int height_px) {
  TempDir tmp;
  const std::string ppm_path = tmp.file("frame.ppm");
  const std::string jpeg_path = tmp.file("frame.jpg");
  write_whole_file(ppm_path, gradient_ppm(width_px, height_px));
  run_program({"cjpeg", "-quality", "90", "-outfile", jpeg_path, ppm_path});
  return read_whole_file(jpeg_path);
}

// Seconds since the epoch split into whole seconds and a fraction, both floored (also before
// 1970, which a large negative offset could reach).
struct SplitTime {
  std::int64_t s = 0;
  std::int64_t ns = 0;
};

SplitTime split_time(std::int64_t t_ns) {
  SplitTime t{t_ns / kNsPerS, t_ns % kNsPerS};
  if (t.ns < 0) {
    t.ns += kNsPerS;
    --t.s;
  }
  return t;
}

// "YYYY:MM:DD HH:MM:SS" and milliseconds of a camera time, as UTC (EXIF has no time zone; a
// camera's clock is whatever it was set to, here UTC plus the offset).
std::pair<std::string, std::string> exif_time(std::int64_t camera_time_ns) {
  const SplitTime t = split_time(camera_time_ns);
  const auto seconds = static_cast<time_t>(t.s);
  tm utc{};
  if (::gmtime_r(&seconds, &utc) == nullptr) throw Failure("camera time out of range");
  char date_time[32];
  std::strftime(date_time, sizeof date_time, "%Y:%m:%d %H:%M:%S", &utc);
  char milliseconds[8];
  std::snprintf(milliseconds, sizeof milliseconds, "%03d", static_cast<int>(t.ns / kNsPerMs));
  return {date_time, milliseconds};
}

// The base JPEG with the camera's EXIF tags, tagged in memory so that a file is written whole.
std::vector<std::uint8_t> tagged_jpeg(const std::vector<std::uint8_t>& base,
                                      std::int64_t camera_time_ns) {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  Exiv2::Image::AutoPtr image =
      Exiv2::ImageFactory::open(base.data(), static_cast<long>(base.size()));
#pragma GCC diagnostic pop
  if (image.get() == nullptr) throw Failure("exiv2: cannot open the base JPEG");
  image->readMetadata();
  const auto [date_time, milliseconds] = exif_time(camera_time_ns);
  Exiv2::ExifData& exif = image->exifData();
  exif["Exif.Image.Make"] = "georef";
  exif["Exif.Image.Model"] = "fake camera";
  exif["Exif.Photo.DateTimeOriginal"] = date_time;
  exif["Exif.Photo.SubSecTimeOriginal"] = milliseconds;
  image->writeMetadata();
  Exiv2::BasicIo& io = image->io();
  io.seek(0, Exiv2::BasicIo::beg);
  const Exiv2::DataBuf buf = io.read(static_cast<long>(io.size()));
  if (buf.pData_ == nullptr || buf.size_ <= 0) throw Failure("exiv2: empty tagged JPEG");
  return {buf.pData_, buf.pData_ + buf.size_};
}

// --- Edge lines ---------------------------------------------------------------------------------

struct EdgeLine {
  unsigned line = 0;
  bool rising = false;
  std::int64_t t_mono_ns = 0;
};

// Next space-separated token of `rest`; empty at the end.
std::string_view next_token(std::string_view& rest) {
  const std::size_t begin = std::min(rest.find_first_not_of(' '), rest.size());
  rest.remove_prefix(begin);
  const std::size_t end = std::min(rest.find(' '), rest.size());
  const std::string_view token = rest.substr(0, end);
  rest.remove_prefix(end);
  return token;
}

template <typename T>
bool parse_number(std::string_view text, T& out) {
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, out);
  return !text.empty() && ec == std::errc() && p == end;
}

// "edge <line> <rise|fall> <t_mono_ns>" as the player writes it and georefd reads it
// (firmware/src/edge_fifo.cpp); anything else is forwarded and otherwise ignored.
std::optional<EdgeLine> parse_edge_line(std::string_view text) {
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  EdgeLine e;
  if (next_token(text) != "edge") return std::nullopt;
  if (!parse_number(next_token(text), e.line)) return std::nullopt;
  const std::string_view edge = next_token(text);
  if (edge != "rise" && edge != "fall") return std::nullopt;
  e.rising = edge == "rise";
  if (!parse_number(next_token(text), e.t_mono_ns) || e.t_mono_ns < 0) return std::nullopt;
  if (!next_token(text).empty()) return std::nullopt;
  return e;
}

// --- The camera ---------------------------------------------------------------------------------

struct PendingFile {
  int pulse = 0;  // 0: an extra shot
  std::int64_t camera_time_ns = 0;
};

struct Counts {
  int pulses = 0;
  int files = 0;
  int skipped = 0;
  int extra = 0;
};

class Camera {
 public:
  explicit Camera(const Options& o)
      : o_(o),
        skip_(o.skip_pulses.begin(), o.skip_pulses.end()),
        extra_after_(o.extra_after_pulses.begin(), o.extra_after_pulses.end()),
        clock_offset_ns_(std::llround(o.clock_offset_s * 1e9)),
        write_delay_ns_(std::llround(o.write_delay_ms * 1e6)),
        realtime_minus_mono_ns_(realtime_minus_mono_ns()),
        base_jpeg_(make_base_jpeg(o.width_px, o.height_px)) {
    open_log();
  }
  ~Camera() {
    if (log_ != nullptr) std::fclose(log_);
  }
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  // A camera edge line read at `t_read_mono_ns`: queues its file (and the test shot after it).
  void on_edge(const EdgeLine& e, std::int64_t t_read_mono_ns) {
    if (e.line != static_cast<unsigned>(o_.camera_line) || !e.rising) return;
    const int pulse = ++counts_.pulses;
    const std::int64_t camera_time_ns = e.t_mono_ns + realtime_minus_mono_ns_ + clock_offset_ns_;
    const std::int64_t due_mono_ns = t_read_mono_ns + write_delay_ns_;
    if (skip_.count(pulse) != 0) {
      ++counts_.skipped;
    } else {
      queue_.emplace(due_mono_ns, PendingFile{pulse, camera_time_ns});
    }
    if (extra_after_.count(pulse) != 0) {
      queue_.emplace(due_mono_ns + kExtraShotAfterNs,
                     PendingFile{0, camera_time_ns + kExtraShotAfterNs});
    }
  }

  // Writes every queued file due by now.
  void write_due() {
    while (!queue_.empty() && queue_.begin()->first <= mono_now_ns()) {
      write_file(queue_.begin()->second);
      queue_.erase(queue_.begin());
    }
  }

  // Waits for and writes every queued file, each at its time (the trigger has ended, the camera
  // still finishes its writes).
  void write_all() {
    while (!queue_.empty()) {
      sleep_until(queue_.begin()->first);
      write_due();
    }
  }

  // Milliseconds until the next file is due, -1 if none (a poll() timeout).
  int ms_to_next_due() const {
    if (queue_.empty()) return -1;
    const std::int64_t wait_ns = std::max<std::int64_t>(0, queue_.begin()->first - mono_now_ns());
    return static_cast<int>(std::min<std::int64_t>((wait_ns + kNsPerMs - 1) / kNsPerMs, 60'000));
  }

  const Counts& counts() const { return counts_; }

 private:
  static void sleep_until(std::int64_t t_mono_ns) {
    const SplitTime t = split_time(t_mono_ns);
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(t.s);
    ts.tv_nsec = static_cast<long>(t.ns);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }

  void open_log() {
    if (o_.log_path.empty()) return;
    log_ = std::fopen(o_.log_path.c_str(), "w");
    if (log_ == nullptr) throw Failure(errno_text(o_.log_path));
    std::fputs("file,pulse,camera_time_s\n", log_);
    std::fflush(log_);
  }

  void log_file(const std::string& name, const PendingFile& f) {
    if (log_ == nullptr) return;
    const SplitTime t = split_time(f.camera_time_ns);
    const std::string pulse = f.pulse > 0 ? std::to_string(f.pulse) : "";
    std::fprintf(log_, "%s,%s,%" PRId64 ".%09" PRId64 "\n", name.c_str(), pulse.c_str(), t.s, t.ns);
    if (std::fflush(log_) != 0) throw Failure(errno_text(o_.log_path));
  }

  // The next name of the camera's counter, which counts files, not pulses.
  std::string next_name() {
    char name[32];
    std::snprintf(name, sizeof name, "IMG_%04d.JPG", counts_.files + 1);
    return name;
  }

  void write_file(const PendingFile& f) {
    const std::string name = next_name();
    const std::string path = o_.image_dir + "/" + name;
    const std::vector<std::uint8_t> jpeg = tagged_jpeg(base_jpeg_, f.camera_time_ns);
    if (o_.rename) {
      // As tethering tools do: the file appears whole, under its name, at the rename.
      const std::string tmp_path = o_.image_dir + "/." + name + ".tmp";
      write_new_file(tmp_path, jpeg);
      if (::rename(tmp_path.c_str(), path.c_str()) != 0) throw Failure(errno_text(path));
    } else {
      write_new_file(path, jpeg);
    }
    ++counts_.files;
    if (f.pulse == 0) ++counts_.extra;
    log_file(name, f);
  }

  // Open, one write, close: the file is complete when it is closed. A file already there is an
  // error (a folder left over from another run would make the test read the wrong images).
  static void write_new_file(const std::string& path, const std::vector<std::uint8_t>& bytes) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) throw Failure(errno_text(path));
    std::size_t written = 0;
    while (written < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const std::string error = errno_text(path);
        ::close(fd);
        throw Failure(error);
      }
      written += static_cast<std::size_t>(n);
    }
    if (::close(fd) != 0) throw Failure(errno_text(path));
  }

  const Options& o_;
  std::set<int> skip_;
  std::set<int> extra_after_;
  std::int64_t clock_offset_ns_;
  std::int64_t write_delay_ns_;
  std::int64_t realtime_minus_mono_ns_;
  std::vector<std::uint8_t> base_jpeg_;
  // Due CLOCK_MONOTONIC -> file; equal times keep their order (the pulse's file before its shot).
  std::multimap<std::int64_t, PendingFile> queue_;
  std::FILE* log_ = nullptr;
  Counts counts_;
};

// --- The FIFOs ----------------------------------------------------------------------------------

int open_blocking(const std::string& path, int flags) {
  int fd = -1;
  do {
    fd = ::open(path.c_str(), flags | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) throw Failure(errno_text(path));
  return fd;
}

// One write per line, as the player writes them (a line is far below PIPE_BUF, so atomic).
void forward_line(int fd, const std::string& path, std::string_view line) {
  for (;;) {
    const ssize_t n = ::write(fd, line.data(), line.size());
    if (n == static_cast<ssize_t>(line.size())) return;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EPIPE) throw Failure(path + ": the reader (georefd) is gone");
    if (n < 0) throw Failure(errno_text(path));
    line.remove_prefix(static_cast<std::size_t>(n));  // partial: write the rest
  }
}

int run(const Options& o) {
  struct stat st {};
  if (::stat(o.image_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw Failure(o.image_dir + ": not a directory");
  Camera camera(o);

  // Blocking opens: the trigger waits for the player, the forward FIFO for the daemon.
  int in_fd = open_blocking(o.trigger_fifo, O_RDONLY);
  const int out_fd = open_blocking(o.forward_fifo, O_WRONLY);

  std::string pending;  // a line not yet ended
  std::uint64_t lines_read = 0;
  char buf[4096];
  for (;;) {
    camera.write_due();
    pollfd p{in_fd, POLLIN, 0};
    const int rc = ::poll(&p, 1, camera.ms_to_next_due());
    if (rc < 0 && errno != EINTR) throw Failure(errno_text("poll " + o.trigger_fifo));
    if (rc <= 0) continue;
    const ssize_t n = ::read(in_fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      throw Failure(errno_text(o.trigger_fifo));
    }
    const std::int64_t t_read_mono_ns = mono_now_ns();
    if (n == 0) {
      if (lines_read > 0) break;
      // A writer that left without a line (a probe): wait for the real one instead of spinning
      // on the hang-up. Nothing is queued yet.
      ::close(in_fd);
      in_fd = open_blocking(o.trigger_fifo, O_RDONLY);
      continue;
    }
    pending.append(buf, static_cast<std::size_t>(n));
    std::size_t begin = 0;
    for (std::size_t end; (end = pending.find('\n', begin)) != std::string::npos; begin = end + 1) {
      const std::string_view line(pending.data() + begin, end + 1 - begin);
      forward_line(out_fd, o.forward_fifo, line);
      ++lines_read;
      if (const auto e = parse_edge_line(line.substr(0, line.size() - 1)))
        camera.on_edge(*e, t_read_mono_ns);
    }
    pending.erase(0, begin);
  }
  ::close(in_fd);
  if (!pending.empty()) forward_line(out_fd, o.forward_fifo, pending);  // unended: as it came
  camera.write_all();
  ::close(out_fd);

  const Counts& c = camera.counts();
  std::fprintf(stderr, "georef-fake-camera: %d pulses, %d files written, %d skipped, %d extra\n",
               c.pulses, c.files, c.skipped, c.extra);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "georef-fake-camera: a camera on the trigger line for the daemon tests. Reads edge lines "
      "'edge <line> <rise|fall> <t_mono_ns>' from --trigger, forwards each unchanged to "
      "--forward, and at each rising edge of the camera line writes IMG_NNNN.JPG into --dir "
      "after --write-delay-ms, its EXIF DateTimeOriginal/SubSecTimeOriginal the camera's clock "
      "(CLOCK_REALTIME at the edge + --clock-offset-s, as UTC). Ends when the trigger's writer "
      "closes.",
      "georef-fake-camera"};
  app.add_option("--trigger", o.trigger_fifo, "FIFO of the player's edge lines (read)")->required();
  app.add_option("--forward", o.forward_fifo, "FIFO the daemon reads the edges from (written)")
      ->required();
  app.add_option("--dir", o.image_dir, "image folder the files appear in")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--clock-offset-s", o.clock_offset_s,
                 "camera clock = CLOCK_REALTIME at the edge + this (may be hours)")
      ->capture_default_str();
  app.add_option("--skip", o.skip_pulses, "pulse numbers (1-based) that get no file")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--extra-after", o.extra_after_pulses,
                 "pulse numbers after which one more file (a test shot) follows 0.4 s later")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--write-delay-ms", o.write_delay_ms,
                 "wall time from reading the pulse to the file appearing")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--rename", o.rename,
               "write a hidden .NAME.tmp then rename() it into place (default: write in place)");
  app.add_option("--line", o.camera_line, "the camera's line number")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--log", o.log_path, "CSV of the files written: file,pulse,camera_time_s");
  std::string pixels = "64x48";
  app.add_option("--pixels", pixels,
                 "WxH of the frame; above 64x48 with noise, for camera-sized files (6000x4000)")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (std::sscanf(pixels.c_str(), "%dx%d", &o.width_px, &o.height_px) != 2 || o.width_px < 2 ||
      o.height_px < 2 || o.width_px > 20000 || o.height_px > 20000) {
    std::fprintf(stderr, "georef-fake-camera: --pixels: '%s', expected WxH (2..20000 each)\n",
                 pixels.c_str());
    return 2;
  }

  ::signal(SIGPIPE, SIG_IGN);  // a gone daemon is an EPIPE from write(), reported
  Exiv2::LogMsg::setLevel(Exiv2::LogMsg::error);

  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "georef-fake-camera: %s\n", e.what());
    return 1;
  }
}
