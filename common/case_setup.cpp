#include "common/case_setup.hpp"

#include <algorithm>
#include <cmath>

#include "common/random.hpp"

namespace bagnold {

template <int D>
InitialState<D> initial_state(const Case& c, const std::function<bool()>& stop_requested) {
  const double shear_rate = c.flow.shear_rate;
  const double d = c.material.d;
  Random packing_rng(c.state.seed, 0);
  InitialState<D> init = make_packing<D>(packing_spec(c), packing_rng, shear_rate, stop_requested);
  Random velocity_rng(c.state.seed, 1);
  const double temperature =
      c.state.temperature.value_or(shear_rate > 0.0 ? 0.1 * shear_rate * shear_rate * d * d : 1.0);
  set_maxwellian_velocities(init.particles, velocity_rng, temperature);
  add_shear_profile(init.particles, init.box);
  return init;
}

template <int D>
PackingDraw packing_draw(const Case& c) {
  return draw_packing_box<D>(packing_spec(c), Random(c.state.seed, 0));
}

RunSchedule run_schedule(const Case& c) {
  RunSchedule s;
  s.sheared = c.flow.shear_rate > 0.0;
  s.time_per_unit = s.sheared ? 1.0 / c.flow.shear_rate : 1.0;
  s.warmup = s.sheared ? c.run.warmup_strain.value_or(0.0) : c.run.warmup_time.value_or(0.0);
  s.measure = s.sheared ? c.run.measure_strain.value_or(0.0) : c.run.measure_time.value_or(0.0);
  // The default: 400 samples, at most 0.05 strain apart under shear, but never more than most_samples.
  s.interval = c.run.sample_interval.value_or(
      std::max(std::min(s.measure / 400.0, s.sheared ? 0.05 : INFINITY), s.measure / RunSection::most_samples));
  return s;
}

template InitialState<2> initial_state<2>(const Case&, const std::function<bool()>&);
template InitialState<3> initial_state<3>(const Case&, const std::function<bool()>&);
template PackingDraw packing_draw<2>(const Case&);
template PackingDraw packing_draw<3>(const Case&);

} // namespace bagnold
