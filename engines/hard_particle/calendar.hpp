#pragma once
// The event calendar: which particle's event comes next. Every particle owns at most one scheduled
// event (its earliest predicted one); the calendar orders those times only, and the engine keeps what
// the events are. Ties are broken by each particle's rank, a fixed number of its own (by default its
// index) that renumbering the particles does not change, so every calendar pops the same order and the
// engine's pop order does not depend on where particles are stored (the engine ranks them by the
// caller's index and renumbers them when it re-sorts its storage).
//
// Interface (the EventCalendar concept), for particles 0 .. size()-1:
//   reset(n)         n particles, none scheduled, ranked by index;
//   reset(ranks)     ranks.size() particles, none scheduled, particle i ranked ranks[i] (distinct);
//   push(i, t)       schedule i at t (i not scheduled);
//   update(i, t)     move i's event to t (earlier or later);
//   invalidate(i)    i has no event;
//   renumber(to)     particle i becomes particle to[i] (a permutation), keeping its event and rank;
//   top()            the earliest entry {time, particle, rank}; time = +inf when nothing is scheduled;
//   pop_next()       top(), and invalidates it;
//   bytes()          the memory it holds.
// Implementations: HeapCalendar (indexed 4-ary heap, contiguous entries: O(log N) per operation),
// BucketCalendar (bucket_calendar.hpp: a near-future heap and time buckets), BoostHeapCalendar
// (boost_calendar.hpp) and ReferenceCalendar (a linear scan, obviously right, for tests).
#include <algorithm>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "engines/hard_particle/cache_aligned.hpp"

namespace bagnold::hard {

inline constexpr double never = std::numeric_limits<double>::infinity();

struct CalendarEntry {
  double time = never;
  std::uint32_t particle = 0;
  std::uint32_t rank = 0; // the tie-break (in the padding of the 16 bytes: no extra space)

