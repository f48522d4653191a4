// NMEA 0183 framing and time keeping (see nmea_decoder.hpp for the sources, the records and the
// status mappings; the sentence handlers are in nmea_sentences.cpp).
#include "georef/core/decode/nmea_decoder.hpp"

#include <cstring>

#include "georef/core/contract.hpp"
#include "nmea_fields.hpp"

namespace georef::core::decode {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr std::int64_t kHalfDayNs = 12 * 3600 * kNsPerSecond;
// CR/LF bytes after an accepted sentence still counted in its frame: LF after CR, and the
// "\r\r\n" some devices send (gpsd).
constexpr int kTrailingTerminators = 2;

bool is_start(std::uint8_t b) {
  return b == '$' || b == '!';
}
bool is_terminator(std::uint8_t b) {
  return b == '\r' || b == '\n';
}
int hex_value(std::uint8_t c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;  // Magellan EC-10X sends lower case (gpsd)
  return -1;
}

bool talker_known(const char* t) {
  static constexpr const char* kTalkers[] = {"GP", "GL", "GA", "GB", "BD", "GQ",
                                             "GN", "GI", "IN", "HE", "HC"};
  for (const char* k : kTalkers) {
    if (t[0] == k[0] && t[1] == k[1]) return true;
  }
  return false;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Framing

NmeaDecoder::NmeaDecoder(const NmeaConfig& config) : config_(config) {
  if (config_.max_sentence_bytes < 16) config_.max_sentence_bytes = 16;
  if (config_.max_sentence_bytes > kNmeaMaxSentenceBytes) {
    config_.max_sentence_bytes = kNmeaMaxSentenceBytes;
  }
  if (config_.initial_date.year != 0) {
    const bool valid = nmea_days_of_date(config_.initial_date.year, config_.initial_date.month,
                                         config_.initial_date.day, date_days_);
    GEOREF_EXPECTS(valid);
    date_known_ = true;  // its time of day is that of the first timed sentence
  }
}

void NmeaDecoder::feed(const std::uint8_t* data, std::size_t size, RecordSink& sink) {
  counters_.bytes_in += size;
  std::size_t i = 0;
  while (i < size) {
    if (len_ > 0) {
      // Inside a sentence: copy the run of ordinary characters in one go (the per-byte state
      // machine below is for the characters that decide something). Same outcome as feeding
      // them one by one: a run that fills the buffer is oversize at its last byte.
      const std::size_t room = config_.max_sentence_bytes - len_;
      const std::size_t limit = size - i < room ? size : i + room;
      std::size_t j = i;
      while (j < limit && !is_terminator(data[j]) && !is_start(data[j])) ++j;
      std::memcpy(buf_.data() + len_, data + i, j - i);
      len_ += j - i;
      i = j;
      if (len_ >= config_.max_sentence_bytes) {
        reject_candidate(counters_.oversize);
        continue;
      }
      if (i == size) break;
    }
    consume(data[i++], sink);
  }
}

void NmeaDecoder::reset() {
  skip_bytes(len_);
  epoch_known_ = false;  // whatever comes next may not follow the last sentence
  len_ = 0;
  trailing_terminators_ = 0;
  in_sync_ = false;
}

void NmeaDecoder::skip_bytes(std::size_t n) {
  if (n == 0) return;
  counters_.bytes_skipped += n;
  epoch_known_ = false;  // a sentence may have been lost: the epoch of HDT/THS is unknown
}

void NmeaDecoder::consume(std::uint8_t byte, RecordSink& sink) {
  if (len_ == 0) {
    if (is_start(byte)) {
      buf_[0] = byte;
      len_ = 1;
      trailing_terminators_ = 0;
      return;
    }
    if (is_terminator(byte) && trailing_terminators_ > 0) {
      --trailing_terminators_;
      ++counters_.bytes_in_frames;
      return;
    }
    trailing_terminators_ = 0;
    if (in_sync_) {
      ++counters_.resyncs;
      in_sync_ = false;
    }
    skip_bytes(1);
    return;
  }
  buf_[len_++] = byte;
  if (is_terminator(byte)) {
    finish_candidate(sink);
  } else if (is_start(byte)) {
    reject_candidate(counters_.checksum_failures);  // cut short: it never got to its checksum
  } else if (len_ >= config_.max_sentence_bytes) {
    reject_candidate(counters_.oversize);
  }
}

void NmeaDecoder::reject(std::uint64_t& counter) {
  ++counter;
  ++counters_.resyncs;
  in_sync_ = false;
  // Skip the first byte and rescan the rest. A candidate ends at its first start character or
  // terminator, so the rest holds a start character only as its last byte: everything before it
  // is skipped and the scan goes on from there.
  const bool restart = len_ > 1 && is_start(buf_[len_ - 1]);
  skip_bytes(restart ? len_ - 1 : len_);
  if (restart) buf_[0] = buf_[len_ - 1];
  len_ = restart ? 1 : 0;
}

bool NmeaDecoder::sentence_like() const {
  // The candidate's characters after the start: without the terminator or the next start
  // character that ended it.
  std::size_t end = len_;
  if (end > 1 && (is_terminator(buf_[end - 1]) || is_start(buf_[end - 1]))) --end;
  std::size_t address = 0;
  while (1 + address < end) {
    const std::uint8_t c = buf_[1 + address];
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) break;
    ++address;
  }
  if (address < 2 || 1 + address >= end) return false;
  if (buf_[1 + address] != ',' && buf_[1 + address] != '*') return false;
  for (std::size_t i = 1 + address; i < end; ++i) {
    if (buf_[i] < 0x20 || buf_[i] > 0x7E) return false;
  }
  return true;
}

void NmeaDecoder::reject_candidate(std::uint64_t& counter) {
  if (sentence_like()) {
    reject(counter);
    return;
  }
  // Not a sentence: garbage from its start character on, as if it had never looked like one.
  if (in_sync_) ++counters_.resyncs;
  in_sync_ = false;
  const bool restart = len_ > 1 && is_start(buf_[len_ - 1]);
  skip_bytes(restart ? len_ - 1 : len_);
  if (restart) buf_[0] = buf_[len_ - 1];
  len_ = restart ? 1 : 0;
}

void NmeaDecoder::finish_candidate(RecordSink& sink) {
  const std::size_t end = len_ - 1;  // the terminator
  // "$" + address + "*hh": the checksum is the last thing before the line end.
  if (end < 5 || buf_[end - 3] != '*') {
    reject_candidate(counters_.checksum_failures);  // no checksum: not accepted (the header)
    return;
  }
  const int hi = hex_value(buf_[end - 2]);
  const int lo = hex_value(buf_[end - 1]);
  std::uint8_t sum = 0;
  for (std::size_t i = 1; i < end - 3; ++i) sum = static_cast<std::uint8_t>(sum ^ buf_[i]);
  if (hi < 0 || lo < 0 || sum != hi * 16 + lo) {
    reject_candidate(counters_.checksum_failures);
    return;
  }
  Outcome outcome = Outcome::kMalformed;
  bool printable = true;
  for (std::size_t i = 1; i < end - 3; ++i)
    printable = printable && buf_[i] >= 0x20 && buf_[i] <= 0x7E;
  if (printable) {
    const char* body = reinterpret_cast<const char*>(buf_.data() + 1);
    outcome = buf_[0] == '!' ? Outcome::kUnknown : decode(body, end - 4, sink);
  }
  if (outcome == Outcome::kMalformed) {
    reject(counters_.malformed);
    return;
  }
  ++counters_.frames_accepted;
  if (outcome == Outcome::kUnknown) ++counters_.unknown_messages;
  counters_.bytes_in_frames += len_;
  len_ = 0;
  in_sync_ = true;
  trailing_terminators_ = kTrailingTerminators;
}

NmeaDecoder::Outcome NmeaDecoder::decode(const char* body, std::size_t size, RecordSink& sink) {
  NmeaFields f;
  nmea_split(body, size, f);
  const NmeaField& address = f[0];
  if (address.n < 2) return Outcome::kMalformed;
  for (std::size_t i = 0; i < address.n; ++i) {
    const char c = address.p[i];
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'))) return Outcome::kMalformed;
  }
  if (address.p[0] == 'P') {
    return address.equals("PASHR") ? decode_pashr(f, sink) : Outcome::kUnknown;
  }
  if (address.n != 5 || !talker_known(address.p)) return Outcome::kUnknown;
  const NmeaField formatter{address.p + 2, 3};
  if (formatter.equals("GGA")) return decode_gga(f, sink);
  if (formatter.equals("RMC")) return decode_rmc(f, sink);
  if (formatter.equals("ZDA")) return decode_zda(f, sink);
  if (formatter.equals("GST")) return decode_gst(f, sink);
  if (formatter.equals("HDT")) return decode_hdt(f, sink);
  if (formatter.equals("THS")) return decode_ths(f, sink);
  return Outcome::kUnknown;
}

// ---------------------------------------------------------------------------------------------
// Time

bool NmeaDecoder::utc_to_gps(std::int64_t days, const TimeOfDay& tod, GpsTime& out) const {
  UtcDateTime utc;
  nmea_date_of_days(days, utc.year, utc.month, utc.day);
  utc.hour = tod.hour;
  utc.minute = tod.minute;
  utc.second = tod.second;
  utc.nanosecond = tod.nanosecond;
  const std::optional<GpsTime> t = from_utc(utc, leaps_);  // second 60 only in a leap second
  if (!t) return false;
  out = *t;
  return true;
}

std::int64_t NmeaDecoder::running_day(std::int64_t tod_ns) const {
  if (!anchor_set_) return date_days_;
  const std::int64_t step = tod_ns - anchor_tod_ns_;
  if (step < -kHalfDayNs) return date_days_ + 1;  // past midnight
  if (step > kHalfDayNs) return date_days_ - 1;   // a sentence from before midnight
  return date_days_;
}

bool NmeaDecoder::time_of(const TimeOfDay& tod, Timing& out) const {
  out.tod_ns = nmea_tod_ns(tod);
  out.day = date_known_ ? running_day(out.tod_ns) : 0;
  out.stamp = Stamp{};
  if (!date_known_) return true;
  if (!utc_to_gps(out.day, tod, out.stamp.t)) return false;
  out.stamp.valid = true;
  return true;
}

void NmeaDecoder::commit(const Timing& timing) {
  if (date_known_) {
    date_days_ = timing.day;
    anchor_tod_ns_ = timing.tod_ns;
    anchor_set_ = true;
  }
  epoch_ = timing.stamp;
  epoch_known_ = true;
}

void NmeaDecoder::observe_date(std::int64_t days, const Timing& timing) {
  if (!date_known_) {
    date_known_ = true;
    date_days_ = days;
    anchor_tod_ns_ = timing.tod_ns;
    anchor_set_ = true;
    pending_valid_ = false;
    return;
  }
  const std::int64_t delta = days - timing.day;
  if (delta == 0) {
    pending_valid_ = false;
    return;
  }
  if (pending_valid_ && pending_delta_days_ == delta) {  // confirmed by a second sentence
    date_days_ = days;
    anchor_tod_ns_ = timing.tod_ns;
    anchor_set_ = true;
    pending_valid_ = false;
    return;
  }
  pending_valid_ = true;
  pending_delta_days_ = delta;
}

NavRecord NmeaDecoder::new_record(const char* formatter) const {
  NavRecord r;
  r.protocol = Protocol::kNmea;
  r.message_id = nmea_message_id(formatter);
  r.sigmas = NavSigmas{kNaNf, kNaNf, kNaNf, kNaNf, kNaNf, kNaNf, kNaNf, kNaNf, kNaNf};
  return r;
}

void NmeaDecoder::emit(NavRecord& record, Kind kind, RecordSink& sink) {
  if (record.time_valid) {
    const auto k = static_cast<std::size_t>(kind);
    if (have_last_time_[k] && !(record.t_gps > last_time_[k])) ++counters_.out_of_order_times;
    last_time_[k] = record.t_gps;
    have_last_time_[k] = true;
  }
  ++counters_.records;
  sink.on_nav(record);
}

void NmeaDecoder::stamp(NavRecord& record, const Stamp& s) {
  record.t_gps = s.valid ? s.t : GpsTime{};
  record.time_valid = s.valid;
}

}  // namespace georef::core::decode
