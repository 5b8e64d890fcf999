// A study under `mpirun -np 2` (builds with -DBAGNOLD_WITH_MPI=ON): both ranks run cases, rank 0
// gathers one folder, and the tables equal those of the same study in one process.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <string>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include "common/io/atomic_file.hpp"
#include "common/io/csv.hpp"
#include "tests/support/scratch_dir.hpp"
#include "tests/support/tables.hpp"

using namespace bagnold;

namespace {

const char* study = R"([study]
name = mpi
[state]
N = 150
seed = 5
[material]
e = 0.8
mu = 0.4
[run]
warmup_strain = 0.5
measure_strain = 1.5
[sweep]
state.nu = 0.3, 0.4
flow.kstar = 1e3, 1e4, 1e5
)";

} // namespace

TEST_CASE("mpirun -np 2 spreads a study over both ranks into one folder with the same tables", "[study][mpi]") {
  test::ScratchDir dir("mpi");
  write_file_atomically(dir / "study.ini", study);
  // Open MPI refuses root (CI containers) unless told; --oversubscribe: the machine may have 1 core.
  // timeout: a hang fails the test instead of the CI run.
  const std::string mpirun =
      fmt::format("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 300 {} {} 2 --oversubscribe",
                  MPIEXEC_EXECUTABLE, MPIEXEC_NUMPROC_FLAG);
  const auto spread = dir / "spread";
  const std::string command =
      fmt::format("{} {} study regime-map {} --out {} --jobs 1 --no-figures > {} 2>&1", mpirun, BAGNOLD_EXECUTABLE,
                  (dir / "study.ini").string(), spread.string(), (dir / "mpi.log").string());
  const int status = std::system(command.c_str());
  const std::string log = read_file(dir / "mpi.log");
  INFO(log);
  REQUIRE(status == 0);
  CHECK_THAT(log,
             Catch::Contains("on each of 2 MPI ranks") && Catch::Contains("(rank 0)") && Catch::Contains("(rank 1)"));
  const auto alone = dir / "alone";
  REQUIRE(std::system(fmt::format("{} study regime-map {} --out {} --no-figures > /dev/null 2>&1", BAGNOLD_EXECUTABLE,
                                  (dir / "study.ini").string(), alone.string())
                          .c_str()) == 0);
  CHECK(read_csv(spread / "cases.csv").row_count() == 8);
  CHECK(bagnold::test::csv_without_timing(spread / "cases.csv") ==
        bagnold::test::csv_without_timing(alone / "cases.csv"));
  CHECK(read_file(spread / "regime_map.csv") == read_file(alone / "regime_map.csv"));
  CHECK(read_file(spread / "boundary.csv") == read_file(alone / "boundary.csv"));
}

TEST_CASE("an error on rank 0 alone (its folder locked by another study) ends every rank", "[study][mpi]") {
  test::ScratchDir dir("mpi-locked");
  write_file_atomically(dir / "study.ini", study);
  const auto out = dir / "locked";
  std::filesystem::create_directories(out);
  // Another study holds the folder's lock; rank 0 is refused before the ranks' first barrier, and the
  // other rank had waited there for ever. timeout: a hang fails the test instead of the CI run.
  const int other = ::open((out / "study.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  REQUIRE(other >= 0);
  REQUIRE(::flock(other, LOCK_EX | LOCK_NB) == 0);
  const std::string command = fmt::format(
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 {} {} 2 --oversubscribe {} study "
      "regime-map {} --out {} --jobs 1 --no-figures > {} 2>&1",
      MPIEXEC_EXECUTABLE, MPIEXEC_NUMPROC_FLAG, BAGNOLD_EXECUTABLE, (dir / "study.ini").string(), out.string(),
      (dir / "mpi.log").string());
  const int status = std::system(command.c_str());
  ::close(other);
  const std::string log = read_file(dir / "mpi.log");
  INFO(log);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) != 0);
  CHECK(WEXITSTATUS(status) != 124); // not the timeout: every rank ended
  CHECK_THAT(log, Catch::Contains("is in use by another study") && Catch::Contains("which ends them all"));
  CHECK_FALSE(std::filesystem::exists(out / "study.ini"));
}
