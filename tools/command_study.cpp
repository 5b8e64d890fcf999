// bagnold study regime-map (the study runner, studies/) and bagnold bench (the throughput of either
// engine).
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"
#include "common/io/csv.hpp"
#include "engines/hard_particle/bench.hpp"
#include "engines/soft_particle/soft_bench.hpp"
#include "studies/study_runner.hpp"
#include "tools/study_mpi.hpp"

#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

namespace {
// SIGINT / SIGTERM: the running cases write checkpoints and stop; the same command continues.
// Lock-free atomic: safe in a signal handler and read by the run's threads.
std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void request_study_stop(int signal) { stop_signal = signal; }

std::string read_text(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw InputError(fmt::format("cannot read study file '{}': it is a directory (its study.ini?)", file));
  return read_file(file);
}

// The plotting script: installed beside the executable's share folder, else in the source tree it
// was built from.
std::filesystem::path plot_script(const char* argv0_hint) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path installed = exe.parent_path().parent_path() / "share" / "bagnold" / "plot_regime_map.py";
    if (fs::exists(installed, ec)) return installed;
  }
  (void)argv0_hint;
  return fs::path(BAGNOLD_SOURCE_DIR) / "tools" / "plot_regime_map.py";
}

std::string minutes(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "?";
  if (seconds < 90) return fmt::format("{:.0f} s", seconds);
  return fmt::format("{:.1f} min", seconds / 60);
}

void show_progress(const studies::StudyProgress& p) {
  std::string running;
  for (const auto& [id, r] : p.running)
    running += fmt::format("{}{} {:.3g}/{:.3g}", running.empty() ? "" : ", ", id, r.done, r.total);
  fmt::print(stderr, "\r\033[K[{}/{} cases] {} | about {} left", p.cases_done, p.cases_total,
             running.empty() ? "-" : running, minutes(p.seconds_left));
}
} // namespace

