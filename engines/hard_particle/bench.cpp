#include "engines/hard_particle/bench.hpp"

#include <chrono>
#include <ctime>

#include "common/errors.hpp"
#include "common/packing.hpp"
#include "engines/hard_particle/engine.hpp"

namespace bagnold::hard {

namespace {
// CPU time of the calling thread: time slicing on a shared machine does not disturb it (the wall clock
// does), so it is the one to compare builds by.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

template <int D, class Calendar>
HardBenchResult time_window(HardEngine<D, Calendar>& engine, const HardBenchSpec& spec);

template <int D, class Calendar>
std::vector<HardBenchResult> run_bench(const HardBenchSpec& spec) {
  require_in_range("--windows", static_cast<double>(spec.windows), Range{1.0, 1000.0});
  Random rng(spec.seed);
  InitialState<D> s = make_packing<D>({spec.N, spec.nu}, rng, spec.shear_rate);
  set_maxwellian_velocities<D>(s.particles, rng, 1.0);
  add_shear_profile<D>(s.particles, s.box);
  HardEngineConfig config;
  config.law = CollisionLaw::smooth(spec.e);
  config.tc_duration = spec.tc_duration;
  config.shell = spec.shell;
  config.reorder_interval = spec.reorder_interval;
  config.sample_interval = 1e3; // sampling is O(N): keep it out of the measurement
  HardEngine<D, Calendar> engine(s.particles, s.box, config);
  engine.advance_collisions(static_cast<std::uint64_t>(10 * static_cast<double>(spec.N)));
  std::vector<HardBenchResult> windows;
  for (long w = 0; w < spec.windows; ++w) {
    windows.push_back(time_window(engine, spec));
    if (windows.back().collapsed) break;
  }
  return windows;
}

// collisions_per_particle timed collisions per particle of the engine, and the counts they took.
template <int D, class Calendar>
HardBenchResult time_window(HardEngine<D, Calendar>& engine, const HardBenchSpec& spec) {
  const auto N = static_cast<double>(spec.N);
  const EventCounts before = engine.counts();
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = thread_cpu_seconds();
  const RunState state = engine.advance_collisions(static_cast<std::uint64_t>(spec.collisions_per_particle * N));
  const double cpu_seconds = thread_cpu_seconds() - cpu_start;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  HardBenchResult r;
  r.collisions = engine.counts().collisions - before.collisions;
  r.events = engine.counts().events() - before.events();
  r.stale = engine.counts().stale - before.stale;
  r.list_rebuilds = engine.counts().list_rebuilds - before.list_rebuilds;
  r.cell_crossings = engine.counts().cell_crossings - before.cell_crossings;
  r.seconds = seconds;
  r.collisions_per_second = static_cast<double>(r.collisions) / seconds;
  r.events_per_second = static_cast<double>(r.events) / seconds;
  r.cpu_seconds = cpu_seconds;
  r.cpu_collisions_per_second = static_cast<double>(r.collisions) / cpu_seconds;
  r.cpu_events_per_second = static_cast<double>(r.events) / cpu_seconds;
  r.bytes_per_particle = engine.memory_bytes() / N;
  r.collapsed = state == RunState::collapsed;
  return r;
}
} // namespace

std::vector<HardBenchResult> bench_hard(const HardBenchSpec& spec) {
  if (spec.boost_calendar)
    return spec.dimension == 2 ? run_bench<2, BoostHeapCalendar>(spec) : run_bench<3, BoostHeapCalendar>(spec);
  return spec.dimension == 2 ? run_bench<2, HeapCalendar>(spec) : run_bench<3, HeapCalendar>(spec);
}

} // namespace bagnold::hard
