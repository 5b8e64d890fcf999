// The soft engine on many particles: restart, conservation, Lees-Edwards consistency.
#include <cmath>

#include <catch2/catch.hpp>

#include "common/io/checkpoint.hpp"
#include "common/packing.hpp"
#include "common/random.hpp"
#include "engines/soft_particle/soft_engine.hpp"
#include "tests/support/checkpoint_edit.hpp"

using bagnold::test::rewrite_section;
using namespace bagnold;
using soft::SoftEngine;
using soft::SoftSettings;

namespace {
struct Setup {
  double nu = 0.5, e = 0.7, mu = 0.5, kstar = 1e4, shear_rate = 1.0, temperature = 0.1, dt_fraction = 0.02;
  double tangential_damping = 0.0;
  double polydispersity = 0.0;
  std::size_t N = 300;
  std::uint64_t seed = 3;
};

Material material_of(const Setup& s, int dimension) {
  MaterialInput in;
  in.dimension = dimension;
  in.restitution = s.e;
  in.friction = s.mu;
  in.shear_rate = s.shear_rate;
  if (s.shear_rate > 0) in.kstar = s.kstar;
  else in.stiffness = s.kstar;
  return Material(in);
}

template <int D>
InitialState<D> initial_state(const Setup& s) {
  Random rng(s.seed);
  PackingSpec spec{s.N, s.nu};
  spec.polydispersity = s.polydispersity;
  auto state = make_packing<D>(spec, rng, s.shear_rate);
  Random velocities(s.seed, 1);
  set_maxwellian_velocities(state.particles, velocities, s.temperature);
  add_shear_profile(state.particles, state.box);
  return state;
}

template <int D>
SoftEngine<D> make_engine(const Setup& s, InitialState<D> state) {
  const Material m = material_of(s, D);
  SoftSettings settings;
  settings.dt = s.dt_fraction * m.contact_time();
  settings.skin = 0.2;
  settings.enduring_contact_time = 2 * m.contact_time();
  settings.tangential_damping = s.tangential_damping;
  return SoftEngine<D>(std::move(state.particles), state.box, m, settings);
}

template <int D>
bool identical(const ParticleSet<D>& a, const ParticleSet<D>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a.position[i] != b.position[i] || a.velocity[i] != b.velocity[i] || a.spin[i] != b.spin[i]) return false;
  return true;
}
} // namespace

TEMPLATE_TEST_CASE_SIG("2n steps equal n steps, a checkpoint, a restore and n steps, bit for bit", "[soft][checkpoint]",
                       ((int D), D), 2, 3) {
  const Setup s;
  auto straight = make_engine<D>(s, initial_state<D>(s));
  auto first = make_engine<D>(s, initial_state<D>(s));
  const int n = 1500; // several list rebuilds and Lees-Edwards crossings
  for (int k = 0; k < n; ++k) {
    straight.step();
    first.step();
  }
  CheckpointWriter out;
  first.save(out);
  const auto in = CheckpointReader::from_bytes(out.bytes(), "test");
  Setup other = s;
  other.seed = 99; // a different state, entirely replaced by the restore
  auto restored = make_engine<D>(other, initial_state<D>(other));
  restored.restore(in);
  for (int k = 0; k < n; ++k) {
    straight.step(k + 1 == n);
    restored.step(k + 1 == n);
  }
  CHECK(straight.list_builds() > 3);
  CHECK(restored.time() == straight.time());
  CHECK(restored.steps() == straight.steps());
  CHECK(restored.box().offset() == straight.box().offset());
  CHECK(identical(restored.particles(), straight.particles()));
  CHECK(restored.tallies().new_contacts == straight.tallies().new_contacts);
  CHECK(restored.sample().stress.total() == straight.sample().stress.total());
}

