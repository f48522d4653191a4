// docs/performance.md's memory table is the objects' sizeof: each row's byte count is compared
// with the compiler's, so that the table cannot go stale when a capacity or a member changes
// (it did: 300 656 in the table against 300 688 measured).
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <sstream>
#include <string>

#include "georef/core/decode/decoder_set.hpp"
#include "georef/core/decode/time_line_gate.hpp"
#include "georef/core/georeferencer.hpp"
#include "georef/core/nav_plausibility.hpp"
#include "georef/firmware/pipeline.hpp"

namespace georef {
namespace {

// The first number after the first cell of the row whose first cell has `name` (backquoted), digits
// grouped by spaces as the table writes them ("300 656"); -1 when there is no such row.
long long table_bytes(const std::string& doc, const std::string& name) {
  std::istringstream lines(doc);
  std::string line;
  const std::string key = "`" + name + "`";
  while (std::getline(lines, line)) {
    if (line.rfind("| ", 0) != 0) continue;
    const std::size_t cell = line.find('|', 1);  // the end of the first cell
    if (cell == std::string::npos || line.find(key) > cell) continue;
    long long value = 0;
    bool any = false;
    for (std::size_t i = cell + 1; i < line.size(); ++i) {
      const char c = line[i];
      if (std::isdigit(static_cast<unsigned char>(c)) != 0) {
        value = value * 10 + (c - '0');
        any = true;
      } else if (c == ' ' &&
                 (!any || (i + 1 < line.size() &&
                           std::isdigit(static_cast<unsigned char>(line[i + 1])) != 0))) {
        continue;  // leading blanks and the thousands' spaces
      } else if (any) {
        break;
      }
    }
    return any ? value : -1;
  }
  return -1;
}

TEST(MemoryTable, EveryRowIsTheObjectsSizeof) {
  std::ifstream in(std::string(GEOREF_SOURCE_DIR) + "/docs/performance.md");
  ASSERT_TRUE(in.good());
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const struct {
    const char* name;
    std::size_t bytes;
  } rows[] = {
      {"Georeferencer", sizeof(core::Georeferencer)},
      {"NavHistory", sizeof(core::NavHistory)},
      {"ClockModel", sizeof(core::ClockModel)},
      {"NavPlausibilityGate", sizeof(core::NavPlausibilityGate)},
      {"TimeLineGate", sizeof(core::decode::TimeLineGate)},
      {"DecoderSet", sizeof(core::decode::DecoderSet)},
      {"Pipeline", sizeof(firmware::Pipeline)},
  };
  for (const auto& row : rows) {
    EXPECT_EQ(table_bytes(doc, row.name), static_cast<long long>(row.bytes))
        << "docs/performance.md, row `" << row.name << "`: sizeof is " << row.bytes;
  }
}

}  // namespace
}  // namespace georef
