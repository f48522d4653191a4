// CRC-32C (Castagnoli): with the CPU's own instruction where it has one (x86-64 SSE4.2, the
// ARMv8 CRC extension: 8 bytes an instruction), else byte by byte from a table (~8 instructions
// a byte, which was a fifth of georefd's user-space instructions; docs/performance.md).
#include <array>
#include <cstring>

#if defined(__x86_64__)
#include <nmmintrin.h>
#elif defined(__aarch64__)
#include <arm_acle.h>
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

#include "georef/firmware/recording_format.hpp"

namespace georef::firmware::rec {
namespace {

constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82f63b78u : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kTable = make_table();
static_assert(kTable[1] == 0xf26b8303u, "CRC-32C table");

// Each kernel runs the register `c` (the CRC before its final inversion) over the bytes.
std::uint32_t bytewise(std::uint32_t c, const std::uint8_t* p, std::size_t length) noexcept {
  for (std::size_t i = 0; i < length; ++i) c = kTable[(c ^ p[i]) & 0xffu] ^ (c >> 8);
  return c;
}

#if defined(__x86_64__)
__attribute__((target("sse4.2"))) std::uint32_t instruction(std::uint32_t c, const std::uint8_t* p,
                                                            std::size_t length) noexcept {
  std::uint64_t c64 = c;
  for (; length >= 8; length -= 8, p += 8) {
    std::uint64_t word = 0;
    std::memcpy(&word, p, 8);  // unaligned, little-endian as the CRC wants
    c64 = _mm_crc32_u64(c64, word);
  }
  c = static_cast<std::uint32_t>(c64);
  for (; length > 0; --length, ++p) c = _mm_crc32_u8(c, *p);
  return c;
}
bool has_instruction() noexcept {
  return __builtin_cpu_supports("sse4.2");
}
#elif defined(__aarch64__)
__attribute__((target("+crc"))) std::uint32_t instruction(std::uint32_t c, const std::uint8_t* p,
                                                          std::size_t length) noexcept {
  for (; length >= 8; length -= 8, p += 8) {
    std::uint64_t word = 0;
    std::memcpy(&word, p, 8);
    c = __crc32cd(c, word);
  }
  for (; length > 0; --length, ++p) c = __crc32cb(c, *p);
  return c;
}
bool has_instruction() noexcept {
  return (getauxval(AT_HWCAP) & HWCAP_CRC32) != 0;
}
#else
std::uint32_t instruction(std::uint32_t c, const std::uint8_t* p, std::size_t length) noexcept {
  return bytewise(c, p, length);
}
bool has_instruction() noexcept {
  return false;
}
#endif

using Kernel = std::uint32_t (*)(std::uint32_t, const std::uint8_t*, std::size_t) noexcept;
// The instruction only if it also gives the published check value (a word and a byte): the
// arm64 path runs in no unit test here (only in the HIL guest), and a wrong CRC would make every
// recording it writes unreadable.
bool instruction_checks_out() noexcept {
  const auto* check = reinterpret_cast<const std::uint8_t*>("123456789");
  return ~instruction(~0u, check, 9) == 0xE3069283u;
}
Kernel kernel() noexcept {
  static const Kernel chosen =
      has_instruction() && instruction_checks_out() ? &instruction : &bytewise;
  return chosen;
}

}  // namespace

std::uint32_t crc32c_update(std::uint32_t crc, const void* data, std::size_t length) noexcept {
  return ~kernel()(~crc, static_cast<const std::uint8_t*>(data), length);
}

std::uint32_t crc32c_update_bytewise(std::uint32_t crc, const void* data,
                                     std::size_t length) noexcept {
  return ~bytewise(~crc, static_cast<const std::uint8_t*>(data), length);
}

bool crc32c_uses_cpu_instruction() noexcept {
  return kernel() != &bytewise;
}

}  // namespace georef::firmware::rec
