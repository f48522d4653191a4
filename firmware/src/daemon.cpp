#include "georef/firmware/daemon.hpp"

#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <systemd/sd-daemon.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "arrival_envelope.hpp"
#include "georef/core/decode/stream_counters.hpp"
#include "georef/core/units.hpp"
#include "georef/firmware/edge_fifo.hpp"
#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/eo_jsonl.hpp"
#include "georef/firmware/eo_log.hpp"
#include "georef/firmware/image_tagger.hpp"
#include "georef/firmware/live_feed.hpp"
#include "georef/firmware/pipeline.hpp"
#include "georef/firmware/recording_writer.hpp"
#include "georef/hal/clock.hpp"
#include "georef/hal/fd_stream.hpp"
#include "georef/hal/gpio_edge.hpp"
#include "georef/hal/pps.hpp"
#include "georef/hal/serial_stream.hpp"
#include "georef/hal/tcp_stream.hpp"
#include "georef/hal/udp_stream.hpp"

// Set by a build that counts heap allocations (georefd-alloc-count links such a counter): the
// status line then reports the event loop thread's allocations since start-up, which must stay
// 0 (the image tagger's thread allocates; it is off the real-time path).
extern "C" std::size_t georef_allocation_count() __attribute__((weak));

namespace georef::firmware {
namespace {

constexpr std::uint16_t kCameraLine = 0;  // the recording's line ids (what replay expects)
constexpr std::uint16_t kPpsLine = 1;
constexpr std::uint16_t kNoteStart = 1;
constexpr std::uint16_t kNoteStop = 2;
constexpr std::int64_t kKernelPpsServiceNs = 100'000'000;  // /dev/ppsN keeps the newest pulse only

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
// User and system CPU since process start (the kernel's share: reads, polls, wake-ups).
void cpu_split(double& user_s, double& system_s) {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  user_s = static_cast<double>(u.ru_utime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec);
  system_s =
      static_cast<double>(u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_stime.tv_usec);
}

// Latency from the read of the bytes that completed a bracket to the EO record's write, in
// 1 us buckets up to 20 ms (beyond: the last bucket). Fixed memory.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBuckets = 20'000;
  void add(std::int64_t ns) {
    const std::int64_t us = std::max<std::int64_t>(0, ns / 1000);
    ++counts_[std::min<std::size_t>(static_cast<std::size_t>(us), kBuckets - 1)];
    ++total_;
  }
  /// The q-quantile in microseconds (upper edge of its bucket); -1 when empty.
  [[nodiscard]] double quantile_us(double q) const {
    if (total_ == 0) return -1.0;
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(total_ - 1)) + 1;
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += counts_[i];
      if (seen >= target) return static_cast<double>(i + 1);
    }
    return static_cast<double>(kBuckets);
  }
  [[nodiscard]] std::uint64_t total() const { return total_; }

 private:
  std::uint32_t counts_[kBuckets] = {};
  std::uint64_t total_ = 0;
};

}  // namespace

struct Daemon::State final : core::EoSink {
  DaemonConfig config;
  DaemonOptions options;

  Pipeline pipeline;
  EoLog eo_log;
  LiveFeed feed;
  // [images]: the tagger's thread (image_tagger.hpp); the loop hands it each record.
  ImageTagger tagger;
  bool tagging = false;
  ImageTaggerCounts fed_image_counts;  // what the feed last said about the images
  std::int64_t next_image_feed_ns = 0;
  rec::RecordingWriter recorder;
  std::string recording_path;
  bool recording = false;

  std::unique_ptr<hal::ByteStream> receiver;
  hal::DeviceStream* receiver_device = nullptr;  // the same object (for can_reopen); serial, fd
  hal::TcpStream* tcp_receiver = nullptr;        // the same object, kind = "tcp" (its counters)
  hal::UdpStream* udp_receiver = nullptr;        // the same object, kind = "udp"
  hal::GpioEdgeSource camera_gpio;
  hal::GpioPpsSource pps_gpio;
  hal::KernelPpsSource pps_kernel;
  // Edge FIFOs: one per distinct path; each serves the camera and/or PPS line numbers.
  struct FifoInput {
    EdgeFifo fifo;
    std::string path;
    bool camera = false;
    bool pps = false;
    [[nodiscard]] bool pps_only() const { return pps && !camera; }
  };
  FifoInput fifos[2];
  std::size_t fifo_count = 0;
  std::uint64_t camera_sequence = 0;
  std::uint64_t pps_sequence = 0;
  std::uint64_t fifo_other_lines = 0;

