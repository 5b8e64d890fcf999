// bagnold study (the runner has not landed yet: a clear message and exit status 3) and bagnold bench
// (the throughput of either engine).
#include <algorithm>
#include <cstdint>
#include <cstdio>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/csv.hpp"
#include "engines/hard_particle/bench.hpp"
#include "engines/soft_particle/soft_bench.hpp"

#include "tools/commands.hpp"
#include "tools/options.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

namespace {
int not_built(const char* what, const char* issue) {
  fmt::print(stderr, "bagnold {}: not built yet: {} lands with its own issue ({}).\n", what, what, issue);
  return exit_not_built;
}
} // namespace

int study(const Arguments& args) {
  po::options_description options(
      "bagnold study regime-map [STUDY.ini] [--quick] [--jobs N] [--out DIR]\n\n"
      "Sweeps matched hard- and soft-particle cases over solid fraction and stiffness k* and draws\n"
      "the regime map. NOT BUILT YET: it needs both engines and the study runner.\n\noptions");
  options.add_options()("help,h", "show this help")("quick", "a small sweep for tests")(
      "jobs", po::value<int>(), "cases run at once")("out", po::value<std::string>(), "output folder")(
      "what", po::value<std::vector<std::string>>(), "study name and study file");
  po::positional_options_description positional;
  positional.add("what", -1);
  const auto vm = parse_options(args, options, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  return not_built("study", "the study runner and regime map");
}

// bench hard: collisions (and all events) per second for elastic or inelastic spheres; defaults N = 4000,
// nu = 0.45, e = 1, no shear (the issue's standard cases), 250 timed collisions per particle.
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
  spec.seed = vm["seed"].as<std::uint64_t>();
  const auto r = hard::bench_hard(spec);
  CsvTable table({"engine", "dimension", "n", "nu", "e", "shear", "collisions", "seconds", "collisions_per_second",
                  "events_per_second", "bytes_per_particle", "state"});
  table.add_row({"hard", static_cast<long long>(spec.dimension), static_cast<unsigned long long>(spec.N), spec.nu,
                 spec.e, spec.shear_rate, static_cast<unsigned long long>(r.collisions), r.seconds,
                 r.collisions_per_second, r.events_per_second, r.bytes_per_particle,
                 r.collapsed ? "collapsed" : "ok"});
  std::fputs(table.str().c_str(), stdout);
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
      "N", po::value<long>()->default_value(2000), "particles")(
      "nu", po::value<double>()->default_value(0.55), "solid fraction")(
      "kstar", po::value<double>()->default_value(1e5), "stiffness k*")(
      "steps", po::value<long>()->default_value(2000), "timed steps")(
      "warmup-steps", po::value<long>()->default_value(500), "untimed steps first")(
      "e", po::value<double>()->default_value(0.7), "restitution")(
      "mu", po::value<double>()->default_value(0.5), "friction")(
      "dimension", po::value<int>()->default_value(3), "2 or 3")(
      "seed", po::value<std::uint64_t>()->default_value(1), "seed of the packing")(
      "collisions", po::value<double>()->default_value(250.0), "hard: timed collisions per particle")(
      "shear", "hard: impose Lees-Edwards shear (e < 1 then uses the TC model)");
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
  const auto r = soft::bench_soft(spec);
  CsvTable table({"engine", "dimension", "n", "nu", "kstar", "steps", "seconds", "particle_steps_per_second",
                  "pairs_per_particle", "contacts_per_particle", "list_builds", "bytes_per_particle"});
  table.add_row({"soft", static_cast<long long>(spec.dimension), static_cast<unsigned long long>(spec.N), spec.nu,
                 spec.kstar, static_cast<long long>(spec.steps), r.seconds, r.particle_steps_per_second,
                 r.pairs_per_particle, r.contacts_per_particle, static_cast<unsigned long long>(r.list_builds),
                 r.bytes_per_particle});
  std::fputs(table.str().c_str(), stdout);
  return exit_ok;
}

} // namespace bagnold::cli
