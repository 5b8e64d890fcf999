#pragma once
// The run protocol of a hard-particle case (`bagnold run CASE.ini` with engine.type = hard), the same
// as the soft engine's (engines/soft_particle/soft_run.hpp): packing at nu (state.seed, stream 0),
// Maxwellian velocities (stream 1; default T = 0.1 (gammadot d)^2 with shear, else 1) plus the shear
// profile; warm-up, then measurement in windows of sample_interval; block-averaged summary with the
// same columns (docs/outputs.md). The collision law is the Material's matched hard law (realised e,
// mu, beta0); the TC model uses engine.tc, else the Material's contact time. A run the watchdog
// finds collapsed ends with state `collapsed` in its summary instead of hanging.
#include <cstddef>
#include <optional>

#include "common/io/case_file.hpp"
#include "common/run_options.hpp"

namespace bagnold::hard {

RunResult run_hard_case(const Case& c, const RunOptions& options);

// The checks run_hard_case makes before its packing (check_case_can_run, and a box wide enough for the
// engine's cells from the radii the packing will draw), for a study to refuse a case before its first
// case runs. A soft case passes.
void check_case_fits(const Case& c);

// For a hard case whose box the engine's cells do not fit, a state.N (same seed and nu) whose box they
// fit; nothing for a case they fit (or a soft case). The case must pass check_case_can_run.
std::optional<std::size_t> state_n_that_fits(const Case& c);

} // namespace bagnold::hard