  // Batched serial reads ([receiver] read_batch_ms; docs/georefd.md "Batched serial reads").
  // Prompt mode: the port is in the poll set and read at every wake-up, as long as a camera edge
  // waits for its bracketing navigation (or a drain stopped at its bound). Batch mode otherwise:
  // the port is left out of the poll set and drained when `next_drain_ns` comes, or at once when
  // a camera edge arrives.
  struct SerialMode {
    std::int64_t batch_ns = 0;         // 0: always prompt
    std::int64_t next_drain_ns = 0;    // batch mode: the next drain (one batch after the last read)
    bool backlog = false;              // the last pass stopped at its bound with more to read
    bool prompt = true;                // the mode of the current loop turn
    std::uint64_t batch_drains = 0;    // drains by the batch timer
    std::uint64_t edge_drains = 0;     // drains at a camera edge that came in batch mode
    std::uint64_t early_drains = 0;    // drains at a wake-up for something else, late in a batch
    std::uint64_t prompt_windows = 0;  // switches from batch to prompt mode
    // Quiet prompt windows: while the oldest waiting exposure's bracketing solution cannot have
    // been sent yet (mid-exposure + the lower envelope of the delivery delay - kQuietMarginNs),
    // the port stays out of the poll set even in prompt mode: no wake-up per message for
    // solutions that cannot complete the bracket.
    ArrivalEnvelope envelope;
    std::int64_t newest_recorded_gps_ns = INT64_MIN;  // the newest solution fed to the envelope
    std::uint64_t quiet_waits = 0;                    // loop turns that kept the port out
    std::uint64_t line_buffer_refills = 0;            // full buffer, then nothing: read on promptly
  } batching;
  // The margin of the quiet window: the envelope's drift over its span (2 ms at 500 ppm) plus
  // 1 ms for a solution sent sooner than any of the last 4 s.
  static constexpr std::int64_t kQuietMarginNs = 3'000'000;
  // What one read of a tty returns at most: n_tty's 4 KiB line buffer keeps a byte free. A read
  // this long may have left more behind (a pipe's reads return up to the 4 KiB asked for).
  static constexpr std::size_t kLineBufferBytes = 4095;
  // Since when events have been waiting (0: none): the timer's ticks only need a wake-up of their
  // own once one could be forced (max_wait after its mid-exposure; see run()).
  std::int64_t pending_since_ns = 0;

  int signal_fd = -1;
  bool stop = false;
  bool input_ended = false;

  // The timer grid (see the header): ticks at t0 + k * period.
  bool timer_started = false;
  std::int64_t next_tick_ns = 0;

  std::int64_t start_mono_ns = 0;
  double start_cpu_s = 0.0;
  std::int64_t next_status_ns = 0;
  std::int64_t next_kernel_pps_ns = 0;
  std::uint64_t watchdog_period_ns = 0;
  std::int64_t next_watchdog_ns = 0;
  std::size_t allocations_at_ready = 0;

  // The sink's state.
  char line[4096] = {};
  std::uint64_t eo_records = 0;
  std::uint64_t eo_no_pose = 0;
  std::uint64_t eo_flagged = 0;
  bool in_bytes = false;
  std::int64_t bytes_read_ns = 0;
  LatencyHistogram latency;
  std::uint64_t status_requests = 0;
  std::uint64_t log_reopens = 0;

  void on_eo(const core::EoRecord& record) override {
    ++eo_records;
    eo_no_pose += record.has_pose() ? 0 : 1;
    eo_flagged += record.flags != 0 ? 1 : 0;
    const std::size_t n = config.eo_format == EoFormat::kCsv
                              ? format_eo_csv_row(record, line, sizeof line)
                              : format_eo_json_line(record, line, sizeof line);
    if (n == 0) return;  // cannot happen with 4 KiB (see the formatters); never a partial line
    eo_log.write_line(line, n);
    feed.send_line(line, n);
    if (in_bytes) latency.add(hal::monotonic_ns() - bytes_read_ns);
    if (tagging) tagger.offer(record);
  }

  // The images' counts, formatted for the status line or the feed.
  [[nodiscard]] static bool same_counts(const ImageTaggerCounts& a, const ImageTaggerCounts& b) {
    return a.files == b.files && a.tagged == b.tagged && a.retagged == b.retagged &&
           a.no_exposure == b.no_exposure && a.no_file == b.no_file && a.no_pose == b.no_pose &&
           a.errors == b.errors && a.queue_full == b.queue_full;
  }
  static int format_image_counts(const ImageTaggerCounts& c, char* out, std::size_t capacity) {
    return std::snprintf(
        out, capacity,
        "images %" PRIu64 " files, %" PRIu64 " tagged, %" PRIu64 " re-tagged, %" PRIu64
        " without exposure, %" PRIu64 " exposures without file, %" PRIu64 " without pose, %" PRIu64
        " tag errors, %" PRIu64 " tag queue full",
        c.files, c.tagged, c.retagged, c.no_exposure, c.no_file, c.no_pose, c.errors, c.queue_full);
  }

  // The feed's line about the images when their counts changed, at most once a second: a
  // comment line in CSV ("# images ..."), an object of its own in JSON lines.
  void feed_image_counts(std::int64_t now) {
    if (!tagging || now < next_image_feed_ns) return;
    const ImageTaggerCounts c = tagger.counts();
    if (same_counts(c, fed_image_counts)) return;
    fed_image_counts = c;
    next_image_feed_ns = now + 1'000'000'000;
    char text[512];
    int n = 0;
    if (config.eo_format == EoFormat::kCsv) {
      n = std::snprintf(text, sizeof text, "# ");
      n += format_image_counts(c, text + n, sizeof text - static_cast<std::size_t>(n));
    } else {
      n = std::snprintf(text, sizeof text,
                        "{\"images\":{\"files\":%" PRIu64 ",\"tagged\":%" PRIu64
                        ",\"retagged\":%" PRIu64 ",\"without_exposure\":%" PRIu64
                        ",\"exposures_without_file\":%" PRIu64 ",\"without_pose\":%" PRIu64
                        ",\"errors\":%" PRIu64 ",\"queue_full\":%" PRIu64 "}}",
                        c.files, c.tagged, c.retagged, c.no_exposure, c.no_file, c.no_pose,
                        c.errors, c.queue_full);
    }
    if (n > 0 && static_cast<std::size_t>(n) < sizeof text) {
      feed.send_line(text, static_cast<std::size_t>(n));
    }
  }

  // --- the timer grid and the recording --------------------------------------------------------

