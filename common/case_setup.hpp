#pragma once
// What both engines' run protocols derive from a case in the same way, so that a matched hard/soft
// pair starts from the same state and measures on the same schedule.
#include "common/io/case_file.hpp"
#include "common/packing.hpp"

namespace bagnold {

// The initial state of a case: the packing at state.nu (generator stream 0 of state.seed),
// Maxwellian peculiar velocities at state.temperature (stream 1; default 0.1 (gammadot d)^2 with
// shear, else 1) and the shear profile on top. `stop_requested` as for make_packing.
template <int D>
InitialState<D> initial_state(const Case& c, const std::function<bool()>& stop_requested = {});

// What the packing of initial_state will draw (draw_packing_box with the same generator stream).
template <int D>
PackingDraw packing_draw(const Case& c);

// Progress is counted in strain with shear and in time without: the run's schedule in those units.
struct RunSchedule {
  bool sheared;
  double time_per_unit; // 1 / shear_rate, or 1
  double warmup;        // warmup_strain or warmup_time
  double measure;       // measure_strain or measure_time
  double interval;      // sample_interval (default: measure / 400, at most 0.05 strain)
};
RunSchedule run_schedule(const Case& c);

extern template InitialState<2> initial_state<2>(const Case&, const std::function<bool()>&);
extern template InitialState<3> initial_state<3>(const Case&, const std::function<bool()>&);
extern template PackingDraw packing_draw<2>(const Case&);
extern template PackingDraw packing_draw<3>(const Case&);

} // namespace bagnold
