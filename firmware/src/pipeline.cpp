#include "georef/firmware/pipeline.hpp"

#include <cmath>

namespace georef::firmware {

class Pipeline::Records : public core::decode::RecordSink {
 public:
  explicit Records(Pipeline& p) : p_(p) {}
  void on_nav(const core::decode::NavRecord& r) override { p_.on_nav_record(r); }
  void on_event(const core::decode::EventMark& m) override { p_.on_mark(m); }
  void on_time(const core::decode::TimeFix& f) override { p_.on_time(f); }

 private:
  Pipeline& p_;
};

class Pipeline::Samples : public core::decode::NavSampleSink {
 public:
  explicit Samples(Pipeline& p) : p_(p) {}
  void on_sample(const core::NavSample& s) override {
    ++p_.counters_.nav_samples;
    const core::GateRelease release = p_.plausibility_.push(s);
    for (int i = 0; i < release.count; ++i) {
      const core::GatedSample& g = release.released[i];
      bool follows_break = g.follows_break;
      if (p_.hole_pending_ && g.sample.t_gps > p_.hole_after_) {
        follows_break = true;  // the first sample after an epoch the time-line gate dropped
        p_.hole_pending_ = false;
      }
      if (p_.georef_->push_nav(g.sample, follows_break) != core::NavPushResult::kAccepted) {
        ++p_.counters_.nav_rejected;
        continue;
      }
      p_.counters_.last_nav_status = g.sample.status;
      p_.counters_.last_nav_time = g.sample.t_gps;
    }
    p_.counters_.nav_implausible = p_.plausibility_.counters().dropped;
    p_.counters_.nav_jumps_confirmed = p_.plausibility_.counters().confirmed;
  }

 private:
  Pipeline& p_;
};

class Pipeline::OnLine : public core::decode::TimedRecordSink {
 public:
  explicit OnLine(Pipeline& p) : p_(p) {}
  void on_gated_record(const core::decode::NavRecord& r, std::int64_t t_arrival_mono_ns,
                       bool starts_new_line) override {
    p_.on_gated_record(r, t_arrival_mono_ns, starts_new_line);
  }

