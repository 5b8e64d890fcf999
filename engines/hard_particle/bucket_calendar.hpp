#pragma once
// The event calendar in two levels, for states beyond the caches: a small indexed heap holds the events of
// the near future, and the later ones wait in time buckets, unsorted. It satisfies the EventCalendar
// concept of calendar.hpp and pops exactly the order of HeapCalendar and of the reference calendar
// (tests/unit/test_hard_calendar.cpp replays the same streams on all of them).
//
// Why: HeapCalendar keeps every particle in one heap, and at N = 1e6 (16 MB of entries) an update walks
// its lower levels through memory, each level's line a miss that waits for the one above. Here an update
// reads the particle's slot and appends to one bucket (independent accesses), or moves an entry within
// the near heap, which stays cached; a bucket's entries are put into the heap only when the calendar
// reaches its time, together, so that their misses overlap.
//
// The order is exactly (time, rank): bucket k holds times t with floor((t - origin) / width) = k, a
// function that never decreases with t, so every entry of a later bucket is later than every entry of an
// earlier one, and equal times share a bucket and meet in the heap.
//
// Buckets hold records {time, particle, rank} that are never removed one by one: a record is live while
// its particle's slot still says "waiting in a bucket" with the record's time; an update leaves the old
// record behind, and the bucket drops it when it is emptied into the heap. An epoch's buckets sit in
// an array by index, their records in chunks of one pool; later times go to an overflow list,
// redistributed (with a fresh origin and width) when the epoch's buckets have been used up.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engines/hard_particle/calendar.hpp"