  void advance_timer(std::int64_t t_ns) {
    if (!timer_started) {
      timer_started = true;
      next_tick_ns = t_ns;
    }
    while (next_tick_ns <= t_ns) {
      pipeline.on_timer(next_tick_ns);
      next_tick_ns += config.timer_period_ns;
    }
  }

  void record_edge(std::uint16_t line_id, rec::EdgeSource source, bool rising,
                   std::uint64_t sequence, std::int64_t t_edge_ns, std::int64_t t_source_ns,
                   std::int64_t t_read_ns, std::uint8_t flags, std::uint32_t uncertainty_ns) {
    advance_timer(t_read_ns);
    if (recording) {
      rec::EdgeRecord e;
      e.line = line_id;
      e.edge = rising ? rec::EdgeKind::kRising : rec::EdgeKind::kFalling;
      e.source = source;
      e.flags = flags;
      e.sequence = sequence;
      e.t_kernel_ns = t_edge_ns;
      e.t_source_ns = t_source_ns;
      e.t_read_ns = t_read_ns;
      e.uncertainty_ns = uncertainty_ns;
      recorder.append_edge(e);
    }
  }

  void on_camera(bool rising, std::uint64_t sequence, std::int64_t t_edge_ns,
                 std::int64_t t_read_ns, std::uint8_t flags) {
    record_edge(kCameraLine, rec::EdgeSource::kGpio, rising, sequence, t_edge_ns, t_edge_ns,
                t_read_ns, flags, 0);
    pipeline.on_camera_edge(t_edge_ns);
  }

  void on_pps(const hal::PpsPulse& p, rec::EdgeSource source) {
    record_edge(kPpsLine, source, true, p.sequence, p.t_mono_ns, p.t_source_ns, p.t_read_ns,
                p.flags,
                static_cast<std::uint32_t>(std::min<std::int64_t>(p.uncertainty_ns, 0xFFFFFFFF)));
    pipeline.on_pps_edge(p.t_mono_ns);
  }

  // --- inputs ------------------------------------------------------------------------------------

  /// Reads the port until it has nothing more (a short read), at most 16 buffers per pass so
  /// that a flooding port cannot starve the edges (then `batching.backlog`: the next turn reads
  /// on).
  void service_receiver() {
    if (!receiver) return;
    batching.backlog = false;
    batching.next_drain_ns = read_pass() + batching.batch_ns;
    // A prompt read of a new solution: its delivery delay goes into the envelope.
    core::GpsTime t_gps;
    std::int64_t read_ns = 0;
    if (batching.prompt && pipeline.newest_nav_time(&t_gps, &read_ns) &&
        t_gps.ns != batching.newest_recorded_gps_ns) {
      batching.newest_recorded_gps_ns = t_gps.ns;
      batching.envelope.add(read_ns, read_ns - t_gps.ns);
    }
  }

  /// Host time before which the oldest waiting event's bracketing solution cannot be read (see
  /// SerialMode), or INT64_MIN when there is nothing to wait for or no envelope yet.
  [[nodiscard]] std::int64_t quiet_until(std::int64_t now) const {
    if (batching.batch_ns == 0 || batching.backlog || pipeline.georeferencer().pending() == 0) {
      return INT64_MIN;
    }
    std::int64_t offset = 0;
    if (!batching.envelope.min_offset(now, &offset)) return INT64_MIN;
    return pipeline.georeferencer().oldest_pending_mid().ns + offset - kQuietMarginNs;
  }

  // One pass of service_receiver(); returns the time of its last read.
  std::int64_t read_pass() {
    std::uint8_t buf[4096];
    std::int64_t last_read_ns = 0;
    for (int i = 0; i < 16; ++i) {
      const hal::ReadResult r = receiver->read(buf, sizeof buf);
      last_read_ns = r.t_mono_ns;
      if (r.status == hal::ReadStatus::kData) {
        advance_timer(r.t_mono_ns);
        if (recording) recorder.append_bytes(0, r.t_mono_ns, buf, r.bytes);
        in_bytes = true;
        bytes_read_ns = r.t_mono_ns;
        pipeline.on_bytes(r.t_mono_ns, buf, r.bytes);
        in_bytes = false;
        // Shorter than what a tty's line buffer can hold: drained (poll or the batch says when).
        if (r.bytes < kLineBufferBytes) return last_read_ns;
        continue;
      }
      if (r.status == hal::ReadStatus::kEnd ||
          (r.status == hal::ReadStatus::kDown && receiver_device != nullptr &&
           !receiver_device->can_reopen())) {  // network streams always reconnect
        input_ended = true;
      }
      // Nothing after a full line buffer: what came beyond it waits in the port's buffers until
      // a kernel worker moves it on, after this read. Read on promptly (backlog) until a short
      // read, or a batch of more than 4 KiB would be drained 4 KiB at a time and the port fall
      // behind (docs/georefd.md, "More than 4 KiB in a batch").
      if (r.status == hal::ReadStatus::kWouldBlock && i > 0) {
        batching.backlog = true;
        ++batching.line_buffer_refills;
      }
      return last_read_ns;
    }
    batching.backlog = true;  // 16 full buffers: there is probably more
    return last_read_ns;
  }

  /// A batch-mode drain: first the PPS edges that waited for it (see run()), then the port; an
  /// edge goes in ahead of the bytes of its batch, as a camera edge does at its drain. (A kernel
  /// PPS device is fetched at every loop turn anyway, a drain's included.)
  void drain() {
    if (config.pps.kind == EdgeInputKind::kGpio) service_pps_gpio();
    for (std::size_t i = 0; i < fifo_count; ++i) {
      if (fifos[i].pps_only()) service_fifo(fifos[i]);
    }
    service_receiver();
  }

