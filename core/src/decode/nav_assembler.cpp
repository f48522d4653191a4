#include "georef/core/decode/nav_assembler.hpp"

#include <cmath>
#include <limits>

namespace georef::core::decode {
namespace {

constexpr std::uint32_t kSolutionFields =
    nav_field::kPosition | nav_field::kVelocity | nav_field::kAttitude | nav_field::kStatus;
constexpr std::uint32_t kSigmaFields =
    nav_field::kPositionSigma | nav_field::kVelocitySigma | nav_field::kAttitudeSigma;

}  // namespace

ConfigCheck NavAssembler::configure(const NavAssemblerConfig& config) {
  if ((config.required_fields & ~kSolutionFields) != 0 || config.required_fields == 0) {
    return ConfigCheck::invalid("navigation.required_fields",
                                "a non-empty set of position, velocity, roll, pitch, heading");
  }
  if (config.sigma_max_age_ns < 0 || config.sigma_max_age_ns > 60 * kNsPerSecond) {
    return ConfigCheck::invalid("navigation.sigma_max_age", "within [0, 60] s");
  }
  if (config.time_jump_back_ns <= 0) {
    return ConfigCheck::invalid("navigation.time_jump_back", "> 0");
  }
  config_ = config;
  pending_ = false;
  have_sigmas_ = false;
  counters_ = Counters{};
  return ConfigCheck::valid();
}

void NavAssembler::merge(NavRecord& into, const NavRecord& from) {
  using namespace nav_field;
  if ((from.fields & kPosition) != 0) {
    if (std::isfinite(from.position.h_ell_m) || (into.fields & kPosition) == 0) {
      into.position = from.position;
    } else {
      into.position.lat_rad = from.position.lat_rad;  // NMEA GGA without geoid: no height
      into.position.lon_rad = from.position.lon_rad;
    }
  }
  if ((from.fields & kVelocity) != 0) {
    // A receiver may give only part of the velocity (NMEA RMC: no vertical, NaN): keep what it
    // gives, never let a NaN overwrite a value.
    for (int i = 0; i < 3; ++i) {
      if (std::isfinite(from.v_n_mps[i]) || (into.fields & kVelocity) == 0) {
        into.v_n_mps[i] = from.v_n_mps[i];
      }
    }
  }
  if ((from.fields & kRoll) != 0) into.attitude.roll_rad = from.attitude.roll_rad;
  if ((from.fields & kPitch) != 0) into.attitude.pitch_rad = from.attitude.pitch_rad;
  if ((from.fields & kHeading) != 0) into.attitude.heading_rad = from.attitude.heading_rad;
  if ((from.fields & kPositionSigma) != 0) {
    into.sigmas.north_m = from.sigmas.north_m;
    into.sigmas.east_m = from.sigmas.east_m;
    into.sigmas.down_m = from.sigmas.down_m;
  }
  if ((from.fields & kVelocitySigma) != 0) {
    into.sigmas.vn_mps = from.sigmas.vn_mps;
    into.sigmas.ve_mps = from.sigmas.ve_mps;
    into.sigmas.vd_mps = from.sigmas.vd_mps;
  }
  if ((from.fields & kAttitudeSigma) != 0) {
    into.sigmas.roll_rad = from.sigmas.roll_rad;
    into.sigmas.pitch_rad = from.sigmas.pitch_rad;
    into.sigmas.heading_rad = from.sigmas.heading_rad;
  }
  if ((from.fields & kStatus) != 0) {
    // Two parts of one solution: the worse status rules.
    const bool had_status = (into.fields & kStatus) != 0;
    if (!had_status || from.status < into.status) {
      into.status = from.status;
      into.receiver_status = from.receiver_status;
    }
  }
  into.fields |= from.fields;
}

void NavAssembler::on_record(const NavRecord& record, NavSampleSink& sink) {
  ++counters_.records;
  if (!record.time_valid) {
    ++counters_.without_time;
    return;
  }
  if ((record.fields & kSolutionFields & ~nav_field::kStatus) == 0 &&
      (record.fields & kSigmaFields) != 0) {
    if (!have_sigmas_ || record.t_gps >= sigmas_.t_gps ||
        sigmas_.t_gps - record.t_gps > config_.time_jump_back_ns) {
      if (!have_sigmas_) sigmas_ = NavRecord{};
      sigmas_.t_gps = record.t_gps;
      merge(sigmas_, record);
      have_sigmas_ = true;
    }
    return;
  }
  if (pending_) {
    if (record.t_gps < current_.t_gps) {
      if (current_.t_gps - record.t_gps <= config_.time_jump_back_ns) {
        ++counters_.out_of_order;
        return;
      }
      // The receiver's time jumped back: follow it (the sigmas of the old time line go too).
      ++counters_.time_jumps_back;
      have_sigmas_ = false;
      emit(sink);
    } else if (record.t_gps > current_.t_gps) {
      emit(sink);
    }
  }
  if (!pending_) {
    current_ = record;
    pending_ = true;
    return;
  }
  merge(current_, record);
}

void NavAssembler::flush(NavSampleSink& sink) {
  if (pending_) emit(sink);
}

void NavAssembler::emit(NavSampleSink& sink) {
  pending_ = false;
  // A velocity with a NaN component is not a velocity the history can use.
  if ((current_.fields & nav_field::kVelocity) != 0 && !current_.v_n_mps.allFinite()) {
    current_.fields &= ~nav_field::kVelocity;
  }
  if ((current_.fields & nav_field::kPosition) != 0 && !std::isfinite(current_.position.h_ell_m)) {
    current_.fields &= ~nav_field::kPosition;
  }
  if ((current_.fields & config_.required_fields) != config_.required_fields) {
    ++counters_.incomplete;
    return;
  }
  NavSample sample;
  sample.t_gps = current_.t_gps;
  sample.position = current_.position;
  sample.v_n_mps =
      (current_.fields & nav_field::kVelocity) != 0 ? current_.v_n_mps : Eigen::Vector3d::Zero();
  sample.attitude = current_.attitude;
  // A receiver that does not report a status is trusted as good; decoders map "no solution"
  // codes to kInvalid, which the history then rejects.
  sample.status = (current_.fields & nav_field::kStatus) != 0 ? current_.status : NavStatus::kGood;
  sample.receiver_status = current_.receiver_status;
  NavRecord with_sigmas = current_;
  if (have_sigmas_ && current_.t_gps - sigmas_.t_gps <= config_.sigma_max_age_ns &&
      current_.t_gps >= sigmas_.t_gps) {
    NavRecord sigmas_only = sigmas_;
    sigmas_only.fields &= kSigmaFields;
    sigmas_only.fields &= ~with_sigmas.fields;  // the solution's own sigmas win
    merge(with_sigmas, sigmas_only);
  }
  // Sigma groups the receiver did not give are NaN (NavSigmas' convention for "unknown").
  const float nan = std::numeric_limits<float>::quiet_NaN();
  NavRecord unknown;
  unknown.sigmas = NavSigmas{nan, nan, nan, nan, nan, nan, nan, nan, nan};
  unknown.fields = 0;
  merge(unknown, with_sigmas);
  sample.sigmas = unknown.sigmas;
  sample.has_sigmas = (with_sigmas.fields & kSigmaFields) != 0;
  ++counters_.samples;
  sink.on_sample(sample);
}

}  // namespace georef::core::decode
