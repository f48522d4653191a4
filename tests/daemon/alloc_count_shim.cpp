// Links the allocation counter of tests/alloc into georefd (georefd-alloc-count): the daemon's
// status line then reports the heap allocations of its event loop's thread since start-up (weak
// symbol in daemon.cpp; the status line is formatted on that thread). The image tagger's thread
// ([images]) allocates freely and is not counted.
#include <cstddef>

#include "alloc/count_allocations.hpp"

extern "C" std::size_t georef_allocation_count() {
  return georef::test::thread_allocation_count();
}