// Beyond the caches the force loop prefetches and shares its load records along the loop (a ring
// taken modulo its size, the last cell plane's particles a record each); a record shared by two
// particles open at once would mix their forces. Forced on at N = 4000 (where the ring is a fraction
// of N), through list rebuilds, re-sorts, Lees-Edwards crossings and a restore, the run must stay the
// plain loop's bit for bit.
TEMPLATE_TEST_CASE_SIG("the force loop's form for large states gives the plain loop's results bit for bit",
                       "[soft][checkpoint]", ((int D), D), 2, 3) {
  Setup s;
  s.N = 4000;
  s.polydispersity = D == 2 ? 0.2 : 0.0;
  const auto engine = [&](bool large) {
    const Material m = material_of(s, D);
    SoftSettings settings;
    settings.dt = s.dt_fraction * m.contact_time();
    settings.enduring_contact_time = 2 * m.contact_time();
    settings.large_state_from = large ? 0 : s.N + 1;
    return SoftEngine<D>(initial_state<D>(s).particles, initial_state<D>(s).box, m, settings);
  };
  auto plain = engine(false);
  auto large = engine(true);
  CHECK(plain.load_slots() == s.N);
  CHECK(large.load_slots() < s.N * 3 / 4);
  const int n = 500;
  for (int k = 0; k < n; ++k) {
    plain.step(k + 1 == n);
    large.step(k + 1 == n);
  }
  CHECK(plain.list_builds() > 4); // at least one re-sort (every fourth build)
  CHECK(large.load_slots() < s.N * 3 / 4);
  CHECK(identical(large.particles(), plain.particles()));
  CHECK(large.sample().stress.total() == plain.sample().stress.total());
  // A restore sizes the records for the restored list.
  CheckpointWriter out;
  plain.save(out);
  auto restored = engine(true);
  for (int k = 0; k < 10; ++k) restored.step();
  restored.restore(CheckpointReader::from_bytes(out.bytes(), "test"));
  CHECK(restored.load_slots() < s.N * 3 / 4);
  for (int k = 0; k < n; ++k) {
    plain.step(k + 1 == n);
    restored.step(k + 1 == n);
  }
  CHECK(identical(restored.particles(), plain.particles()));
  CHECK(restored.tallies().new_contacts == plain.tallies().new_contacts);
}

// The engine takes shortcuts for equal particles (one reduced mass and radius for every pair); they
// must follow the restored particles, not the ones the engine was built with.
TEMPLATE_TEST_CASE_SIG("a polydisperse checkpoint restored into an engine built with equal particles runs on "
                       "bit for bit",
                       "[soft][checkpoint]", ((int D), D), 2, 3) {
  Setup s;
  s.polydispersity = 0.3;
  auto straight = make_engine<D>(s, initial_state<D>(s));
  const int n = 300;
  for (int k = 0; k < n; ++k) straight.step();
  CheckpointWriter out;
  straight.save(out);
  Setup equal = s;
  equal.polydispersity = 0.0;
  auto restored = make_engine<D>(equal, initial_state<D>(equal));
  restored.restore(CheckpointReader::from_bytes(out.bytes(), "test"));
  for (int k = 0; k < n; ++k) {
    straight.step(k + 1 == n);
    restored.step(k + 1 == n);
  }
  CHECK(identical(restored.particles(), straight.particles()));
  CHECK(restored.sample().stress.total() == straight.sample().stress.total());
}

// The last section restore() reads is soft.ids: without it the restore fails after reading everything
// else, and must still leave the engine as it was.
TEST_CASE("a restore that fails on its last section leaves the engine untouched", "[soft][checkpoint][input]") {
  const Setup s;
  auto source = make_engine<3>(s, initial_state<3>(s));
  for (int k = 0; k < 200; ++k) source.step();
  CheckpointWriter out;
  source.save(out);
  const auto broken =
      CheckpointReader::from_bytes(rewrite_section(out.bytes(), "soft.ids", [](CheckpointWriter&) {}), "test");
  Setup other = s;
  other.seed = 99;
  auto target = make_engine<3>(other, initial_state<3>(other));
  auto twin = make_engine<3>(other, initial_state<3>(other));
  REQUIRE_THROWS_WITH(target.restore(broken), Catch::Contains("soft.ids"));
  for (int k = 0; k < 200; ++k) {
    target.step(k + 1 == 200);
    twin.step(k + 1 == 200);
  }
  CHECK(identical(target.particles(), twin.particles()));
  CHECK(target.sample().stress.total() == twin.sample().stress.total());
}

