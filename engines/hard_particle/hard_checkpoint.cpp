// HardEngine::save / restore: the complete state, so that a restored engine continues with the
// identical event sequence.
//
// Everything the future depends on is saved bit for bit rather than recomputed (a recomputed prediction
// could differ in the last bit from the one the continuous run holds): the delayed states (position at
// the particle's own time), velocities, spins, masses, inertia, last-collision times, collision
// counters, both predictions of every particle and its calendar time, the cell membership in slot order
// (the order candidates are gathered in, which decides exact ties), the neighbour lists in their order
// with shell centres and rebuild stamps, the Lees-Edwards clock, the sample clock with the open stress
// window and the samples so far, event counts and the watchdog's state.
//
// Rebuilt deterministically: the heap (its top is the least (time, rank) pair, the rank being the
// caller's index from hard.order, unique whatever the heap's internal layout, so the pop order is that of
// the saved times), the cell lattice's geometry and stencils (from the box, the largest radius and the
// saved integer shift), the minimum-image helper, and the next storage re-sort (a function of the
// collision count and this run's engine.reorder_interval; re-sorting changes no arithmetic, so the
// interval need not match).
//
// Format (section hard.format): 2 since the calendar breaks ties by the caller's index (format 1, without
// the section, broke them by the internal index: such a checkpoint is refused rather than continued with
// another tie rule).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/checkpoint.hpp"
#include "engines/hard_particle/engine.hpp"

namespace bagnold::hard {

namespace {

constexpr std::uint64_t hard_format = 2;
constexpr std::uint64_t u32_max = std::numeric_limits<std::uint32_t>::max();

std::vector<double> f64s(const CheckpointReader& in, const std::string& name, std::size_t count) {
  std::vector<double> v = in.get_f64s(name);
  if (v.size() != count) in.fail(fmt::format("section {} has {} values, expected {}", name, v.size(), count));
  return v;
}

std::vector<std::uint64_t> u64s(const CheckpointReader& in, const std::string& name, std::size_t count,
                                std::uint64_t bound) {
  std::vector<std::uint64_t> v = in.get_u64s(name);
  if (v.size() != count) in.fail(fmt::format("section {} has {} values, expected {}", name, v.size(), count));
  for (std::size_t k = 0; k < v.size(); ++k)
    if (v[k] > bound) in.fail(fmt::format("section {} holds {} at {}, beyond {}", name, v[k], k, bound));
  return v;
}

std::uint64_t u64(const CheckpointReader& in, const std::string& name, std::uint64_t bound) {
  const std::uint64_t v = in.get_u64(name);
  if (v > bound) in.fail(fmt::format("section {} holds {}, beyond {}", name, v, bound));
  return v;
}

void no_nan(const CheckpointReader& in, const std::string& name, const std::vector<double>& v) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (std::isnan(v[k])) in.fail(fmt::format("section {} holds NaN at {}", name, k));
}

template <int D>
void put_vec(std::vector<double>& out, const Vec<D>& x) {
  for (int k = 0; k < D; ++k) out.push_back(x[k]);
}

template <int D>
Vec<D> vec_at(const std::vector<double>& flat, std::size_t i) {
  Vec<D> x;
  for (int k = 0; k < D; ++k) x[k] = flat[D * i + k];
  return x;
}

template <int D>
void put_angular(std::vector<double>& out, const Angular<D>& w) {
  if constexpr (D == 2) out.push_back(w);
  else put_vec<3>(out, w);
}

template <int D>
Angular<D> angular_at(const std::vector<double>& flat, std::size_t i) {
  if constexpr (D == 2) return flat[i];
  else return vec_at<3>(flat, i);
}

template <int D>
constexpr std::size_t angular_width = D == 2 ? 1 : 3;

template <int D>
void put_matrix(std::vector<double>& out, const Mat<D>& m) {
  out.insert(out.end(), m.data(), m.data() + D * D);
}

template <int D>
Mat<D> matrix_at(const std::vector<double>& flat, std::size_t i) {
  Mat<D> m;
  for (int k = 0; k < D * D; ++k) m.data()[k] = flat[static_cast<std::size_t>(D) * D * i + static_cast<std::size_t>(k)];
  return m;
}

// Refuses a checkpoint whose configuration value differs from this run's.
void same(const CheckpointReader& in, std::string_view field, double saved, double here) {
  if (saved != here)
    in.fail(fmt::format("{} differs: the checkpoint was written with {}, this run has {}", field, saved, here));
}
void same(const CheckpointReader& in, std::string_view field, std::uint64_t saved, std::uint64_t here) {
  if (saved != here)
    in.fail(fmt::format("{} differs: the checkpoint was written with {}, this run has {}", field, saved, here));
}
} // namespace

