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
#include "common/run_options.hpp"

namespace bagnold::soft {

using bagnold::RunOptions;
using bagnold::RunProgress;
using bagnold::RunResult;

// Throws InputError for cases that cannot run (checked before anything is computed or written).
RunResult run_soft_case(const Case& c, const RunOptions& options);

// The checks run_soft_case makes before its packing (check_case_can_run, then what needs the radii
// the packing will draw: the engine's particle limit, the clock's 2^52 steps, a sample interval of at
// least one step), for a study to refuse a case before its first case runs. A hard case passes.
void check_case_fits(const Case& c);

} // namespace bagnold::soft