// Format 2 (and 1) saved the full step's velocities and spins and the accelerations of the last two
// steps, where format 3 saves the half step's and the predictor's increments. Made here from a format-3
// file of time step dt (to round-off: v_n = v_(n+1/2) - a dt/2, a_(n-1) = 2 a - increment / (dt/2)).
namespace {
std::string as_format2(const std::string& format3, double dt) {
  const auto in = CheckpointReader::from_bytes(format3, "format 3");
  const double half = 0.5 * dt;
  const auto full_step = [&](const std::string& name, const std::string& acceleration) {
    std::vector<double> v = in.get_f64s(name);
    const std::vector<double> a = in.get_f64s(acceleration);
    for (std::size_t k = 0; k < v.size(); ++k) v[k] -= half * a[k];
    return v;
  };
  const auto before = [&](const std::string& increment, const std::string& acceleration) {
    std::vector<double> d = in.get_f64s(increment);
    const std::vector<double> a = in.get_f64s(acceleration);
    for (std::size_t k = 0; k < d.size(); ++k) d[k] = 2.0 * a[k] - d[k] / half;
    return d;
  };
  std::string bytes =
      rewrite_section(format3, "soft.format", [](CheckpointWriter& out) { out.put_u64("soft.format", 2); });
  bytes = rewrite_section(bytes, "soft.particles.velocity", [&](CheckpointWriter& out) {
    out.put_f64s("soft.particles.velocity", full_step("soft.particles.velocity", "soft.acceleration"));
  });
  bytes = rewrite_section(bytes, "soft.particles.spin", [&](CheckpointWriter& out) {
    out.put_f64s("soft.particles.spin", full_step("soft.particles.spin", "soft.angular_acceleration"));
  });
  bytes = rewrite_section(bytes, "soft.increment.velocity", [&](CheckpointWriter& out) {
    out.put_f64s("soft.previous_acceleration", before("soft.increment.velocity", "soft.acceleration"));
  });
  return rewrite_section(bytes, "soft.increment.spin", [&](CheckpointWriter& out) {
    out.put_f64s("soft.previous_angular_acceleration", before("soft.increment.spin", "soft.angular_acceleration"));
  });
}
} // namespace

namespace {
// The checkpoint of the standard engine after `steps`, and an engine of another state to restore into.
std::string checkpoint_after(int steps) {
  const Setup s;
  auto source = make_engine<3>(s, initial_state<3>(s));
  for (int k = 0; k < steps; ++k) source.step();
  CheckpointWriter out;
  source.save(out);
  return out.bytes();
}
soft::SoftEngine<3> another_engine() {
  Setup other;
  other.seed = 99;
  return make_engine<3>(other, initial_state<3>(other));
}
} // namespace

