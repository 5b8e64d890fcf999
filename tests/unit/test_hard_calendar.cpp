// Every calendar against the brute-force reference calendar on the same random event streams
// (the DynamO habit, STYLE.md): identical pop order, including ties and invalidated particles.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "engines/hard_particle/calendar.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
using namespace bagnold::hard;

namespace {

enum class Op { push_or_update, invalidate, pop };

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
    else s.push_back({Op::invalidate, i, 0.0});
    now += 0.01;
  }
  return s;
}

template <class Calendar>
std::vector<CalendarEntry> replay(const std::vector<Step>& stream, std::size_t n) {
  Calendar c;
  c.reset(n);
  std::vector<bool> scheduled(n, false);
  std::vector<CalendarEntry> popped;
  for (const Step& s : stream) {
    switch (s.op) {
    case Op::push_or_update:
      if (scheduled[s.particle]) c.update(s.particle, s.time);
      else c.push(s.particle, s.time);
      scheduled[s.particle] = true;
      break;
    case Op::invalidate:
      c.invalidate(s.particle);
      scheduled[s.particle] = false;
      break;
    case Op::pop: {
      const CalendarEntry top = c.top();
      const CalendarEntry e = c.pop_next();
      REQUIRE(top == e);
      if (e.time != never) scheduled[e.particle] = false;
      popped.push_back(e);
      break;
    }
    }
  }
  // Drain.
  for (CalendarEntry e = c.pop_next(); e.time != never; e = c.pop_next()) popped.push_back(e);
  REQUIRE(c.top().time == never);
  return popped;
}

} // namespace

TEMPLATE_TEST_CASE("calendar pops the same order as the reference calendar", "[hard][calendar]", HeapCalendar) {
  static_assert(EventCalendar<TestType>);
  const bool coarse = GENERATE(false, true);
  const std::size_t n = GENERATE(1, 2, 7, 100, 1000);
  const auto stream = random_stream(n, 20000, 7 + n, coarse);
  const auto expected = replay<ReferenceCalendar>(stream, n);
  const auto got = replay<TestType>(stream, n);
  REQUIRE(got.size() == expected.size());
  for (std::size_t k = 0; k < got.size(); ++k) {
    INFO("pop " << k);
    REQUIRE(got[k] == expected[k]);
  }
}

TEMPLATE_TEST_CASE("calendar basics: empty, ties by particle index, earlier and later updates", "[hard][calendar]",
                   HeapCalendar, ReferenceCalendar) {
  TestType c;
  c.reset(5);
  REQUIRE(c.size() == 5);
  REQUIRE(c.top().time == never);
  REQUIRE(c.pop_next().time == never);
  c.push(3, 2.0);
  c.push(1, 2.0);
  c.push(4, 5.0);
  REQUIRE(c.top() == CalendarEntry{2.0, 1});
  c.update(4, 1.0); // earlier
  REQUIRE(c.pop_next() == CalendarEntry{1.0, 4});
  c.update(1, 3.0); // later
  REQUIRE(c.pop_next() == CalendarEntry{2.0, 3});
  c.invalidate(1);
  REQUIRE(c.top().time == never);
  REQUIRE(c.time_of(1) == never);
}
