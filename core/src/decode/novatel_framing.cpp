// The part both NovAtel decoders share: byte buffer, resynchronisation, counters and emission.
#include <algorithm>
#include <cstring>

#include "georef/core/contract.hpp"
#include "georef/core/decode/novatel_decoder.hpp"

namespace georef::core::decode {
namespace {

// Slot of a nav message id for the out-of-order count; kOrderSlots for none.
std::size_t order_slot(std::uint32_t message_id) {
  switch (message_id) {
    case novatel::id::kInspvax:
      return 0;
    case novatel::id::kInspva:
      return 1;
    case novatel::id::kInspvas:
      return 2;
    case novatel::id::kInsstdev:
      return 3;
    case novatel::id::kInsstdevs:
      return 4;
    default:
      return 5;
  }
}

// Appends `text` to the note, keeping the terminating NUL.
void append(StatusNote& note, const char* text) {
  std::size_t at = std::strlen(note.text);
  while (*text != '\0' && at + 1 < sizeof note.text) note.text[at++] = *text++;
  note.text[at] = '\0';
}

void append(StatusNote& note, std::uint32_t value) {
  char digits[11];
  std::size_t n = 0;
  do {
    digits[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0);
  char text[11];
  for (std::size_t i = 0; i < n; ++i) text[i] = digits[n - 1 - i];
  text[n] = '\0';
  append(note, text);
}

}  // namespace

void NovatelDecoderBase::feed(const std::uint8_t* data, std::size_t size, RecordSink& sink) {
  counters_.bytes_in += size;
  std::size_t at = 0;
  while (at < size) {
    // Append as much as fits, then frame it all: scanning once per chunk, not once per byte,
    // is what makes the decoder fast. scan() never waits on a candidate longer than the buffer,
    // so after process() there is always room again.
    if (head_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + head_, size_);
      head_ = 0;
    }
    GEOREF_EXPECTS(size_ < buffer_.size());
    const std::size_t n = std::min(size - at, buffer_.size() - size_);
    std::memcpy(buffer_.data() + size_, data + at, n);
    size_ += n;
    at += n;
    process(sink);
  }
}

void NovatelDecoderBase::reset() {
  counters_.bytes_skipped += size_;
  head_ = 0;
  size_ = 0;
  skipping_ = false;
  restart();
}

void NovatelDecoderBase::process(RecordSink& sink) {
  while (size_ > 0) {
    const ScanResult r = scan(buffer_.data() + head_, size_);
    switch (r.kind) {
      case Scan::kNeedMore:
        return;
      case Scan::kNotStart:
        skip(r.length > 1 ? r.length : 1);
        break;
      case Scan::kBroken:
        skip_one();
        break;
      case Scan::kChecksumFail:
        ++counters_.checksum_failures;
        skip_one();
        break;
      case Scan::kOversize:
        ++counters_.oversize;
        skip_one();
        break;
      case Scan::kTrailer:
        counters_.bytes_in_frames += 1;
        consume(1);
        break;
      case Scan::kFrame: {
        ParsedLog log;
        const Parse parsed = parse(buffer_.data() + head_, r.length, log);
        if (parsed == Parse::kMalformed || (parsed == Parse::kOk && !emit(log, sink))) {
          ++counters_.malformed;
          skip_one();
          break;
        }
        if (parsed == Parse::kUnknown) ++counters_.unknown_messages;
        ++counters_.frames_accepted;
        counters_.bytes_in_frames += r.length;
        consume(r.length);
        skipping_ = false;
        frame_accepted();
        break;
      }
    }
  }
}

void NovatelDecoderBase::skip(std::size_t count) {
  if (!skipping_) ++counters_.resyncs;
  skipping_ = true;
  counters_.bytes_skipped += count;
  consume(count);
}

void NovatelDecoderBase::skip_one() {
  if (!skipping_) ++counters_.resyncs;
  skipping_ = true;
  ++counters_.bytes_skipped;
  consume(1);
}

void NovatelDecoderBase::consume(std::size_t count) {
  head_ += count;
  size_ -= count;
  if (size_ == 0) head_ = 0;
  restart();
}

bool NovatelDecoderBase::emit(const ParsedLog& log, RecordSink& sink) {
  using novatel::LogKind;
  NavRecord nav;
  TimeFix time;
  EventMark mark;
  bool valid = false;
  switch (log.kind) {
    case LogKind::kInspvax:
      if (!novatel::make_inspvax(log.header, log.pvax, nav)) return false;
      emit_nav(nav, sink);
      return true;
    case LogKind::kInspva:
      if (!novatel::make_inspva(log.header, log.pva, nav)) return false;
      emit_nav(nav, sink);
      return true;
    case LogKind::kInsstdev:
      if (!novatel::make_insstdev(log.header, log.sigmas, nav)) return false;
      emit_nav(nav, sink);
      return true;
    case LogKind::kTime:
      if (!novatel::make_time(log.header, log.time, time)) return false;
      ++counters_.records;
      sink.on_time(time);
      return true;
    case LogKind::kMarkTime:
      if (!novatel::make_mark_time(log.header, log.mark_time, mark, valid)) return false;
      emit_mark(mark, valid, sink);
      return true;
    case LogKind::kMarkPos:
      if (!novatel::make_mark_pos(log.header, log.mark_pos, mark, valid)) return false;
      emit_mark(mark, valid, sink);
      return true;
    case LogKind::kMarkPva:
      if (!novatel::make_mark_pva(log.header, log.pva, mark, valid)) return false;
      emit_mark(mark, valid, sink);
      return true;
    case LogKind::kUnknown:
      break;
  }
  return false;  // parse() said kOk for a kind it does not fill: a programming error upstream
}

void NovatelDecoderBase::emit_nav(const NavRecord& record, RecordSink& sink) {
  const std::size_t slot = order_slot(record.message_id);
  if (slot < kOrderSlots && record.time_valid) {
    if (last_nav_known_[slot] && record.t_gps <= last_nav_time_[slot]) {
      ++counters_.out_of_order_times;
    }
    last_nav_time_[slot] = record.t_gps;
    last_nav_known_[slot] = true;
  }
  ++counters_.records;
  sink.on_nav(record);
}

void NovatelDecoderBase::emit_mark(const EventMark& mark, bool valid, RecordSink& sink) {
  ++counters_.records;
  if (valid) {
    sink.on_event(mark);
    return;
  }
  StatusNote note;
  note.protocol = mark.protocol;
  note.message_id = mark.message_id;
  append(note, "mark event on input ");
  append(note, mark.input);
  append(note, " without valid GPS time (receiver time not solved): not used");
  sink.on_status(note);
}

}  // namespace georef::core::decode