namespace bagnold::hard {

class BucketCalendar {
public:
  // Entries the near heap should hold about: a bucket's records then fill the heap together, so that
  // the reads of their slots overlap, an epoch has few enough buckets (twice the entries over this) that
  // the ends where updates append stay cached, and the heap (16 kB) stays in the second-level cache.
  // Engine at N = 1e6, solo runs: 64 a bucket 3.5-3.7e5 collisions/s, 256 3.8e5, 1024 3.9e5, HeapCalendar
  // 3.2-3.3e5; time-sliced against HeapCalendar, 1024 1.117 and 4096 1.114 (docs/hard-engine.md).
  static constexpr double default_per_bucket = 1024.0;
  explicit BucketCalendar(double per_bucket = default_per_bucket) : per_bucket_(per_bucket) {}
  void reset(std::size_t n) { reset(ranks_by_index(n)); }
  void reset(const std::vector<std::uint32_t>& ranks) {
    slot_.resize(ranks.size());
    idle_ = CalendarEntry{};
    for (std::size_t i = 0; i < ranks.size(); ++i) {
      slot_[i] = {never, none, ranks[i]};
      if (i == 0 || ranks[i] < idle_.rank) idle_ = {never, static_cast<std::uint32_t>(i), ranks[i]};
    }
    heap_.clear();
    for (Bucket& b : buckets_) release(b);
    overflow_.clear();
    in_buckets_ = 0;
    scheduled_ = 0;
    // No origin yet: every first push goes to the overflow, and the first refill places them.
    calibrated_ = false;
  }
  void push(std::size_t i, double t) { update(i, t); }
  void update(std::size_t i, double t) {
    Slot& s = slot_[i];
    if (t == s.time) return;
    const bool was_scheduled = s.time != never;
    const auto p = static_cast<std::uint32_t>(i);
    if (s.where < in_bucket) { // in the heap
      if (t != never && calibrated_ && bucket_of(t) <= current_) {
        move_in_heap(s.where, t);
        return;
      }
      remove_from_heap(s.where);
    }
    s.time = t;
    if (t == never) {
      s.where = none;
      --scheduled_;
    } else {
      if (!was_scheduled) ++scheduled_;
      place(p, s);
    }
  }
  void invalidate(std::size_t i) { update(i, never); }
  // The order is by (time, rank), which renumbering keeps: only the names change, in the slots, the heap
  // and every record (the dead ones too, so that they stay recognisably dead).
  void renumber(const std::vector<std::uint32_t>& to) {
    std::vector<Slot> slot(slot_.size());
    for (std::size_t i = 0; i < slot_.size(); ++i) slot[to[i]] = slot_[i];
    slot_.swap(slot);
    for (auto& e : heap_) e.particle = to[e.particle];
    for (const Bucket& b : buckets_) for_each_record(b, [&to](CalendarEntry& e) { e.particle = to[e.particle]; });
    for (auto& e : overflow_) e.particle = to[e.particle];
    if (!slot_.empty()) idle_.particle = to[idle_.particle];
  }
  // Moves on to the next bucket when the near heap is empty (a change of representation only, hence
  // const with mutable members).
  [[nodiscard]] CalendarEntry top() const {
    if (heap_.empty()) refill();
    return heap_.empty() ? idle_ : heap_[0];
  }
  CalendarEntry pop_next() {
    const CalendarEntry e = top();
    if (e.time != never) invalidate(e.particle);
    return e;
  }
  [[nodiscard]] std::size_t size() const { return slot_.size(); }
  [[nodiscard]] double time_of(std::size_t i) const { return slot_[i].time; }
  // The second and third entries, as HeapCalendar::following (for prefetching ahead), from the near heap
  // only (as it stands after top()): when that holds fewer, the missing ones are at +inf.
  [[nodiscard]] Following following() const {
    return following_in_heap<arity>(heap_.size(), [this](std::size_t p) -> const CalendarEntry& { return heap_[p]; });
  }
  // The particle's slot, which its next update reads first: the engine reads it ahead, with the
  // particle's other records, when it guesses the next events.
  [[nodiscard]] const void* slot_address(std::size_t i) const { return &slot_[i]; }
  // Memory held (capacities), for the engine's bytes per particle.
  [[nodiscard]] std::size_t bytes() const {
    return slot_.capacity() * sizeof(Slot) + (heap_.capacity() + overflow_.capacity()) * sizeof(CalendarEntry) +
           chunks_.capacity() * sizeof(Chunk) + next_chunk_.capacity() * sizeof(std::uint32_t) +
           buckets_.capacity() * sizeof(Bucket);
  }
  // Entries now in the near heap, in the buckets' records (live and dead) and in the overflow: for tests
  // and benchmarks.
  struct Occupancy {
    std::size_t heap, buckets, overflow;
  };
  [[nodiscard]] Occupancy occupancy() const { return {heap_.size(), in_buckets_, overflow_.size()}; }

private:
  static constexpr std::size_t arity = 4;
  // Where a particle's event is: a heap position below in_bucket, or waiting in a bucket or the overflow,
  // or none (not scheduled).
  static constexpr std::uint32_t in_bucket = 0xfffffffe;
  static constexpr std::uint32_t none = 0xffffffff;
  struct Slot {
    double time;
    std::uint32_t where;
    std::uint32_t rank;
  };
  static constexpr std::uint32_t chunk_size = 64; // records (1 kB)
  static constexpr std::uint32_t no_chunk = 0xffffffff;
  struct Chunk {
    CalendarEntry record[chunk_size];
  };
  struct Bucket {
    std::uint32_t first = no_chunk, last = no_chunk;
    std::uint32_t size = 0; // records, live and dead
  };

  [[nodiscard]] double bucket_of(double t) const { return std::floor((t - origin_) * inverse_width_); }

  // A scheduled particle whose slot is not in the heap: into the heap, a bucket or the overflow.
  void place(std::uint32_t p, Slot& s) const {
    const CalendarEntry e{s.time, p, s.rank};
    if (!calibrated_) {
      s.where = in_bucket;
      overflow_.push_back(e);
      return;
    }
    const double k = bucket_of(s.time);
    if (k <= current_) {
      insert_into_heap(e);
    } else if (k < epoch_end_) {
      s.where = in_bucket;
      append(buckets_[static_cast<std::size_t>(k)], e);
      ++in_buckets_;
    } else {
      s.where = in_bucket;
      overflow_.push_back(e);
    }
  }

  // Live: the particle still waits in a bucket at exactly this time (not moved since, nor already taken
  // from another record of the same time).
  [[nodiscard]] bool live(const CalendarEntry& e) const {
    const Slot& s = slot_[e.particle];
    return s.where == in_bucket && s.time == e.time;
  }

