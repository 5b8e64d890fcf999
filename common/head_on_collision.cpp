#include "common/head_on_collision.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "common/geometry.hpp"

namespace bagnold {

namespace {

void check_setup(const HeadOnCollisionSetup& s) {
  require_in_range("--mass", s.mass, Range::positive());
  require_in_range("--radius", s.radius, Range::positive());
  require_in_range("--vn", s.approach_speed, Range::positive());
  require_in_range("--dt-fraction", s.dt_fraction, Range::open_closed(0.0, 0.5));
  require_in_range("--phase", s.phase, Range{0.0, 1.0, false, true});
  if (s.dimension != 2 && s.dimension != 3)
    throw InputError(fmt::format("--dimension = {} is invalid: expected 2 or 3", s.dimension));
  // Validates K and C against critical damping for this pair.
  SpringDashpot::from_stiffness_and_damping(s.law.K, s.law.C, PairMass::equal(s.mass));
}

template <int D>
struct TwoBodies {
  Vec<D> x[2], v[2], a[2];
};

template <int D>
HeadOnCollisionResult integrate(const HeadOnCollisionSetup& s) {
  const PairMass pair = PairMass::equal(s.mass);
  const double tc = s.clamp_attraction ? s.law.clamped_contact_time(pair) : s.law.contact_time(pair);
  const double dt = s.dt_fraction * tc;
  const double vn = s.approach_speed;

  // Sphere 0 moves along +x, sphere 1 along -x; the gap closes at t = (2 + phase) dt.
  TwoBodies<D> b;
  const double gap = vn * (2.0 + s.phase) * dt;
  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? -1.0 : 1.0;
    b.x[k] = Vec<D>::Zero();
    b.x[k].x() = side * (s.radius + 0.5 * gap);
    b.v[k] = Vec<D>::Zero();
    b.v[k].x() = -side * 0.5 * vn;
    b.a[k] = Vec<D>::Zero();
  }

  struct ContactState {
    double overlap, approach_rate, force;
  };
  auto contact = [&](const Vec<D> (&x)[2], const Vec<D> (&v)[2]) {
    const Vec<D> r = x[1] - x[0];
    const double dist = r.norm();
    const Vec<D> n = r / dist;
    const double overlap = 2.0 * s.radius - dist;
    const double rate = (v[0] - v[1]).dot(n);
    double force = overlap > 0.0 ? s.law.normal_force(overlap, rate) : 0.0;
    if (s.clamp_attraction) force = std::max(force, 0.0);
    return ContactState{overlap, rate, force};
  };
  // The contact criterion whose sign change marks release: overlap, or the force for the clamped law.
  auto in_contact_measure = [&](const ContactState& c) {
    return s.clamp_attraction ? s.law.normal_force(c.overlap, c.approach_rate) : c.overlap;
  };

  double t = 0.0, t_touch = NAN, t_release = NAN;
  long steps_in_contact = 0;
  ContactState prev = contact(b.x, b.v);
  bool touched = false;
  const long max_steps = static_cast<long>(std::ceil(20.0 / s.dt_fraction)) + 10;
  for (long step = 0; step < max_steps; ++step) {
    Vec<D> v_half[2], v_pred[2];
    for (int k = 0; k < 2; ++k) {
      v_half[k] = b.v[k] + 0.5 * dt * b.a[k];
      b.x[k] += dt * v_half[k];
      v_pred[k] = v_half[k] + 0.5 * dt * b.a[k];
    }
    const ContactState now = contact(b.x, v_pred);
    const Vec<D> n = (b.x[1] - b.x[0]).normalized();
    b.a[0] = -now.force / s.mass * n;
    b.a[1] = now.force / s.mass * n;
    for (int k = 0; k < 2; ++k) b.v[k] = v_half[k] + 0.5 * dt * b.a[k];
    t += dt;

    if (!touched && now.overlap > 0.0) {
      touched = true;
      t_touch = t - dt * now.overlap / (now.overlap - prev.overlap);
    }
    if (touched) {
      const double m_now = in_contact_measure(now);
      if (m_now > 0.0 && now.overlap > 0.0) {
        ++steps_in_contact;
      } else {
        const double m_prev = in_contact_measure(prev);
        t_release = t - dt * (-m_now) / (m_prev - m_now);
        break;
      }
    }
    prev = now;
  }
  if (std::isnan(t_release))
    throw std::runtime_error("head-on collision did not end within 20 contact times (over-damped law?)");

  const Vec<D> n = (b.x[1] - b.x[0]).normalized();
  const double separation_speed = (b.v[1] - b.v[0]).dot(n);
  return {dt,
          s.clamp_attraction ? s.law.clamped_restitution(pair) : s.law.restitution(pair),
          separation_speed / vn,
          tc,
          t_release - t_touch,
          steps_in_contact};
}
} // namespace

HeadOnCollisionResult simulate_head_on_collision(const HeadOnCollisionSetup& setup) {
  check_setup(setup);
  return setup.dimension == 2 ? integrate<2>(setup) : integrate<3>(setup);
}

} // namespace bagnold
