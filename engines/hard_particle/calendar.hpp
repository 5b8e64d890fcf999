#pragma once
// The event calendar: which particle's event comes next. Every particle owns at most one scheduled
// event (its earliest predicted one); the calendar orders those times only, and the engine keeps what
// the events are. Ties are broken by the smaller particle index, so every calendar pops the same order.
//
// Interface (the EventCalendar concept), for particles 0 .. size()-1:
//   reset(n)         n particles, none scheduled;
//   push(i, t)       schedule i at t (i not scheduled);
//   update(i, t)     move i's event to t (earlier or later);
//   invalidate(i)    i has no event;
//   top()            the earliest entry {time, particle}; time = +inf when nothing is scheduled;
//   pop_next()       top(), and invalidates it.
// Implementations: HeapCalendar (boost::heap::d_ary_heap, arity 4, mutable handles: O(log N) per
// operation; DESIGN 4 measured it the fastest Boost heap at N <= 1e5) and ReferenceCalendar (a linear
// scan, obviously right, for tests).
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

// boost::heap::d_ary_heap: mutable handles let an event move in O(log N) without lazy deletion.
#include <boost/heap/d_ary_heap.hpp>

namespace bagnold::hard {

inline constexpr double never = std::numeric_limits<double>::infinity();

struct CalendarEntry {
  double time = never;
  std::uint32_t particle = 0;

  // Earlier first; equal times by particle index.
  friend bool operator<(const CalendarEntry& a, const CalendarEntry& b) {
    return a.time < b.time || (a.time == b.time && a.particle < b.particle);
  }
  friend bool operator==(const CalendarEntry&, const CalendarEntry&) = default;
};

template <class C>
concept EventCalendar = requires(C c, const C cc, std::size_t i, double t) {
  c.reset(i);
  c.push(i, t);
  c.update(i, t);
  c.invalidate(i);
  { cc.top() } -> std::same_as<CalendarEntry>;
  { c.pop_next() } -> std::same_as<CalendarEntry>;
  { cc.size() } -> std::convertible_to<std::size_t>;
};

// Binary-heap-like 4-ary heap. Every particle stays in the heap (an invalidated one at +inf), so a
// handle is made once per particle and update() is the only operation of the inner loop.
class HeapCalendar {
public:
  void reset(std::size_t n) {
    heap_.clear();
    handles_.clear();
    handles_.reserve(n);
    for (std::size_t i = 0; i < n; ++i) handles_.push_back(heap_.push({never, static_cast<std::uint32_t>(i)}));
  }
  void push(std::size_t i, double t) { update(i, t); }
  void update(std::size_t i, double t) {
    const auto& h = handles_[i];
    const double old = (*h).time;
    const CalendarEntry moved{t, static_cast<std::uint32_t>(i)};
    // d_ary_heap is a max-heap on its comparator; Later makes it a min-heap on time, so an earlier
    // time is an 'increase'.
    if (t < old) heap_.increase(h, moved);
    else if (t > old) heap_.decrease(h, moved);
  }
  void invalidate(std::size_t i) { update(i, never); }
  [[nodiscard]] CalendarEntry top() const { return heap_.top(); }
  CalendarEntry pop_next() {
    const CalendarEntry e = heap_.top();
    if (e.time != never) invalidate(e.particle);
    return e;
  }
  [[nodiscard]] std::size_t size() const { return handles_.size(); }
  [[nodiscard]] double time_of(std::size_t i) const { return (*handles_[i]).time; }

private:
  struct Later {
    bool operator()(const CalendarEntry& a, const CalendarEntry& b) const { return b < a; }
  };
  using Heap = boost::heap::d_ary_heap<CalendarEntry, boost::heap::arity<4>, boost::heap::mutable_<true>,
                                       boost::heap::compare<Later>>;
  Heap heap_;
  std::vector<Heap::handle_type> handles_;
};

// Linear scan over all particles: the reference every calendar is tested against.
class ReferenceCalendar {
public:
  void reset(std::size_t n) { times_.assign(n, never); }
  void push(std::size_t i, double t) { times_[i] = t; }
  void update(std::size_t i, double t) { times_[i] = t; }
  void invalidate(std::size_t i) { times_[i] = never; }
  [[nodiscard]] CalendarEntry top() const {
    CalendarEntry best{never, 0};
    for (std::size_t i = 0; i < times_.size(); ++i) {
      const CalendarEntry e{times_[i], static_cast<std::uint32_t>(i)};
      if (e < best) best = e;
    }
    return best;
  }
  CalendarEntry pop_next() {
    const CalendarEntry e = top();
    if (e.time != never) invalidate(e.particle);
    return e;
  }
  [[nodiscard]] std::size_t size() const { return times_.size(); }
  [[nodiscard]] double time_of(std::size_t i) const { return times_[i]; }

private:
  std::vector<double> times_;
};

static_assert(EventCalendar<HeapCalendar>);
static_assert(EventCalendar<ReferenceCalendar>);

} // namespace bagnold::hard
