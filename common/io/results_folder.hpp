#pragma once
// A results folder: everything one run leaves behind, beside the exact input that produced it.
//
//   DIR/case.ini          the fully resolved case (every key, defaults written out, the seed): re-runnable
//   DIR/summary.csv       one header row and one data row (columns: docs/outputs.md)
//   DIR/timeseries.csv    one row per sample
//   DIR/snapshots/        frame_000000.extxyz when snapshots are asked for
//   DIR/checkpoint.bin    the latest checkpoint when checkpoints are asked for
// Every file is written atomically (io/atomic_file.hpp): a killed run leaves whole files only.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <optional>

#include "common/io/case_file.hpp"
#include "common/io/checkpoint.hpp"
#include "common/io/csv.hpp"

namespace bagnold {

class ResultsFolder {
public:
  // Creates the folder (and parents) if needed; InputError naming it if that is impossible.
  explicit ResultsFolder(std::filesystem::path dir);

  [[nodiscard]] const std::filesystem::path& path() const { return dir_; }
  [[nodiscard]] std::filesystem::path case_path() const { return dir_ / "case.ini"; }
  [[nodiscard]] std::filesystem::path summary_path() const { return dir_ / "summary.csv"; }
  [[nodiscard]] std::filesystem::path time_series_path() const { return dir_ / "timeseries.csv"; }
  [[nodiscard]] std::filesystem::path checkpoint_path() const { return dir_ / "checkpoint.bin"; }
  // DIR/snapshots/frame_<index, 6 digits>.<extension>; creates DIR/snapshots.
  [[nodiscard]] std::filesystem::path snapshot_path(std::size_t index, std::string_view extension) const;

  void write_case(const Case& c) const;
  // A run that starts here from the beginning: what an earlier run left (summary.csv, timeseries.csv,
  // snapshots/frame_*, and snapshots/ itself once empty) is removed, so that none of it sits beside the
  // new case.ini as if it were the new run's, and the case is written. Other files are left alone.
  void begin_fresh_run(const Case& c) const;
  // std::logic_error unless the table has exactly one data row.
  void write_summary(const CsvTable& summary) const;
  [[nodiscard]] TimeSeriesWriter time_series(const std::vector<std::string>& header) const;

  // The checkpoint a stopped run of this case left here (section run.case holds its resolved text),
  // or none. A checkpoint of another case is refused with InputError rather than mixed in.
  [[nodiscard]] std::optional<CheckpointReader> checkpoint_of(const std::string& case_text) const;

private:
  std::filesystem::path dir_;
};

} // namespace bagnold
