#include "georef/core/decode/time_line_gate.hpp"

#include "georef/core/contract.hpp"

namespace georef::core::decode {

ConfigCheck TimeLineGate::configure(const TimeLineGateConfig& config) {
  if (config.jump_back_ns <= 0) return ConfigCheck::invalid("time_line.jump_back_ns", "> 0");
  if (config.forward_tolerance_ns <= 0) {
    return ConfigCheck::invalid("time_line.forward_tolerance_ns", "> 0");
  }
  if (config.forward_limit_ns <= 0) {
    return ConfigCheck::invalid("time_line.forward_limit_ns", "> 0");
  }
  config_ = config;
  configured_ = true;
  have_line_ = false;
  held_count_ = 0;
  counters_ = Counters{};
  return ConfigCheck::valid();
}

bool TimeLineGate::on_line(const Line& line, const NavRecord& record,
                           std::int64_t t_arrival_mono_ns) const {
  const DurationNs dt_gps_ns = record.t_gps - line.t_gps;
  if (dt_gps_ns < -config_.jump_back_ns) return false;
  if (dt_gps_ns <= 0) return true;
  // The records of one read carry the read's time: between them host time says nothing (a
  // daemon stalled for a second reads a second of epochs at once), so only the forward limit
  // judges them, as without arrival times.
  if (!config_.arrival_times_known || t_arrival_mono_ns == line.t_arrival_mono_ns) {
    return dt_gps_ns <= config_.forward_limit_ns;
  }
  const DurationNs dt_host_ns = t_arrival_mono_ns - line.t_arrival_mono_ns;
  return dt_gps_ns - dt_host_ns <= config_.forward_tolerance_ns;
}

void TimeLineGate::advance(Line& line, const NavRecord& record, std::int64_t t_arrival_mono_ns) {
  if (record.t_gps > line.t_gps) {
    line.t_gps = record.t_gps;
    line.t_arrival_mono_ns = t_arrival_mono_ns;
  }
}

void TimeLineGate::hold(const NavRecord& record, std::int64_t t_arrival_mono_ns) {
  if (held_count_ == 0) {
    ++counters_.held_epochs;
    held_epoch_ = record.t_gps;
    held_line_ = Line{record.t_gps, t_arrival_mono_ns};
  }
  if (held_count_ == held_.size()) {
    ++counters_.dropped_records;  // an epoch of more records than any receiver sends
    return;
  }
  held_[held_count_++] = Held{record, t_arrival_mono_ns};
  advance(held_line_, record, t_arrival_mono_ns);
}

void TimeLineGate::drop_held() {
  counters_.dropped_records += held_count_;
  held_count_ = 0;
}

void TimeLineGate::on_record(const NavRecord& record, std::int64_t t_arrival_mono_ns,
                             TimedRecordSink& sink) {
  GEOREF_EXPECTS(configured_);
  if (!record.time_valid) {
    sink.on_gated_record(record, t_arrival_mono_ns, false);
    return;
  }
  if (!have_line_) {
    have_line_ = true;
    line_ = Line{record.t_gps, t_arrival_mono_ns};
    sink.on_gated_record(record, t_arrival_mono_ns, false);
    return;
  }
  if (held_count_ > 0) {
    if (on_line(held_line_, record, t_arrival_mono_ns) &&
        !on_line(line_, record, t_arrival_mono_ns)) {
      if (record.t_gps <= held_epoch_) {
        hold(record, t_arrival_mono_ns);  // the held epoch's other messages
        return;
      }
      // A later epoch on the held line: the receiver's time really jumped.
      ++counters_.confirmed_jumps;
      for (std::size_t i = 0; i < held_count_; ++i) {
        sink.on_gated_record(held_[i].record, held_[i].t_arrival_mono_ns, i == 0);
      }
      held_count_ = 0;
      line_ = held_line_;
      advance(line_, record, t_arrival_mono_ns);
      sink.on_gated_record(record, t_arrival_mono_ns, false);
      return;
    }
    drop_held();
  }
  if (on_line(line_, record, t_arrival_mono_ns)) {
    advance(line_, record, t_arrival_mono_ns);
    sink.on_gated_record(record, t_arrival_mono_ns, false);
    return;
  }
  hold(record, t_arrival_mono_ns);
}

void TimeLineGate::flush() {
  drop_held();
}

}  // namespace georef::core::decode
