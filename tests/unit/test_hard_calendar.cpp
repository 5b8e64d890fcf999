// Every calendar (HeapCalendar, the engine's; BoostHeapCalendar, on boost::heap) against the brute-force
// reference calendar on the same random event streams (the DynamO habit, STYLE.md): identical pop order,
// including ties and invalidated particles.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "engines/hard_particle/boost_calendar.hpp"
#include "engines/hard_particle/bucket_calendar.hpp"
#include "engines/hard_particle/calendar.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
using namespace bagnold::hard;

namespace {

// BucketCalendar with a few entries a bucket, so that streams of a few hundred particles go through its
// buckets, its overflow and many recalibrations (with the default, 1024 a bucket, they would stay in its
// near heap).
struct FineBucketCalendar : BucketCalendar {
  FineBucketCalendar() : BucketCalendar(4.0) {}
};

enum class Op { push_or_update, invalidate, pop, renumber };

struct Step {
  Op op;
  std::size_t particle;
  double time;
};

// A stream like the engine's: mostly pops followed by re-scheduling of one or two particles at later
// times, plus random updates (earlier and later), invalidations and exact ties (times on a coarse grid).
std::vector<Step> random_stream(std::size_t n, std::size_t steps, std::uint64_t seed, bool coarse_times) {
  test::TestRandom rng(seed);
  std::vector<Step> s;
  double now = 0.0;
  for (std::size_t k = 0; k < steps; ++k) {
    const double u = rng.uniform();
    const std::size_t i = static_cast<std::size_t>(rng.uniform() * static_cast<double>(n)) % n;
    double t = now + -std::log(1.0 - rng.uniform());
    if (coarse_times) t = std::floor(t * 4.0) / 4.0;
    if (u < 0.4) s.push_back({Op::pop, 0, 0.0});
    else if (u < 0.9) s.push_back({Op::push_or_update, i, t});
    else if (u < 0.999) s.push_back({Op::invalidate, i, 0.0});
    else s.push_back({Op::renumber, 0, rng.uniform()}); // time: the seed of the permutation
    now += 0.01;
  }
  return s;
}

// A random permutation of 0 .. n-1 (Fisher-Yates).
std::vector<std::uint32_t> permutation(std::size_t n, std::uint64_t seed) {
  test::TestRandom rng(seed);
  std::vector<std::uint32_t> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint32_t>(i);
  for (std::size_t i = n; i > 1; --i) std::swap(p[i - 1], p[static_cast<std::size_t>(rng.uniform() * i) % i]);
  return p;
}

// Replays a stream on particles ranked by `ranks`. Steps name particles by rank-independent labels
// 0 .. n-1; renumber steps rename the calendar's particles at random, and the replay keeps the map from
// labels to the present names, so every calendar sees the same events under different names. Returns
// the pops as {time, label, rank}.
template <class Calendar>
std::vector<CalendarEntry> replay(const std::vector<Step>& stream, const std::vector<std::uint32_t>& ranks) {
  const std::size_t n = ranks.size();
  Calendar c;
  c.reset(ranks);
  std::vector<std::uint32_t> name(n), label(n); // label -> present name, and back
  for (std::size_t i = 0; i < n; ++i) name[i] = label[i] = static_cast<std::uint32_t>(i);
  std::vector<bool> scheduled(n, false); // by label
  std::vector<CalendarEntry> popped;
  auto record = [&](CalendarEntry e) {
    e.particle = label[e.particle];
    popped.push_back(e);
  };
  for (const Step& s : stream) {
    switch (s.op) {
    case Op::push_or_update:
      if (scheduled[s.particle]) c.update(name[s.particle], s.time);
      else c.push(name[s.particle], s.time);
      scheduled[s.particle] = true;
      break;
    case Op::invalidate:
      c.invalidate(name[s.particle]);
      scheduled[s.particle] = false;
      break;
    case Op::pop: {
      const CalendarEntry top = c.top();
      const CalendarEntry e = c.pop_next();
      REQUIRE(top == e);
      if (e.time != never) scheduled[label[e.particle]] = false;
      record(e);
      break;
    }
    case Op::renumber: {
      const std::vector<std::uint32_t> to = permutation(n, static_cast<std::uint64_t>(s.time * 1e9));
      c.renumber(to);
      for (std::size_t l = 0; l < n; ++l) {
        name[l] = to[name[l]];
        label[name[l]] = static_cast<std::uint32_t>(l);
      }
      break;
    }
    }
  }
  // Drain.
  for (CalendarEntry e = c.pop_next(); e.time != never; e = c.pop_next()) record(e);
  REQUIRE(c.top().time == never);
  return popped;
}

} // namespace