TEST_CASE("a format-2 checkpoint (full-step velocities) restores and runs on as its format-3 twin does",
          "[soft][checkpoint]") {
  const std::string bytes = checkpoint_after(300);
  auto twin = another_engine();
  auto old = another_engine();
  twin.restore(CheckpointReader::from_bytes(bytes, "format 3"));
  old.restore(CheckpointReader::from_bytes(as_format2(bytes, twin.dt()), "format 2"));
  // The restored full-step state is the saved one to round-off; a restore that took the full-step
  // velocities for half-step ones would be off by a dt/2 (about 1e-2 of the velocities here).
  const auto t = twin.particles(), o = old.particles();
  double largest_dv = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) largest_dv = std::max(largest_dv, (t.velocity[i] - o.velocity[i]).norm());
  CHECK(largest_dv < 1e-12);
  const int n = 50;
  for (int k = 0; k < n; ++k) {
    twin.step(k + 1 == n);
    old.step(k + 1 == n);
  }
  double largest = 0.0, largest_v = 0.0;
  const auto t2 = twin.particles(), o2 = old.particles();
  for (std::size_t i = 0; i < t2.size(); ++i) {
    largest = std::max(largest, (t2.position[i] - o2.position[i]).norm());
    largest_v = std::max(largest_v, (t2.velocity[i] - o2.velocity[i]).norm());
  }
  CHECK(largest < 1e-10);
  CHECK(largest_v < 1e-10);
  CHECK(twin.tallies().new_contacts == old.tallies().new_contacts);
}

// Format 1 (before image codes) saved each pair's shift and its y-image, not the offset at the build.
// Made here from a format-2 file, with each shift off by a round-off as format 1's were.
namespace {
std::string as_format1(const std::string& format2, double shift_error) {
  const auto in = CheckpointReader::from_bytes(format2, "format 2");
  const double build_offset = in.get_f64("soft.list.build_offset");
  const std::vector<double> box = in.get_f64s("soft.box.lengths");
  std::vector<std::uint64_t> ids = in.get_u64s("soft.list.pairs");
  std::vector<double> shifts;
  for (std::size_t k = 0; k < ids.size(); k += 3) {
    const auto image = static_cast<std::uint32_t>(ids[k + 2]);
    const int ny = soft::ImageCode<3>::image_y(image);
    shifts.push_back(soft::ImageCode<3>::image_x(image) * box[0] + ny * build_offset + shift_error);
    shifts.push_back(ny * box[1] - shift_error);
    shifts.push_back(soft::ImageCode<3>::image_z(image) * box[2] + shift_error);
    ids[k + 2] = ny == -1 ? 0 : ny == 0 ? 1 : 2; // image_y + 1
  }
  std::string bytes = rewrite_section(format2, "soft.format", [](CheckpointWriter&) {});
  bytes =
      rewrite_section(bytes, "soft.list.pairs", [&](CheckpointWriter& out) { out.put_u64s("soft.list.pairs", ids); });
  return rewrite_section(bytes, "soft.list.build_offset",
                         [&](CheckpointWriter& out) { out.put_f64s("soft.list.shifts", shifts); });
}
} // namespace

TEST_CASE("a format-1 checkpoint (a shift per pair) restores and runs on as its format-3 twin does",
          "[soft][checkpoint]") {
  const std::string bytes = checkpoint_after(700); // past list builds with the offset away from 0
  auto twin = another_engine();
  auto old = another_engine();
  twin.restore(CheckpointReader::from_bytes(bytes, "format 3"));
  const double saved_time = twin.time();
  old.restore(CheckpointReader::from_bytes(as_format1(as_format2(bytes, twin.dt()), 1e-15), "format 1"));
  const int n = 50; // short of the next list build: the same pairs through the same images
  for (int k = 0; k < n; ++k) {
    twin.step(k + 1 == n);
    old.step(k + 1 == n);
  }
  // Format 1's build offset is found again to round-off (about 1e-16 of L_x), so the separations, and
  // after 50 steps the positions, differ by round-off only; a wrong image would move a particle by a box.
  double largest = 0.0;
  const auto t = twin.particles(), o = old.particles();
  for (std::size_t i = 0; i < t.size(); ++i) largest = std::max(largest, (t.position[i] - o.position[i]).norm());
  CHECK(largest < 1e-10);
  CHECK(twin.tallies().new_contacts == old.tallies().new_contacts);
  // A shift that is no periodic image is a damaged file.
  auto target = another_engine();
  REQUIRE_THROWS_WITH(
      target.restore(CheckpointReader::from_bytes(as_format1(as_format2(bytes, twin.dt()), 0.25), "damaged")),
      Catch::Contains("not a periodic image"));
  // A build offset outside the box's range, and a list built after the state's time, are damaged files.
  const auto far_offset = rewrite_section(bytes, "soft.list.build_offset",
                                          [](CheckpointWriter& w) { w.put_f64("soft.list.build_offset", 1e300); });
  REQUIRE_THROWS_WITH(target.restore(CheckpointReader::from_bytes(far_offset, "damaged")),
                      Catch::Contains("soft.list.build_offset"));
  const auto late_build = rewrite_section(
      bytes, "soft.list.build_time", [&](CheckpointWriter& w) { w.put_f64("soft.list.build_time", saved_time + 1.0); });
  REQUIRE_THROWS_WITH(target.restore(CheckpointReader::from_bytes(late_build, "damaged")),
                      Catch::Contains("build time"));
  // A later format is refused by name.
  const auto later = rewrite_section(bytes, "soft.format", [](CheckpointWriter& w) { w.put_u64("soft.format", 4); });
  REQUIRE_THROWS_WITH(target.restore(CheckpointReader::from_bytes(later, "later")), Catch::Contains("format 4"));
}

