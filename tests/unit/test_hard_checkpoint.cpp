// HardEngine save / restore: a restored run continues with the identical event sequence. Run A goes
// two legs straight; run B goes one leg, is saved, goes on; the checkpoint is restored into a fresh
// engine C built from a different initial state, which goes the second leg. A, B and C must agree
// exactly (particles, counts, samples), and C must save the same bytes as B did. Damaged checkpoints
// and checkpoints of another configuration are refused with InputError and leave the engine as it was.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <string>

#include "common/errors.hpp"
#include "common/io/checkpoint.hpp"
#include "common/packing.hpp"
#include "engines/hard_particle/engine.hpp"
#include "tests/support/checkpoint_edit.hpp"

using bagnold::test::rewrite_section;
using namespace bagnold;
using namespace bagnold::hard;

namespace {

template <int D>
InitialState<D> fluid(std::size_t N, double nu, std::uint64_t seed, double shear = 0.0) {
  Random rng(seed);
  InitialState<D> s = make_packing<D>({N, nu}, rng, shear);
  set_maxwellian_velocities<D>(s.particles, rng, 1.0);
  add_shear_profile<D>(s.particles, s.box);
  return s;
}

template <int D, class Calendar>
std::string checkpoint_of(const HardEngine<D, Calendar>& engine) {
  CheckpointWriter out;
  engine.save(out);
  return out.bytes();
}

CheckpointReader reader(std::string bytes) { return CheckpointReader::from_bytes(std::move(bytes), "test checkpoint"); }

template <class F>
void require_input_error(F&& f, const std::string& part) {
  try {
    f();
  } catch (const InputError& e) {
    INFO("message: " << e.what());
    CHECK(std::string(e.what()).find(part) != std::string::npos);
    return;
  }
  FAIL("no InputError (expected one mentioning '" << part << "')");
}

template <int D, class CalendarA, class CalendarB>
void require_same(HardEngine<D, CalendarA>& a, HardEngine<D, CalendarB>& b) {
  REQUIRE(a.time() == b.time());
  REQUIRE(a.state() == b.state());
  const EventCounts &ca = a.counts(), &cb = b.counts();
  CHECK(ca.collisions == cb.collisions);
  CHECK(ca.tc_elastic == cb.tc_elastic);
  CHECK(ca.cell_crossings == cb.cell_crossings);
  CHECK(ca.lees_edwards_crossings == cb.lees_edwards_crossings);
  CHECK(ca.stencil_shifts == cb.stencil_shifts);
  CHECK(ca.list_rebuilds == cb.list_rebuilds);
  CHECK(ca.stale == cb.stale);
  CHECK(ca.samples == cb.samples);
  REQUIRE(a.samples().size() == b.samples().size());
  for (std::size_t k = 0; k < a.samples().size(); ++k) {
    const HardSample<D>&sa = a.samples()[k], &sb = b.samples()[k];
    INFO("sample " << k);
    CHECK(sa.time == sb.time);
    CHECK(sa.duration == sb.duration);
    CHECK(sa.stress.kinetic == sb.stress.kinetic);
    CHECK(sa.stress.contact == sb.stress.contact);
    CHECK(sa.temperature == sb.temperature);
    CHECK(sa.rotational_temperature == sb.rotational_temperature);
    CHECK(sa.collision_rate == sb.collision_rate);
  }
  const ParticleSet<D>& pa = a.particles();
  const ParticleSet<D>& pb = b.particles();
  REQUIRE(pa.size() == pb.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    if (!(pa.position[i] == pb.position[i]) || !(pa.velocity[i] == pb.velocity[i]) || !(pa.spin[i] == pb.spin[i]))
      ++differ;
  CHECK(differ == 0);
}

// A: two legs; B: one leg, saved, a second leg; C: fresh from `other`, restored, the second leg.
// advance(engine, legs) runs that many legs. Returns the checkpoint (B after one leg).
template <int D, class Advance>
std::string round_trip(const InitialState<D>& s, const InitialState<D>& other, const HardEngineConfig& config,
                       Advance advance, const std::function<void(const HardEngine<D>&)>& check_saved) {
  HardEngine<D> a(s.particles, s.box, config), b(s.particles, s.box, config);
  REQUIRE(advance(a, 2) == RunState::running);
  REQUIRE(advance(b, 1) == RunState::running);
  check_saved(b);
  std::string bytes = checkpoint_of(b); // not const: returned by move
  HardEngine<D> c(other.particles, other.box, config);
  c.restore(reader(bytes));
  REQUIRE(c.time() == b.time());
  REQUIRE(checkpoint_of(c) == bytes); // everything saved came back bit for bit
  REQUIRE(advance(b, 1) == RunState::running);
  REQUIRE(advance(c, 1) == RunState::running);
  require_same(a, c);
  require_same(b, c);
  REQUIRE(c.counts().collisions > a.counts().collisions / 3);
  return bytes;
}

template <int D>
auto by_collisions(std::uint64_t n) {
  return [n](HardEngine<D>& e, int legs) { return e.advance_collisions(static_cast<std::uint64_t>(legs) * n); };
}

template <int D>
auto by_time(double t) {
  return [t](HardEngine<D>& e, int legs) { return e.advance_to(e.time() + legs * t); };
}

} // namespace

TEMPLATE_TEST_CASE_SIG("checkpoint round trip: elastic spheres with neighbour lists", "[hard][checkpoint]",
                       ((int D), D), 2, 3) {
  const std::size_t N = 400;
  auto s = fluid<D>(N, 0.35, 71);
  auto other = fluid<D>(N, 0.35, 72);
  HardEngineConfig config; // e = 1, neighbour lists (no shear)
  config.sample_interval = 0.25;
  round_trip<D>(s, other, config, by_collisions<D>(10 * N), [](const HardEngine<D>& b) {
    REQUIRE(b.counts().list_rebuilds > 0);
    REQUIRE(b.counts().stale > 0);
    REQUIRE(b.counts().samples > 0);
    REQUIRE(b.counts().cell_crossings == 0);
  });
}

// A configuration that leaves the shell to the engine (every case file's) continues a checkpoint with the
// shell it was written with, e.g. 0.15, the default before it became 0.3: the same events as the run that
// was never stopped. One that sets another shell is refused (below, "another configuration"), and so is a
// saved shell outside (0, 1] or one that disagrees with the saved lists' radius.
TEMPLATE_TEST_CASE_SIG("a restore that leaves the shell to the engine takes the checkpoint's", "[hard][checkpoint]",
                       ((int D), D), 2, 3) {
  const std::size_t N = 400;
  auto s = fluid<D>(N, 0.35, 73);
  HardEngineConfig written;
  written.sample_interval = 0.25;
  written.shell = 0.15;
  HardEngine<D> a(s.particles, s.box, written), b(s.particles, s.box, written);
  REQUIRE(a.advance_collisions(5 * N) == RunState::running);
  const std::string bytes = checkpoint_of(a);
  HardEngineConfig left_to_engine = written;
  left_to_engine.shell.reset();
  HardEngine<D> c(s.particles, s.box, left_to_engine);
  REQUIRE(c.shell() == HardEngineConfig::default_shell);
  c.restore(reader(bytes));
  CHECK(c.shell() == 0.15);
  REQUIRE(checkpoint_of(c) == bytes);
  REQUIRE(a.advance_collisions(5 * N) == RunState::running);
  REQUIRE(b.advance_collisions(10 * N) == RunState::running);
  REQUIRE(c.advance_collisions(5 * N) == RunState::running);
  require_same(a, c);
  require_same(b, c);
  REQUIRE(a.counts().list_rebuilds > 0);

  HardEngine<D> d(s.particles, s.box, left_to_engine);
  const std::string own = checkpoint_of(d);
  for (double bad : {0.0, 1.5, std::nan("")}) {
    INFO("saved shell " << bad);
    require_input_error(
        [&] {
          d.restore(reader(rewrite_section(bytes, "hard.config.shell",
                                           [&](CheckpointWriter& w) { w.put_f64("hard.config.shell", bad); })));
        },
        "hard.config.shell");
  }
  const std::string wrong_radius =
      rewrite_section(bytes, "hard.lists.shell", [&](CheckpointWriter& w) { w.put_f64("hard.lists.shell", 0.31); });
  require_input_error([&] { d.restore(reader(wrong_radius)); }, "hard.lists.shell");
  REQUIRE(checkpoint_of(d) == own);
  // The same check holds where the shell is set (and matches).
  HardEngine<D> e(s.particles, s.box, written);
  const std::string own_e = checkpoint_of(e);
  require_input_error([&] { e.restore(reader(wrong_radius)); }, "hard.lists.shell");
  REQUIRE(checkpoint_of(e) == own_e);
}

TEMPLATE_TEST_CASE_SIG("checkpoint round trip: inelastic spheres, TC model, Lees-Edwards shear in cells",
                       "[hard][checkpoint]", ((int D), D), 2, 3) {
  const std::size_t N = 400;
  auto s = fluid<D>(N, 0.3, 73, 1.0);
  auto other = fluid<D>(N, 0.3, 74, 1.0);
  HardEngineConfig config;
  config.law = CollisionLaw::smooth(0.9);
  config.tc_duration = 0.02; // long enough that some collisions are made elastic
  config.sample_interval = 0.5;
  // Saved at t = 2.3: in the middle of a stress window.
  round_trip<D>(s, other, config, by_time<D>(2.3), [](const HardEngine<D>& b) {
    REQUIRE(b.tc_model());
    REQUIRE(b.counts().tc_elastic > 0);
    REQUIRE(b.counts().lees_edwards_crossings > 0);
    REQUIRE(b.counts().stencil_shifts > 0);
    REQUIRE(b.counts().samples == 4);
    REQUIRE(b.counts().list_rebuilds == 0);
    REQUIRE(b.box().offset() != 0.0);
  });
}

TEMPLATE_TEST_CASE_SIG("checkpoint round trip: rough spheres", "[hard][checkpoint]", ((int D), D), 2, 3) {
  const std::size_t N = 400;
  auto s = fluid<D>(N, 0.3, 75);
  auto other = fluid<D>(N, 0.3, 76);
  HardEngineConfig config;
  config.law = CollisionLaw::rough(0.9, 0.5, 0.4);
  config.tc_duration = 1e-3;
  config.sample_interval = 0.3;
  config.neighbour_lists = GENERATE(true, false);
  round_trip<D>(s, other, config, by_collisions<D>(8 * N), [](const HardEngine<D>& b) {
    REQUIRE(b.counts().samples > 0);
    REQUIRE(b.samples().back().rotational_temperature > 0.0);
  });
}

TEMPLATE_TEST_CASE_SIG("checkpoint round trip with storage re-sorts before and after the checkpoint",
                       "[hard][checkpoint]", ((int D), D), 2, 3) {
  const std::size_t N = 400;
  HardEngineConfig config;
  config.reorder_interval = 3.0; // collisions per particle: re-sorts at 3 N, 6 N, 9 N | 12 N, ...
  config.sample_interval = 0.25;
  SECTION("elastic spheres with neighbour lists") {
    auto s = fluid<D>(N, 0.35, 81);
    auto other = fluid<D>(N, 0.35, 82);
    round_trip<D>(s, other, config, by_collisions<D>(10 * N),
                  [](const HardEngine<D>& b) { REQUIRE(b.counts().list_rebuilds > 0); });
  }
  SECTION("inelastic spheres in shear, cells, TC model") {
    auto s = fluid<D>(N, 0.3, 83, 1.0);
    auto other = fluid<D>(N, 0.3, 84, 1.0);
    config.law = CollisionLaw::smooth(0.9);
    config.tc_duration = 0.02;
    config.reorder_interval = 1.0;
    round_trip<D>(s, other, config, by_time<D>(2.3), [&](const HardEngine<D>& b) {
      REQUIRE(b.counts().collisions > 2 * N); // at least two re-sorts before the checkpoint
      REQUIRE(b.counts().lees_edwards_crossings > 0);
    });
  }
}

// The three search modes the bit-for-bit comparisons cover: 0 elastic with neighbour lists, 1 inelastic
// sheared with cells and the TC model, 2 rough spheres with cells.
HardEngineConfig search_mode_config(int mode) {
  HardEngineConfig config;
  config.sample_interval = 0.2;
  if (mode == 1) {
    config.law = CollisionLaw::smooth(0.9);
    config.tc_duration = 0.02;
  } else if (mode == 2) {
    config.law = CollisionLaw::rough(0.9, 0.5, 0.4);
    config.tc_duration = 1e-3;
    config.neighbour_lists = false;
  }
  return config;
}

// The calendar decides only which event is next, and every calendar pops the same order (ties by rank):
// the engine on boost::heap or on time buckets repeats the engine on its indexed heap bit for bit, and
// their checkpoints (the calendar saved as each particle's time) are the same bytes and restore into
// each other.
TEMPLATE_TEST_CASE_SIG("the engine on another calendar repeats the engine on HeapCalendar", "[hard][checkpoint]",
                       ((int D, class Calendar), D, Calendar), (2, BoostHeapCalendar), (3, BoostHeapCalendar),
                       (2, BucketCalendar), (3, BucketCalendar)) {
  // Enough particles that BucketCalendar uses its ring of buckets (from twice its 1024 a bucket on).
  const std::size_t N = 3000;
  const int mode = GENERATE(0, 1, 2);
  InitialState<D> s = fluid<D>(N, mode == 0 ? 0.4 : 0.3, 91, mode == 1 ? 1.0 : 0.0);
  HardEngineConfig config = search_mode_config(mode);
  config.reorder_interval = 2.0;
  HardEngine<D, HeapCalendar> a(s.particles, s.box, config);
  HardEngine<D, Calendar> b(s.particles, s.box, config);
  REQUIRE(a.advance_collisions(static_cast<std::uint64_t>(15 * N)) == RunState::running);
  REQUIRE(b.advance_collisions(static_cast<std::uint64_t>(15 * N)) == RunState::running);
  require_same(a, b);
  REQUIRE(a.counts().collisions > 15 * N / 2);
  REQUIRE(checkpoint_of(a) == checkpoint_of(b));
  // Each restores the other's checkpoint and both go on alike.
  HardEngine<D, HeapCalendar> c(s.particles, s.box, config);
  c.restore(reader(checkpoint_of(b)));
  REQUIRE(a.advance_to(a.time() + 1.0) == RunState::running);
  REQUIRE(b.advance_to(b.time() + 1.0) == RunState::running);
  REQUIRE(c.advance_to(c.time() + 1.0) == RunState::running);
  require_same(a, b);
  require_same(a, c);
}

// Re-sorting renames particles only: with and without it the event sequence and every output are the
// same bit for bit (ties by the caller's index, candidate orders kept, sums in the caller's order).
TEMPLATE_TEST_CASE_SIG("storage re-sorts do not change the dynamics", "[hard][checkpoint]", ((int D), D), 2, 3) {
  const std::size_t N = 500;
  const int mode = GENERATE(0, 1, 2);
  InitialState<D> s = fluid<D>(N, mode == 0 ? 0.4 : 0.3, 85, mode == 1 ? 1.0 : 0.0);
  HardEngineConfig config = search_mode_config(mode);
  HardEngineConfig never_sorted = config, often_sorted = config;
  never_sorted.reorder_interval = 0.0;
  often_sorted.reorder_interval = 0.5;
  HardEngine<D> a(s.particles, s.box, never_sorted), b(s.particles, s.box, often_sorted);
  const auto collisions = static_cast<std::uint64_t>(20 * N);
  REQUIRE(a.advance_collisions(collisions) == RunState::running);
  REQUIRE(b.advance_collisions(collisions) == RunState::running);
  require_same(a, b);
  REQUIRE(a.advance_to(a.time() + 1.0) == RunState::running);
  REQUIRE(b.advance_to(b.time() + 1.0) == RunState::running);
  require_same(a, b);
  REQUIRE(checkpoint_of(a) != checkpoint_of(b)); // the storage orders did differ
}

// Each shell exit takes two fresh rebuild stamps from a 32-bit counter, which a long run wraps (at some
// 10^5 exits a second, in about six hours). A restore with the counter a few stamps below its end must go
// on through the wrap with the same events as the same checkpoint with the counter where it was, and
// with lists that hold exactly the overlapping shells, even where old stamps equal the first new ones.
TEMPLATE_TEST_CASE_SIG("the rebuild stamps wrap without changing the events or the lists", "[hard][checkpoint]",
                       ((int D), D), 2, 3) {
  const std::size_t N = 400;
  auto s = fluid<D>(N, 0.35, 79);
  HardEngineConfig config;
  config.sample_interval = 0.25;
  HardEngine<D> a(s.particles, s.box, config);
  REQUIRE(a.advance_collisions(5 * N) == RunState::running);
  const std::string bytes = checkpoint_of(a);
  const std::uint64_t u32_max = 0xffffffffULL;
  for (std::uint64_t below = 1; below <= 16; ++below) {
    INFO("stamp counter " << below << " below its end");
    std::string near_end = rewrite_section(
        bytes, "hard.lists.epoch", [&](CheckpointWriter& w) { w.put_u64("hard.lists.epoch", u32_max - below); });
    // Old stamps equal to the first "listed before" stamp after the wrap, which must not pass for it.
    const std::vector<std::uint64_t> mark(N, 1);
    near_end =
        rewrite_section(near_end, "hard.lists.mark", [&](CheckpointWriter& w) { w.put_u64s("hard.lists.mark", mark); });
    HardEngine<D> b(s.particles, s.box, config), c(s.particles, s.box, config);
    b.restore(reader(bytes));
    c.restore(reader(near_end));
    REQUIRE(b.advance_collisions(5 * N) == RunState::running);
    REQUIRE(c.advance_collisions(5 * N) == RunState::running);
    REQUIRE(c.counts().list_rebuilds > a.counts().list_rebuilds + 10);
    require_same(b, c);
    CHECK(c.list_fault().empty());
    const std::uint64_t epoch = reader(checkpoint_of(c)).get_u64("hard.lists.epoch");
    CHECK(epoch < 2 * c.counts().list_rebuilds); // wrapped: counted from zero since
  }
}

TEMPLATE_TEST_CASE_SIG("damaged checkpoints and checkpoints of another configuration are refused", "[hard][checkpoint]",
                       ((int D), D), 2, 3) {
  const std::size_t N = 300;
  auto s = fluid<D>(N, 0.3, 77);
  HardEngineConfig config;
  config.law = CollisionLaw::smooth(0.9);
  config.tc_duration = 1e-3;
  HardEngine<D> b(s.particles, s.box, config);
  REQUIRE(b.advance_to(1.5) == RunState::running);
  const std::string bytes = checkpoint_of(b);

  HardEngine<D> c(fluid<D>(N, 0.3, 78).particles, s.box, config);
  const std::string before = checkpoint_of(c);
  auto refused = [&](const std::string& damaged, const std::string& part) {
    require_input_error([&] { c.restore(reader(damaged)); }, part);
    REQUIRE(checkpoint_of(c) == before); // untouched
  };

  SECTION("truncated or corrupted bytes") {
    for (std::size_t keep : {std::size_t{0}, std::size_t{17}, bytes.size() / 3, bytes.size() - 1})
      require_input_error([&] { (void)reader(bytes.substr(0, keep)); }, "test checkpoint");
    std::string flipped = bytes;
    flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x10);
    require_input_error([&] { (void)reader(flipped); }, "test checkpoint");
  }
  SECTION("well-formed containers with inconsistent content") {
    refused(rewrite_section(bytes, "hard.format", [](CheckpointWriter&) {}), "format 1");
    refused(rewrite_section(bytes, "hard.format", [](CheckpointWriter& w) { w.put_u64("hard.format", 3); }),
            "format 3");
    refused(rewrite_section(bytes, "hard.calendar.time", [](CheckpointWriter&) {}), "hard.calendar.time");
    refused(rewrite_section(bytes, "hard.body.time",
                            [](CheckpointWriter& w) { w.put_f64s("hard.body.time", std::vector<double>(3, 0.0)); }),
            "hard.body.time");
    refused(rewrite_section(bytes, "hard.collision.partner",
                            [&](CheckpointWriter& w) {
                              w.put_u64s("hard.collision.partner", std::vector<std::uint64_t>(N, N + 5));
                            }),
            "hard.collision.partner");
    refused(rewrite_section(bytes, "hard.order",
                            [&](CheckpointWriter& w) { w.put_u64s("hard.order", std::vector<std::uint64_t>(N, 1)); }),
            "hard.order");
    refused(rewrite_section(
                bytes, "hard.lattice.members",
                [&](CheckpointWriter& w) { w.put_u64s("hard.lattice.members", std::vector<std::uint64_t>(N, 0)); }),
            "hard.lattice.members");
    refused(rewrite_section(
                bytes, "hard.calendar.time",
                [&](CheckpointWriter& w) { w.put_f64s("hard.calendar.time", std::vector<double>(N, std::nan(""))); }),
            "NaN");
    {
      // Neighbour lists that are not symmetric (lengths consistent).
      const CheckpointReader in = reader(bytes);
      auto length = in.get_u64s("hard.lists.length");
      auto members = in.get_u64s("hard.lists.members");
      REQUIRE(length.size() == N);
      std::size_t i = 0;
      while (length[i] == 0) ++i;
      // i's first neighbour replaced by another particle: the pair (i, old) loses its mirror.
      std::uint64_t j = (i + 1) % N;
      while (j == members[0] || j == i) j = (j + 1) % N;
      members[0] = j;
      std::string asym = rewrite_section(bytes, "hard.lists.members",
                                         [&](CheckpointWriter& w) { w.put_u64s("hard.lists.members", members); });
      refused(asym, "symmetric");
    }
    {
      // A particle listed twice by a neighbour that is listed twice by it: symmetric, but a repeat.
      const CheckpointReader in = reader(bytes);
      auto length = in.get_u64s("hard.lists.length");
      auto members = in.get_u64s("hard.lists.members");
      std::vector<std::vector<std::uint64_t>> rows(N);
      for (std::size_t i = 0, k = 0; i < N; ++i)
        for (std::uint64_t m = 0; m < length[i]; ++m) rows[i].push_back(members[k++]);
      std::size_t i = 0;
      while (rows[i].empty()) ++i;
      const std::uint64_t j = rows[i][0];
      rows[i].push_back(j);
      rows[j].push_back(i);
      ++length[i];
      ++length[j];
      members.clear();
      for (const auto& row : rows) members.insert(members.end(), row.begin(), row.end());
      std::string twice = rewrite_section(bytes, "hard.lists.members",
                                          [&](CheckpointWriter& w) { w.put_u64s("hard.lists.members", members); });
      twice = rewrite_section(twice, "hard.lists.length",
                              [&](CheckpointWriter& w) { w.put_u64s("hard.lists.length", length); });
      refused(twice, "twice");
      // A rebuild stamp above the stamp counter.
      const std::uint64_t epoch = in.get_u64("hard.lists.epoch");
      std::vector<std::uint64_t> mark = in.get_u64s("hard.lists.mark");
      mark[N / 2] = epoch + 1;
      refused(
          rewrite_section(bytes, "hard.lists.mark", [&](CheckpointWriter& w) { w.put_u64s("hard.lists.mark", mark); }),
          "hard.lists.epoch");
    }
    CheckpointWriter foreign; // e.g. a soft-engine checkpoint
    save_particles<D>(foreign, s.particles, "soft.particles");
    refused(foreign.bytes(), "not a hard-particle");
  }
  SECTION("another configuration") {
    auto refused_by = [&](const HardEngineConfig& other, const std::string& field) {
      HardEngine<D> e(s.particles, s.box, other);
      const std::string own = checkpoint_of(e);
      require_input_error([&] { e.restore(reader(bytes)); }, field);
      REQUIRE(checkpoint_of(e) == own);
    };
    HardEngineConfig other = config;
    other.law = CollisionLaw::smooth(0.8);
    refused_by(other, "material.e");
    other = config;
    other.law = CollisionLaw::rough(0.9, 0.5, 0.4);
    refused_by(other, "material.mu");
    other = config;
    other.tc_duration = 2e-3;
    refused_by(other, "engine.tc_duration");
    other = config;
    other.tc_model = false;
    refused_by(other, "engine.tc_model");
    other = config;
    other.neighbour_lists = false;
    refused_by(other, "engine.neighbour_lists");
    other = config;
    other.shell = 0.2;
    refused_by(other, "engine.shell");
    other = config;
    other.sample_interval = 0.5;
    refused_by(other, "engine.sample_interval");
    other = config;
    other.watchdog_factor = 50.0;
    refused_by(other, "engine.watchdog_factor");

    // Another particle count, another box (shear), another dimension.
    auto fewer = fluid<D>(N - 20, 0.3, 79);
    HardEngine<D> small(fewer.particles, fewer.box, config);
    require_input_error([&] { small.restore(reader(bytes)); }, "particle count");
    auto sheared = fluid<D>(N, 0.3, 77, 0.5);
    HardEngineConfig cells = config;
    cells.neighbour_lists = false;
    HardEngine<D> shear_engine(sheared.particles, sheared.box, cells);
    {
      HardEngine<D> plain(s.particles, s.box, cells);
      REQUIRE(plain.advance_to(0.5) == RunState::running);
      require_input_error([&] { shear_engine.restore(reader(checkpoint_of(plain))); }, "flow.shear_rate");
    }
    constexpr int E = D == 2 ? 3 : 2;
    auto s_other = fluid<E>(N, 0.3, 80);
    HardEngine<E> other_dimension(s_other.particles, s_other.box, config);
    require_input_error([&] { other_dimension.restore(reader(bytes)); }, "dimension");
  }
}
