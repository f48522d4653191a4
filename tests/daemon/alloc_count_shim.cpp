// Links the allocation counter of tests/alloc into georefd (georefd-alloc-count): the daemon's
// status line then reports the heap allocations since start-up (weak symbol in daemon.cpp).
#include <cstddef>

#include "alloc/count_allocations.hpp"

extern "C" std::size_t georef_allocation_count() {
  return georef::test::allocation_count();
}