  /// Whether this loop turn reads the port promptly (see SerialMode).
  [[nodiscard]] bool serial_prompt() const {
    return batching.batch_ns == 0 || batching.backlog || pipeline.georeferencer().pending() > 0;
  }

  void service_camera_gpio() {
    if (camera_gpio.service() < 0) return;
    hal::EdgeEvent e;
    while (camera_gpio.pop(e)) {
      on_camera(e.edge == hal::Edge::kRising, e.sequence, e.t_kernel_ns, e.t_read_ns, e.flags);
    }
  }

  void service_pps_gpio() {
    if (pps_gpio.service() < 0) return;
    hal::PpsPulse p;
    while (pps_gpio.pop(p)) on_pps(p, rec::EdgeSource::kPpsGpio);
  }

  void service_pps_kernel() {
    pps_kernel.service();
    hal::PpsPulse p;
    while (pps_kernel.pop(p)) on_pps(p, rec::EdgeSource::kPpsKernel);
  }

  void service_fifo(FifoInput& in) {
    in.fifo.service([&](const FifoEdge& e) {
      if (in.camera && e.line == config.camera.fifo_line) {
        on_camera(e.rising, ++camera_sequence, e.t_mono_ns, e.t_read_ns, 0);
      } else if (in.pps && e.line == config.pps.fifo_line && e.rising) {
        hal::PpsPulse p;
        p.t_mono_ns = e.t_mono_ns;
        p.t_source_ns = e.t_mono_ns;
        p.t_read_ns = e.t_read_ns;
        p.sequence = ++pps_sequence;
        on_pps(p, rec::EdgeSource::kPpsGpio);
      } else {
        ++fifo_other_lines;
      }
    });
  }

