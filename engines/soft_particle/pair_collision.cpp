#include "engines/soft_particle/pair_collision.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/step_stability.hpp"
#include "engines/soft_particle/soft_engine.hpp"

namespace bagnold::soft {

namespace {

void check(const PairCollisionSetup& s) {
  require_in_range("--vn", s.approach_speed, Range::positive());
  require_in_range("--angle", s.angle, Range{0.0, 0.5 * pi, false, true});
  // The case file's range (engine.dt_fraction): a step collide takes is one a run could take.
  require_in_range("--dt-fraction", s.dt_fraction, Range::closed(1e-6, 0.2));
  require_in_range("--phase", s.phase, Range{0.0, 1.0, false, true});
  require_in_range("--tangential-damping", s.tangential_damping, Range::closed(0.0, 1e6));
}

template <int D>
Angular<D> angular_momentum(const ParticleSet<D>& p) {
  Angular<D> l = angular_zero<D>();
  for (std::size_t i = 0; i < p.size(); ++i)
    l += p.mass[i] * cross(p.position[i], p.velocity[i]) + p.inertia[i] * p.spin[i];
  return l;
}

double magnitude(double w) { return std::abs(w); }
double magnitude(const Eigen::Vector3d& w) { return w.norm(); }

template <int D>
PairCollisionResult run(const Material& material, const PairCollisionSetup& s) {
  const double d = material.diameter();
  const double a = 0.5 * d;
  const PairMass pair = material.reference_pair();
  const double gn = s.approach_speed * std::cos(s.angle);
  const double gt = s.approach_speed * std::sin(s.angle);
  const double tc =
      material.hertz_law() ? material.hertz_law()->elastic_contact_time(pair, 0.5 * a, gn) : material.contact_time();
  const double dt = s.dt_fraction * tc;
  // Inputs the integrator cannot honour are refused, not run: overlaps beyond half a radius (the
  // spheres would pass through), a step that explicit stepping makes unstable (unless the caller asks
  // to see what it does), steps lost in round-off.
  const double deepest = material.hertz_law() ? material.hertz_law()->max_overlap(pair, 0.5 * a, gn)
                                              : gn * std::sqrt(pair.reduced / material.stiffness());
  if (deepest > 0.5 * a)
    throw InputError(fmt::format("--vn = {} would press the spheres {} deep, beyond half a radius ({}): lower --vn or "
                                 "raise --K",
                                 s.approach_speed, deepest, 0.5 * a));
  // Hertz: omega dt and gamma dt at the deepest overlap are the same for every impact speed when dt is
  // dt_fraction of that speed's contact time, so the material's reference impact stands for this one.
  if (s.check_step)
    require_stable_step(material, s.dt_fraction, s.tangential_damping,
                        {"--dt-fraction", "--e", "--tangential-damping", "--ks-over-k"});
  if (gn * dt < 1e-9 * a)
    throw InputError(fmt::format("a step moves the spheres {:.3g} along their line of centres (less than 1e-9 of a "
                                 "radius): --K, --vn, or an --angle this near 90 degrees, is too extreme for "
                                 "double precision",
                                 gn * dt));

  ParticleSet<D> p;
  Vec<D> g = Vec<D>::Zero();
  g.x() = gn;
  g.y() = gt;
  // Placed so that they touch (2 + phase) steps in, with the line of centres along x at that instant:
  // each starts where it will be at contact less its velocity times that time. (With both on the x axis
  // at the start, the tangential motion turned the line of centres before contact, and a grazing impact
  // on a soft spring missed altogether: k* = 100 at 89.3 degrees never touched.)
  const double gap = gn * (2.0 + s.phase) * dt;
  Vec<D> x0 = Vec<D>::Zero(), x1 = Vec<D>::Zero();
  x0.x() = -(a + 0.5 * gap);
  x1.x() = a + 0.5 * gap;
  if (gt != 0.0) {
    const double slide = gt * (2.0 + s.phase) * dt;
    x0.y() = -0.5 * slide;
    x1.y() = 0.5 * slide;
  }
  p.add(x0, 0.5 * g, a, material.density());
  p.add(x1, -0.5 * g, a, material.density());
  // A box wide enough that the spheres meet no image during the run.
  const Box<D> box(Vec<D>::Constant(20.0 * d + 4.0 * s.approach_speed * tc), 0.0);

  const double energy_before = 0.5 * pair.reduced * s.approach_speed * s.approach_speed; // no spin before
  const Angular<D> l_before = angular_momentum(p);
  SoftSettings settings;
  settings.dt = dt;
  settings.skin = 0.2 * d;
  settings.spatial_sort = false; // keep sphere 0 at index 0
  settings.tangential_damping = s.tangential_damping;
  SoftEngine<D> engine(std::move(p), box, material, settings);
  const long max_steps = static_cast<long>(std::ceil(20.0 / s.dt_fraction)) + 10;
  long steps = 0;
  while (engine.tallies().ended_contacts == 0 && steps++ < max_steps) engine.step();
  if (engine.tallies().ended_contacts == 0)
    throw std::runtime_error("the collision did not end within 20 contact times: an over-damped law, or an --angle so "
                             "near 90 degrees that the spheres slide along each other instead of rebounding");
  engine.step(); // one more step: the final half-kick has no force left

  const auto& q = engine.particles();
  const Vec<D> n = (q.position[0] - q.position[1]).normalized(); // from 1 to 0
  const Vec<D> g_after = q.velocity[0] - q.velocity[1];
  const Vec<D> vc = g_after - cross(a * q.spin[0] + a * q.spin[1], n);
  const double gn_after = vc.dot(n); // n points from 1 to 0: separating is > 0
  const Vec<D> vt_after = vc - vc.dot(n) * n;

  PairCollisionResult r{};
  r.dt = dt;
  r.normal_speed = gn;
  r.restitution_predicted = material.realised_restitution();
  r.restitution_measured = gn_after / gn;
  r.tangential_restitution = gt > 0.0 ? -vt_after.y() / gt : NAN;
  r.spin_after = magnitude(q.spin[0]);
  // The engine's contact lasts as long as the overlap; with the force clamped that outlasts the force
  // (tc, which sets the step) by C/K.
  r.contact_time_predicted =
      material.clamp_attraction() && !material.hertz_law() ? material.normal_law().clamped_overlap_time(pair) : tc;
  r.contact_time_measured = engine.tallies().duration_sum;
  const Angular<D> l_after = angular_momentum(q);
  const double l_scale = magnitude(l_before);
  r.angular_momentum_error = l_scale > 0.0 ? magnitude(Angular<D>(l_after - l_before)) / l_scale : magnitude(l_after);
  r.energy_loss_fraction = 1.0 - engine.kinetic_energy() / energy_before;
  return r;
}
} // namespace

PairCollisionResult simulate_pair_collision(const Material& material, const PairCollisionSetup& s) {
  check(s);
  if (!material.has_stiffness()) (void)material.normal_law(); // throws the "no stiffness" message
  return material.dimension() == 2 ? run<2>(material, s) : run<3>(material, s);
}

} // namespace bagnold::soft
