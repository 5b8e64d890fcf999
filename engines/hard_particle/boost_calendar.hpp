#pragma once
// The event calendar on boost::heap: a mutable 4-ary heap of the same (time, particle, rank) entries with
// one handle per particle. It satisfies the EventCalendar concept of calendar.hpp, pops exactly the
// order of HeapCalendar and of the reference calendar (tests/unit/test_hard_calendar.cpp replays the
// same streams on all three), and is the yardstick HeapCalendar is measured against
// (`bagnold_calendar_bench`). The engine runs on HeapCalendar: boost's heap reaches every entry through
// its handle, a dependent load per comparison, which beyond the caches made each update 1.6-2.4x slower
// (N = 1e5 to 1e6, docs/hard-engine.md); at N = 1e3 the two are equal.
#include <boost/heap/d_ary_heap.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engines/hard_particle/calendar.hpp"

namespace bagnold::hard {

class BoostHeapCalendar {
public:
  void reset(std::size_t n) { reset(ranks_by_index(n)); }
  // Every particle stays in the heap (an unscheduled one at +inf), as in HeapCalendar, so update() is
  // the only operation of an event.
  void reset(const std::vector<std::uint32_t>& ranks) {
    heap_.clear();
    handle_.clear();
    handle_.reserve(ranks.size());
    for (std::size_t i = 0; i < ranks.size(); ++i)
      handle_.push_back(heap_.push({never, static_cast<std::uint32_t>(i), ranks[i]}));
  }
  void push(std::size_t i, double t) { update(i, t); }
  void update(std::size_t i, double t) {
    const CalendarEntry old = *handle_[i];
    const CalendarEntry moved{t, old.particle, old.rank};
    // Later in time is lower priority: boost's decrease (the heap keeps its greatest on top).
    if (t < old.time) heap_.increase(handle_[i], moved);
    else if (t > old.time) heap_.decrease(handle_[i], moved);
  }
  void invalidate(std::size_t i) { update(i, never); }
  // The order is by (time, rank), which renumbering keeps: only the names and the handle table change.
  void renumber(const std::vector<std::uint32_t>& to) {
    std::vector<Handle> moved(handle_.size());
    for (std::size_t i = 0; i < handle_.size(); ++i) {
      CalendarEntry e = *handle_[i];
      e.particle = to[i];
      heap_.update(handle_[i], e); // same (time, rank): the entry stays where it is
      moved[to[i]] = handle_[i];
    }
    handle_.swap(moved);
  }
  [[nodiscard]] CalendarEntry top() const { return heap_.empty() ? CalendarEntry{} : heap_.top(); }
  CalendarEntry pop_next() {
    const CalendarEntry e = top();
    if (e.time != never) invalidate(e.particle);
    return e;
  }
  [[nodiscard]] std::size_t size() const { return handle_.size(); }
  [[nodiscard]] double time_of(std::size_t i) const { return (*handle_[i]).time; }
  // An estimate: boost's mutable heap keeps each entry in a list node (the entry, its index, two links)
  // and a pointer to it in its array, beside our handle.
  [[nodiscard]] std::size_t bytes() const {
    return handle_.capacity() * sizeof(Handle) +
           heap_.size() * (sizeof(CalendarEntry) + sizeof(std::size_t) + 3 * sizeof(void*));
  }

private:
  // boost's heaps put the greatest element on top: "greater" here means earlier (or equal time and
  // lower rank).
  struct Later {
    bool operator()(const CalendarEntry& a, const CalendarEntry& b) const { return b < a; }
  };
  using Heap = boost::heap::d_ary_heap<CalendarEntry, boost::heap::arity<4>, boost::heap::mutable_<true>,
                                       boost::heap::compare<Later>>;
  using Handle = Heap::handle_type;
  Heap heap_;
  std::vector<Handle> handle_;
};

static_assert(EventCalendar<BoostHeapCalendar>);

} // namespace bagnold::hard
