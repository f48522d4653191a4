#include "georef/firmware/eo_jsonl.hpp"

#include <cstring>

#include "georef/firmware/eo_csv.hpp"
#include "georef/firmware/text_row.hpp"

namespace georef::firmware {
namespace {

bool is_text_column(const char* name, std::size_t length) {
  static const char* const kText[] = {"source", "nav_status", "clock_status", "flags"};
  for (const char* t : kText) {
    if (std::strlen(t) == length && std::memcmp(t, name, length) == 0) return true;
  }
  return false;
}

}  // namespace

std::size_t format_eo_json_line(const core::EoRecord& record, char* out, std::size_t capacity) {
  char row[1024];
  const std::size_t row_length = format_eo_csv_row(record, row, sizeof row);
  if (row_length == 0) return 0;
  const char* header = eo_csv_header();
  const char* h = header;
  const char* v = row;
  const char* const row_end = row + row_length;
  TextRow o(out, capacity);
  o.character('{');
  bool first = true;
  while (*h != '\0') {
    const char* h_end = std::strchr(h, ',');
    if (h_end == nullptr) h_end = h + std::strlen(h);
    const char* v_end =
        static_cast<const char*>(std::memchr(v, ',', static_cast<std::size_t>(row_end - v)));
    if (v_end == nullptr) v_end = row_end;
    const std::size_t name_length = static_cast<std::size_t>(h_end - h);
    const std::size_t value_length = static_cast<std::size_t>(v_end - v);
    if (!first) o.character(',');
    first = false;
    o.character('"');
    o.text(h, name_length);
    o.literal("\":");
    if (value_length == 0 && !is_text_column(h, name_length)) {
      o.literal("null");
    } else if (is_text_column(h, name_length)) {
      // Names are lower-case words joined by '|': nothing to escape.
      o.character('"');
      o.text(v, value_length);
      o.character('"');
    } else {
      o.text(v, value_length);
    }
    h = *h_end == ',' ? h_end + 1 : h_end;
    v = v_end < row_end ? v_end + 1 : row_end;
  }
  o.character('}');
  return o.length();
}

}  // namespace georef::firmware