  // Earlier first; equal times by rank.
  friend bool operator<(const CalendarEntry& a, const CalendarEntry& b) {
    return a.time < b.time || (a.time == b.time && a.rank < b.rank);
  }
  friend bool operator==(const CalendarEntry&, const CalendarEntry&) = default;
};

// Ranks 0 .. n-1: each particle ranked by its index (reset(n) of every calendar).
inline std::vector<std::uint32_t> ranks_by_index(std::size_t n) {
  std::vector<std::uint32_t> ranks(n);
  for (std::size_t i = 0; i < n; ++i) ranks[i] = static_cast<std::uint32_t>(i);
  return ranks;
}

template <class C>
concept EventCalendar = requires(C c, const C cc, std::size_t i, double t, const std::vector<std::uint32_t>& v) {
  c.reset(i);
  c.reset(v);
  c.renumber(v);
  c.push(i, t);
  c.update(i, t);
  c.invalidate(i);
  { cc.top() } -> std::same_as<CalendarEntry>;
  { c.pop_next() } -> std::same_as<CalendarEntry>;
  { cc.size() } -> std::convertible_to<std::size_t>;
  { cc.bytes() } -> std::convertible_to<std::size_t>;
};

// The entries after a heap's top.
struct Following {
  CalendarEntry second, third;
};

// The second and third entries of an Arity-ary min-heap of n entries, entry p at(p): among the root's
// children and the children of the least of them (a missing one at +inf).
template <std::size_t Arity, class At>
Following following_in_heap(std::size_t n, const At& at) {
  Following f;
  if (n < 2) return f;
  std::size_t b = 1;
  for (std::size_t c = 2; c <= Arity && c < n; ++c)
    if (at(c) < at(b)) b = c;
  f.second = at(b);
  for (std::size_t c = 1; c <= Arity && c < n; ++c)
    if (c != b && at(c) < f.third) f.third = at(c);
  for (std::size_t c = Arity * b + 1; c <= Arity * b + Arity && c < n; ++c)
    if (at(c) < f.third) f.third = at(c);
  return f;
}

// Indexed 4-ary min-heap on (time, rank). Every particle stays in the heap (an invalidated one at
// +inf), so update() is the only operation of the inner loop. Entries are stored by value in one
// contiguous array (16 bytes each, four children on one cache line) with each particle's position
// beside it; boost's mutable d_ary_heap reached its entries through handles, a pointer chase per
// comparison that dominated at large N. The order is total, so every heap pops the same sequence.
class HeapCalendar {
public:
  void reset(std::size_t n) { reset(ranks_by_index(n)); }
  void reset(const std::vector<std::uint32_t>& ranks) {
    const std::size_t n = ranks.size();
    heap_.assign(n + pad, CalendarEntry{});
    position_.resize(n);
    for (std::size_t i = 0; i < n; ++i) at(i) = {never, static_cast<std::uint32_t>(i), ranks[i]};
    // All at +inf: ordered by rank, which a sort makes a valid heap.
    std::sort(heap_.begin() + pad, heap_.end());
    for (std::size_t p = 0; p < n; ++p) position_[at(p).particle] = static_cast<std::uint32_t>(p);
  }
  void push(std::size_t i, double t) { update(i, t); }
  void update(std::size_t i, double t) {
    const std::uint32_t p = position_[i];
    const CalendarEntry old = at(p);
    if (t < old.time) sift_up(p, {t, old.particle, old.rank});
    else if (t > old.time) sift_down(p, {t, old.particle, old.rank});
  }
  // The heap's order is by (time, rank), which renumbering keeps: only the names change.
  void renumber(const std::vector<std::uint32_t>& to) {
    for (std::size_t p = 0; p < size(); ++p) {
      at(p).particle = to[at(p).particle];
      position_[at(p).particle] = static_cast<std::uint32_t>(p);
    }
  }
  void invalidate(std::size_t i) { update(i, never); }
  [[nodiscard]] CalendarEntry top() const { return size() == 0 ? CalendarEntry{} : at(0); }
  CalendarEntry pop_next() {
    const CalendarEntry e = top();
    if (e.time != never) invalidate(e.particle);
    return e;
  }
  [[nodiscard]] std::size_t size() const { return heap_.size() - pad; }
  [[nodiscard]] double time_of(std::size_t i) const { return at(position_[i]).time; }
  [[nodiscard]] std::size_t bytes() const {
    return heap_.capacity() * sizeof(CalendarEntry) + position_.capacity() * sizeof(std::uint32_t);
  }
  // The second and third entries (by time, rank): the next events if the top's moves later and nothing
  // earlier comes in, for prefetching ahead. Both lie among the root's children and the children of the
  // least of them, two cache lines that every sift passes through.
  [[nodiscard]] Following following() const {
    return following_in_heap<arity>(size(), [this](std::size_t p) -> const CalendarEntry& { return at(p); });
  }

private:
  static constexpr std::uint32_t arity = 4;
  // Entry p lives at heap_[p + pad] in a line-aligned block: the children 4p + 1 .. 4p + 4 then fill one
  // cache line exactly (unpadded they straddled two).
  static constexpr std::size_t pad = arity - 1;
  static constexpr std::uint32_t branchless_below = 16384; // children within the first 256 kB of entries
  // a < b (operator<) without short-circuit branches: both comparisons made, combined bitwise.
  static bool earlier(const CalendarEntry& a, const CalendarEntry& b) {
    return static_cast<bool>(static_cast<int>(a.time < b.time) |
                             (static_cast<int>(a.time == b.time) & static_cast<int>(a.rank < b.rank)));
  }
  CalendarEntry& at(std::size_t p) { return heap_[p + pad]; }
  [[nodiscard]] const CalendarEntry& at(std::size_t p) const { return heap_[p + pad]; }
  void place(std::uint32_t p, const CalendarEntry& e) {
    at(p) = e;
    position_[e.particle] = p;
  }
  void sift_up(std::uint32_t p, const CalendarEntry e) {
    while (p > 0) {
      const std::uint32_t parent = (p - 1) / arity;
      if (!(e < at(parent))) break;
      place(p, at(parent));
      p = parent;
    }
    place(p, e);
  }
  void sift_down(std::uint32_t p, const CalendarEntry e) {
    const auto n = static_cast<std::uint32_t>(size());
    for (;;) {
      const std::uint32_t first = arity * p + 1;
      if (first >= n) break;
      // The grandchildren, four adjacent lines, are asked for before the children are compared: the
      // next level's line is then on its way while this level decides (beyond the caches each level
      // was a miss waiting for the one before).
      // Only below the levels that stay cached (the first 4096 entries, 64 kB), where it costs more than
      // it saves.
      const std::size_t grand = static_cast<std::size_t>(arity) * first + 1;
      if (grand < n && grand >= 4096)
        for (std::size_t g = 0; g < arity; ++g) __builtin_prefetch(&at(grand + arity * g));
      std::uint32_t best = first;
      if (first + arity <= n && first < branchless_below) {
        // The least of four children without a branch on the data: which child wins is a coin toss that
        // a branch mispredicted about every other level. The order is total, so it is the same child.
        // Only in the cached levels: below them a correctly guessed branch lets the next level's load
        // start early, which a data dependence would not (calendar bench, N = 1e6).
        const std::uint32_t a = first + (earlier(at(first + 1), at(first)) ? 1u : 0u);
        const std::uint32_t b = first + 2 + (earlier(at(first + 3), at(first + 2)) ? 1u : 0u);
        best = earlier(at(b), at(a)) ? b : a;
      } else {
        const std::uint32_t last = first + arity < n ? first + arity : n;
        for (std::uint32_t c = first + 1; c < last; ++c)
          if (at(c) < at(best)) best = c;
      }
      if (!(at(best) < e)) break;
      place(p, at(best));
      p = best;
    }
    place(p, e);
  }
  using Entries = std::vector<CalendarEntry, CacheAligned<CalendarEntry>>;
  Entries heap_ = Entries(pad);
  std::vector<std::uint32_t> position_;
};

// Linear scan over all particles: the reference every calendar is tested against.
class ReferenceCalendar {
public:
  void reset(std::size_t n) { reset(ranks_by_index(n)); }
  void reset(const std::vector<std::uint32_t>& ranks) {
    times_.assign(ranks.size(), never);
    ranks_ = ranks;
  }
  void push(std::size_t i, double t) { times_[i] = t; }
  void update(std::size_t i, double t) { times_[i] = t; }
  void invalidate(std::size_t i) { times_[i] = never; }
  void renumber(const std::vector<std::uint32_t>& to) {
    std::vector<double> times(times_.size());
    std::vector<std::uint32_t> ranks(ranks_.size());
    for (std::size_t i = 0; i < times_.size(); ++i) {
      times[to[i]] = times_[i];
      ranks[to[i]] = ranks_[i];
    }
    times_.swap(times);
    ranks_.swap(ranks);
  }
  [[nodiscard]] CalendarEntry top() const {
    if (times_.empty()) return {};
    CalendarEntry best{times_[0], 0, ranks_[0]};
    for (std::size_t i = 1; i < times_.size(); ++i) {
      const CalendarEntry e{times_[i], static_cast<std::uint32_t>(i), ranks_[i]};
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
  [[nodiscard]] std::size_t bytes() const {
    return times_.capacity() * sizeof(double) + ranks_.capacity() * sizeof(std::uint32_t);
  }

private:
  std::vector<double> times_;
  std::vector<std::uint32_t> ranks_;
};

static_assert(EventCalendar<HeapCalendar>);
static_assert(EventCalendar<ReferenceCalendar>);

} // namespace bagnold::hard