  // The heap is empty: move on bucket by bucket until one holds a live record (or nothing is scheduled).
  void refill() const {
    while (heap_.empty() && scheduled_ > 0) {
      // Past the epoch's last bucket (or nothing left in them): every live record is in the overflow.
      if (!calibrated_ || in_buckets_ == 0 || current_ + 1.0 >= epoch_end_) {
        if (!recalibrate()) return; // nothing live: cannot be while scheduled_ > 0
        continue;
      }
      current_ += 1.0;
      Bucket& bucket = buckets_[static_cast<std::size_t>(current_)];
      in_buckets_ -= bucket.size;
      for_each_record(bucket, [this](const CalendarEntry& e) {
        if (live(e)) insert_into_heap(e);
      });
      release(bucket);
    }
  }

  // Every live record is in the overflow (the buckets are empty): a new origin at the earliest time, a width
  // that puts about per_bucket entries into each of the first buckets, and the records redistributed.
  bool recalibrate() const {
    // The buckets' dead records go too (when in_buckets_ is 0 there are none).
    std::vector<CalendarEntry> records;
    records.swap(overflow_);
    for (Bucket& b : buckets_) {
      for_each_record(b, [&records](const CalendarEntry& e) { records.push_back(e); });
      release(b);
    }
    in_buckets_ = 0;
    std::erase_if(records, [this](const CalendarEntry& e) { return !live(e); });
    if (records.empty()) return false;
    // Buckets for about twice the live entries at per_bucket each.
    const auto buckets =
        std::max<std::size_t>(16, static_cast<std::size_t>(2.0 * static_cast<double>(records.size()) / per_bucket_));
    buckets_.resize(buckets);
    // The width from the spread of the earliest entries: the q-th earliest of them lies about
    // q / per_bucket buckets from the origin.
    const std::size_t q = std::min<std::size_t>(records.size() - 1, 16 * static_cast<std::size_t>(per_bucket_));
    // On the records themselves, not on a copy of their times: the copy was a fresh 8 bytes a particle
    // each epoch (pages the kernel zeroes on first touch). The records' order changes, which changes
    // nothing: the heap orders by (time, rank), and a particle's duplicates are told apart by its slot.
    const auto by_time = [](const CalendarEntry& a, const CalendarEntry& b) { return a.time < b.time; };
    std::nth_element(records.begin(), records.begin() + static_cast<std::ptrdiff_t>(q), records.end(), by_time);
    const double t_q = records[q].time;
    const double earliest =
        std::min_element(records.begin(), records.begin() + static_cast<std::ptrdiff_t>(q) + 1, by_time)->time;
    double width = (t_q - earliest) * per_bucket_ / static_cast<double>(std::max<std::size_t>(q, 1));
    // All tied (or one entry): any width holds them in one bucket.
    if (!(width > 0.0) || !std::isfinite(width)) width = std::max(std::abs(earliest), 1.0);
    origin_ = earliest;
    inverse_width_ = 1.0 / width;
    current_ = 0.0; // bucket_of(earliest) = 0: the earliest goes straight into the heap
    epoch_end_ = static_cast<double>(buckets);
    calibrated_ = true;
    for (const CalendarEntry& e : records) {
      Slot& s = slot_[e.particle];
      if (!live(e)) continue; // a second record of the same time, already placed
      s.where = none;         // so that place() sees it as not yet anywhere
      place(e.particle, s);
    }
    return true;
  }

