#include "georef/firmware/eo_jsonl.hpp"

#include <cstring>

#include "georef/firmware/eo_csv.hpp"

namespace georef::firmware {
namespace {

bool is_text_column(const char* name, std::size_t length) {
  static const char* const kText[] = {"source", "nav_status", "clock_status", "flags"};
  for (const char* t : kText) {
    if (std::strlen(t) == length && std::memcmp(t, name, length) == 0) return true;
  }
  return false;
}

class Out {
 public:
  Out(char* out, std::size_t capacity) : out_(out), capacity_(capacity) {}
  void put(const char* text, std::size_t length) {
    if (length_ + length > capacity_) {
      overflow_ = true;
      return;
    }
    std::memcpy(out_ + length_, text, length);
    length_ += length;
  }
  void put(const char* text) { put(text, std::strlen(text)); }
  [[nodiscard]] std::size_t length() const { return overflow_ ? 0 : length_; }

 private:
  char* out_;
  std::size_t capacity_;
  std::size_t length_ = 0;
  bool overflow_ = false;
};

}  // namespace

std::size_t format_eo_json_line(const core::EoRecord& record, char* out, std::size_t capacity) {
  char row[1024];
  const std::size_t row_length = format_eo_csv_row(record, row, sizeof row);
  if (row_length == 0) return 0;
  const char* header = eo_csv_header();
  const char* h = header;
  const char* v = row;
  const char* const row_end = row + row_length;
  Out o(out, capacity);
  o.put("{");
  bool first = true;
  while (*h != '\0') {
    const char* h_end = std::strchr(h, ',');
    if (h_end == nullptr) h_end = h + std::strlen(h);
    const char* v_end =
        static_cast<const char*>(std::memchr(v, ',', static_cast<std::size_t>(row_end - v)));
    if (v_end == nullptr) v_end = row_end;
    const std::size_t name_length = static_cast<std::size_t>(h_end - h);
    const std::size_t value_length = static_cast<std::size_t>(v_end - v);
    if (!first) o.put(",");
    first = false;
    o.put("\"");
    o.put(h, name_length);
    o.put("\":");
    if (value_length == 0 && !is_text_column(h, name_length)) {
      o.put("null");
    } else if (is_text_column(h, name_length)) {
      // Names are lower-case words joined by '|': nothing to escape.
      o.put("\"");
      o.put(v, value_length);
      o.put("\"");
    } else {
      o.put(v, value_length);
    }
    h = *h_end == ',' ? h_end + 1 : h_end;
    v = v_end < row_end ? v_end + 1 : row_end;
  }
  o.put("}");
  return o.length();
}

}  // namespace georef::firmware