  void handle_signals() {
    signalfd_siginfo info{};
    while (::read(signal_fd, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      switch (info.ssi_signo) {
        case SIGTERM:
        case SIGINT:
          stop = true;
          break;
        case SIGHUP: {
          std::string error;
          ++log_reopens;
          if (!eo_log.reopen(error)) std::fprintf(stderr, "georefd: %s\n", error.c_str());
          break;
        }
        case SIGUSR1:
          ++status_requests;
          print_status();
          break;
        default:
          break;
      }
    }
  }

  void print_status() const {
    char text[2048];
    const std::size_t n = status(text, sizeof text);
    text[n] = '\0';
    std::fprintf(stderr, "georefd: %s\n", text);
  }

  std::size_t status(char* out, std::size_t capacity) const {
    if (capacity == 0) return 0;
    const PipelineCounters& pc = pipeline.counters();
    const core::Georeferencer& g = pipeline.georeferencer();
    const core::ClockMapping clock = g.clock().map(hal::monotonic_ns());
    // The counters of the decoder(s) that carry the navigation (the locked protocol), not of the
    // decoder with most frames: on a u-blox port the NMEA decoder's rejects are UBX bytes.
    const core::decode::StreamCounters sc =
        core::decode::stream_counters(pipeline.decoders().decoders());
    char protocols[64];
    core::decode::format_protocols(sc, protocols, sizeof protocols);
    const double up_s = 1e-9 * static_cast<double>(hal::monotonic_ns() - start_mono_ns);
    const double cpu_s = cpu_seconds() - start_cpu_s;
    double user_s = 0.0, system_s = 0.0;
    cpu_split(user_s, system_s);
    const hal::StreamState port = receiver ? receiver->state() : hal::StreamState::kClosed;
    const char* port_state = port == hal::StreamState::kOpen    ? "open"
                             : port == hal::StreamState::kDown  ? "down"
                             : port == hal::StreamState::kEnded ? "ended"
                                                                : "closed";
    const rec::WriterCounters* rc = recording ? &recorder.counters() : nullptr;
    long long allocations = -1;
    if (georef_allocation_count != nullptr) {
      allocations = static_cast<long long>(georef_allocation_count() - allocations_at_ready);
    }
    const int n = std::snprintf(
        out, capacity,
        "up %.1f s; port %s, %" PRIu64 " bytes, %s %s, %" PRIu64 " frames, %" PRIu64
        " checksum failures, %" PRIu64 " bytes skipped, %" PRIu64 " reopens; nav %s, %" PRIu64
        " samples (%" PRIu64 " rejected, %" PRIu64 " implausible, %" PRIu64
        " off the time line, %" PRIu64 " time jumps back, %" PRIu64 " forward); clock %s (%" PRIu64
        " PPS, %" PRIu64 " unpaired); events %" PRIu64 " (camera edges %" PRIu64 ", marks %" PRIu64
        "); EO %" PRIu64 " (%" PRIu64 " no pose, %" PRIu64 " flagged); drops: queue %" PRIu64
        ", eo-log %" PRIu64 ", recorder %" PRIu64 ", feed %" PRIu64
        "; recorder %s%s; cpu %.3f s "
        "(%.4f %% of a core; process user %.3f s, system %.3f s); latency p50 %.0f us p99 %.0f us "
        "(%" PRIu64
        "); feed clients %zu; "
        "allocations since start-up %lld; serial: %" PRIu64 " reads (%" PRIu64
        " empty), batch %.0f ms, %" PRIu64 " timed drains, %" PRIu64 " early drains, %" PRIu64
        " edge drains, %" PRIu64 " prompt windows, %" PRIu64 " quiet waits, %" PRIu64
        " line-buffer refills",
        up_s, port_state, pc.bytes, sc.protocol_count > 1 ? "protocols" : "protocol", protocols,
        sc.frames, sc.checksum_failures, sc.bytes_skipped,
        receiver ? receiver->counters().reopens : 0, core::to_string(pc.last_nav_status),
        pc.nav_samples, pc.nav_rejected, pc.nav_implausible, pc.nav_records_off_time_line,
        pc.receiver_time_jumps_back, pc.receiver_time_jumps_forward, core::to_string(clock.status),
        pc.pps_edges, pc.pps_unpaired, g.counters().events, pc.camera_edges, pc.marks, eo_records,
        eo_no_pose, eo_flagged, g.counters().queue_overflows, eo_log.counters().write_errors,
        rc ? rc->records_dropped : 0, feed.counters().dropped_slow, recording ? "on" : "off",
        rc && rc->disk_full ? " (DISK FULL)" : "", cpu_s, up_s > 0 ? 100.0 * cpu_s / up_s : 0.0,
        user_s, system_s, latency.quantile_us(0.5), latency.quantile_us(0.99), latency.total(),
        feed.clients(), allocations, receiver ? receiver->counters().reads : 0,
        receiver ? receiver->counters().empty_reads : 0,
        1e-6 * static_cast<double>(batching.batch_ns), batching.batch_drains, batching.early_drains,
        batching.edge_drains, batching.prompt_windows, batching.quiet_waits,
        batching.line_buffer_refills);
    if (n < 0) return 0;
    std::size_t length = std::min(static_cast<std::size_t>(n), capacity - 1);
    length = append_network_counts(out, length, capacity);
    if (tagging && length + 3 < capacity) {
      out[length++] = ';';
      out[length++] = ' ';
      const int m = format_image_counts(tagger.counts(), out + length, capacity - length);
      if (m > 0) length = std::min(length + static_cast<std::size_t>(m), capacity - 1);
    }
    return length;
  }

  // The network port's own counters after the status line's: "; tcp: ..." or "; udp: ...".
  std::size_t append_network_counts(char* out, std::size_t length, std::size_t capacity) const {
    int m = 0;
    if (tcp_receiver != nullptr) {
      const hal::TcpCounters& t = tcp_receiver->tcp_counters();
      m = std::snprintf(
          out + length, capacity - length,
          "; tcp: %s, %" PRIu64 " connects (%" PRIu64 " reconnects), %" PRIu64
          " connect failures (%" PRIu64 " timed out), %" PRIu64 " drops (%" PRIu64 " silent)",
          tcp_receiver->connected() ? "connected" : "not connected", t.connects, t.reconnects,
          t.connect_failures, t.connect_timeouts, t.drops, t.silence_drops);
    } else if (udp_receiver != nullptr) {
      const hal::UdpCounters& u = udp_receiver->udp_counters();
      m = std::snprintf(out + length, capacity - length,
                        "; udp: %" PRIu64 " datagrams, %" PRIu64
                        " dropped by the kernel (gaps), receive buffer %d bytes",
                        u.datagrams, u.kernel_drops, udp_receiver->receive_buffer_bytes());
    }
    if (m > 0) length = std::min(length + static_cast<std::size_t>(m), capacity - 1);
    return length;
  }

  // --- start-up ----------------------------------------------------------------------------------

  bool open_receiver(std::string& error) {
    if (config.port_kind == PortKind::kTcp) {
      hal::TcpOptions o;
      o.silence_timeout_ns = config.silence_timeout_ns;
      auto tcp = std::make_unique<hal::TcpStream>(o);
      if (!tcp->open(config.port_path)) {
        // A receiver that is not up yet (powered on with the aircraft) is connected to later.
        std::fprintf(stderr, "georefd: %s (retrying)\n", tcp->last_error().c_str());
      }
      tcp_receiver = tcp.get();
      receiver = std::move(tcp);
    } else if (config.port_kind == PortKind::kUdp) {
      hal::UdpOptions o;
      o.receive_buffer_bytes = config.udp_receive_buffer_bytes;
      auto udp = std::make_unique<hal::UdpStream>(o);
      if (!udp->open(config.port_path)) {
        // An address not configured yet (the interface comes up late) is bound later.
        std::fprintf(stderr, "georefd: %s (retrying)\n", udp->last_error().c_str());
      }
      udp_receiver = udp.get();
      receiver = std::move(udp);
    } else if (config.port_kind == PortKind::kSerial) {
      hal::SerialOptions o;
      o.settings = config.serial;
      auto serial = std::make_unique<hal::SerialStream>(o);
      if (!serial->open(config.port_path)) {
        // A port that is missing now may come (USB adapter plugged in late): keep retrying.
        std::fprintf(stderr, "georefd: %s: %s (retrying)\n", config.port_path.c_str(),
                     serial->last_error().c_str());
      }
      receiver_device = serial.get();
      receiver = std::move(serial);
    } else {
      hal::FdOptions o;
      o.baud = config.serial.baud;
      auto fd = std::make_unique<hal::FdStream>(o);
      if (!fd->open_path(config.port_path)) {
        std::fprintf(stderr, "georefd: %s: %s (retrying)\n", config.port_path.c_str(),
                     fd->last_error().c_str());
      }
      receiver_device = fd.get();
      receiver = std::move(fd);
    }
    (void)error;
    return true;
  }

  bool open_edges(std::string& error) {
    if (config.camera.kind == EdgeInputKind::kGpio && !camera_gpio.open(config.camera.gpio)) {
      error = "camera GPIO: " + camera_gpio.last_error();
      return false;
    }
    if (config.pps.kind == EdgeInputKind::kGpio && !pps_gpio.open(config.pps.gpio)) {
      error = "PPS GPIO: " + pps_gpio.last_error();
      return false;
    }
    if (config.pps.kind == EdgeInputKind::kKernelPps && !pps_kernel.open(config.pps.device)) {
      error = "PPS: " + pps_kernel.last_error();
      return false;
    }
    auto add_fifo = [&](const std::string& path, bool camera) {
      for (std::size_t i = 0; i < fifo_count; ++i) {
        if (fifos[i].path == path) {
          (camera ? fifos[i].camera : fifos[i].pps) = true;
          return true;
        }
      }
      FifoInput& in = fifos[fifo_count++];
      in.path = path;
      (camera ? in.camera : in.pps) = true;
      // The daemon owns its input: a missing FIFO is created (private to the daemon's user and
      // group); one that cannot be opened now is retried like a lost device.
      struct stat st {};
      if (::stat(path.c_str(), &st) != 0 && ::mkfifo(path.c_str(), 0660) != 0) {
        error = path + ": cannot create the edge FIFO: " + std::strerror(errno);
        return false;
      }
      if (!in.fifo.open(path)) {
        std::fprintf(stderr, "georefd: %s (retrying)\n", in.fifo.stream().last_error().c_str());
      }
      return true;
    };
    if (config.camera.kind == EdgeInputKind::kEdgeFifo &&
        !add_fifo(config.camera.fifo_path, true)) {
      return false;
    }
    if (config.pps.kind == EdgeInputKind::kEdgeFifo && !add_fifo(config.pps.fifo_path, false)) {
      return false;
    }
    return true;
  }

  bool open_recorder(std::string& error, std::int64_t now_mono, std::int64_t now_real) {
    if (!config.recorder_enabled) return true;
    rec::WriterOptions o;
    o.flush_interval_ns = config.recorder_flush_interval_ns;
    o.fsync = config.recorder_fsync;
    o.creator = "georefd 0.1.0";
    const rec::Status st =
        recorder.open_new(config.recording_dir, config.recording_prefix, o, now_real, now_mono);
    if (st != rec::Status::kOk) {
      error = config.recording_dir + ": cannot create a recording: " + rec::status_name(st) + " (" +
              std::strerror(recorder.counters().last_errno) + ")";
      return false;
    }
    recording = true;
    recording_path = recorder.path();
    // What was in force, first: a replay configures itself from these.
    recorder.append_blob(now_mono, rec::BlobKind::kConfig, config.source_path, config.source_text);
    if (!config.calibration_text.empty()) {
      recorder.append_blob(now_mono, rec::BlobKind::kCalibration, config.calibration_path,
                           config.calibration_text);
    }
    recorder.append_note(now_mono, kNoteStart, "georefd start");
    // On disk before any input: a recording cut right after start still names its configuration.
    recorder.flush(now_mono);
    return true;
  }

  bool open_signals(std::string& error) {
    sigset_t set;
    sigemptyset(&set);
    for (int s : {SIGTERM, SIGINT, SIGHUP, SIGUSR1}) sigaddset(&set, s);
    if (sigprocmask(SIG_BLOCK, &set, nullptr) != 0) {
      error = std::string("sigprocmask: ") + std::strerror(errno);
      return false;
    }
    signal(SIGPIPE, SIG_IGN);  // a live-feed client that left must not kill us
    signal_fd = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
    if (signal_fd < 0) {
      error = std::string("signalfd: ") + std::strerror(errno);
      return false;
    }
    return true;
  }

  void apply_realtime() {
    if (config.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      std::fprintf(stderr,
                   "georefd: realtime.lock_memory: mlockall failed (%s); running without (needs "
                   "CAP_IPC_LOCK or LimitMEMLOCK=infinity in the unit)\n",
                   std::strerror(errno));
    }
    if (config.sched_fifo_priority > 0) {
      sched_param p{};
      p.sched_priority = config.sched_fifo_priority;
      if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) {
        std::fprintf(stderr,
                     "georefd: realtime.sched_fifo_priority %d: not permitted (%s); running "
                     "with the normal scheduler (needs CAP_SYS_NICE or LimitRTPRIO in the unit)\n",
                     config.sched_fifo_priority, std::strerror(errno));
      }
    }
  }
};

