// Turns decoders' navigation records into complete NavSamples for the history.
//
// Full INS logs (INSPVAX, Group 1, HNR-PVT + HNR-ATT) carry a whole solution; other receivers
// split it (UBX NAV-PVT + NAV-ATT, NMEA GGA + RMC + PASHR) with the same time of validity. Records
// with the same time are merged; when a record of a later time arrives, the merged solution is
// emitted if it has every required field, otherwise dropped and counted. Records that carry only
// sigmas (INSSTDEV, Group 2, GST) usually come at a lower rate and another time: they are kept and
// attached to the following samples for up to sigma_max_age_ns.
#pragma once

#include <cstdint>

#include "georef/core/config_check.hpp"
#include "georef/core/decode/records.hpp"
#include "georef/core/nav_sample.hpp"

namespace georef::core::decode {

class NavSampleSink {
 public:
  virtual ~NavSampleSink() = default;
  virtual void on_sample(const NavSample& sample) = 0;
};

struct NavAssemblerConfig {
  /// nav_field bits a sample needs. Default: position, velocity and the three angles -- what the
  /// history's Hermite interpolation and the georeferencer need.
  std::uint32_t required_fields =
      nav_field::kPosition | nav_field::kVelocity | nav_field::kAttitude;
  /// How long a sigma-only record stays attached to later samples, ns, in [0, 60 s].
  DurationNs sigma_max_age_ns = 2 * kNsPerSecond;
  /// A record more than this older than the one being merged is a jump back of the receiver's
  /// time, not a late record: the merged solution is emitted and the new time line followed
  /// (the history then starts over, NavHistory::Counters::time_jumps_back), ns, > 0. Default:
  /// the history's default max_gap_ns.
  DurationNs time_jump_back_ns = 50 * kNsPerMillisecond;
};

class NavAssembler {
 public:
  struct Counters {
    std::uint64_t records = 0;
    std::uint64_t samples = 0;
    std::uint64_t incomplete = 0;       ///< merged solutions missing a required field: dropped
    std::uint64_t out_of_order = 0;     ///< records older than the one being merged: dropped
    std::uint64_t without_time = 0;     ///< records with time_valid false: dropped
    std::uint64_t time_jumps_back = 0;  ///< records older by more than time_jump_back_ns
  };

  ConfigCheck configure(const NavAssemblerConfig& config);
  void on_record(const NavRecord& record, NavSampleSink& sink);
  /// Emits the solution being merged (end of stream).
  void flush(NavSampleSink& sink);
  [[nodiscard]] const Counters& counters() const { return counters_; }

 private:
  void emit(NavSampleSink& sink);
  static void merge(NavRecord& into, const NavRecord& from);

  NavAssemblerConfig config_;
  bool pending_ = false;
  NavRecord current_;
  bool have_sigmas_ = false;
  NavRecord sigmas_;  // latest sigma-only record
  Counters counters_;
};

}  // namespace georef::core::decode
