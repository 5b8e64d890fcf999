// bagnold_memory_probe [MiB ...]: what a random read of memory costs on this machine, by footprint. The
// hard engine's cost per event beyond the caches is that of the lines each event reads at a random place
// in the state (docs/hard-engine.md, seventh round), so this is the yardstick its scaling is read
// against. One CSV row per footprint (default 1, 4, 8, 16, 32, 64, 128, 256, 512 MiB), in nanoseconds of
// the thread's CPU time:
//   latency_ns: one pointer chase over every line of the footprint in random order (each read waits for
//     the one before: the full latency of a miss, page walk included);
//   chains32_ns_per_read: 32 such chases interleaved (independent reads in flight together: the
//     machine's throughput of random lines);
//   lookahead_touch_ns_per_line, lookahead_prefetch_ns_per_line: "events" of 56 random lines each (about
//     what an engine collision reads beyond the caches), every line of the event 8 ahead read early by a
//     volatile one-byte load (what the engine's look-ahead does) or by a prefetch instruction, then the
//     event's lines read; the cost per line;
//   with_work_touch_ns_per_line, with_work_prefetch_ns_per_line: the same events with about 12 ns of
//     dependent arithmetic per line after its read (an engine collision's work in the caches, 0.71 us,
//     over its 56 lines), so that the 1 MiB row is the work alone and the rows beyond the caches show how
//     much of the memory's time the work hides;
//   with_work_8pages_touch_ns_per_line: those events with the work and the touch look-ahead, their 56
//     lines on 8 distinct random 4 kB pages (7 distinct lines on each) instead of 56: what the page walks of
//     the other columns cost, and what lines sharing a page share besides (DRAM rows, adjacent-line
//     prefetches); beyond the last-level cache every line on a new page also misses the page-table entry.
// Pin it to one core (taskset -c 1). The chase order and the events come from a fixed seed.
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <vector>

#include "common/random.hpp"

namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct alignas(64) Line {
  std::uint64_t next;
  std::uint64_t pad[7];
};

constexpr std::size_t reads = 4000000; // per measurement
constexpr int chains = 32;
constexpr std::size_t lines_per_event = 56;
constexpr std::size_t ahead = 8;
constexpr std::size_t pages_per_event = 8;
constexpr int work_steps = 8; // dependent multiply-adds per line in the with_work columns

// Every line's `next` set so that following it visits all lines once, in random order (a single cycle).
void link_random_cycle(std::vector<Line>& lines, bagnold::Random& rng) {
  const std::size_t n = lines.size();
  std::vector<std::uint64_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  for (std::size_t k = n - 1; k > 0; --k) std::swap(order[k], order[rng.uniform_index(k + 1)]);
  for (std::size_t k = 0; k < n; ++k) lines[order[k]].next = order[(k + 1) % n];
}

// ns per read of `m` interleaved chases started at evenly spaced points of the cycle.
double chase(const std::vector<Line>& lines, int m) {
  std::vector<std::uint64_t> at(static_cast<std::size_t>(m));
  std::uint64_t p = 0;
  for (int c = 0; c < m; ++c) {
    at[static_cast<std::size_t>(c)] = p;
    for (std::size_t s = 0; s < lines.size() / static_cast<std::size_t>(m); ++s) p = lines[p].next;
  }
  const std::size_t steps = reads / static_cast<std::size_t>(m);
  const double start = thread_cpu_seconds();
  for (std::size_t s = 0; s < steps; ++s)
    for (int c = 0; c < m; ++c) at[static_cast<std::size_t>(c)] = lines[at[static_cast<std::size_t>(c)]].next;
  const double seconds = thread_cpu_seconds() - start;
  std::uint64_t sink = 0;
  for (const std::uint64_t a : at) sink += a;
  if (sink == ~std::uint64_t{0}) std::puts(""); // keeps the chases from being optimised away
  return 1e9 * seconds / static_cast<double>(steps * static_cast<std::size_t>(m));
}