template <int D, class Calendar>
void HardEngine<D, Calendar>::save(CheckpointWriter& out) const {
  const std::size_t n = body_.size();
  out.put_u64("hard.format", hard_format);
  // Configuration, checked on restore.
  out.put_u64("hard.dimension", D);
  out.put_u64("hard.count", n);
  out.put_f64("hard.config.e", config_.law.e);
  out.put_f64("hard.config.mu", config_.law.mu);
  out.put_f64("hard.config.beta0", config_.law.beta0);
  out.put_f64("hard.config.tc", tc_);
  out.put_u64("hard.config.neighbour_lists", lists_ ? 1 : 0);
  out.put_f64("hard.config.shell", config_.shell.value_or(0.0)); // resolved in list mode; unused with cells
  out.put_f64("hard.config.sample_interval", config_.sample_interval);
  out.put_f64("hard.config.watchdog_factor", config_.watchdog_factor);
  out.put_u64("hard.config.watchdog_events", watchdog_events_);
  save_box(out, box_, "hard.box");
  // The output copy in the caller's order (radius, mass, inertia by the caller's index).
  save_particles(out, particles_, "hard.output");

  // Particles in internal order.
  std::vector<double> x, t, v, radius, spin, mass, collision_time, crossing_time;
  std::vector<std::uint64_t> order(order_.begin(), order_.end()), count(count_.begin(), count_.end()),
      cell(cell_.begin(), cell_.end()), partner, partner_count, axis, direction;
  for (std::size_t i = 0; i < n; ++i) {
    const Body& b = body_[i];
    put_vec<D>(x, b.x);
    t.push_back(b.t);
    put_vec<D>(v, b.v);
    radius.push_back(b.radius);
    put_angular<D>(spin, spin_[i]);
    mass.push_back(hot_[i].mass);
    collision_time.push_back(hot_[i].collision.time);
    partner.push_back(hot_[i].collision.partner);
    partner_count.push_back(hot_[i].collision.partner_count);
    crossing_time.push_back(hot_[i].crossing_time);
    axis.push_back(static_cast<std::uint64_t>(wall_[i].axis));
    direction.push_back(static_cast<std::uint64_t>(wall_[i].direction + 1));
  }
  out.put_u64s("hard.order", order);
  out.put_f64s("hard.body.position", x);
  out.put_f64s("hard.body.time", t);
  out.put_f64s("hard.body.velocity", v);
  out.put_f64s("hard.body.radius", radius);
  out.put_f64s("hard.spin", spin);
  out.put_f64s("hard.mass", mass);
  out.put_f64s("hard.inertia", inertia_);
  out.put_f64s("hard.last_collision", last_collision_);
  out.put_u64s("hard.collision_count", count);
  out.put_u64s("hard.cell", cell);
  out.put_f64s("hard.collision.time", collision_time);
  out.put_u64s("hard.collision.partner", partner);
  out.put_u64s("hard.collision.partner_count", partner_count);
  out.put_f64s("hard.crossing.time", crossing_time);
  out.put_u64s("hard.crossing.axis", axis);
  out.put_u64s("hard.crossing.direction", direction);
  std::vector<double> calendar(n);
  for (std::size_t i = 0; i < n; ++i) calendar[i] = calendar_.time_of(i);
  out.put_f64s("hard.calendar.time", calendar);

  // Cells: geometry (checked against the rebuilt lattice), shift, members in slot order.
  std::vector<std::uint64_t> cells_per_side, occupancy, members;
  for (int k = 0; k < D; ++k) cells_per_side.push_back(static_cast<std::uint64_t>(lattice_.cells(k)));
  for (std::uint32_t c = 0; c < lattice_.cell_count(); ++c) {
    occupancy.push_back(lattice_.occupancy(c));
    lattice_.for_each_in_cell(c, [&](std::uint32_t i) { members.push_back(i); });
  }
  out.put_u64s("hard.lattice.cells", cells_per_side);
  out.put_u64("hard.lattice.shift", static_cast<std::uint64_t>(lattice_.shift()));
  out.put_u64s("hard.lattice.occupancy", occupancy);
  out.put_u64s("hard.lattice.members", members);

  // Neighbour lists (empty in cell mode), in their order, with centres and rebuild stamps.
  std::vector<double> centre;
  std::vector<std::uint64_t> length, listed, mark(mark_.begin(), mark_.end());
  for (const Shell& s : shells_) put_vec<D>(centre, s.centre);
  for (std::uint32_t i = 0; i < neighbours_.particles(); ++i) {
    length.push_back(neighbours_.size(i));
    listed.insert(listed.end(), neighbours_.begin(i), neighbours_.end(i));
  }
  out.put_f64("hard.lists.shell", shell_);
  out.put_f64s("hard.lists.centre", centre);
  out.put_u64s("hard.lists.length", length);
  out.put_u64s("hard.lists.members", listed);
  out.put_u64s("hard.lists.mark", mark);
  out.put_u64("hard.lists.epoch", epoch_);

  // Clocks.
  out.put_f64("hard.clock.now", now_);
  out.put_f64("hard.shear.offset_ref", offset_ref_);
  out.put_f64("hard.shear.t_ref", t_ref_);
  out.put_u64("hard.shear.shift_count", static_cast<std::uint64_t>(static_cast<std::int64_t>(shift_count_)));
  out.put_f64("hard.shear.next_shift", next_shift_);

  // Sampling: the open window (the accumulator's sums: finish with V = T = 1 scales by exactly 1) and
  // the samples so far.
  out.put_f64("hard.sample.next", next_sample_);
  out.put_f64("hard.sample.origin", sample_origin_);
  out.put_u64("hard.sample.grid_count", samples_on_grid_);
  out.put_f64("hard.sample.window_start", window_start_);
  out.put_u64("hard.sample.window_collisions", window_collisions_);
  StressAccumulator<D> window = stress_;
  const StressSample<D> open = window.finish(1.0, 1.0);
  std::vector<double> kinetic, contact;
  put_matrix<D>(kinetic, open.kinetic);
  put_matrix<D>(contact, open.contact);
  out.put_f64s("hard.sample.kinetic", kinetic);
  out.put_f64s("hard.sample.contact", contact);
  std::vector<double> s_time, s_duration, s_kinetic, s_contact, s_temperature, s_rotational, s_rate;
  for (const HardSample<D>& s : samples_) {
    s_time.push_back(s.time);
    s_duration.push_back(s.duration);
    put_matrix<D>(s_kinetic, s.stress.kinetic);
    put_matrix<D>(s_contact, s.stress.contact);
    s_temperature.push_back(s.temperature);
    s_rotational.push_back(s.rotational_temperature);
    s_rate.push_back(s.collision_rate);
  }
  out.put_f64s("hard.samples.time", s_time);
  out.put_f64s("hard.samples.duration", s_duration);
  out.put_f64s("hard.samples.kinetic", s_kinetic);
  out.put_f64s("hard.samples.contact", s_contact);
  out.put_f64s("hard.samples.temperature", s_temperature);
  out.put_f64s("hard.samples.rotational_temperature", s_rotational);
  out.put_f64s("hard.samples.collision_rate", s_rate);

  // Run state, watchdog, counts.
  out.put_u64("hard.state", state_ == RunState::collapsed ? 1 : 0);
  out.put_u64("hard.watchdog.events_since_check", events_since_check_);
  out.put_u64("hard.watchdog.collisions_at_check", collisions_at_check_);
  out.put_f64("hard.watchdog.time_at_check", time_at_check_);
  out.put_f64("hard.watchdog.mean_diameter", mean_diameter_);
  out.put_f64("hard.watchdog.solid_fraction", solid_fraction_);
  out.put_u64s("hard.counts", std::vector<std::uint64_t>{counts_.collisions, counts_.tc_elastic, counts_.cell_crossings,
                                                         counts_.lees_edwards_crossings, counts_.stencil_shifts,
                                                         counts_.list_rebuilds, counts_.stale, counts_.samples});
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::restore(const CheckpointReader& in) {
  // Read and check everything first; the engine is changed only once nothing can fail.
  if (!in.has("hard.dimension")) in.fail("not a hard-particle engine checkpoint (no section hard.dimension)");
  const std::uint64_t format = in.has("hard.format") ? in.get_u64("hard.format") : 1;
  if (format != hard_format)
    in.fail(fmt::format("hard-particle checkpoint format {} (this build reads format {} only{}): start the run "
                        "again",
                        format, hard_format,
                        format < hard_format ? "; format 1 broke calendar ties by another rule, so the event "
                                               "sequence would not continue bit for bit"
                                             : ""));
  const std::uint64_t dimension = in.get_u64("hard.dimension");
  if (dimension != D)
    in.fail(fmt::format("dimension differs: the checkpoint holds a {}D state, this run is {}D", dimension, D));
  const std::size_t n = body_.size();
  same(in, "particle count", in.get_u64("hard.count"), n);
  same(in, "material.e (normal restitution)", in.get_f64("hard.config.e"), config_.law.e);
  same(in, "material.mu (friction)", in.get_f64("hard.config.mu"), config_.law.mu);
  same(in, "material.beta0 (tangential restitution)", in.get_f64("hard.config.beta0"), config_.law.beta0);
  const double tc = in.get_f64("hard.config.tc");
  if ((tc > 0.0) != (tc_ > 0.0))
    in.fail(fmt::format("engine.tc_model differs: the checkpoint was written with the TC model {}, this run has it {}",
                        tc > 0.0 ? "on" : "off", tc_ > 0.0 ? "on" : "off"));
  same(in, "engine.tc_duration (TC time)", tc, tc_);
  const bool lists = in.get_u64("hard.config.neighbour_lists") != 0;
  if (lists != lists_)
    in.fail(fmt::format("engine.neighbour_lists differs: the checkpoint was written with {}, this run uses {}",
                        lists ? "neighbour lists" : "cells", lists_ ? "neighbour lists" : "cells"));
  // The shell in largest diameters: left to the engine, the checkpoint's; set, it must be the checkpoint's.
  double shell_used = config_.shell.value_or(0.0);
  if (lists_) {
    const double saved = in.get_f64("hard.config.shell");
    if (!shell_fitted_) {
      same(in, "engine.shell", saved, *config_.shell);
    } else if (saved > 0.0 && saved <= 1.0) {
      shell_used = saved;
    } else {
      in.fail(fmt::format("section hard.config.shell holds {}, outside the allowed range (0, 1]", saved));
    }
  }
  same(in, "engine.sample_interval", in.get_f64("hard.config.sample_interval"), config_.sample_interval);
  same(in, "engine.watchdog_factor", in.get_f64("hard.config.watchdog_factor"), config_.watchdog_factor);
  same(in, "engine.watchdog_events", in.get_u64("hard.config.watchdog_events"), watchdog_events_);
  const Box<D> box = load_box<D>(in, "hard.box");
  for (int k = 0; k < D; ++k) same(in, fmt::format("box.L{}", "xyz"[k]), box.length(k), box_.length(k));
  same(in, "flow.shear_rate", box.shear_rate(), box_.shear_rate());
  // Without shear the offset is fixed by the configuration (with shear it is state).
  if (box_.shear_rate() == 0.0) same(in, "box.offset", box.offset(), box_.offset());

  ParticleSet<D> output;
  load_particles(in, output, "hard.output");
  if (output.size() != n) in.fail(fmt::format("section hard.output holds {} particles, expected {}", output.size(), n));

  const auto order = u64s(in, "hard.order", n, n - 1);
  {
    std::vector<char> seen(n, 0);
    for (std::uint64_t i : order) {
      if (seen[i]) in.fail(fmt::format("section hard.order lists particle {} twice", i));
      seen[i] = 1;
    }
  }
  const auto x = f64s(in, "hard.body.position", n * D);
  const auto t = f64s(in, "hard.body.time", n);
  const auto v = f64s(in, "hard.body.velocity", n * D);
  const auto radius = f64s(in, "hard.body.radius", n);
  const auto spin = f64s(in, "hard.spin", n * angular_width<D>);
  auto mass = f64s(in, "hard.mass", n);
  auto inertia = f64s(in, "hard.inertia", n);
  auto last_collision = f64s(in, "hard.last_collision", n);
  const auto count = u64s(in, "hard.collision_count", n, u32_max);
  const auto collision_time = f64s(in, "hard.collision.time", n);
  const auto partner = u64s(in, "hard.collision.partner", n, n - 1);
  const auto partner_count = u64s(in, "hard.collision.partner_count", n, u32_max);
  const auto crossing_time = f64s(in, "hard.crossing.time", n);
  const auto axis = u64s(in, "hard.crossing.axis", n, D - 1);
  const auto direction = u64s(in, "hard.crossing.direction", n, 2);
  const auto calendar = f64s(in, "hard.calendar.time", n);
  no_nan(in, "hard.calendar.time", calendar);
  no_nan(in, "hard.collision.time", collision_time);
  no_nan(in, "hard.crossing.time", crossing_time);
  for (std::size_t i = 0; i < n; ++i)
    if (!(radius[i] > 0.0)) in.fail(fmt::format("section hard.body.radius holds {} at {}", radius[i], i));

  // The lattice, rebuilt as the constructor builds it (reach: the largest contact distance, plus both
  // shells in list mode), must have the saved geometry.
  const double largest = *std::max_element(radius.begin(), radius.end());
  const double reach = lists_ ? 2.0 * largest * (1.0 + 2.0 * shell_used) : 2.0 * largest;
  CellLattice<D> lattice = [&] {
    try {
      return CellLattice<D>(box, reach, n);
    } catch (const InputError& e) {
      in.fail(e.what());
    }
  }();
  const auto cells_per_side = in.get_u64s("hard.lattice.cells");
  bool same_cells = cells_per_side.size() == static_cast<std::size_t>(D);
  for (int k = 0; same_cells && k < D; ++k)
    same_cells = cells_per_side[static_cast<std::size_t>(k)] == static_cast<std::uint64_t>(lattice.cells(k));
  if (!same_cells)
    in.fail("section hard.lattice.cells does not match the cell lattice of the saved particles (a checkpoint of a "
            "dilute box, nu below about 0.065, written before 2026-12-18 when its cells were narrower, cannot "
            "continue: run the case afresh)");
  const std::uint32_t cell_count = static_cast<std::uint32_t>(lattice.cell_count());
  const auto cell = u64s(in, "hard.cell", n, cell_count - 1);
  const auto shift = u64(in, "hard.lattice.shift", static_cast<std::uint64_t>(lattice.cells(0) - 1));
  const auto occupancy = u64s(in, "hard.lattice.occupancy", cell_count, n);
  const auto members = u64s(in, "hard.lattice.members", n, n - 1);
  {
    std::vector<char> seen(n, 0);
    std::size_t k = 0;
    for (std::uint32_t c = 0; c < cell_count; ++c)
      for (std::uint64_t m = 0; m < occupancy[c]; ++m, ++k) {
        if (k >= n) in.fail("section hard.lattice.occupancy counts more particles than there are");
        const std::uint64_t i = members[k];
        if (seen[i] || cell[i] != c)
          in.fail(
              fmt::format("section hard.lattice.members puts particle {} in cell {} (hard.cell: {})", i, c, cell[i]));
        seen[i] = 1;
      }
    if (k != n) in.fail("section hard.lattice.occupancy counts fewer particles than there are");
  }
  lattice.set_shift(static_cast<int>(shift));
  for (std::size_t k = 0; k < n; ++k)
    lattice.insert(static_cast<std::uint32_t>(members[k]), static_cast<std::uint32_t>(cell[members[k]]));

  // Neighbour lists: symmetric, no self-pairs, no repeats (exit_shell relies on all three).
  const std::size_t listed_particles = lists_ ? n : 0;
  const double shell = in.get_f64("hard.lists.shell");
  // The same product as the constructor's, so equal bit for bit in a checkpoint that is whole.
  if (lists_ && shell != shell_used * 2.0 * largest)
    in.fail(fmt::format("section hard.lists.shell holds {}, but the shell {} of the largest diameter {} is {}", shell,
                        shell_used, 2.0 * largest, shell_used * 2.0 * largest));
  const auto centre = f64s(in, "hard.lists.centre", listed_particles * D);
  const auto length = u64s(in, "hard.lists.length", listed_particles, n);
  const auto mark = u64s(in, "hard.lists.mark", listed_particles, u32_max);
  const std::uint64_t epoch = u64(in, "hard.lists.epoch", u32_max);
  // A rebuild stamps its old neighbours above every earlier stamp; one above the counter could pass for
  // a stamp of the next rebuild and hide a new neighbour from its prediction.
  for (std::size_t i = 0; i < mark.size(); ++i)
    if (mark[i] > epoch)
      in.fail(fmt::format("section hard.lists.mark holds {} for particle {}, above hard.lists.epoch ({})", mark[i], i,
                          epoch));
  std::vector<std::uint64_t> listed = in.get_u64s("hard.lists.members");
  std::vector<std::vector<std::uint32_t>> neighbours(listed_particles);
  {
    std::uint64_t total = 0;
    for (std::uint64_t l : length) total += l;
    if (total != listed.size())
      in.fail(
          fmt::format("section hard.lists.members has {} values, hard.lists.length counts {}", listed.size(), total));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs, mirrored;
    std::size_t k = 0;
    for (std::size_t i = 0; i < listed_particles; ++i)
      for (std::uint64_t m = 0; m < length[i]; ++m, ++k) {
        const std::uint64_t j = listed[k];
        if (j >= n || j == i) in.fail(fmt::format("section hard.lists.members lists {} as a neighbour of {}", j, i));
        neighbours[i].push_back(static_cast<std::uint32_t>(j));
        pairs.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
        mirrored.emplace_back(static_cast<std::uint32_t>(j), static_cast<std::uint32_t>(i));
      }
    std::sort(pairs.begin(), pairs.end());
    std::sort(mirrored.begin(), mirrored.end());
    if (pairs != mirrored) in.fail("section hard.lists.members holds neighbour lists that are not symmetric");
    if (std::adjacent_find(pairs.begin(), pairs.end()) != pairs.end())
      in.fail("section hard.lists.members lists a neighbour twice in one list");
  }

  const auto window_kinetic = f64s(in, "hard.sample.kinetic", static_cast<std::size_t>(D) * D);
  const auto window_contact = f64s(in, "hard.sample.contact", static_cast<std::size_t>(D) * D);
  const auto s_time = in.get_f64s("hard.samples.time");
  const std::size_t m = s_time.size();
  const auto s_duration = f64s(in, "hard.samples.duration", m);
  const auto s_kinetic = f64s(in, "hard.samples.kinetic", m * D * D);
  const auto s_contact = f64s(in, "hard.samples.contact", m * D * D);
  const auto s_temperature = f64s(in, "hard.samples.temperature", m);
  const auto s_rotational = f64s(in, "hard.samples.rotational_temperature", m);
  const auto s_rate = f64s(in, "hard.samples.collision_rate", m);
  const auto counts = u64s(in, "hard.counts", 8, std::numeric_limits<std::uint64_t>::max());
  const std::uint64_t state = u64(in, "hard.state", 1);

  const double now = in.get_f64("hard.clock.now");
  const double offset_ref = in.get_f64("hard.shear.offset_ref");
  const double t_ref = in.get_f64("hard.shear.t_ref");
  const auto shift_count = static_cast<std::int64_t>(in.get_u64("hard.shear.shift_count"));
  const double next_shift = in.get_f64("hard.shear.next_shift");
  const double next_sample = in.get_f64("hard.sample.next");
  // Sample times are origin + k interval; a checkpoint written before they were (2026-12-18) holds only
  // the next one, which then becomes the grid's first.
  const bool has_grid = in.has("hard.sample.origin");
  const double sample_origin = has_grid ? in.get_f64("hard.sample.origin") : next_sample - config_.sample_interval;
  const std::uint64_t samples_on_grid = has_grid ? in.get_u64("hard.sample.grid_count") : 0;
  const double window_start = in.get_f64("hard.sample.window_start");
  const std::uint64_t window_collisions = in.get_u64("hard.sample.window_collisions");
  const std::uint64_t events_since_check = in.get_u64("hard.watchdog.events_since_check");
  const std::uint64_t collisions_at_check = in.get_u64("hard.watchdog.collisions_at_check");
  const double time_at_check = in.get_f64("hard.watchdog.time_at_check");
  const double mean_diameter = in.get_f64("hard.watchdog.mean_diameter");
  const double solid_fraction = in.get_f64("hard.watchdog.solid_fraction");
  if (!std::isfinite(now)) in.fail(fmt::format("section hard.clock.now holds {}", now));

  // Nothing can fail from here on: replace the state.
  box_ = box;
  image_ = MinimumImage<D>(box_);
  particles_ = std::move(output);
  for (std::size_t i = 0; i < n; ++i) {
    order_[i] = static_cast<std::uint32_t>(order[i]);
    body_[i] = {vec_at<D>(x, i), t[i], vec_at<D>(v, i), radius[i]};
    spin_[i] = angular_at<D>(spin, i);
    count_[i] = static_cast<std::uint32_t>(count[i]);
    hot_[i].mass = mass[i];
    cell_[i] = static_cast<std::uint32_t>(cell[i]);
    hot_[i].collision = {collision_time[i], static_cast<std::uint32_t>(partner[i]),
                         static_cast<std::uint32_t>(partner_count[i])};
    hot_[i].crossing_time = crossing_time[i];
    wall_[i] = {static_cast<int>(axis[i]), static_cast<int>(direction[i]) - 1};
  }
  inertia_ = std::move(inertia);
  last_collision_ = std::move(last_collision);
  invert_order();
  lattice_ = std::move(lattice);
  morton_cells_ = morton_order(lattice_);
  calendar_.reset(order_);
  for (std::size_t i = 0; i < n; ++i) calendar_.update(i, calendar[i]);

  if (lists_) {
    config_.shell = shell_used;
    shell_ = shell;
    shells_.resize(n);
    for (std::size_t i = 0; i < n; ++i) shells_[i] = {vec_at<D>(centre, i), radius[i]};
    neighbours_.reset(n);
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t j : neighbours[i]) neighbours_.push(i, j);
    mark_.assign(mark.begin(), mark.end());
    epoch_ = static_cast<std::uint32_t>(epoch);
  }
  fresh_.clear();

  now_ = now;
  offset_ref_ = offset_ref;
  t_ref_ = t_ref;
  shift_count_ = static_cast<long>(shift_count);
  next_shift_ = next_shift;

  next_sample_ = next_sample;
  sample_origin_ = sample_origin;
  samples_on_grid_ = samples_on_grid;
  window_start_ = window_start;
  window_collisions_ = window_collisions;
  // The open window: kinetic sums added as one integral, the collisional ones row by row (e_k (x) row_k
  // adds the row exactly: the other products are zeros).
  stress_ = StressAccumulator<D>();
  stress_.add_kinetic_integral(matrix_at<D>(window_kinetic, 0));
  const Mat<D> contact = matrix_at<D>(window_contact, 0);
  for (int k = 0; k < D; ++k) stress_.add_collision_impulse(Vec<D>::Unit(k), Vec<D>(contact.row(k).transpose()));
  samples_.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    HardSample<D>& s = samples_[k];
    s.time = s_time[k];
    s.duration = s_duration[k];
    s.stress.kinetic = matrix_at<D>(s_kinetic, k);
    s.stress.contact = matrix_at<D>(s_contact, k);
    s.temperature = s_temperature[k];
    s.rotational_temperature = s_rotational[k];
    s.collision_rate = s_rate[k];
  }

  state_ = state == 1 ? RunState::collapsed : RunState::running;
  events_since_check_ = events_since_check;
  collisions_at_check_ = collisions_at_check;
  time_at_check_ = time_at_check;
  mean_diameter_ = mean_diameter;
  solid_fraction_ = solid_fraction;
  counts_ = {counts[0], counts[1], counts[2], counts[3], counts[4], counts[5], counts[6], counts[7]};
  next_reorder_ = first_reorder_after(counts_.collisions);
}