TEST_CASE("a checkpoint of another time step is refused", "[soft][checkpoint][input]") {
  Setup s;
  auto a = make_engine<3>(s, initial_state<3>(s));
  CheckpointWriter out;
  a.save(out);
  s.dt_fraction = 0.01;
  auto b = make_engine<3>(s, initial_state<3>(s));
  REQUIRE_THROWS_WITH(b.restore(CheckpointReader::from_bytes(out.bytes(), "ckpt")), Catch::Contains("time step"));
}

TEMPLATE_TEST_CASE_SIG("elastic frictionless spheres conserve energy to O(dt^2) and momentum to round-off",
                       "[soft][conservation]", ((int D), D), 2, 3) {
  Setup s;
  s.e = 1.0;
  s.mu = 0.0;
  s.shear_rate = 0.0;
  s.kstar = 1e4; // K without shear
  s.nu = 0.4;
  s.temperature = 1.0;
  double drift[3];
  const double fractions[3] = {0.04, 0.02, 0.01};
  for (int k = 0; k < 3; ++k) {
    s.dt_fraction = fractions[k];
    auto engine = make_engine<D>(s, initial_state<D>(s));
    const double e0 = engine.kinetic_energy() + engine.elastic_energy();
    double worst = 0.0;
    while (engine.time() < 2.0) {
      engine.step();
      worst = std::max(worst, std::abs(engine.kinetic_energy() + engine.elastic_energy() - e0) / e0);
      REQUIRE(engine.momentum().norm() < 1e-11 * std::sqrt(2 * engine.kinetic_energy() * s.N));
    }
    drift[k] = worst;
  }
  INFO("energy error " << drift[0] << " at dt = t_c/25, " << drift[1] << " at t_c/50, " << drift[2] << " at t_c/100");
  // Below a bound that shrinks as dt^2: |dE|/E < 0.5 (dt/t_c)^2 at every dt (measured 0.14-0.43 of
  // it). A 4 times smaller step gives an error 9.7 (2D) and 23 (3D) times smaller; at least 8 is required.
  for (int k = 0; k < 3; ++k) CHECK(drift[k] < 0.5 * fractions[k] * fractions[k]);
  CHECK(drift[0] / drift[2] > 8.0);
}