Daemon::Daemon(DaemonConfig config, DaemonOptions options) : s_(std::make_unique<State>()) {
  s_->config = std::move(config);
  s_->options = options;
}

Daemon::~Daemon() {
  if (s_ && s_->signal_fd >= 0) ::close(s_->signal_fd);
}

bool Daemon::start(std::string& error) {
  State& s = *s_;
  if (const core::ConfigCheck c = s.pipeline.configure(s.config.pipeline, s); !c.ok()) {
    error = s.config.source_path + ": " + c.field + ": expected " + c.expected;
    return false;
  }
  const std::int64_t now_real = hal::realtime_ns();
  const std::string eo_path = expand_time_pattern(s.config.eo_log_path, now_real / 1'000'000'000);
  // [images] first: a folder that is not there stops the start before anything is created. Its
  // thread starts before the real-time settings, which are the loop's alone.
  if (s.config.images.enabled) {
    ImageTaggerContext context;
    context.eo_log_path = eo_path;
    context.calibration = s.config.calibration_path.empty() ? "the mount in " + s.config.source_path
                                                            : s.config.calibration_path;
    context.origin_lat_deg = core::rad_to_deg(s.config.pipeline.georeferencer.origin_lat_rad);
    context.origin_lon_deg = core::rad_to_deg(s.config.pipeline.georeferencer.origin_lon_rad);
    // An EO comes at the latest max_wait after its mid-exposure (then it is forced); half a
    // second more for the pulse-to-mid-exposure time and the tagger's own poll.
    context.settle_ns = s.config.pipeline.georeferencer.max_wait_ns + 500'000'000;
    if (!s.tagger.start(s.config.images, context, error)) return false;
    s.tagging = true;
  }
  if (!s.eo_log.open(eo_path, s.config.eo_format == EoFormat::kCsv ? eo_csv_header() : "", error)) {
    return false;
  }
  if (!s.config.feed_socket_path.empty() &&
      !s.feed.open(s.config.feed_socket_path, s.config.feed_socket_mode, error)) {
    return false;
  }
  if (!s.open_signals(error)) return false;
  if (!s.open_edges(error)) return false;
  const std::int64_t now_mono = hal::monotonic_ns();
  if (!s.open_recorder(error, now_mono, now_real)) return false;
  s.advance_timer(now_mono);  // the grid starts at the first record
  if (!s.open_receiver(error)) return false;
  s.apply_realtime();

  s.batching.batch_ns = s.config.pipeline.events_from_marks ? 0 : s.config.read_batch_ns;
  s.batching.next_drain_ns = now_mono;
  s.start_mono_ns = now_mono;
  s.start_cpu_s = cpu_seconds();
  s.next_status_ns = s.config.status_interval_s > 0
                         ? now_mono + static_cast<std::int64_t>(s.config.status_interval_s * 1e9)
                         : INT64_MAX;
  s.next_kernel_pps_ns = now_mono;
  std::uint64_t watchdog_us = 0;
  if (sd_watchdog_enabled(0, &watchdog_us) > 0 && watchdog_us > 0) {
    s.watchdog_period_ns = watchdog_us * 1000 / 2;
    s.next_watchdog_ns = now_mono;
  }
  std::fprintf(stderr, "georefd: started; EO log %s%s%s; receiver %s%s%s\n", eo_path.c_str(),
               s.recording ? "; recording " : "", s.recording ? s.recording_path.c_str() : "",
               s.config.port_path.c_str(), s.tagging ? "; tagging images in " : "",
               s.tagging ? s.config.images.directory.c_str() : "");
  sd_notify(0, "READY=1\nSTATUS=running");
  if (georef_allocation_count != nullptr) s.allocations_at_ready = georef_allocation_count();
  return true;
}

int Daemon::run() {
  State& s = *s_;
  pollfd fds[8];
  enum Slot { kSignal, kReceiver, kCamera, kPps, kFifo0, kFifo1, kFeed, kSlots };
  static_assert(kSlots <= 8);
  while (!s.stop) {
    // Which descriptors, and how long we may sleep: the next timer tick, stream maintenance, the
    // recorder's flush, the status line, the kernel PPS fetch and the watchdog.
    for (pollfd& p : fds) p = pollfd{-1, POLLIN, 0};
    fds[kSignal].fd = s.signal_fd;
    // The port: in the poll set in prompt mode; in batch mode drained on time (below).
    const std::int64_t now = hal::monotonic_ns();
    const bool prompt = s.serial_prompt();
    if (prompt && !s.batching.prompt) ++s.batching.prompt_windows;
    s.batching.prompt = prompt;
    const int receiver_fd = s.receiver ? s.receiver->poll_fd() : -1;
    const std::int64_t quiet_until = prompt ? s.quiet_until(now) : INT64_MIN;
    const bool quiet = now < quiet_until;
    if (quiet) ++s.batching.quiet_waits;
    fds[kReceiver].fd = prompt && !quiet ? receiver_fd : -1;
    // In batch mode the PPS edges wait for the next drain instead of waking the loop each
    // second: they carry their own stamps (the kernel's, the FIFO line's), so reading them up to
    // a batch late changes nothing, and PPS pairing allows for the late read (docs/georefd.md).
    const bool pps_at_drains = !prompt && receiver_fd >= 0;
    if (s.config.camera.kind == EdgeInputKind::kGpio) fds[kCamera].fd = s.camera_gpio.poll_fd();
    if (s.config.pps.kind == EdgeInputKind::kGpio && !pps_at_drains) {
      fds[kPps].fd = s.pps_gpio.poll_fd();
    }
    for (std::size_t i = 0; i < s.fifo_count; ++i) {
      if (!(pps_at_drains && s.fifos[i].pps_only())) {
        fds[kFifo0 + i].fd = s.fifos[i].fifo.stream().poll_fd();
      }
    }
    fds[kFeed].fd = s.feed.listen_fd();

    // The timer's ticks run before every input anyway (advance_timer); waking up for one only
    // matters while events wait for navigation that may never come, i.e. once the oldest could
    // be forced: max_wait after its mid-exposure, which is at least max_wait - max_latency
    // after it began to wait (a mark comes up to max_latency after its pulse).
    const std::size_t pending = s.pipeline.georeferencer().pending();
    if (pending == 0) {
      s.pending_since_ns = 0;
    } else if (s.pending_since_ns == 0) {
      s.pending_since_ns = now;
    }
    std::int64_t wake = INT64_MAX;
    if (pending > 0) {
      const std::int64_t forcing_from =
          s.pending_since_ns + s.config.pipeline.georeferencer.max_wait_ns -
          s.config.pipeline.max_nav_latency_ns - s.config.timer_period_ns;
      wake = std::max(s.next_tick_ns, forcing_from);
    }
    if (!prompt && receiver_fd >= 0) wake = std::min(wake, s.batching.next_drain_ns);
    if (quiet && receiver_fd >= 0) wake = std::min(wake, quiet_until);
    if (s.receiver && s.receiver->next_maintenance_ns() >= 0) {
      wake = std::min(wake, s.receiver->next_maintenance_ns());
    }
    for (std::size_t i = 0; i < s.fifo_count; ++i) {
      const std::int64_t m = s.fifos[i].fifo.stream().next_maintenance_ns();
      if (m >= 0) wake = std::min(wake, m);
    }
    if (s.recording && s.recorder.buffered_records() > 0) {
      wake = std::min(wake, now + s.config.recorder_flush_interval_ns);
    }
    wake = std::min(wake, s.next_status_ns);
    if (s.config.pps.kind == EdgeInputKind::kKernelPps && !pps_at_drains) {
      wake = std::min(wake, s.next_kernel_pps_ns);
    }
    if (s.watchdog_period_ns > 0) wake = std::min(wake, s.next_watchdog_ns);
    const std::int64_t wait_ns = std::clamp<std::int64_t>(wake - now, 0, 1'000'000'000);
    timespec timeout{static_cast<time_t>(wait_ns / 1'000'000'000),
                     static_cast<long>(wait_ns % 1'000'000'000)};
    const int ready = ppoll(fds, kSlots, &timeout, nullptr);
    if (ready < 0 && errno != EINTR) {
      std::fprintf(stderr, "georefd: poll: %s\n", std::strerror(errno));
      break;
    }

    // Time first, then the inputs (each read later than `turn`): the grid stays ordered.
    const std::int64_t turn = hal::monotonic_ns();
    s.advance_timer(turn);
    if (fds[kSignal].revents != 0) s.handle_signals();
    const std::uint64_t camera_edges_before = s.pipeline.counters().camera_edges;
    if (fds[kCamera].revents != 0) s.service_camera_gpio();
    if (fds[kPps].revents != 0) s.service_pps_gpio();
    for (std::size_t i = 0; i < s.fifo_count; ++i) {
      if (fds[kFifo0 + i].revents != 0) s.service_fifo(s.fifos[i]);
    }
    if (s.config.pps.kind == EdgeInputKind::kKernelPps && turn >= s.next_kernel_pps_ns) {
      s.service_pps_kernel();
      s.next_kernel_pps_ns = turn + kKernelPpsServiceNs;
    }
    if (prompt) {
      if (fds[kReceiver].revents != 0) s.service_receiver();
    } else if (receiver_fd >= 0) {
      // Batch mode: a camera edge drains the port at once (its bracketing solution may already
      // be there; from now on the reads are prompt), else the batch timer does.
      if (s.pipeline.counters().camera_edges != camera_edges_before) {
        ++s.batching.edge_drains;
        s.drain();
      } else if (turn >= s.batching.next_drain_ns) {
        ++s.batching.batch_drains;
        s.drain();
      } else if (ready > 0 && turn >= s.batching.next_drain_ns - s.batching.batch_ns / 2) {
        // Awake anyway (a signal, a FIFO's writer, ...) and more than half a batch since the
        // last drain: one read now instead of a wake-up of its own soon.
        ++s.batching.early_drains;
        s.drain();
      }
    }
    if (fds[kFeed].revents != 0) s.feed.accept_clients();

    const std::int64_t after = hal::monotonic_ns();
    if (s.receiver) s.receiver->maintain(after);
    for (std::size_t i = 0; i < s.fifo_count; ++i) s.fifos[i].fifo.stream().maintain(after);
    if (s.recording) s.recorder.maybe_flush(after);
    if (after >= s.next_status_ns) {
      if (!s.options.quiet) s.print_status();
      s.next_status_ns = after + static_cast<std::int64_t>(s.config.status_interval_s * 1e9);
    }
    if (s.watchdog_period_ns > 0 && after >= s.next_watchdog_ns) {
      sd_notify(0, "WATCHDOG=1");
      s.next_watchdog_ns = after + static_cast<std::int64_t>(s.watchdog_period_ns);
    }
    s.feed_image_counts(after);
    if (s.input_ended && s.options.exit_on_input_end) s.stop = true;
  }

  // Drain: the timer up to now, a stop note (so that a replay runs the same ticks), then every
  // event still waiting is resolved and written.
  sd_notify(0, "STOPPING=1");
  // What waits in the port's buffer (up to a batch in batch mode) goes in first.
  if (s.receiver && s.receiver->poll_fd() >= 0) s.service_receiver();
  const std::int64_t end = hal::monotonic_ns();
  s.advance_timer(end);
  if (s.recording) s.recorder.append_note(end, kNoteStop, "georefd stop");
  s.pipeline.finish();
  // Every record is out: the tagger takes the last ones and the files already written.
  if (s.tagging) {
    s.tagger.stop();
    s.next_image_feed_ns = 0;  // the final counts, whenever the last line went
    s.feed_image_counts(hal::monotonic_ns());
  }
  s.print_status();
  int code = 0;
  if (s.recording) {
    if (s.recorder.close(end) != rec::Status::kOk) {
      std::fprintf(stderr, "georefd: %s: the recording's last chunk could not be written\n",
                   s.recording_path.c_str());
      code = 1;
    }
  }
  s.eo_log.close();
  s.feed.close();
  return code;
}

std::size_t Daemon::format_status(char* out, std::size_t capacity) const {
  return s_->status(out, capacity);
}

}  // namespace georef::firmware
