#pragma once
// The run protocol of a soft-particle case (`bagnold run CASE.ini` with engine.type = soft):
//   prepare a packing at nu (state.seed, stream 0), Maxwellian velocities at state.temperature
//   (stream 1; default 0.1 (gammadot d)^2 with shear, else 1) plus the shear profile;
//   run warmup_strain (or warmup_time), then measure over measure_strain (measure_time), sampling every
//   sample_interval; report every observable as a mean and block standard error in both scalings
//   (docs/outputs.md) and write the results folder. With run.checkpoint_interval > 0 the folder holds a
//   checkpoint while the run goes on; running the same case into the same folder continues from it,
//   bit for bit, and the finished run removes it.
// dt = dt_fraction * t_c of the lightest pair (polydisperse packings have pairs faster than the
// reference pair of two diameter-d particles).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "common/io/case_file.hpp"
#include "common/io/csv.hpp"

namespace bagnold::soft {

struct RunProgress {
  double done;  // strain (with shear) or time done, warm-up included
  double total; // the same for the whole run
  double particle_steps_per_second;
  double seconds_left;
};

struct RunOptions {
  std::filesystem::path out;                         // results folder; empty: write nothing
  std::function<void(const RunProgress&)> progress; // called about once per second; may be empty
  std::function<void(const std::string&)> warn;     // warnings (e.g. a large dt_fraction)
  // Asked after every sample: true stops the run after writing a checkpoint into `out` (SIGTERM,
  // SIGINT); a later run of the same case into the same folder continues from it.
  std::function<bool()> stop_requested;
};

struct RunResult {
  bool finished = false;       // false: stopped on request, with a checkpoint to continue from
  CsvTable summary{{"state"}}; // one row, the columns of docs/outputs.md (finished runs)
  std::uint64_t steps = 0;
  double wall_seconds = 0.0;
};

// Throws InputError for cases that cannot run (checked before anything is computed or written).
RunResult run_soft_case(const Case& c, const RunOptions& options);

} // namespace bagnold::soft
