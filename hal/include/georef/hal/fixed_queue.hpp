// A fixed-capacity FIFO that never allocates: push fails when full and the caller counts it.
// Single-threaded by design (the event loop both fills and drains it). The core's ring
// (georef/core/ring.hpp) under the queue's two verbs.
#pragma once

#include <cstddef>

#include "georef/core/ring.hpp"

namespace georef::hal {

template <typename T, std::size_t N>
class FixedQueue : public core::Ring<T, N> {
 public:
  /// False (nothing stored) when full.
  bool push(const T& value) { return this->push_back(value); }
  /// False when empty.
  bool pop(T& out) { return this->pop_front(out); }
};

}  // namespace georef::hal
