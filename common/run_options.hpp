#pragma once
// What a caller gives and gets from one run of either engine (`bagnold run`): where to write, how to
// report progress and warnings, when to stop; the summary row and the cost.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "common/io/csv.hpp"

namespace bagnold {

struct RunProgress {
  double done;  // strain (with shear) or time done, warm-up included
  double total; // the same for the whole run
  double rate;  // particle-steps per second (soft) or collisions per second (hard)
  double seconds_left;
};

struct RunOptions {
  std::filesystem::path out;                        // results folder; empty: write nothing
  std::function<void(const RunProgress&)> progress; // called about once per second; may be empty
  std::function<void(const std::string&)> warn;     // warnings (e.g. a large dt_fraction)
  // Asked after every sample (soft) or piece (hard): true stops the run after writing a checkpoint into
  // `out` (SIGTERM, SIGINT); a later run of the same case into the same folder continues from it.
  std::function<bool()> stop_requested;
  // Asked during the set-up, before there is anything to save (the packing, which at large N takes
  // minutes, before each of its quench steps): true throws StopRequested (errors.hpp). Empty: not asked. Apart
  // from stop_requested so that a caller counting its calls sees only the run's.
  std::function<bool()> stop_during_setup;
  // Hard engine: also asked every this many collisions within a stretch between samples, so that a
  // long stretch (a hot or large system) still stops within about a second; at least 1.
  std::uint64_t stop_check_collisions = 1000000;
};

struct RunResult {
  bool finished = false;        // false: stopped on request, with a checkpoint to continue from
  CsvTable summary{{"state"}};  // one row, the columns of docs/outputs.md (finished runs)
  std::uint64_t steps = 0;      // time steps (soft) or collisions (hard), of the whole run
  std::uint64_t steps_here = 0; // of them, those this process made (fewer in a continued run)
  double wall_seconds = 0.0;
};

// Builds the summary row: names and values side by side, in the order they are added.
class SummaryBuilder {
public:
  void add(std::string name, CsvCell value) {
    names_.push_back(std::move(name));
    row_.push_back(std::move(value));
  }
  // A mean and its block standard error as name and name_err, both times scale.
  template <class MeanAndError>
  void add(const std::string& name, const MeanAndError& m, double scale) {
    add(name, m.mean * scale);
    add(name + "_err", m.error * scale);
  }
  CsvTable table() && {
    CsvTable t(std::move(names_));
    t.add_row(std::move(row_));
    return t;
  }

private:
  std::vector<std::string> names_;
  CsvRow row_;
};

} // namespace bagnold
