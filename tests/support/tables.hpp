#pragma once
// Comparing result tables across runs: every column but those that time the machine.
#include <filesystem>
#include <string>
#include <vector>

#include "common/io/csv.hpp"

namespace bagnold::test {

// The table at `path` as CSV text without wall_seconds, particle_steps_per_second and
// collisions_per_second (they differ from run to run; every other cell is reproducible).
inline std::string csv_without_timing(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  std::vector<std::string> keep;
  for (const auto& name : t.header())
    if (name != "wall_seconds" && name != "particle_steps_per_second" && name != "collisions_per_second")
      keep.push_back(name);
  CsvTable out(keep);
  for (std::size_t i = 0; i < t.row_count(); ++i) {
    CsvRow row;
    for (const auto& name : keep) row.push_back(t.at(i, name));
    out.add_row(row);
  }
  return out.str();
}

} // namespace bagnold::test
