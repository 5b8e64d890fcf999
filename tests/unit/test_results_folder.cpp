#include <filesystem>

#include <catch2/catch.hpp>

#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"
#include "common/io/results_folder.hpp"
#include "tests/support/scratch_dir.hpp"

using namespace bagnold;

namespace {

const char* sheared_case = "[state]\nnu = 0.5\nseed = 42\n[material]\ne = 0.7\nmu = 0.5\n[flow]\nkstar = 1e5\n"
                           "[run]\nwarmup_strain = 5\nmeasure_strain = 20\n";
} // namespace

TEST_CASE("a results folder holds the resolved, re-runnable case, the summary and the time series", "[results]") {
  test::ScratchDir tmp("results-folder");
  const ResultsFolder folder(tmp.path() / "nested" / "run1");
  REQUIRE(std::filesystem::is_directory(folder.path()));
  const Case c = parse_case(sheared_case, {"state.N=500"});
  folder.write_case(c);
  // Re-runnable as is: reading it back gives the same case, seed included.
  const Case again = read_case(folder.case_path());
  CHECK(again == c);
  CHECK(again.state.seed == 42);
  CHECK(again.state.N == 500);

  CsvTable summary({"tau_bagnold", "tau_bagnold_err"});
  summary.add_row({1.25, 0.03});
  folder.write_summary(summary);
  CHECK(read_file(folder.summary_path()) == "tau_bagnold,tau_bagnold_err\n1.25,0.03\n");
  CsvTable two({"x"});
  two.add_row({1.0});
  two.add_row({2.0});
  REQUIRE_THROWS_AS(folder.write_summary(two), std::logic_error);

  {
    auto series = folder.time_series({"strain", "tau_bagnold"});
    series.append({0.5, 1.0});
    series.flush();
    CHECK(read_file(folder.time_series_path()) == "strain,tau_bagnold\n0.5,1\n");
  }
  CHECK(folder.snapshot_path(12, "extxyz") == folder.path() / "snapshots" / "frame_000012.extxyz");
  CHECK(std::filesystem::is_directory(folder.path() / "snapshots"));
  // Nothing else was left behind: no temporary files.
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder.path())) files += entry.is_regular_file();
  CHECK(files == 3);
}

TEST_CASE("a results folder under a regular file is refused with its path", "[results][input]") {
  test::ScratchDir tmp("results-folder");
  std::filesystem::create_directories(tmp.path());
  write_file_atomically(tmp.path() / "plainfile", "x");
  REQUIRE_THROWS_WITH(ResultsFolder(tmp.path() / "plainfile" / "run"), Catch::Contains("plainfile"));
}

TEST_CASE("a fresh run removes what an earlier run left, and nothing else", "[results]") {
  test::ScratchDir tmp("results-folder-fresh");
  const ResultsFolder folder(tmp.path() / "run");
  const Case first = parse_case(sheared_case, {"state.N=500"});
  folder.write_case(first);
  CsvTable summary({"tau_bagnold"});
  summary.add_row({1.0});
  folder.write_summary(summary);
  folder.time_series({"strain", "tau_bagnold"}).flush();
  for (std::size_t k = 0; k < 5; ++k) write_file_atomically(folder.snapshot_path(k, "extxyz"), "frame");
  write_file_atomically(folder.path() / "notes.txt", "mine");
  write_file_atomically(folder.path() / "snapshots" / "rendering.png", "mine");

  const Case second = parse_case(sheared_case, {"state.N=600"});
  folder.begin_fresh_run(second);
  CHECK(read_case(folder.case_path()) == second);
  CHECK_FALSE(std::filesystem::exists(folder.summary_path()));
  CHECK_FALSE(std::filesystem::exists(folder.time_series_path()));
  for (std::size_t k = 0; k < 5; ++k) CHECK_FALSE(std::filesystem::exists(folder.snapshot_path(k, "extxyz")));
  CHECK(read_file(folder.path() / "notes.txt") == "mine");
  CHECK(read_file(folder.path() / "snapshots" / "rendering.png") == "mine");
}

TEST_CASE("a fresh run removes a snapshots folder that held only frames", "[results]") {
  // A run of the new case that fails before its first snapshot must not leave an empty folder that
  // reads as a run without frames.
  test::ScratchDir tmp("results-folder-frames-only");
  const ResultsFolder folder(tmp.path() / "run");
  for (std::size_t k = 0; k < 3; ++k) write_file_atomically(folder.snapshot_path(k, "extxyz"), "frame");
  folder.begin_fresh_run(parse_case(sheared_case, {"state.N=600"}));
  CHECK_FALSE(std::filesystem::exists(folder.path() / "snapshots"));
  // A link to storage elsewhere stays, emptied of frames.
  const auto elsewhere = tmp.path() / "scratch";
  std::filesystem::create_directories(elsewhere);
  std::filesystem::create_directory_symlink(elsewhere, folder.path() / "snapshots");
  write_file_atomically(folder.snapshot_path(0, "extxyz"), "frame");
  folder.begin_fresh_run(parse_case(sheared_case, {"state.N=600"}));
  CHECK(std::filesystem::is_symlink(folder.path() / "snapshots"));
  CHECK(std::filesystem::is_directory(elsewhere));
  CHECK_FALSE(std::filesystem::exists(elsewhere / "frame_000000.extxyz"));
}