int study(const Arguments& args) {
  po::options_description options(
      "bagnold study regime-map [STUDY.ini] [--quick] [--jobs N] [--out DIR] [--set key=value]...\n\n"
      "Runs matched hard- and soft-particle cases over solid fraction and stiffness k* and draws the\n"
      "regime map: where the hard-particle (Bagnold) model holds and where softness matters. Without\n"
      "a study file it runs the embedded default (3D, e = 0.7, mu = 0.5, nu 0.30-0.60, k* 1e2-1e6;\n"
      "under 10 minutes on 2 cores); --quick runs a small sweep (under 2 minutes). Rerunning the same\n"
      "command on the same folder skips finished cases. Tables and figures: docs/regime-map.md.\n\noptions");
  options.add_options()("help,h", "show this help")("quick", "the small embedded sweep")(
      "jobs", po::value<int>(),
      "cases run at once (default: all cores; under mpirun, per rank: the cores over the ranks on the machine)")(
      "out", po::value<std::string>(), "output folder (default: regime-map, or regime-map-quick)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override: section.key=value (base case), study.key=value, sweep.section.key=a,b,c")(
      "no-figures", "do not run the plotting script")("what", po::value<std::vector<std::string>>(),
                                                      "study name and study file");
  po::positional_options_description positional;
  positional.add("what", -1);
  const auto vm = parse_options(args, options, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  const auto what = vm.count("what") ? vm["what"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (what.empty() || what.front() != "regime-map")
    fail_input("study", what.empty() ? "" : what.front(), "regime-map (bagnold study regime-map [STUDY.ini])");
  if (what.size() > 2)
    throw InputError(fmt::format("bagnold study regime-map takes one study file, got {}", what.size() - 1));
  const bool quick = vm.count("quick") > 0;
  if (quick && what.size() == 2)
    throw InputError("--quick picks the embedded quick study; with a study file, size the study in the file");
  const auto overrides = vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  const std::string text = what.size() == 2 ? read_text(what[1]) : studies::default_study_text(quick);
  const auto spec = studies::parse_study(text, overrides, what.size() == 2 ? what[1] : "the embedded study");

  const MpiSession mpi; // under mpirun: the ranks share the cases, rank 0 writes the tables
  const bool root = !mpi.transport() || mpi.transport()->rank == 0;
  studies::StudyOptions run;
  run.transport = mpi.transport();
  run.out = vm.count("out") ? vm["out"].as<std::string>() : (quick ? "regime-map-quick" : "regime-map");
  unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  // Ranks on one machine share its cores.
  for (const char* name : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"})
    if (const char* local = std::getenv(name); local && mpi.transport())
      cores = std::max(1U, cores / static_cast<unsigned>(std::max(1, std::atoi(local))));
  if (vm.count("jobs")) {
    const int jobs = vm["jobs"].as<int>();
    if (jobs < 1) throw InputError(fmt::format("--jobs = {} is outside the allowed range [1, inf)", jobs));
    run.jobs = static_cast<unsigned>(jobs);
  } else {
    run.jobs = cores;
  }
  run.log = [](const std::string& line) { fmt::print(stderr, "\r\033[K{}\n", line); };
  if (root) run.progress = show_progress;
  run.stop_requested = [] { return stop_signal != 0; };
  if (!vm.count("no-figures")) run.plot_script = plot_script(nullptr);
  std::signal(SIGINT, request_study_stop);
  std::signal(SIGTERM, request_study_stop);
  if (root)
    fmt::print(stderr, "bagnold study: {} into {} with {} job{}{}\n", spec.settings.name, run.out.string(), run.jobs,
               run.jobs == 1 ? "" : "s",
               mpi.transport() ? fmt::format(" on each of {} MPI ranks", mpi.transport()->size) : "");
  const auto r = studies::run_study(spec, run);
  if (!root) return r.finished ? exit_ok : exit_failure;
  if (!r.finished) {
    fmt::print(stderr,
               "\r\033[Kbagnold study: stopped by signal {} with {} of {} cases done; run the same command "
               "again to continue\n",
               stop_signal.load(), r.cases_reused + r.cases_run, r.cases_total);
    return exit_failure;
  }
  fmt::print(stderr, "\r\033[Kbagnold study: done: {} cases ({} run now, {} reused, {} failed)\n", r.cases_total,
             r.cases_run, r.cases_reused, r.cases_failed);
  fmt::print("tables: {0}/cases.csv {0}/regime_map.csv {0}/boundary.csv\n{1}\n", run.out.string(), r.figures);
  return r.cases_failed > 0 ? exit_failure : exit_ok;
}

// With more than one timed window: the median and range of the CPU-clock rates on stderr (the table's
// rows are on stdout), so that a benchmark on a shared machine is judged by more than one window.
// `requested`: the windows asked for (a hard window that collapsed ends the run and is left out).
void report_windows(const std::vector<double>& cpu_rates, long requested, const char* unit) {
  if (requested < 2) return;
  if (cpu_rates.empty()) {
    fmt::print(stderr, "bagnold bench: no window of {} ran to its end (collapsed)\n", requested);
    return;
  }
  std::vector<double> sorted = cpu_rates;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  const double median = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  const std::string count = static_cast<long>(n) == requested
                                ? fmt::format("{}", n)
                                : fmt::format("{} of {} (the rest collapsed)", n, requested);
  fmt::print(stderr, "bagnold bench: {} over {} windows (CPU clock): median {:.4g}, range {:.4g} to {:.4g}\n", unit,
             count, median, sorted.front(), sorted.back());
}

// bench hard: collisions (and all events) per second for elastic or inelastic spheres; defaults N = 4000,
// nu = 0.45, e = 1, no shear (the standard cases), 250 timed collisions per particle.
int bench_hard(const po::variables_map& vm) {
  hard::HardBenchSpec spec;
  spec.dimension = vm["dimension"].as<int>();
  if (spec.dimension != 2 && spec.dimension != 3)
    throw InputError(fmt::format("--dimension = {} is invalid: expected 2 or 3", spec.dimension));
  const long n = vm.count("N") && !vm["N"].defaulted() ? vm["N"].as<long>() : 4000;
  if (n < 2) throw InputError(fmt::format("--N = {} is outside the allowed range [2, inf)", n));
  spec.N = static_cast<std::size_t>(n);
  spec.nu = vm["nu"].defaulted() ? 0.45 : vm["nu"].as<double>();
  spec.e = vm["e"].defaulted() ? 1.0 : require_in_range("--e", vm["e"].as<double>(), Range::open_closed(0.0, 1.0));
  spec.shear_rate = vm.count("shear") ? 1.0 : 0.0;
  spec.collisions_per_particle = vm["collisions"].as<double>();
  const auto calendar = vm["calendar"].as<std::string>();
  if (calendar != "heap" && calendar != "boost") fail_input("--calendar", calendar, "heap or boost");
  spec.boost_calendar = calendar == "boost";
  spec.seed = vm["seed"].as<std::uint64_t>();
  spec.windows = vm["windows"].as<long>();
  const auto windows = hard::bench_hard(spec);
  CsvTable table({"engine", "dimension", "n", "nu", "e", "shear", "calendar", "collisions", "seconds",
                  "collisions_per_second", "events_per_second", "cpu_seconds", "cpu_collisions_per_second",
                  "cpu_events_per_second", "bytes_per_particle", "state", "window"});
  std::vector<double> rates;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const auto& r = windows[w];
    table.add_row({"hard", static_cast<long long>(spec.dimension), static_cast<unsigned long long>(spec.N), spec.nu,
                   spec.e, spec.shear_rate, calendar, static_cast<unsigned long long>(r.collisions), r.seconds,
                   r.collisions_per_second, r.events_per_second, r.cpu_seconds, r.cpu_collisions_per_second,
                   r.cpu_events_per_second, r.bytes_per_particle, r.collapsed ? "collapsed" : "ok",
                   static_cast<unsigned long long>(w + 1)});
    if (!r.collapsed) rates.push_back(r.cpu_collisions_per_second);
  }
  std::fputs(table.str().c_str(), stdout);
  report_windows(rates, spec.windows, "collisions per second");
  return exit_ok;
}

int bench(const Arguments& args) {
  po::options_description options(
      "bagnold bench soft|hard [options]\n\n"
      "Throughput of an engine on a standard case. soft: particle-steps per second (N x steps / wall\n"
      "time of the stepping loop, after an untimed warm-up) for a sheared packing at nu with e = 0.7,\n"
      "mu = 0.5, Ks/K = 2/7, dt = t_c/50, skin 0.2 d unless set. hard: collisions and events per second\n"
      "(defaults N = 4000, nu = 0.45, e = 1, no shear; 10 collisions per particle of warm-up).\n\noptions");
  options.add_options()("help,h", "show this help")("engine", po::value<std::string>(), "soft | hard")(
      "N", po::value<long>()->default_value(2000),
      "particles")("nu", po::value<double>()->default_value(0.55),
                   "solid fraction")("kstar", po::value<double>()->default_value(1e5),
                                     "stiffness k*")("steps", po::value<long>()->default_value(2000), "timed steps")(
      "warmup-steps", po::value<long>()->default_value(500),
      "untimed steps first")("e", po::value<double>()->default_value(0.7),
                             "restitution")("mu", po::value<double>()->default_value(0.5), "friction")(
      "dimension", po::value<int>()->default_value(3), "2 or 3")("seed", po::value<std::uint64_t>()->default_value(1),
                                                                 "seed of the packing")(
      "collisions", po::value<double>()->default_value(250.0),
      "hard: timed collisions per particle")("shear", "hard: impose Lees-Edwards shear (e < 1 then uses the TC model)")(
      "calendar", po::value<std::string>()->default_value("heap"),
      "hard: heap (the engine's indexed heap) | boost (boost::heap; the same events)")(
      "windows", po::value<long>()->default_value(1),
      "timed windows, one after the other on the same state: a row each, and their median on stderr");
  po::positional_options_description positional;
  positional.add("engine", 1);
  const auto vm = parse_options(args, options, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  const std::string engine = vm.count("engine") ? vm["engine"].as<std::string>() : "";
  if (engine == "hard") return bench_hard(vm);
  if (engine != "soft") fail_input("engine", engine, "soft or hard (bagnold bench soft|hard)");
  soft::BenchSpec spec;
  spec.dimension = vm["dimension"].as<int>();
  if (spec.dimension != 2 && spec.dimension != 3)
    throw InputError(fmt::format("--dimension = {} is invalid: expected 2 or 3", spec.dimension));
  const long n = vm["N"].as<long>();
  if (n < 2) throw InputError(fmt::format("--N = {} is outside the allowed range [2, inf)", n));
  spec.N = static_cast<std::size_t>(n);
  spec.nu = vm["nu"].as<double>();
  spec.kstar = vm["kstar"].as<double>();
  spec.steps = vm["steps"].as<long>();
  spec.warmup_steps = std::max(0L, vm["warmup-steps"].as<long>());
  spec.e = vm["e"].as<double>();
  spec.mu = vm["mu"].as<double>();
  spec.seed = vm["seed"].as<std::uint64_t>();
  spec.windows = vm["windows"].as<long>();
  const auto windows = soft::bench_soft(spec);
  CsvTable table({"engine", "dimension", "n", "nu", "kstar", "steps", "seconds", "particle_steps_per_second",
                  "cpu_seconds", "cpu_particle_steps_per_second", "pairs_per_particle", "contacts_per_particle",
                  "list_builds", "bytes_per_particle", "window"});
  std::vector<double> rates;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const auto& r = windows[w];
    table.add_row({"soft", static_cast<long long>(spec.dimension), static_cast<unsigned long long>(spec.N), spec.nu,
                   spec.kstar, static_cast<long long>(spec.steps), r.seconds, r.particle_steps_per_second,
                   r.cpu_seconds, r.cpu_particle_steps_per_second, r.pairs_per_particle, r.contacts_per_particle,
                   static_cast<unsigned long long>(r.list_builds), r.bytes_per_particle,
                   static_cast<unsigned long long>(w + 1)});
    rates.push_back(r.cpu_particle_steps_per_second);
  }
  std::fputs(table.str().c_str(), stdout);
  report_windows(rates, spec.windows, "particle-steps per second");
  return exit_ok;
}

} // namespace bagnold::cli
