#pragma once
// The study's "time left" estimate. Case costs are estimated before the run (estimate_cost in
// matched_cases.cpp, seconds on one core from a rough model); the estimate is calibrated by what the
// run has seen so far: the finished cases and the part of each running case already done. Without
// the running cases the first estimate was the bare model, about 1.5 times too long on the default
// map, until the first case finished.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace bagnold::studies {

struct CaseInProgress {
  double cost = 0.0;              // the case's estimated cost
  double fraction = 0.0;          // of it done, [0, 1]
  double fraction_at_start = 0.0; // done when its rate began to be timed (its first progress report)
  double seconds = 0.0;           // wall time since then
};

// A running case calibrates once this fraction of it has been timed: a shorter stretch is noisy.
inline constexpr double calibrating_fraction = 0.2;

// Wall seconds per unit of estimated cost; 1 (the model itself) before anything can calibrate it.
// cost_done, seconds_done: the finished cases that ran to their end (one that stopped early took
// only part of its cost and would make the estimate far too short).
inline double seconds_per_cost(double cost_done, double seconds_done, const std::vector<CaseInProgress>& running) {
  double cost = cost_done, seconds = seconds_done;
  for (const auto& r : running) {
    const double here = r.fraction - r.fraction_at_start;
    if (here >= calibrating_fraction && r.cost > 0.0) {
      cost += r.cost * here;
      seconds += r.seconds;
    }
  }
  return cost > 0.0 && seconds > 0.0 ? seconds / cost : 1.0;
}

// Seconds until the unfinished cost (the cases not finished, running ones at their full cost) is
// done by `workers` cases at a time; the rest as in seconds_per_cost.
inline double seconds_left(double cost_unfinished, double cost_done, double seconds_done,
                           const std::vector<CaseInProgress>& running, std::size_t workers) {
  double left = cost_unfinished;
  for (const auto& r : running) left -= r.cost * std::clamp(r.fraction, 0.0, 1.0);
  return std::max(0.0, left) * seconds_per_cost(cost_done, seconds_done, running) /
         static_cast<double>(std::max<std::size_t>(workers, 1));
}

} // namespace bagnold::studies