// ns per line of events of lines_per_event random lines, each event's lines read `ahead` events early,
// with `work` dependent multiply-adds after each line's read (a chain through the whole event).
template <bool use_prefetch>
double events(const std::vector<Line>& lines, const std::vector<std::uint32_t>& picks, int work) {
  const std::size_t n_events = picks.size() / lines_per_event;
  std::uint64_t sum = 0;
  const double start = thread_cpu_seconds();
  for (std::size_t e = 0; e < n_events; ++e) {
    if (e + ahead < n_events) {
      const std::uint32_t* early = &picks[(e + ahead) * lines_per_event];
      for (std::size_t k = 0; k < lines_per_event; ++k) {
        if constexpr (use_prefetch) __builtin_prefetch(&lines[early[k]]);
        else (void)*static_cast<const volatile unsigned char*>(static_cast<const void*>(&lines[early[k]]));
      }
    }
    const std::uint32_t* now = &picks[e * lines_per_event];
    for (std::size_t k = 0; k < lines_per_event; ++k) {
      std::uint64_t x = lines[now[k]].next + sum;
      for (int w = 0; w < work; ++w) x = x * 6364136223846793005ULL + 1442695040888963407ULL;
      sum ^= x;
    }
  }
  const double seconds = thread_cpu_seconds() - start;
  if (sum == ~std::uint64_t{0}) std::puts("");
  return 1e9 * seconds / static_cast<double>(picks.size());
}

// Events of lines_per_event lines on pages_per_event random 4 kB pages each: the lines of each page a
// random pick of its 64.
std::vector<std::uint32_t> page_grouped_picks(const std::vector<Line>& lines, bagnold::Random& rng) {
  constexpr std::size_t page = 4096, per_page = page / sizeof(Line);
  constexpr std::size_t per_group = lines_per_event / pages_per_event; // 7
  static_assert(per_group * pages_per_event == lines_per_event);
  const auto address = reinterpret_cast<std::uintptr_t>(lines.data());
  const std::size_t first = ((page - address % page) % page) / sizeof(Line); // the first line on a page start
  const std::size_t pages = (lines.size() - first) / per_page;
  std::vector<std::uint32_t> picks(reads);
  std::array<std::size_t, per_page> slots{};
  for (std::size_t e = 0; e + lines_per_event <= reads; e += lines_per_event) {
    // Distinct pages (where the footprint has them), and distinct lines within each: as many lines and
    // pages as the columns it is compared with, none read twice in an event.
    std::array<std::size_t, pages_per_event> group{};
    for (std::size_t g = 0; g < pages_per_event; ++g) {
      bool taken = true;
      while (taken) {
        group[g] = rng.uniform_index(pages);
        taken = pages >= pages_per_event && std::find(group.begin(), group.begin() + g, group[g]) != group.begin() + g;
      }
      for (std::size_t l = 0; l < per_page; ++l) slots[l] = l;
      for (std::size_t l = 0; l < per_group; ++l) { // a partial shuffle: per_group distinct lines of the page
        std::swap(slots[l], slots[l + rng.uniform_index(per_page - l)]);
        picks[e + g * per_group + l] = static_cast<std::uint32_t>(first + group[g] * per_page + slots[l]);
      }
    }
  }
  return picks;
}

// A footprint in MiB within [1, 65536], or exit status 2 with a message naming the argument.
std::size_t footprint_argument(const char* text) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || errno != 0 || !(v >= 1.0 && v <= 65536.0) || v != std::floor(v)) {
    std::fprintf(stderr, "bagnold_memory_probe: footprint '%s' must be a whole number of MiB in [1, 65536]\n", text);
    std::exit(2);
  }
  return static_cast<std::size_t>(v);
}

} // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes;
  for (int a = 1; a < argc; ++a) sizes.push_back(footprint_argument(argv[a]));
  if (sizes.empty()) sizes = {1, 4, 8, 16, 32, 64, 128, 256, 512};
  std::printf("footprint_mib,latency_ns,chains32_ns_per_read,lookahead_touch_ns_per_line,"
              "lookahead_prefetch_ns_per_line,with_work_touch_ns_per_line,with_work_prefetch_ns_per_line,"
              "with_work_8pages_touch_ns_per_line\n");
  bagnold::Random rng(1);
  for (const std::size_t mib : sizes) {
    std::vector<Line> lines(mib * (std::size_t{1} << 20) / sizeof(Line));
    link_random_cycle(lines, rng);
    std::vector<std::uint32_t> picks(reads);
    for (std::uint32_t& p : picks) p = static_cast<std::uint32_t>(rng.uniform_index(lines.size()));
    const double latency = chase(lines, 1);
    const double throughput = chase(lines, chains);
    const double touched = events<false>(lines, picks, 0);
    const double prefetched = events<true>(lines, picks, 0);
    const double touched_work = events<false>(lines, picks, work_steps);
    const double prefetched_work = events<true>(lines, picks, work_steps);
    const double grouped_work = events<false>(lines, page_grouped_picks(lines, rng), work_steps);
    std::printf("%zu,%.1f,%.1f,%.1f,%.1f,%.1f,%.1f,%.1f\n", mib, latency, throughput, touched, prefetched, touched_work,
                prefetched_work, grouped_work);
    std::fflush(stdout);
  }
  return 0;
}
