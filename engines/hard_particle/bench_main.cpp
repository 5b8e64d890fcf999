// bagnold_hard_bench [N] [nu] [e] [shear] [collisions per particle] [D] [shell, 0: the engine's] [reorder interval]
// [calendar: auto | heap | buckets | boost]: prints
// collisions/s.
// A stand-alone driver of bench_hard until `bagnold bench hard` calls it.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engines/hard_particle/bench.hpp"

int main(int argc, char** argv) {
  bagnold::hard::HardBenchSpec spec;
  if (argc > 1) spec.N = static_cast<std::size_t>(std::atol(argv[1]));
  if (argc > 2) spec.nu = std::atof(argv[2]);
  if (argc > 3) spec.e = std::atof(argv[3]);
  if (argc > 4) spec.shear_rate = std::atof(argv[4]);
  if (argc > 5) spec.collisions_per_particle = std::atof(argv[5]);
  if (argc > 6) spec.dimension = std::atoi(argv[6]);
  if (argc > 7 && std::atof(argv[7]) > 0.0) spec.shell = std::atof(argv[7]); // 0: the engine's
  if (argc > 8) spec.reorder_interval = std::atof(argv[8]);
  if (argc > 9) {
    if (!bagnold::hard::parse_calendar_kind(argv[9], spec.calendar)) {
      std::fprintf(stderr, "bagnold_hard_bench: calendar = '%s' must be auto, heap, buckets or boost\n", argv[9]);
      return 2;
    }
  }
  const auto r = bagnold::hard::bench_hard(spec).front();
  std::printf("D=%d N=%zu nu=%g e=%g shear=%g: %llu collisions (%llu events) in %.3f s: %.4g collisions/s, %.4g "
              "events/s; CPU %.3f s: "
              "%.4g collisions/s, %.4g events/s; "
              "%.0f bytes/particle (stale %llu, list rebuilds %llu, cell crossings %llu)%s\n",
              spec.dimension, spec.N, spec.nu, spec.e, spec.shear_rate, static_cast<unsigned long long>(r.collisions),
              static_cast<unsigned long long>(r.events), r.seconds, r.collisions_per_second, r.events_per_second,
              r.cpu_seconds, r.cpu_collisions_per_second, r.cpu_events_per_second, r.bytes_per_particle,
              static_cast<unsigned long long>(r.stale), static_cast<unsigned long long>(r.list_rebuilds),
              static_cast<unsigned long long>(r.cell_crossings), r.collapsed ? " (collapsed)" : "");
  return r.collapsed ? 1 : 0;
}