 private:
  Pipeline& p_;
};

Pipeline::Pipeline() = default;
Pipeline::~Pipeline() = default;

core::ConfigCheck Pipeline::configure(const PipelineConfig& config, core::EoSink& sink) {
  if (config.max_nav_latency_ns <= 0 ||
      config.max_nav_latency_ns >= 500 * core::kNsPerMillisecond) {
    return core::ConfigCheck::invalid("receiver.max_latency", "within (0, 500) ms");
  }
  // A jump of the receiver's time back is one where the history starts over (NavHistory).
  core::decode::NavAssemblerConfig assembler = config.assembler;
  if (config.georeferencer.interpolation.max_gap_ns > 0) {  // else the georeferencer refuses it
    assembler.time_jump_back_ns = config.georeferencer.interpolation.max_gap_ns;
  }
  if (const auto c = assembler_.configure(assembler); !c.ok()) return c;
  core::decode::TimeLineGateConfig time_line;
  time_line.jump_back_ns = assembler.time_jump_back_ns;
  time_line.forward_tolerance_ns = config.max_nav_latency_ns + 500 * core::kNsPerMillisecond;
  time_line.arrival_times_known = config.arrival_times_known;
  if (const auto c = time_line_.configure(time_line); !c.ok()) return c;
  if (const auto c = plausibility_.configure(config.plausibility); !c.ok()) return c;
  georef_ = std::make_unique<core::Georeferencer>();
  if (const auto c = georef_->configure(config.georeferencer, sink); !c.ok()) return c;
  decoders_ = std::make_unique<core::decode::DecoderSet>(config.protocol);
  records_ = std::make_unique<Records>(*this);
  samples_ = std::make_unique<Samples>(*this);
  on_line_ = std::make_unique<OnLine>(*this);
  config_ = config;
  counters_ = PipelineCounters{};
  have_nav_time_ = false;
  hole_pending_ = false;
  return core::ConfigCheck::valid();
}

void Pipeline::on_bytes(std::int64_t t_mono_ns, const std::uint8_t* data, std::size_t size) {
  ++counters_.byte_chunks;
  counters_.bytes += size;
  current_chunk_mono_ns_ = t_mono_ns;
  decoders_->feed(data, size, *records_);
}

void Pipeline::on_nav_record(const core::decode::NavRecord& record) {
  const std::uint64_t dropped = time_line_.counters().dropped_records;
  const core::GpsTime line_time = time_line_.line_time();
  time_line_.on_record(record, current_chunk_mono_ns_, *on_line_);
  if (time_line_.counters().dropped_records != dropped) {
    // The dropped epoch left a hole after the line's newest time: the bracket across it is
    // marked, as the plausibility gate marks the one across a refused solution.
    hole_pending_ = true;
    hole_after_ = line_time;
  }
  counters_.nav_records_off_time_line = time_line_.counters().dropped_records;
}

void Pipeline::on_gated_record(const core::decode::NavRecord& record,
                               std::int64_t t_arrival_mono_ns, bool starts_new_line) {
  // The time-line gate has confirmed any jump of the receiver's time (back by more than max_gap,
  // the history's rule; forward by more than the host time since the previous solution plus
  // max_nav_latency + 500 ms: the excess is the previous solution's latency minus this one's,
  // plus how late a batched read stamped either, the batch being at most 200 ms).
  const bool jumped_back = starts_new_line && have_nav_time_ && record.t_gps < last_nav_gps_;
  // The assembler first: it emits the old time line's last sample, which the waiting events may
  // still use.
  assembler_.on_record(record, *samples_);
  if (starts_new_line) {
    ++(jumped_back ? counters_.receiver_time_jumps_back : counters_.receiver_time_jumps_forward);
    // Resolved at once, deterministically: left to the timer, an event waiting across a forward
    // jump would be forced or bracketed across the gap depending on where a read split the
    // epoch's messages; across a jump back it would wait for (and get) the wrong samples. And
    // the clock model's PPS labels are the old time line's. The plausibility gate's reference is
    // of the old line too.
    georef_->on_receiver_time_jump();
    plausibility_.restart();
    hole_pending_ = false;  // the hole was on the line left behind
  }
  if (record.time_valid && (!have_nav_time_ || record.t_gps > last_nav_gps_ || starts_new_line)) {
    have_nav_time_ = true;
    last_nav_gps_ = record.t_gps;
    last_nav_arrival_mono_ns_ = t_arrival_mono_ns;
  }
}

void Pipeline::on_mark(const core::decode::EventMark& mark) {
  ++counters_.marks;
  if (!config_.events_from_marks) {
    ++counters_.marks_ignored;
    return;
  }
  const auto source =
      static_cast<core::EventSource>(mark.input >= 1 && mark.input <= 4 ? mark.input : 1);
  if (!mark.time_valid) {
    // The exposure happened: it gets its record (flagged clock-none, no pose), not silence.
    ++counters_.marks_without_time;
    georef_->push_mark_without_time(source);
    return;
  }
  georef_->push_mark(mark.t_gps, source);
}

void Pipeline::on_event_gps(core::GpsTime t_pulse) {
  ++counters_.marks;
  georef_->push_mark(t_pulse, core::EventSource::kMark1);
}

void Pipeline::on_time(const core::decode::TimeFix&) {
  ++counters_.time_fixes;
}

void Pipeline::on_camera_edge(std::int64_t t_mono_ns) {
  ++counters_.camera_edges;
  if (config_.events_from_marks) {
    ++counters_.camera_edges_ignored;
    return;
  }
  georef_->push_edge(t_mono_ns);
}

void Pipeline::on_pps_edge(std::int64_t t_mono_ns) {
  ++counters_.pps_edges;
  if (!have_nav_time_) {
    ++counters_.pps_unpaired;
    return;
  }
  // GPS time at the edge, from the newest solution: its time of validity plus the host time since
  // its bytes arrived, minus nothing for the latency (unknown, < max_nav_latency_ns) -- so the
  // estimate is late by the latency at most, and the nearest whole second is the right one while
  // that stays below half a second.
  const core::GpsTime estimate =
      last_nav_gps_ + (t_mono_ns - last_nav_arrival_mono_ns_) + config_.max_nav_latency_ns / 2;
  const std::int64_t second =
      (estimate.ns + core::kNsPerSecond / 2) / core::kNsPerSecond * core::kNsPerSecond;
  georef_->push_pps(t_mono_ns, core::GpsTime::from_ns(second));
}

void Pipeline::on_timer(std::int64_t t_mono_ns) {
  const core::ClockMapping now = georef_->clock().map(t_mono_ns);
  if (now.valid) {
    georef_->advance_to(now.t_gps);
  } else if (have_nav_time_) {
    georef_->advance_to(last_nav_gps_ + (t_mono_ns - last_nav_arrival_mono_ns_));
  }
}

void Pipeline::finish() {
  time_line_.flush();  // held records the end of the stream never confirmed
  assembler_.flush(*samples_);
  plausibility_.flush();
  counters_.nav_records_off_time_line = time_line_.counters().dropped_records;
  counters_.nav_implausible = plausibility_.counters().dropped;
  georef_->flush();
}

}  // namespace georef::firmware
