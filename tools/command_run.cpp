// bagnold run CASE.ini [--set section.key=value]... [--out DIR]
// The case is read, resolved and checked (case file, material, packing) before anything runs; the
// engine named by engine.type runs it and writes the results folder.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/case_file.hpp"
#include "common/material.hpp"
#include "engines/hard_particle/hard_run.hpp"
#include "engines/soft_particle/soft_run.hpp"
#include "tools/commands.hpp"
#include "tools/options.hpp"
#include "tools/output_folder.hpp"
#include "tools/time_left_text.hpp"

namespace bagnold::cli {

namespace po = boost::program_options;

namespace {
// SIGINT / SIGTERM ask the run to stop soon (soft: at its next sample; hard: within about a million
// collisions), after writing a checkpoint.
// Lock-free atomic: safe in a signal handler and read by the run's threads.
std::atomic<int> stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void request_stop(int signal) { stop_signal = signal; }
} // namespace

int run(const Arguments& args) {
  po::options_description options("bagnold run CASE.ini [--set section.key=value]... [--out DIR]\n\n"
                                  "Runs one case through the engine named by engine.type and writes its results\n"
                                  "folder (case.ini, summary.csv, timeseries.csv). Keys: docs/case-files.md.\n\n"
                                  "options");
  options.add_options()("help,h", "show this help")("set", po::value<std::vector<std::string>>()->composing(),
                                                    "override a case key: section.key=value")(
      "out", po::value<std::string>(), "results folder (default: CASE-results beside the case file)");
  // The case file is a positional word, not an option a user types: kept out of --help.
  po::options_description words;
  words.add_options()("case", po::value<std::string>(), "the case file");
  po::options_description all;
  all.add(options).add(words);
  po::positional_options_description positional;
  positional.add("case", 1);
  const auto vm = parse_options(args, all, positional);
  if (vm.count("help")) {
    print_help(options);
    return exit_ok;
  }
  if (!vm.count("case")) throw InputError("no case file given: bagnold run CASE.ini [--set section.key=value]...");
  const auto overrides = vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  const Case c = read_case(vm["case"].as<std::string>(), overrides);
  check_case_can_run(c);
  if (vm.count("out") && vm["out"].as<std::string>().empty())
    throw InputError("--out = '' is empty: expected the results folder's path (or leave --out out for "
                     "CASE-results beside the case file)");
  const std::filesystem::path out =
      vm.count("out") ? std::filesystem::path(vm["out"].as<std::string>())
                      : std::filesystem::path(vm["case"].as<std::string>()).replace_extension("").concat("-results");
  // Room for snapshots/frame_000000.extxyz and a temporary file's suffix.
  require_usable_folder(vm.count("out") ? "--out" : "the results folder CASE-results", out, 64);
  soft::RunOptions run_options;
  run_options.out = out;
  bool on_progress_line = false; // a warning then starts a line of its own
  run_options.warn = [&](const std::string& w) {
    fmt::print(stderr, "{}bagnold run: warning: {}\n", on_progress_line ? "\n" : "", w);
    on_progress_line = false;
  };
  for (const std::string& w : ignored_engine_keys(c)) run_options.warn(w);
  run_options.progress = [&](const soft::RunProgress& p) {
    on_progress_line = true;
    fmt::print(stderr, "\r{} {:.4g} of {:.4g} ({:.0f} %), {:.3g} {}/s, {} left   ",
               c.flow.shear_rate > 0 ? "strain" : "time", p.done, p.total, 100.0 * p.done / p.total, p.rate,
               c.engine.type == EngineType::hard ? "collisions" : "particle-steps", time_left_text(p.seconds_left));
  };
  run_options.stop_requested = [] { return stop_signal != 0; };
  run_options.stop_during_setup = run_options.stop_requested;
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  const bool hard = c.engine.type == EngineType::hard;
  RunResult result;
  try {
    result = hard ? hard::run_hard_case(c, run_options) : soft::run_soft_case(c, run_options);
  } catch (const StopRequested& stopped) {
    std::error_code ec;
    const bool checkpoint = std::filesystem::exists(out / "checkpoint.bin", ec);
    fmt::print(stderr, "\rbagnold run: {} (signal {}): {}\n", stopped.what(), stop_signal.load(),
               checkpoint ? fmt::format("the checkpoint in {} is as it was: run the same command again to continue",
                                        out.string())
                          : std::string("nothing was run: run the same command again to start"));
    return exit_failure;
  }
  if (!result.finished) {
    fmt::print(stderr,
               "\rbagnold run: stopped by signal {} after {} {} in all ({} by this process); the checkpoint is "
               "in {}: run the same command again to continue\n",
               stop_signal.load(), result.steps, hard ? "collisions" : "steps", result.steps_here, out.string());
    return exit_failure;
  }
  if (result.summary.find_column("state") && result.summary.at(0, "state").text() == "collapsed")
    fmt::print(stderr, "\rbagnold run: warning: the run collapsed (inelastic collapse: collisions without end); its "
                       "summary says state = collapsed. The TC model (engine.tc_model = on) prevents it.\n");
  if (result.summary.find_column("state") && result.summary.at(0, "state").text() == "unstable-step")
    fmt::print(stderr,
               "\rbagnold run: warning: the time step did not integrate the contacts ({}); the summary says state "
               "= unstable-step and its numbers are not to be trusted: lower engine.dt_fraction\n",
               std::isnan(result.summary.at(0, "step_limit_share").number())
                   ? std::string("the state went non-finite")
                   : fmt::format("step_limit_share {:.3g}, energy_residual {:.3g}",
                                 result.summary.at(0, "step_limit_share").number(),
                                 result.summary.at(0, "energy_residual").number()));
  const char* unit = hard ? "collisions" : "steps";
  fmt::print(stderr, "\rbagnold run: done, {} {}{} in {:.1f} s; results in {}\n", result.steps, unit,
             result.steps_here == result.steps ? std::string()
                                               : fmt::format(" in all, {} of them by this process", result.steps_here),
             result.wall_seconds, out.string());
  std::fputs(result.summary.str().c_str(), stdout);
  return exit_ok;
}

} // namespace bagnold::cli