  // A bucket's records, in chunks of one pool linked bucket by bucket: a drained bucket's chunks go back
  // to the pool, so that the memory follows the records held now (with a vector per bucket it followed
  // each bucket's largest fill: 119 bytes per particle at N = 1e5 instead of about 40).
  void append(Bucket& b, const CalendarEntry& e) const {
    const std::uint32_t fill = b.size % chunk_size;
    if (fill == 0) {
      const std::uint32_t c = new_chunk();
      if (b.size == 0) b.first = c;
      else next_chunk_[b.last] = c;
      b.last = c;
    }
    chunks_[b.last].record[fill] = e;
    ++b.size;
  }
  std::uint32_t new_chunk() const {
    std::uint32_t c = free_chunk_;
    if (c != no_chunk) {
      free_chunk_ = next_chunk_[c];
    } else {
      c = static_cast<std::uint32_t>(chunks_.size());
      chunks_.emplace_back();
      next_chunk_.push_back(no_chunk);
    }
    next_chunk_[c] = no_chunk;
    return c;
  }
  template <class F>
  void for_each_record(const Bucket& b, F&& f) const {
    std::uint32_t left = b.size;
    for (std::uint32_t c = b.first; left > 0; c = next_chunk_[c]) {
      const std::uint32_t m = std::min(left, chunk_size);
      for (std::uint32_t k = 0; k < m; ++k) f(chunks_[c].record[k]);
      left -= m;
    }
  }
  void release(Bucket& b) const {
    if (b.size > 0) {
      next_chunk_[b.last] = free_chunk_;
      free_chunk_ = b.first;
    }
    b = Bucket{};
  }

  // The indexed heap of the near future (positions in the slots).
  void set(std::size_t p, const CalendarEntry& e) const {
    heap_[p] = e;
    slot_[e.particle].where = static_cast<std::uint32_t>(p);
  }
  void insert_into_heap(const CalendarEntry& e) const {
    heap_.push_back(e);
    sift_up(heap_.size() - 1, e);
  }
  void remove_from_heap(std::size_t p) const {
    const CalendarEntry last = heap_.back();
    heap_.pop_back();
    if (p == heap_.size()) return;
    if (last < heap_[p]) sift_up(p, last);
    else sift_down(p, last);
  }
  void move_in_heap(std::size_t p, double t) const {
    CalendarEntry e = heap_[p];
    const bool earlier = t < e.time;
    e.time = t;
    slot_[e.particle].time = t;
    if (earlier) sift_up(p, e);
    else sift_down(p, e);
  }
  void sift_up(std::size_t p, const CalendarEntry& e) const {
    while (p > 0) {
      const std::size_t parent = (p - 1) / arity;
      if (!(e < heap_[parent])) break;
      set(p, heap_[parent]);
      p = parent;
    }
    set(p, e);
  }
  void sift_down(std::size_t p, const CalendarEntry& e) const {
    const std::size_t n = heap_.size();
    for (;;) {
      const std::size_t first = arity * p + 1;
      if (first >= n) break;
      std::size_t best = first;
      const std::size_t last = std::min(first + arity, n);
      for (std::size_t c = first + 1; c < last; ++c)
        if (heap_[c] < heap_[best]) best = c;
      if (!(heap_[best] < e)) break;
      set(p, heap_[best]);
      p = best;
    }
    set(p, e);
  }

  double per_bucket_;
  // Mutable: top() may empty a bucket into the heap or recalibrate (the calendar's contents stay).
  mutable std::vector<Slot> slot_;
  mutable std::vector<CalendarEntry> heap_;
  mutable std::vector<Bucket> buckets_; // the epoch's buckets 0 .. epoch_end_ - 1
  mutable std::vector<Chunk> chunks_;
  mutable std::vector<std::uint32_t> next_chunk_; // the bucket's next chunk, or the pool's next free one
  mutable std::uint32_t free_chunk_ = no_chunk;
  mutable std::vector<CalendarEntry> overflow_;
  mutable std::size_t in_buckets_ = 0; // records in the buckets, live and dead
  std::size_t scheduled_ = 0;          // particles with a finite time
  // top() when nothing is scheduled: +inf and the particle of the least rank, as HeapCalendar's (whose
  // unscheduled particles all wait at +inf, ordered by rank).
  CalendarEntry idle_;
  mutable bool calibrated_ = false;
  mutable double origin_ = 0.0;
  mutable double inverse_width_ = 1.0;
  mutable double current_ = 0.0;   // the heap holds every scheduled particle of bucket current_ or earlier
  mutable double epoch_end_ = 0.0; // buckets current_ + 1 .. epoch_end_ - 1; later times overflow
};

static_assert(EventCalendar<BucketCalendar>);

} // namespace bagnold::hard
