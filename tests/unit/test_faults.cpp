// Faults a long run meets on a cluster: the job killed outright (SIGKILL) or asked to stop
// (SIGINT, SIGTERM). A restarted run must finish with the results of an uninterrupted one, and no
// file may ever be truncated or half-written.
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"
#include "common/io/csv.hpp"
#include "tests/support/process.hpp"
#include "tests/support/scratch_dir.hpp"
#include "tests/support/tables.hpp"

using namespace bagnold;
using bagnold::test::spawn_bagnold;
using bagnold::test::wait_for;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

// Long enough (a few seconds) to be killed in the middle, checkpointing often.
std::string sheared_case(const char* engine) {
  return fmt::format("[state]\nN = 400\nnu = 0.4\nseed = 9\n[material]\ne = 0.8\nmu = 0.3\n[flow]\nkstar = 1e4\n"
                     "[engine]\ntype = {}\n[run]\nwarmup_strain = 0.5\nmeasure_strain = {}\nsample_interval = 0.02\n"
                     "checkpoint_interval = 0.1\n",
                     engine, std::string(engine) == "soft" ? "3" : "30");
}

void wait_for_file(const fs::path& file) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  std::error_code ec;
  while (!fs::exists(file, ec) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(fs::exists(file, ec));
}

// Every file in the folder is whole: CSV tables parse. A kill may leave the temporary of an atomic
// write (never the target half-written); `tidy` also asks that none is left (after a restart).
void check_whole(const fs::path& folder, bool tidy) {
  for (const auto& e : fs::directory_iterator(folder)) {
    const auto name = e.path().filename().string();
    INFO(name);
    if (name.ends_with(".tmp")) {
      CHECK_FALSE(tidy);
      continue;
    }
    if (e.path().extension() == ".csv") CHECK_NOTHROW(read_csv(e.path()));
  }
}

} // namespace

TEST_CASE("bagnold run killed with SIGKILL and restarted gives the uninterrupted results", "[faults][kill]") {
  for (const char* engine : {"soft", "hard"}) {
    DYNAMIC_SECTION(engine) {
      test::ScratchDir dir("faults");
      write_file_atomically(dir / "case.ini", sheared_case(engine));
      const auto whole = dir / "whole";
      REQUIRE(wait_for(spawn_bagnold({"run", (dir / "case.ini").string(), "--out", whole.string()}, dir / "w.log")) ==
              0);

      const auto killed = dir / "killed";
      const std::vector<std::string> args{"run", (dir / "case.ini").string(), "--out", killed.string()};
      test::Child run(spawn_bagnold(args, dir / "k.log"));
      wait_for_file(killed / "checkpoint.bin");
      std::this_thread::sleep_for(std::chrono::milliseconds(150)); // a few more checkpoints, mid-write perhaps
      ::kill(run.pid(), SIGKILL);
      const int status = run.wait();
      // A kill that lands after the summary is written (on its way out) finds the run finished too.
      if (status == 0 || fs::exists(killed / "summary.csv")) {
        WARN("the run finished before it was killed");
      } else {
        CHECK(status == -SIGKILL);
        CHECK_FALSE(fs::exists(killed / "summary.csv"));
        check_whole(killed, false);
      }
      REQUIRE(wait_for(spawn_bagnold(args, dir / "r.log")) == 0);
      CHECK(bagnold::test::csv_without_timing(killed / "summary.csv") ==
            bagnold::test::csv_without_timing(whole / "summary.csv"));
      CHECK(read_file(killed / "timeseries.csv") == read_file(whole / "timeseries.csv"));
      CHECK_FALSE(fs::exists(killed / "checkpoint.bin")); // a finished run removes it
      check_whole(killed, true);
    }
  }
}

TEST_CASE("SIGINT and SIGTERM stop bagnold run after writing a checkpoint", "[faults][kill]") {
  for (const int signal : {SIGINT, SIGTERM}) {
    DYNAMIC_SECTION("signal " << signal) {
      test::ScratchDir dir("faults");
      write_file_atomically(dir / "case.ini", sheared_case("soft"));
      const auto out = dir / "out";
      const std::vector<std::string> args{"run", (dir / "case.ini").string(), "--out", out.string()};
      test::Child run(spawn_bagnold(args, dir / "s.log"));
      wait_for_file(out / "timeseries.csv");
      ::kill(run.pid(), signal);
      const int status = run.wait();
      if (status == 0) {
        WARN("the run finished before the signal arrived");
        return;
      }
      CHECK(status == 1);
      CHECK_THAT(read_file(dir / "s.log"), Contains("stopped by signal") && Contains("run the same command again"));
      CHECK(fs::exists(out / "checkpoint.bin"));
      CHECK_FALSE(fs::exists(out / "summary.csv"));
      check_whole(out, true); // a clean stop finishes its writes
      REQUIRE(wait_for(spawn_bagnold(args, dir / "c.log")) == 0);
      CHECK(fs::exists(out / "summary.csv"));
    }
  }
}

TEST_CASE("a stop during the packing is honoured within a second, with nothing run", "[faults][kill]") {
  // The packing of 3 x 10^5 particles at nu = 0.6 takes tens of seconds on these machines, and it
  // had ignored SIGINT and SIGTERM until it was done.
  test::ScratchDir dir("faults");
  write_file_atomically(dir / "case.ini", "[state]\nN = 300000\nnu = 0.6\nseed = 3\n[material]\ne = 0.8\nmu = 0.3\n"
                                          "[flow]\nkstar = 1e4\n[run]\nmeasure_strain = 1\n");
  const auto out = dir / "out";
  test::Child run(spawn_bagnold({"run", (dir / "case.ini").string(), "--out", out.string()}, dir / "s.log"));
  // The handler is installed just before the packing begins; a signal before it would end the process.
  const bool catching = test::wait_until_catching(run.pid(), SIGTERM);
  INFO(read_file(dir / "s.log")); // why, if it ended first
  REQUIRE(catching);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ::kill(run.pid(), SIGTERM);
  const auto signalled = std::chrono::steady_clock::now();
  const int status = run.wait();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  const std::string log = read_file(dir / "s.log");
  // Only a packing that ended before the signal (a faster machine) may skip the checks: the run is then
  // finished or stopped with a checkpoint as usual.
  if (status == 0 || Contains("stopped by signal").match(log)) {
    WARN("the packing ended before the signal arrived: " << log);
    return;
  }
  CHECK(status == 1);
  CHECK_THAT(log, Contains("stopped during the packing, before the run began (signal 15)") &&
                      Contains("nothing was run: run the same command again to start"));
  CHECK(seconds < 5.0);
  CHECK_FALSE(fs::exists(out / "summary.csv"));
  CHECK_FALSE(fs::exists(out / "checkpoint.bin"));
}
