// The EO log as JSON lines: one object per exposure with the CSV columns as keys (docs/eo-log.md),
// numbers as JSON numbers, names (source, nav_status, clock_status, flags) as strings, unknown
// values as null. Made from the CSV row, so that both formats always carry the same content.
#pragma once

#include <cstddef>

#include "georef/core/eo_record.hpp"

namespace georef::firmware {

/// Formats one record as a JSON object (no trailing newline) into `out`; returns the length, or
/// 0 if it did not fit (4096 bytes always suffice). No allocation.
std::size_t format_eo_json_line(const core::EoRecord& record, char* out, std::size_t capacity);

}  // namespace georef::firmware
