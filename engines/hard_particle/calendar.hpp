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
// Implementations: HeapCalendar (indexed 4-ary heap, contiguous entries: O(log N) per operation) and ReferenceCalendar (a linear
// scan, obviously right, for tests).
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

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

// Indexed 4-ary min-heap on (time, particle). Every particle stays in the heap (an invalidated one at
// +inf), so update() is the only operation of the inner loop. Entries are stored by value in one
// contiguous array (16 bytes each, four children on one cache line) with each particle's position
// beside it; boost's mutable d_ary_heap reached its entries through handles, a pointer chase per
// comparison that dominated at large N. The order is total, so every heap pops the same sequence.
class HeapCalendar {
public:
  void reset(std::size_t n) {
    heap_.resize(n);
    position_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      heap_[i] = {never, static_cast<std::uint32_t>(i)};
      position_[i] = static_cast<std::uint32_t>(i);
    }
  }
  void push(std::size_t i, double t) { update(i, t); }
  void update(std::size_t i, double t) {
    const std::uint32_t p = position_[i];
    const double old = heap_[p].time;
    if (t < old) sift_up(p, {t, static_cast<std::uint32_t>(i)});
    else if (t > old) sift_down(p, {t, static_cast<std::uint32_t>(i)});
  }
  void invalidate(std::size_t i) { update(i, never); }
  [[nodiscard]] CalendarEntry top() const { return heap_.empty() ? CalendarEntry{} : heap_[0]; }
  CalendarEntry pop_next() {
    const CalendarEntry e = top();
    if (e.time != never) invalidate(e.particle);
    return e;
  }
  [[nodiscard]] std::size_t size() const { return heap_.size(); }
  [[nodiscard]] double time_of(std::size_t i) const { return heap_[position_[i]].time; }

private:
  static constexpr std::uint32_t arity = 4;
  void place(std::uint32_t p, const CalendarEntry& e) {
    heap_[p] = e;
    position_[e.particle] = p;
  }
  void sift_up(std::uint32_t p, const CalendarEntry e) {
    while (p > 0) {
      const std::uint32_t parent = (p - 1) / arity;
      if (!(e < heap_[parent])) break;
      place(p, heap_[parent]);
      p = parent;
    }
    place(p, e);
  }
  void sift_down(std::uint32_t p, const CalendarEntry e) {
    const auto n = static_cast<std::uint32_t>(heap_.size());
    for (;;) {
      const std::uint32_t first = arity * p + 1;
      if (first >= n) break;
      std::uint32_t best = first;
      const std::uint32_t last = first + arity < n ? first + arity : n;
      for (std::uint32_t c = first + 1; c < last; ++c)
        if (heap_[c] < heap_[best]) best = c;
      if (!(heap_[best] < e)) break;
      place(p, heap_[best]);
      p = best;
    }
    place(p, e);
  }
  std::vector<CalendarEntry> heap_;
  std::vector<std::uint32_t> position_;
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