template void HardEngine<2>::save(CheckpointWriter&) const;
template void HardEngine<3>::save(CheckpointWriter&) const;
template void HardEngine<2>::restore(const CheckpointReader&);
template void HardEngine<3>::restore(const CheckpointReader&);
template void HardEngine<2, BoostHeapCalendar>::save(CheckpointWriter&) const;
template void HardEngine<3, BoostHeapCalendar>::save(CheckpointWriter&) const;
template void HardEngine<2, BoostHeapCalendar>::restore(const CheckpointReader&);
template void HardEngine<3, BoostHeapCalendar>::restore(const CheckpointReader&);
template void HardEngine<2, HeapCalendar>::save(CheckpointWriter&) const;
template void HardEngine<3, HeapCalendar>::save(CheckpointWriter&) const;
template void HardEngine<2, HeapCalendar>::restore(const CheckpointReader&);
template void HardEngine<3, HeapCalendar>::restore(const CheckpointReader&);
template void HardEngine<2, BucketCalendar>::save(CheckpointWriter&) const;
template void HardEngine<3, BucketCalendar>::save(CheckpointWriter&) const;
template void HardEngine<2, BucketCalendar>::restore(const CheckpointReader&);
template void HardEngine<3, BucketCalendar>::restore(const CheckpointReader&);

} // namespace bagnold::hard