TEMPLATE_TEST_CASE_SIG("a dissipative frictional sheared flow conserves momentum to round-off", "[soft][conservation]",
                       ((int D), D), 2, 3) {
  const Setup s;
  auto engine = make_engine<D>(s, initial_state<D>(s));
  // Momentum is invariant under Lees-Edwards wrapping only up to image shifts: compare peculiar totals.
  auto peculiar_momentum = [&] {
    Vec<D> m = Vec<D>::Zero();
    const auto& p = engine.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      m += p.mass[i] * engine.box().peculiar_velocity(p.position[i], p.velocity[i]);
    return m;
  };
  const Vec<D> before = peculiar_momentum();
  for (int k = 0; k < 3000; ++k) engine.step();
  // Contact forces cancel pairwise; the only drift is round-off.
  CHECK((peculiar_momentum() - before).norm() < 1e-10);
}

TEMPLATE_TEST_CASE_SIG("a long sheared run keeps every particle, a linear profile and only physical overlaps",
                       "[soft][lees-edwards]", ((int D), D), 2, 3) {
  Setup s;
  s.nu = 0.4;
  s.e = 0.9;
  auto engine = make_engine<D>(s, initial_state<D>(s));
  const double L = engine.box().length(1);
  const int bins = 4;
  std::vector<double> sum(bins, 0.0), count(bins, 0.0);
  double deepest = 0.0, fastest = 0.0;
  while (engine.time() < 20.0) { // strain 20: the images have slid past each other several times
    for (int k = 0; k < 200; ++k) engine.step();
    const ParticleSet<D> p = engine.wrapped_particles();
    REQUIRE(p.size() == s.N);
    for (std::size_t i = 0; i < p.size(); ++i) {
      REQUIRE(engine.box().contains(p.position[i]));
      fastest = std::max(fastest, engine.box().peculiar_velocity(p.position[i], p.velocity[i]).norm());
      const int b = std::min(bins - 1, static_cast<int>((p.position[i].y() / L + 0.5) * bins));
      sum[b] += p.velocity[i].x();
      count[b] += 1;
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const double gap = engine.box().separation(p.position[i], p.position[j]).r.norm() - p.radius[i] - p.radius[j];
        deepest = std::max(deepest, -gap);
      }
    }
  }
  // The mean flow follows u_x = gammadot y: bin centres at y = (b + 1/2) L / bins - L/2.
  for (int b = 0; b < bins; ++b) {
    const double y = (b + 0.5) * L / bins - 0.5 * L;
    INFO("bin " << b << ": <v_x> = " << sum[b] / count[b] << ", gammadot y = " << y);
    CHECK(sum[b] / count[b] == Approx(s.shear_rate * y).margin(0.1 * s.shear_rate * L / bins));
  }
  // Overlaps stay physical: an impact at relative speed g presses at most g / omega_0 (undamped);
  // the fastest pair approaches at up to 2 c_max + gammadot d. Margin 1.5 for speeds between samples.
  const Material m = material_of(s, D);
  const double omega0 = std::sqrt(m.stiffness() / m.reference_pair().reduced);
  INFO("deepest overlap " << deepest << ", fastest peculiar speed " << fastest);
  CHECK(deepest < 1.5 * (2.0 * fastest + s.shear_rate) / omega0);
  CHECK(deepest < 0.1);
}

TEMPLATE_TEST_CASE_SIG("where the box is cut does not matter: a shifted origin gives the same flow",
                       "[soft][lees-edwards]", ((int D), D), 2, 3) {
  const Setup s;
  auto state = initial_state<D>(s);
  auto shifted = state;
  // Move the origin by a fraction of the box in every direction; a Galilean boost by gammadot dy keeps
  // every peculiar velocity, wrapping keeps every particle the same physical image.
  Vec<D> shift;
  for (int k = 0; k < D; ++k) shift[k] = (0.31 + 0.1 * k) * state.box.length(k);
  for (std::size_t i = 0; i < shifted.particles.size(); ++i) {
    shifted.particles.position[i] += shift;
    shifted.particles.velocity[i].x() += s.shear_rate * shift.y();
    shifted.box.wrap(shifted.particles.position[i], shifted.particles.velocity[i]);
  }
  auto a = make_engine<D>(s, state);
  auto b = make_engine<D>(s, shifted);
  for (int k = 0; k < 1000; ++k) {
    a.step(k + 1 == 1000);
    b.step(k + 1 == 1000);
  }
  const auto sa = a.sample(), sb = b.sample();
  // Same trajectory up to round-off (the run is short enough that chaos has not amplified it).
  CHECK((sa.stress.total() - sb.stress.total()).norm() < 1e-8 * sa.stress.total().norm());
  CHECK(sa.translational_temperature == Approx(sb.translational_temperature).epsilon(1e-8));
  CHECK(sa.contacts.contacts == sb.contacts.contacts);
}

