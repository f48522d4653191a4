// A fixed-capacity ring buffer, oldest first: the one container behind the navigation history,
// the georeferencer's waiting events, the clock model's PPS window and the HAL's edge queues.
// Never allocates; the capacity is a template argument, so that each user's memory is fixed at
// compile time (capacities.hpp). Index 0 is the oldest element.
#pragma once

#include <array>
#include <cstddef>

#include "georef/core/contract.hpp"

namespace georef::core {

template <typename T, std::size_t N>
class Ring {
  static_assert(N > 0);

 public:
  static constexpr std::size_t capacity() { return N; }
  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] bool full() const { return size_ == N; }
  void clear() { head_ = size_ = 0; }

  /// The element `age` places after the oldest (0 = oldest), age < size().
  T& operator[](std::size_t age) { return items_[slot(age)]; }
  const T& operator[](std::size_t age) const { return items_[slot(age)]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }

  /// Appends; false (nothing stored) when full.
  bool push_back(const T& value) {
    if (size_ == N) return false;
    items_[(head_ + size_) % N] = value;
    ++size_;
    return true;
  }
  /// Appends; when `limit` elements are already held (limit in [1, N]), the oldest is dropped
  /// first. True when one was dropped.
  bool push_back_evicting(const T& value, std::size_t limit = N) {
    GEOREF_EXPECTS(limit >= 1 && limit <= N);
    bool evicted = false;
    while (size_ >= limit) {
      pop_front();
      evicted = true;
    }
    items_[(head_ + size_) % N] = value;
    ++size_;
    return evicted;
  }
  /// Drops the oldest; the ring must not be empty.
  void pop_front() {
    GEOREF_EXPECTS(size_ > 0);
    head_ = (head_ + 1) % N;
    --size_;
  }
  /// Moves the oldest out; false when empty.
  bool pop_front(T& out) {
    if (size_ == 0) return false;
    out = items_[head_];
    pop_front();
    return true;
  }

 private:
  [[nodiscard]] std::size_t slot(std::size_t age) const {
    GEOREF_EXPECTS(age < size_);
    return (head_ + age) % N;
  }

  std::array<T, N> items_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace georef::core
