// Counts every heap allocation of the process: global operator new (all forms) and, where no
// sanitizer owns the allocator, the C allocation functions too (glibc's __libc_* entry points).
// The hooks live in count_allocations.cpp; link it into the test program.
#pragma once

#include <atomic>
#include <cstddef>

namespace georef::test {
/// Allocations since process start (monotonic).
std::size_t allocation_count();
/// Allocations of the calling thread since it started.
std::size_t thread_allocation_count();
}  // namespace georef::test
