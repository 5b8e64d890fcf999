// bagnold_calendar_bench [N] [events]: the calendar alone, HeapCalendar against BucketCalendar and
// BoostHeapCalendar, on a
// stream shaped like the engine's (each event takes the earliest particle and reschedules it and one
// partner drawn at random, both a unit-mean exponential time later). Prints one CSV row per calendar:
// events per second of the thread's CPU time, and the sum of the popped times, which must agree (the
// calendars pop the same order; exit status 1 if they do not). Defaults: N = 1e5, 3e6 events.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <initializer_list>
#include <utility>

#include "common/random.hpp"
#include "engines/hard_particle/boost_calendar.hpp"
#include "engines/hard_particle/bucket_calendar.hpp"
#include "engines/hard_particle/calendar.hpp"

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Result {
  double cpu_seconds = 0.0;
  double checksum = 0.0;
};

template <class Calendar>
Result run(std::size_t n, std::size_t events) {
  bagnold::Random rng(1);
  const auto later = [&rng] { return -std::log1p(-rng.uniform()); };
  Calendar c;
  c.reset(n);
  for (std::size_t i = 0; i < n; ++i) c.update(i, later());
  Result r;
  const double start = thread_cpu_seconds();
  for (std::size_t k = 0; k < events; ++k) {
    const bagnold::hard::CalendarEntry e = c.top();
    r.checksum += e.time;
    c.update(e.particle, e.time + later());
    c.update(rng.uniform_index(n), e.time + later());
  }
  r.cpu_seconds = thread_cpu_seconds() - start;
  return r;
}

// A positive whole number within [1, most], or exit status 2 with a message naming the argument.
std::size_t count_argument(const char* text, const char* name, double most) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno != 0 || !(v >= 1.0 && v <= most) || v != std::floor(v)) {
    std::fprintf(stderr, "bagnold_calendar_bench: %s = '%s' must be a whole number in [1, %.0e]\n", name, text, most);
    std::exit(2);
  }
  return static_cast<std::size_t>(v);
}

} // namespace

int main(int argc, char** argv) {
  if (argc > 3) {
    std::fprintf(stderr, "usage: bagnold_calendar_bench [N] [events]\n");
    return 2;
  }
  const std::size_t n = argc > 1 ? count_argument(argv[1], "N", 1e8) : 100000;
  const std::size_t events = argc > 2 ? count_argument(argv[2], "events", 1e11) : 3000000;
  const Result own = run<bagnold::hard::HeapCalendar>(n, events);
  const Result buckets = run<bagnold::hard::BucketCalendar>(n, events);
  const Result boost = run<bagnold::hard::BoostHeapCalendar>(n, events);
  std::printf("calendar,n,events,cpu_seconds,events_per_cpu_second,checksum\n");
  for (const auto& [name, r] :
       {std::pair{"HeapCalendar", own}, std::pair{"BucketCalendar", buckets}, std::pair{"BoostHeapCalendar", boost}})
    std::printf("%s,%zu,%zu,%.6f,%.6g,%.17g\n", name, n, events, r.cpu_seconds,
                static_cast<double>(events) / r.cpu_seconds, r.checksum);
  if (own.checksum != boost.checksum || own.checksum != buckets.checksum) {
    std::fprintf(stderr, "bagnold_calendar_bench: the calendars popped different sequences\n");
    return 1;
  }
  return 0;
}
