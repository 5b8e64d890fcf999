#pragma once
// The engine's default calendar: HeapCalendar for states that stay in the caches, BucketCalendar for
// larger ones, chosen by the number of particles at reset. Both pop the same order (ties by rank), so
// the choice changes the speed and nothing else. It satisfies the EventCalendar concept of calendar.hpp.
//
// Where the two cross (engine, time-sliced A/B, CPU clock, BucketCalendar against HeapCalendar,
// docs/hard-engine.md): N = 1000 and 4000 0.94-0.95 (the indexed heap is cached and tuned for it), N = 1e5
// 1.07, N = 1e6 1.12 (the heap's lower levels are misses that wait for each other).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engines/hard_particle/bucket_calendar.hpp"
#include "engines/hard_particle/calendar.hpp"

namespace bagnold::hard {

class AdaptiveCalendar {
public:
  // From this many particles on, BucketCalendar.
  static constexpr std::size_t buckets_from = 32768;

  void reset(std::size_t n) { reset(ranks_by_index(n)); }
  void reset(const std::vector<std::uint32_t>& ranks) {
    buckets_ = ranks.size() >= buckets_from;
    const std::vector<std::uint32_t> none;
    bucket_.reset(buckets_ ? ranks : none);
    heap_.reset(buckets_ ? none : ranks);
  }
  void push(std::size_t i, double t) { update(i, t); }
  void update(std::size_t i, double t) {
    if (buckets_) bucket_.update(i, t);
    else heap_.update(i, t);
  }
  void invalidate(std::size_t i) { update(i, never); }
  void renumber(const std::vector<std::uint32_t>& to) {
    if (buckets_) bucket_.renumber(to);
    else heap_.renumber(to);
  }
  [[nodiscard]] CalendarEntry top() const { return buckets_ ? bucket_.top() : heap_.top(); }
  CalendarEntry pop_next() { return buckets_ ? bucket_.pop_next() : heap_.pop_next(); }
  [[nodiscard]] std::size_t size() const { return buckets_ ? bucket_.size() : heap_.size(); }
  [[nodiscard]] double time_of(std::size_t i) const { return buckets_ ? bucket_.time_of(i) : heap_.time_of(i); }
  [[nodiscard]] std::size_t bytes() const { return bucket_.bytes() + heap_.bytes(); }
  [[nodiscard]] Following following() const { return buckets_ ? bucket_.following() : heap_.following(); }
  // BucketCalendar::slot_address, or null with the heap (whose position table the engine does not read
  // ahead).
  [[nodiscard]] const void* slot_address(std::size_t i) const { return buckets_ ? bucket_.slot_address(i) : nullptr; }
  [[nodiscard]] bool uses_buckets() const { return buckets_; }

private:
  bool buckets_ = false;
  HeapCalendar heap_;
  BucketCalendar bucket_;
};

static_assert(EventCalendar<AdaptiveCalendar>);

} // namespace bagnold::hard