TEMPLATE_TEST_CASE("calendar pops the same order as the reference calendar", "[hard][calendar]", HeapCalendar,
                   BucketCalendar, FineBucketCalendar, BoostHeapCalendar) {
  static_assert(EventCalendar<TestType>);
  const bool coarse = GENERATE(false, true);
  const std::size_t n = GENERATE(1, 2, 7, 100, 1000);
  const bool ranked = GENERATE(false, true); // ranks: the index, or a permutation of it
  const auto stream = random_stream(n, 20000, 7 + n, coarse);
  std::vector<std::uint32_t> ranks = permutation(n, ranked ? 99 + n : 0);
  if (!ranked) std::sort(ranks.begin(), ranks.end());
  const auto expected = replay<ReferenceCalendar>(stream, ranks);
  const auto got = replay<TestType>(stream, ranks);
  REQUIRE(got.size() == expected.size());
  for (std::size_t k = 0; k < got.size(); ++k) {
    INFO("pop " << k);
    REQUIRE(got[k] == expected[k]);
  }
}

TEMPLATE_TEST_CASE("calendar basics: empty, ties by particle index, earlier and later updates", "[hard][calendar]",
                   HeapCalendar, BucketCalendar, FineBucketCalendar, BoostHeapCalendar, ReferenceCalendar) {
  TestType c;
  c.reset(5);
  REQUIRE(c.size() == 5);
  REQUIRE(c.top().time == never);
  REQUIRE(c.pop_next().time == never);
  c.push(3, 2.0);
  c.push(1, 2.0);
  c.push(4, 5.0);
  REQUIRE(c.top() == CalendarEntry{2.0, 1, 1});
  c.update(4, 1.0); // earlier
  REQUIRE(c.pop_next() == CalendarEntry{1.0, 4, 4});
  c.update(1, 3.0); // later
  REQUIRE(c.pop_next() == CalendarEntry{2.0, 3, 3});
  c.invalidate(1);
  REQUIRE(c.top().time == never);
  REQUIRE(c.time_of(1) == never);
}

TEMPLATE_TEST_CASE("calendar ties by rank and keeps events and ranks through a renumbering", "[hard][calendar]",
                   HeapCalendar, BucketCalendar, FineBucketCalendar, BoostHeapCalendar, ReferenceCalendar) {
  TestType c;
  c.reset(std::vector<std::uint32_t>{4, 2, 0, 3, 1}); // particle 2 ranks first, then 4, 1, 3, 0
  c.push(0, 2.0);
  c.push(1, 2.0);
  c.push(3, 2.0);
  c.push(4, 1.0);
  REQUIRE(c.top() == CalendarEntry{1.0, 4, 1});
  REQUIRE(c.pop_next() == CalendarEntry{1.0, 4, 1});
  REQUIRE(c.top() == CalendarEntry{2.0, 1, 2});          // rank 2 before ranks 3 and 4
  c.renumber(std::vector<std::uint32_t>{3, 0, 4, 1, 2}); // 0 -> 3, 1 -> 0, 2 -> 4, 3 -> 1, 4 -> 2
  REQUIRE(c.time_of(0) == 2.0);
  REQUIRE(c.time_of(2) == never);
  REQUIRE(c.pop_next() == CalendarEntry{2.0, 0, 2});
  REQUIRE(c.pop_next() == CalendarEntry{2.0, 1, 3});
  REQUIRE(c.pop_next() == CalendarEntry{2.0, 3, 4});
  REQUIRE(c.top().time == never);
  c.update(4, 0.5); // the old particle 2, rank 0
  REQUIRE(c.pop_next() == CalendarEntry{0.5, 4, 0});
}

