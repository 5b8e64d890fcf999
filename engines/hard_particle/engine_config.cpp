#include "engines/hard_particle/engine_config.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"

namespace bagnold::hard {

HardEngineConfig HardEngineConfig::from_material(const Material& material) {
  HardEngineConfig c;
  c.law = material.hard_law();
  if (material.has_stiffness()) c.tc_duration = material.contact_time();
  return c;
}

bool HardEngineConfig::dissipative() const {
  // With mu > 0 and beta0 > -1 sticking (|beta| < 1) or sliding (beta < beta0) loses energy; beta0 = -1
  // gives no tangential impulse at all.
  return law.e < 1.0 || (law.mu > 0.0 && law.beta0 > -1.0);
}

bool HardEngineConfig::uses_tc_model() const {
  if (!tc_model || !dissipative()) return false;
  if (!tc_duration)
    throw InputError("engine.tc_duration is missing: the TC model (on by default where collisions dissipate) needs "
                     "the contact duration t_c; give the material a stiffness (k* or K), set engine.tc_duration, or "
                     "turn the model off (engine.tc_model = off)");
  require_in_range("engine.tc_duration", *tc_duration, Range::non_negative());
  return *tc_duration > 0.0;
}

double HardEngineConfig::shell_for(double shortest_side, double d) const {
  if (shell) return require_in_range("engine.shell", *shell, Range::open_closed(0.0, 1.0));
  // The cell lattice needs 4 cells per side of width d (1 + 2 s) at least (5 along x under shear, but
  // sheared boxes use cells, not lists). Below the floor the lattice's own error names the box.
  double s = std::clamp((shortest_side / (4.0 * d) - 1.0) / 2.0, smallest_fitted_shell, default_shell);
  // Round-off in d (1 + 2 s) can leave the lattice's floor(L / width) at 3 where the exact quotient is 4
  // (d = 0.1, N = 79 at nu = 0.45, for one): step down by ulps until it counts 4, as the lattice will.
  while (s > smallest_fitted_shell && std::floor(shortest_side / (d * (1.0 + 2.0 * s))) < 4.0)
    s = std::nextafter(s, 0.0);
  return s;
}

std::string_view to_string(RunState s) { return s == RunState::collapsed ? "collapsed" : "running"; }

} // namespace bagnold::hard