TEMPLATE_TEST_CASE_SIG("the dissipation tallies close the energy balance of a frictional cooling gas",
                       "[soft][conservation]", ((int D), D), 2, 3) {
  // Kinetic + stored elastic + dissipated (normal dashpot, tangential friction including the spring
  // energy a released contact takes with it) stays the initial energy, up to the integrator's error.
  Setup s;
  s.e = 0.7;
  s.mu = 0.5;
  s.shear_rate = 0.0;
  s.nu = 0.3;
  s.temperature = 1.0;
  double error[2];
  const double fractions[2] = {0.02, 0.005};
  for (int k = 0; k < 2; ++k) {
    s.dt_fraction = fractions[k];
    auto engine = make_engine<D>(s, initial_state<D>(s));
    const double e0 = engine.kinetic_energy() + engine.elastic_energy();
    engine.advance_to(1.0);
    const auto& t = engine.tallies();
    const double total =
        engine.kinetic_energy() + engine.elastic_energy() + t.normal_dissipation + t.tangential_dissipation;
    error[k] = std::abs(total / e0 - 1.0);
    INFO("dt = t_c * " << fractions[k] << ": balance error " << error[k] << ", dissipated "
                       << (t.normal_dissipation + t.tangential_dissipation) / e0 << " of it, tangential "
                       << t.tangential_dissipation / e0);
    CHECK(t.tangential_dissipation > 0.01 * e0); // friction matters in this test
    CHECK(error[k] < 1e-3);
  }
  // Measured 2.3e-4 / 3.2e-4 at t_c/50 and 4e-6 / 4e-7 at t_c/200 (2D / 3D): it converges.
  CHECK(error[1] < 0.1 * error[0]);
}

TEST_CASE("a tangential dashpot dissipates more and the balance still closes", "[soft][conservation]") {
  Setup s;
  s.e = 0.7;
  s.mu = 0.5;
  s.shear_rate = 0.0;
  s.nu = 0.3;
  s.temperature = 1.0;
  s.dt_fraction = 0.005;
  double tangential[2];
  for (int k = 0; k < 2; ++k) {
    s.tangential_damping = k == 0 ? 0.0 : 1.0;
    auto engine = make_engine<3>(s, initial_state<3>(s));
    const double e0 = engine.kinetic_energy() + engine.elastic_energy();
    engine.advance_to(0.5);
    const auto& t = engine.tallies();
    CHECK(
        std::abs((engine.kinetic_energy() + engine.elastic_energy() + t.normal_dissipation + t.tangential_dissipation) /
                     e0 -
                 1.0) < 1e-4);
    tangential[k] = t.tangential_dissipation;
  }
  CHECK(tangential[1] > 1.05 * tangential[0]);
}