// The two levels of BucketCalendar at work: most entries wait in the buckets or in the overflow (later
// than the epoch's buckets), only the near future is in the heap, and the pops still follow the reference
// through many recalibrations, with ties across the whole stream, entries far in the future and updates
// to times before the current bucket.
TEST_CASE("BucketCalendar keeps the far future out of its heap and pops in order", "[hard][calendar]") {
  const std::size_t n = 5000;
  test::TestRandom rng(17);
  BucketCalendar buckets(64.0);
  ReferenceCalendar reference;
  buckets.reset(n);
  reference.reset(n);
  const auto schedule = [&](std::size_t i, double t) {
    buckets.update(i, t);
    reference.update(i, t);
  };
  for (std::size_t i = 0; i < n; ++i)
    schedule(i, i % 10 == 0 ? 1e6 + static_cast<double>(i % 3) : 10.0 * rng.uniform());
  std::size_t most_in_heap = 0, most_in_buckets = 0, most_in_overflow = 0;
  double heap_sum = 0.0, observed = 0.0;
  double now = 0.0;
  for (std::size_t k = 0; k < 40000; ++k) {
    const CalendarEntry expected = reference.pop_next();
    const CalendarEntry got = buckets.pop_next();
    INFO("pop " << k);
    REQUIRE(got == expected);
    now = got.time;
    const auto o = buckets.occupancy();
    if (k > 100) {
      most_in_heap = std::max(most_in_heap, o.heap);
      heap_sum += static_cast<double>(o.heap);
      observed += 1.0;
      most_in_buckets = std::max(most_in_buckets, o.buckets);
      most_in_overflow = std::max(most_in_overflow, o.overflow);
    }
    // Reschedule on a coarse grid (exact ties), now and then to the present instant or far later.
    const double u = rng.uniform();
    double t = now + std::floor(8.0 * -std::log(1.0 - rng.uniform())) / 8.0;
    if (u < 0.02) t = now;
    else if (u < 0.03) t = now + 1e5;
    schedule(got.particle, t);
    if (u > 0.9) schedule(static_cast<std::size_t>(rng.uniform() * n) % n, now + rng.uniform());
  }
  // The heap held the near future only (a few buckets' worth: the times on a grid of 1/8 crowd some
  // buckets), the buckets most of the rest, the overflow the far future.
  CAPTURE(most_in_heap, heap_sum / observed);
  REQUIRE(heap_sum / observed < static_cast<double>(n) / 10.0);
  REQUIRE(most_in_heap < n / 4);
  REQUIRE(most_in_buckets > n / 2);
  REQUIRE(most_in_overflow > n / 20);
  // Drained, through the entries 1e5 and 1e6 later as well.
  for (CalendarEntry e = reference.pop_next(); e.time != never; e = reference.pop_next())
    REQUIRE(buckets.pop_next() == e);
  REQUIRE(buckets.top().time == never);
  REQUIRE(now < 1e5);
}

// The look-ahead's guess (the engine reads the next events' records early): the second and third
// entries by (time, rank). The reference: the same calendar, copied, its top taken off in turn; once
// only unscheduled particles are left (at +inf, which a top's invalidation does not move), the guess
// need only say +inf.
TEST_CASE("HeapCalendar::following() names the second and third entries", "[hard][calendar]") {
  const std::size_t n = GENERATE(2, 3, 5, 100, 1000);
  test::TestRandom rng(5 + n);
  HeapCalendar c;
  c.reset(permutation(n, 17 + n));
  for (int round = 0; round < 200; ++round) {
    for (int k = 0; k < 20; ++k) {
      const std::size_t i = static_cast<std::size_t>(rng.uniform() * static_cast<double>(n)) % n;
      if (rng.uniform() < 0.2) c.invalidate(i);
      else c.update(i, std::floor(rng.uniform() * 8.0) / 4.0); // exact ties
    }
    HeapCalendar copy = c;
    std::vector<CalendarEntry> order;
    for (std::size_t k = 0; k < 3; ++k) {
      const CalendarEntry e = copy.top();
      if (k >= n || e.time == never) {
        order.push_back({});
      } else {
        order.push_back(e);
        copy.invalidate(e.particle);
      }
    }
    const Following f = c.following();
    INFO("round " << round);
    REQUIRE(f.second.time == order[1].time);
    if (order[1].time != never) REQUIRE(f.second == order[1]);
    REQUIRE(f.third.time == order[2].time);
    if (order[2].time != never) REQUIRE(f.third == order[2]);
  }
}
