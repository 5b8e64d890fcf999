#include "engines/hard_particle/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>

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

// The standard case of `spec`, warmed up by 10 collisions per particle.
template <int D, class Calendar>
std::unique_ptr<HardEngine<D, Calendar>> warmed_up_engine(const HardBenchSpec& spec) {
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
  auto engine = std::make_unique<HardEngine<D, Calendar>>(s.particles, s.box, config);
  engine->advance_collisions(static_cast<std::uint64_t>(10 * static_cast<double>(spec.N)));
  return engine;
}

template <int D, class Calendar>
std::vector<HardBenchResult> run_bench(const HardBenchSpec& spec) {
  const auto engine = warmed_up_engine<D, Calendar>(spec);
  std::vector<HardBenchResult> windows;
  for (long w = 0; w < spec.windows; ++w) {
    windows.push_back(time_window(*engine, spec));
    if (windows.back().collapsed) break;
  }
  return windows;
}

template <int D, class Calendar>
std::vector<HardScalingWindow> run_scaling(const HardBenchSpec& spec, const std::vector<std::size_t>& sizes) {
  if (sizes.empty()) throw InputError("--scaling: no sizes given");
  const std::size_t largest = *std::max_element(sizes.begin(), sizes.end());
  struct Case {
    HardBenchSpec spec;
    std::unique_ptr<HardEngine<D, Calendar>> engine;
    bool collapsed = false;
  };
  std::vector<Case> cases(sizes.size());
  // Largest first, so that a size the memory cannot hold fails before the others were set up.
  for (std::size_t k = sizes.size(); k-- > 0;) {
    HardBenchSpec s = spec;
    s.N = sizes[k];
    // The same collisions in every window: collisions_per_particle at the largest size, more per
    // particle at smaller ones.
    s.collisions_per_particle = spec.collisions_per_particle * static_cast<double>(largest) / static_cast<double>(s.N);
    cases[k] = {s, warmed_up_engine<D, Calendar>(s)};
  }
  std::vector<HardScalingWindow> out;
  for (long w = 0; w < spec.windows; ++w)
    for (std::size_t k = 0; k < cases.size(); ++k) {
      // Smallest first in odd windows, largest first in even ones: no size always follows the same one.
      Case& c = cases[w % 2 == 0 ? k : cases.size() - 1 - k];
      if (c.collapsed) continue; // a collapsed state does not go on
      out.push_back({c.spec.N, c.spec.collisions_per_particle, w + 1, time_window(*c.engine, c.spec)});
      c.collapsed = out.back().result.collapsed;
    }
  return out;
}

// collisions_per_particle timed collisions per particle of the engine, and the counts they took.
template <int D, class Calendar>
HardBenchResult time_window(HardEngine<D, Calendar>& engine, const HardBenchSpec& spec) {
  const auto N = static_cast<double>(spec.N);
  const EventCounts before = engine.counts();
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = thread_cpu_seconds();
  // Rounded, not truncated: a scaled per-particle count times N gives the intended total back.
  const RunState state =
      engine.advance_collisions(static_cast<std::uint64_t>(std::llround(spec.collisions_per_particle * N)));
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
  r.shell = engine.shell();
  r.collapsed = state == RunState::collapsed;
  return r;
}
} // namespace

const char* calendar_name(CalendarKind kind) {
  switch (kind) {
  case CalendarKind::heap:
    return "heap";
  case CalendarKind::buckets:
    return "buckets";
  case CalendarKind::boost:
    return "boost";
  case CalendarKind::automatic:
    break;
  }
  return "auto";
}

const char* calendar_used(CalendarKind kind, std::size_t n) {
  if (kind != CalendarKind::automatic) return calendar_name(kind);
  return calendar_name(n >= AdaptiveCalendar::buckets_from ? CalendarKind::buckets : CalendarKind::heap);
}

bool parse_calendar_kind(const std::string& name, CalendarKind& kind) {
  for (const CalendarKind k : {CalendarKind::automatic, CalendarKind::heap, CalendarKind::buckets, CalendarKind::boost})
    if (name == calendar_name(k)) {
      kind = k;
      return true;
    }
  return false;
}

namespace {
// f.template operator()<D, Calendar>() for the spec's dimension and calendar.
template <class F>
auto with_engine_type(const HardBenchSpec& spec, F&& f) {
  const auto in_dimension = [&]<class Calendar>() {
    return spec.dimension == 2 ? f.template operator()<2, Calendar>() : f.template operator()<3, Calendar>();
  };
  switch (spec.calendar) {
  case CalendarKind::heap:
    return in_dimension.template operator()<HeapCalendar>();
  case CalendarKind::buckets:
    return in_dimension.template operator()<BucketCalendar>();
  case CalendarKind::boost:
    return in_dimension.template operator()<BoostHeapCalendar>();
  case CalendarKind::automatic:
    break;
  }
  return in_dimension.template operator()<AdaptiveCalendar>();
}
} // namespace

std::vector<HardBenchResult> bench_hard(const HardBenchSpec& spec) {
  return with_engine_type(spec, [&]<int D, class Calendar>() { return run_bench<D, Calendar>(spec); });
}

std::vector<HardScalingWindow> bench_hard_scaling(const HardBenchSpec& spec, const std::vector<std::size_t>& sizes) {
  return with_engine_type(spec, [&]<int D, class Calendar>() { return run_scaling<D, Calendar>(spec, sizes); });
}

} // namespace bagnold::hard