TEST_CASE("Hertz contacts in a many-particle run: energy conserved when undamped, restart bit for bit",
          "[soft][hertz]") {
  MaterialInput in;
  in.restitution = 1.0;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e6;
  in.poisson_ratio = 0.3;
  in.shear_rate = 0.0;
  const Material m(in);
  Random rng(4);
  auto state = make_packing<3>({300, 0.4}, rng, 0.0);
  Random velocities(4, 1);
  set_maxwellian_velocities(state.particles, velocities, 1.0);
  SoftSettings settings;
  // Hertz contacts are shorter at higher speed: take t_c at a fast impact (4 sqrt(T)).
  settings.dt = 0.02 * m.hertz_law()->elastic_contact_time(m.reference_pair(), 0.25, 4.0);
  SoftEngine<3> a(state.particles, state.box, m, settings);
  SoftEngine<3> b(state.particles, state.box, m, settings);
  const double e0 = a.kinetic_energy() + a.elastic_energy();
  for (int k = 0; k < 2000; ++k) {
    a.step();
    b.step();
  }
  CHECK(std::abs(a.kinetic_energy() + a.elastic_energy() - e0) < 1e-3 * e0);
  CHECK(a.tallies().new_contacts > 100);
  CheckpointWriter out;
  b.save(out);
  SoftEngine<3> c(state.particles, state.box, m, settings);
  c.restore(CheckpointReader::from_bytes(out.bytes(), "hertz"));
  for (int k = 0; k < 2000; ++k) {
    a.step();
    c.step();
  }
  CHECK(identical(a.particles(), c.particles()));
}

TEST_CASE("the engine's stiffest contact is the Hertz law's at the overlap it reached", "[soft][hertz][step]") {
  // Two undamped spheres head on at speed v: the deepest overlap is HertzLaw::max_overlap, and there the
  // normal mode is omega^2 = (3/2) k_H sqrt(delta) / m_eff; with friction the contact point's mode is
  // (1 + 1/q) Ks / m_eff with Mindlin's Ks = ks_over_k (3/2) k_H sqrt(delta) (q = 2/5 for spheres).
  MaterialInput in;
  in.restitution = 1.0;
  in.friction = 0.5;
  in.law = ContactLawKind::hertz;
  in.youngs_modulus = 1e6;
  in.poisson_ratio = 0.3;
  in.shear_rate = 0.0;
  const Material m(in);
  const double v = 2.0;
  const PairMass pair = m.reference_pair();
  const double delta = m.hertz_law()->max_overlap(pair, 0.25, v);
  ParticleSet<3> p;
  p.add(Vec<3>(2.0, 2.0, 2.0), Vec<3>(0.5 * v, 0.0, 0.0), 0.5, m.density());
  p.add(Vec<3>(3.01, 2.0, 2.0), Vec<3>(-0.5 * v, 0.0, 0.0), 0.5, m.density());
  SoftSettings settings;
  settings.dt = 1e-3 * m.hertz_law()->elastic_contact_time(pair, 0.25, v);
  SoftEngine<3> engine(p, Box<3>(Vec<3>(6.0, 6.0, 6.0)), m, settings);
  double deepest = 0.0;
  ModeStep normal, tangential;
  for (int k = 0; k < 20000; ++k) {
    engine.step(true);
    const auto s = engine.sample();
    if (s.deepest_overlap > deepest) {
      deepest = s.deepest_overlap;
      normal = s.stiffest_normal;
      tangential = s.stiffest_tangential;
    }
  }
  REQUIRE(deepest > 0.0);
  // Sampled every step of a contact some 1000 steps long: within (pi / 1000)^2 of the peak.
  CHECK(deepest == Approx(delta).epsilon(1e-4));
  const double k_h = m.hertz_law()->stiffness(0.25);
  CHECK(normal.omega_dt == Approx(std::sqrt(1.5 * k_h * std::sqrt(delta) / pair.reduced) * settings.dt).epsilon(1e-4));
  CHECK(normal.gamma_dt == 0.0);
  CHECK(tangential.omega_dt == Approx(std::sqrt(3.5 * (2.0 / 7.0)) * normal.omega_dt).epsilon(1e-9));
  // The same as the check before a run takes for this impact: omega t_c = 4.030 at the deepest overlap.
  CHECK(normal.omega_dt == Approx(std::sqrt(15.0 / 8.0) * 2.9432 * 1e-3).epsilon(2e-4));
}
