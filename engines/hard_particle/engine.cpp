#include "engines/hard_particle/engine.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/observables/temperature.hpp"
#include "engines/hard_particle/collision_operators.hpp"
#include "engines/hard_particle/prediction.hpp"

namespace bagnold::hard {

template <int D>
double contact_radial_distribution(double nu) {
  if constexpr (D == 3) return (1.0 - 0.5 * nu) / std::pow(1.0 - nu, 3);
  else return (1.0 - 7.0 * nu / 16.0) / ((1.0 - nu) * (1.0 - nu));
}

template <int D>
double enskog_collision_rate(double n, double d, double nu, double T) {
  const double g0 = contact_radial_distribution<D>(nu);
  if constexpr (D == 3) return 4.0 * std::sqrt(pi) * n * d * d * g0 * std::sqrt(T);
  else return 2.0 * std::sqrt(pi) * n * d * g0 * std::sqrt(T);
}

namespace {
constexpr std::size_t prefetch_from = 8192;

// Brings the line at p in ahead of use by reading one byte of it and dropping the value (volatile: the
// load is kept though nothing uses it). A software prefetch (__builtin_prefetch) was mostly lost here
// beyond the caches: timed with rdtscp at N = 1e5, the row of the calendar's third entry, "prefetched" an
// event earlier, still took ~450 cycles to read in 4 of 5 events (a read of a cached line: ~55), and
// after a plain load of it ~110 (missing only where the guess was wrong). Presumably the prefetch is
// dropped when its page misses the TLB, which a random particle's page mostly does (~47 MB of state at
// N = 1e5), where a load walks the page table. Nothing waits for the value, so the load only holds its
// place in the reorder buffer until the line is in.
inline void touch(const void* p) { (void)*static_cast<const volatile unsigned char*>(p); }

template <int D>
double largest_radius(const ParticleSet<D>& p) {
  double a = 0.0;
  for (double r : p.radius) a = std::max(a, r);
  return a;
}

template <int D>
bool use_lists(const Box<D>& box, const HardEngineConfig& c) {
  return c.neighbour_lists && box.shear_rate() == 0.0 && box.offset() == 0.0;
}

// The configuration with its shell resolved (HardEngineConfig::shell_for) in list mode.
template <int D>
HardEngineConfig with_shell(HardEngineConfig c, double largest_radius, const Box<D>& box) {
  if (!use_lists(box, c)) return c;
  double shortest = box.lengths()[0];
  for (int k = 1; k < D; ++k) shortest = std::min(shortest, box.lengths()[k]);
  c.shell = c.shell_for(shortest, 2.0 * largest_radius);
  return c;
}

// Cells must reach every partner: contact distance, plus both shells in list mode (c with its shell).
template <int D>
double cell_reach(double largest_radius, const Box<D>& box, const HardEngineConfig& c) {
  const double d = 2.0 * largest_radius;
  return use_lists(box, c) ? d * (1.0 + 2.0 * *c.shell) : d;
}
} // namespace

template <int D, class Calendar>
void HardEngine<D, Calendar>::check_fits(const Box<D>& box, double largest_radius, std::size_t particle_count,
                                         const HardEngineConfig& config) {
  const HardEngineConfig resolved = with_shell(config, largest_radius, box);
  CellLattice<D>::check_fits(box, cell_reach(largest_radius, box, resolved), particle_count);
}

template <int D, class Calendar>
HardEngine<D, Calendar>::HardEngine(const ParticleSet<D>& particles, const Box<D>& box, const HardEngineConfig& config)
    : box_(box), image_(box), config_(with_shell(config, largest_radius(particles), box)),
      smooth_(config.law.mu == 0.0 || config.law.beta0 == -1.0), lists_(use_lists(box, config)),
      prefetch_(lists_ && particles.size() >= prefetch_from), shell_fitted_(!config.shell),
      lattice_(box, cell_reach(largest_radius(particles), box, config_), particles.size()), particles_(particles) {
  const std::size_t n = particles.size();
  if (n < 2) throw InputError("the hard-particle engine needs at least two particles");
  if (config_.uses_tc_model()) tc_ = *config_.tc_duration;
  require_in_range("engine.sample_interval", config_.sample_interval, Range::positive());
  require_in_range("engine.watchdog_factor", config_.watchdog_factor, Range::positive());

  // Internal order: by cell, so that neighbours sit close in memory (a prediction reads ~10-30 partners;
  // in drawing order each is a cache miss once N outgrows the caches). order_[k] is the caller's index.
  order_.resize(n);
  std::vector<std::uint32_t> input_cell(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    Vec<D> x = particles.position[i];
    box_.wrap_position(x);
    input_cell[i] = cell_of(x);
    order_[i] = i;
  }
  // Cells in Morton (Z) order: a cell's neighbours along every axis, not only the fastest one, then lie
  // a few hundred particles away at most for most cells (row-major order put the x neighbours a whole
  // y-z plane away, out of the caches at large N). Stable: a cell's particles in the caller's order.
  morton_cells_ = morton_order(lattice_);
  std::vector<std::uint32_t> cell_rank(lattice_.cell_count());
  for (std::uint32_t r = 0; r < morton_cells_.size(); ++r) cell_rank[morton_cells_[r]] = r;
  std::stable_sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
    return cell_rank[input_cell[a]] < cell_rank[input_cell[b]];
  });
  invert_order();
  body_.resize(n);
  inertia_.resize(n);
  spin_.resize(n);
  count_.assign(n, 0);
  hot_.assign(n, Hot{});
  last_collision_.assign(n, -never);
  wall_.assign(n, Wall{});
  cell_.resize(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t i = order_[k];
    Vec<D> x = particles.position[i], v = particles.velocity[i];
    box_.wrap(x, v);
    body_[k] = {x, 0.0, v, particles.radius[i]};
    hot_[k].mass = particles.mass[i];
    inertia_[k] = particles.inertia[i];
    spin_[k] = particles.spin[i];
    cell_[k] = cell_of(x);
    lattice_.insert(k, cell_[k]);
  }
  offset_ref_ = box_.offset();
  if (lattice_.sheared()) {
    shift_count_ = static_cast<long>(std::floor(offset_ref_ / lattice_.width(0)));
    lattice_.set_shift(static_cast<int>(shift_count_ % lattice_.cells(0)));
    if (box_.shear_rate() != 0.0) next_shift_ = next_shift_time();
  }
  if (lists_) {
    shell_ = *config_.shell * 2.0 * largest_radius(particles);
    build_lists();
  }
  if (min_gap() < -1e-10) throw InputError("the initial state has overlapping particles");

  calendar_.reset(order_); // ties by the caller's index, wherever particles are stored
  for (std::uint32_t i = 0; i < n; ++i) predict(i);
  next_sample_ = config_.sample_from_start ? config_.sample_interval : never;
  const double reorder_interval = config_.reorder_interval_for(n);
  require_in_range("engine.reorder_interval", reorder_interval, Range{0.0, 1e9});
  reorder_every_ = static_cast<std::uint64_t>(std::ceil(reorder_interval * static_cast<double>(n)));
  next_reorder_ = first_reorder_after(0);

  // Watchdog: Enskog rates need the number density, mean diameter and solid fraction.
  watchdog_events_ = config_.watchdog_events ? config_.watchdog_events : std::max<std::uint64_t>(20 * n, 10000);
  for (double a : particles.radius) mean_diameter_ += 2.0 * a / static_cast<double>(n);
  solid_fraction_ = particles.solid_volume() / box_.volume();
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::invert_order() {
  index_of_.resize(order_.size());
  for (std::uint32_t k = 0; k < order_.size(); ++k) index_of_[order_[k]] = k;
}

template <int D, class Calendar>
std::uint64_t HardEngine<D, Calendar>::first_reorder_after(std::uint64_t collisions) const {
  // Re-sorts fall on whole multiples of reorder_every_ collisions: a function of the collision count
  // alone, so a restored run re-sorts where the continuous one does.
  return reorder_every_ == 0 ? ~std::uint64_t{0} : (collisions / reorder_every_ + 1) * reorder_every_;
}

namespace {
// out[k] = v[from[k]].
template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& from) {
  if (v.empty()) return;
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < from.size(); ++k) out[k] = v[from[k]];
  v.swap(out);
}
} // namespace

template <int D, class Calendar>
void HardEngine<D, Calendar>::reorder() {
  // New internal index: the particles cell by cell along the Morton curve, each cell's in slot order
  // (so slots, neighbour rows and candidate orders keep their order under the new names). Everything
  // indexed by particle moves; everything holding a particle index is renamed; no value changes.
  const std::size_t n = body_.size();
  std::vector<std::uint32_t> to(n), from(n); // to[old] = new, from[new] = old
  std::uint32_t k = 0;
  for (std::uint32_t c : morton_cells_)
    lattice_.for_each_in_cell(c, [&](std::uint32_t i) {
      from[k] = i;
      to[i] = k++;
    });
  assert(k == n && "every particle is in one cell");
  permute(body_, from);
  permute(inertia_, from);
  permute(spin_, from);
  permute(count_, from);
  permute(hot_, from);
  permute(last_collision_, from);
  permute(wall_, from);
  permute(cell_, from);
  for (Hot& h : hot_) h.collision.partner = to[h.collision.partner];
  permute(shells_, from);
  permute(mark_, from);
  permute(order_, from);
  invert_order();
  lattice_.renumber(to);
  if (lists_) neighbours_.renumber(to, from);
  calendar_.renumber(to);
}

template <int D, class Calendar>
std::uint32_t HardEngine<D, Calendar>::cell_of(const Vec<D>& x) const {
  return lattice_.index(lattice_.grid().cell_coordinates(x));
}

template <int D, class Calendar>
double HardEngine<D, Calendar>::next_shift_time() const {
  // The unwrapped offset crosses (shift_count_ + 1) w going up, shift_count_ w going down.
  const double u = box_.image_velocity();
  const double w = lattice_.width(0);
  const double target = u > 0.0 ? (static_cast<double>(shift_count_) + 1.0) * w : static_cast<double>(shift_count_) * w;
  return std::max(now_, t_ref_ + (target - offset_ref_) / u);
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::set_clock(double t) {
  now_ = t;
  if (box_.shear_rate() != 0.0) {
    box_.set_offset(offset_ref_ + box_.image_velocity() * (t - t_ref_));
    image_.set(box_);
  }
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::advance(std::uint32_t i) {
  Body& b = body_[i];
  const double dt = now_ - b.t;
  if (dt == 0.0) return;
  // Exact time integral of m C (x) C over the flight (C_x drifts under shear as y changes).
  stress_.add_kinetic_integral(
      free_flight_kinetic_integral<D>(hot_[i].mass, box_.peculiar_velocity(b.x, b.v), b.v.y(), box_.shear_rate(), dt));
  b.x += b.v * dt;
  b.t = now_;
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::search_cells(std::uint32_t i, const std::vector<std::uint32_t>& cells) {
  const std::size_t room = cells.size() * lattice_.capacity();
  if (candidates_.size() < room) candidates_.resize(room);
  search_candidates(i, candidates_.data(), lattice_.gather(cells, candidates_.data()));
}

template <int D, class Calendar>
inline typename HardEngine<D, Calendar>::PairLanes
HardEngine<D, Calendar>::pair_lanes(const Vec<D>& xi, const Vec<D>& vi, double ai, std::uint32_t j0,
                                    std::uint32_t j1) const {
  const Body& b0 = body_[j0];
  const Body& b1 = body_[j1];
  Lanes xj[D], vj[D];
  for (int a = 0; a < D; ++a) {
    xj[a] = Lanes{b0.x[a], b1.x[a]};
    vj[a] = Lanes{b0.v[a], b1.v[a]};
  }
  const Lanes dt = Lanes{now_, now_} - Lanes{b0.t, b1.t};
  return {image_.pair(xi, vi, xj, vj, dt), ai + Lanes{b0.radius, b1.radius}};
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::search_candidates(std::uint32_t i, const std::uint32_t* candidates, std::size_t m) {
  const Vec<D> xi = position_now(i);
  const Vec<D> vi = body_[i].v;
  const double ai = body_[i].radius;
  // Screen first, in a straight loop: most candidates recede or pass by, and the division-free test of
  // pair_collision_time decides that (b < 0 and b^2 > a c; for neighbours b^2 and a c are of order one,
  // so no digits are lost). As a branch per candidate it mispredicted about every other time and
  // serialised the candidates' independent arithmetic; written as a data-dependent write position it
  // does not. i itself may be among the candidates and drops out (r = g = 0: never approaching).
  if (approaching_.size() < m) approaching_.resize(m);
  std::uint32_t* approaching = approaching_.data();
  std::size_t hits = 0;
  // Two candidates at a time in the lanes of a vector register: half the instructions (the scalar loop
  // ran out of registers and spilled), each lane's numbers those of the scalar screen bit for bit.
  std::size_t k = 0;
  for (; k + 1 < m; k += 2) {
    const std::uint32_t j0 = candidates[k], j1 = candidates[k + 1];
    const auto [p, sigma] = pair_lanes(xi, vi, ai, j0, j1);
    const Lanes b = p.rg();
    // Lane masks (all bits set where true): approaching and not passing by.
    const auto hit = (b < 0.0) & (b * b > p.gg() * (p.rr() - sigma * sigma));
    approaching[hits] = j0;
    hits += static_cast<std::size_t>(hit[0] & 1);
    approaching[hits] = j1;
    hits += static_cast<std::size_t>(hit[1] & 1);
  }
  for (; k < m; ++k) {
    const std::uint32_t j = candidates[k];
    const Body& bj = body_[j];
    const typename MinimumImage<D>::Pair p = image_.pair(xi, vi, bj.x, bj.v, now_ - bj.t);
    const double sigma = ai + bj.radius;
    const double b = p.rg();
    const bool receding = !(b < 0.0);
    const bool passes = !(b * b > p.gg() * (p.rr() - sigma * sigma));
    approaching[hits] = j;
    hits += static_cast<std::size_t>(!(receding || passes));
  }
  // Only the approaching ones pay for the root, with the same arithmetic, in the candidates' order (the
  // first of equal times wins, as before).
  double best_time = hot_[i].collision.time;
  std::uint32_t best_partner = none_;
  // Two at a time in lanes again (the divisions and the root of both in flight together), then the times
  // taken in the candidates' order.
  k = 0;
  for (; k + 1 < hits; k += 2) {
    const std::uint32_t j0 = approaching[k], j1 = approaching[k + 1];
    const auto [p, sigma] = pair_lanes(xi, vi, ai, j0, j1);
    double tau[2];
    pair_collision_times(p, sigma, tau);
    const double t0 = now_ + tau[0];
    if (t0 < best_time) {
      best_time = t0;
      best_partner = j0;
    }
    const double t1 = now_ + tau[1];
    if (t1 < best_time) {
      best_time = t1;
      best_partner = j1;
    }
  }
  Vec<D> r, g;
  for (; k < hits; ++k) {
    const std::uint32_t j = approaching[k];
    const Body& bj = body_[j];
    const int image_y = image_.separation(xi, bj.x + bj.v * (now_ - bj.t), r);
    image_.relative_velocity(vi, bj.v, image_y, g);
    const double t = now_ + pair_collision_time(r, g, ai + bj.radius);
    if (t < best_time) {
      best_time = t;
      best_partner = j;
    }
  }
  if (best_partner != none_) hot_[i].collision = {best_time, best_partner, count_[best_partner]};
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::build_lists() {
  const std::size_t n = body_.size();
  shells_.resize(n);
  neighbours_.reset(n);
  mark_.assign(n, 0);
  for (std::uint32_t i = 0; i < n; ++i) shells_[i] = {body_[i].x, body_[i].radius};
  Vec<D> r;
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t c : lattice_.stencil(cell_[i]))
      lattice_.for_each_in_cell(c, [&](std::uint32_t j) {
        if (j <= i) return;
        const double reach = body_[i].radius + body_[j].radius + 2.0 * shell_;
        image_.separation(shells_[i].centre, shells_[j].centre, r);
        if (r.squaredNorm() < reach * reach) {
          neighbours_.push(i, j);
          neighbours_.push(j, i);
        }
      });
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::predict_shell_exit(std::uint32_t i) {
  const double tau = sphere_exit_time(Vec<D>(position_now(i) - shells_[i].centre), body_[i].v, shell_);
  hot_[i].crossing_time = tau == never ? never : now_ + tau;
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::exit_shell(std::uint32_t i) {
  // i leaves its shell: new centre at its position (wrapped into the box), new list. Velocities do not
  // change, so i's collision prediction stays valid; only the new list members are searched.
  advance(i);
  Body& b = body_[i];
  box_.wrap(b.x, b.v); // no shear in list mode: a periodic shift only
  shells_[i].centre = b.x;
  // Two stamps per rebuild: "listed before" and "listed before and kept". Stamps older than both are
  // below them; when the counter would wrap, every stamp is cleared first.
  if (epoch_ > std::numeric_limits<std::uint32_t>::max() - 2) {
    std::fill(mark_.begin(), mark_.end(), 0U);
    epoch_ = 0;
  }
  epoch_ += 2;
  const std::uint32_t listed = epoch_ - 1, kept_listed = epoch_;
  for (const std::uint32_t* it = neighbours_.begin(i); it != neighbours_.end(i); ++it) mark_[*it] = listed;
  const std::array<int, D> coordinates = lattice_.grid().cell_coordinates(b.x);
  const std::uint32_t cell = lattice_.index(coordinates);
  if (cell != cell_[i]) {
    lattice_.remove(i, cell_[i]);
    lattice_.insert(i, cell);
    cell_[i] = cell;
  }
  // The centres of the stencil's particles, gathered and filtered in place in a straight loop (every
  // candidate is written, the write position advances only for the ones within reach).
  constexpr std::size_t around = D == 3 ? 27 : 9; // cells of an unsheared stencil
  const std::size_t room = around * lattice_.capacity();
  if (candidates_.size() < room) candidates_.resize(room);
  const std::size_t m = lattice_.gather_around(coordinates, candidates_.data());
  if (prefetch_)
    for (std::size_t k = 0; k < m; ++k) touch(&shells_[candidates_[k]]);
  std::size_t kept = 0;
  const Vec<D> ci = shells_[i].centre;
  // Two candidates at a time, as in search_candidates (each lane bit for bit the scalar test); every write
  // goes to a position at most that of the candidates just read.
  std::size_t k = 0;
  for (; k + 1 < m; k += 2) {
    const std::uint32_t j0 = candidates_[k], j1 = candidates_[k + 1];
    const Shell& s0 = shells_[j0];
    const Shell& s1 = shells_[j1];
    Lanes cj[D];
    for (int a = 0; a < D; ++a) cj[a] = Lanes{s0.centre[a], s1.centre[a]};
    const Lanes reach = (b.radius + Lanes{s0.radius, s1.radius}) + 2.0 * shell_;
    const auto within = image_.squared_distance(ci, cj) < reach * reach;
    candidates_[kept] = j0;
    kept += (within[0] != 0 && j0 != i) ? 1 : 0;
    candidates_[kept] = j1;
    kept += (within[1] != 0 && j1 != i) ? 1 : 0;
  }
  for (; k < m; ++k) {
    const std::uint32_t j = candidates_[k];
    const Shell& sj = shells_[j];
    const double reach = b.radius + sj.radius + 2.0 * shell_;
    candidates_[kept] = j;
    kept += (image_.squared_distance(ci, sj.centre) < reach * reach && j != i) ? 1 : 0;
  }
  // Only the rows of the neighbours that join or leave are edited: one that stays keeps i where it was
  // in its row (most do: the centre moved by a shell width), so its row is neither read nor written.
  fresh_.clear();
  for (std::size_t k = 0; k < kept; ++k) {
    const std::uint32_t j = candidates_[k];
    if (mark_[j] == listed) {
      mark_[j] = kept_listed; // its pair prediction with i is already known
    } else {
      neighbours_.push(j, i);
      fresh_.push_back(j);
    }
  }
  for (std::uint32_t o = 0; o < neighbours_.size(i); ++o) {
    const std::uint32_t j = neighbours_.data(i)[o];
    if (mark_[j] != kept_listed) neighbours_.remove(j, i);
  }
  neighbours_.clear(i);
  for (std::size_t k = 0; k < kept; ++k) neighbours_.push(i, candidates_[k]);
  ++counts_.list_rebuilds;
  // i's velocity is unchanged: pairs with old neighbours were predicted when i or they last changed.
  // Only new neighbours need a prediction, unless i's own prediction has gone stale.
  if (stale(i)) {
    hot_[i].collision = {};
    search_candidates(i, neighbours_.data(i), neighbours_.size(i));
  } else {
    search_candidates(i, fresh_.data(), fresh_.size());
  }
  predict_shell_exit(i);
  schedule(i);
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::predict_crossing(std::uint32_t i) {
  const CellExit e = cell_exit<D>(position_now(i), body_[i].v, lattice_.lower_corner(lattice_.coordinates_of(cell_[i])),
                                  lattice_.grid().cell_size());
  hot_[i].crossing_time = e.time == never ? never : now_ + e.time;
  wall_[i] = {e.axis, e.direction};
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::predict(std::uint32_t i) {
  hot_[i].collision = {};
  if (lists_) {
    search_candidates(i, neighbours_.data(i), neighbours_.size(i));
    predict_shell_exit(i);
  } else {
    // Off the sheared boundary rows the stencil is a plain product: gathered without the stored list.
    const std::array<int, D>& c = lattice_.coordinates_of(cell_[i]);
    if (lattice_.plain_stencil(c)) {
      constexpr std::size_t around = D == 3 ? 27 : 9;
      const std::size_t room = around * lattice_.capacity();
      if (candidates_.size() < room) candidates_.resize(room);
      search_candidates(i, candidates_.data(), lattice_.gather_around(c, candidates_.data()));
    } else {
      search_cells(i, lattice_.stencil(cell_[i]));
    }
    predict_crossing(i);
  }
  schedule(i);
}

// Prefetching. Beyond the caches an event is a chain of dependent misses (i's prediction, its partner,
// both lists, the listed bodies, the heap path), each waiting for the one before. What can be named
// early is asked for early, two events ahead: while an event runs, the particle of the event after next
// (the calendar's third entry) has its own records asked for, and the next one (the second entry),
// whose records came in meanwhile, the next level: its listed bodies, its partner's records, or for a
// shell exit its old neighbours' rows. At a collision the partner's listed bodies follow once its row is
// in. So the misses overlap instead of queueing. Hints only: nothing computed depends on them. The
// records of one particle, its listed bodies and a shell exit's candidate shells are read with touch(),
// not prefetched: the prefetches were mostly dropped (see touch; N = 1e5 +16 % for the own records,
// +19 % more for the bodies and shells). A shell exit's old neighbours' rows and the heap's lower levels stay
// prefetches: as loads they cost 2-4 % (neighbours lie in nearby pages, the heap's 1.6 MB is few pages). Only from prefetch_from particles on (state of
// several MB, beyond the 1 MB L2): below, the data is cached and the extra instructions cost
// (N = 4000: -12 %; N = 1e4: +7-12 %).
template <int D, class Calendar>
void HardEngine<D, Calendar>::prefetch_own(std::uint32_t i) const {
  touch(&hot_[i]);
  touch(&body_[i]);
  if constexpr (requires(const Calendar& c) { c.slot_address(i); })
    if (const void* slot = calendar_.slot_address(i)) touch(slot);
  if (lists_) {
    touch(neighbours_.data(i)); // the row's first line, with its length
    touch(&shells_[i]);
  }
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::prefetch_listed_bodies(std::uint32_t i) const {
  for (const std::uint32_t* it = neighbours_.begin(i); it != neighbours_.end(i); ++it) touch(&body_[*it]);
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::prefetch_event(std::uint32_t i) const {
  if (hot_[i].collision.time <= hot_[i].crossing_time) {
    const std::uint32_t j = hot_[i].collision.partner;
    prefetch_own(j);
    prefetch_listed_bodies(i);
  } else {
    for (const std::uint32_t* it = neighbours_.begin(i); it != neighbours_.end(i); ++it) neighbours_.prefetch(*it);
  }
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::handle(std::uint32_t i) {
  if (hot_[i].collision.time <= hot_[i].crossing_time) {
    const std::uint32_t j = hot_[i].collision.partner;
    if (count_[j] != hot_[i].collision.partner_count) {
      ++counts_.stale;
      if (prefetch_) prefetch_listed_bodies(i);
      predict(i);
      return;
    }
    if (prefetch_) {
      prefetch_own(j);
      prefetch_listed_bodies(i);
    }
    collide(i, j);
    if (prefetch_) prefetch_listed_bodies(j);
    predict(i);
    predict(j);
  } else if (lists_) {
    // The old neighbours' rows: exit_shell edits those of the ones that leave. Asking for all of them
    // measured 1.4 % better at N = 1e5 than asking for none.
    if (prefetch_)
      for (const std::uint32_t* it = neighbours_.begin(i); it != neighbours_.end(i); ++it) neighbours_.prefetch(*it);
    exit_shell(i);
  } else {
    cross(i);
  }
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::collide(std::uint32_t i, std::uint32_t j) {
  advance(i);
  advance(j);
  Body& bi = body_[i];
  Body& bj = body_[j];
  const PairSeparation<D> s = box_.separation(bi.x, bj.x);
  const Vec<D> g = box_.relative_velocity(bi.v, bj.v, s.image_y);
  const double distance = s.r.norm();
  assert(distance > (bi.radius + bj.radius) * (1.0 - 1e-9) && "hard particles overlap");
  const Vec<D> n = s.r / distance;
  const bool elastic = tc_ > 0.0 && (now_ - last_collision_[i] < tc_ || now_ - last_collision_[j] < tc_);
  Vec<D> J;
  if (smooth_) {
    J = smooth_impulse<D>(n, g, hot_[i].mass * hot_[j].mass / (hot_[i].mass + hot_[j].mass),
                          elastic ? 1.0 : config_.law.e);
    bi.v += J / hot_[i].mass;
    bj.v -= J / hot_[j].mass;
  } else {
    // j as seen through its image: velocity v_i - g, so the operator sees the true relative velocity.
    const CollisionBody<D> ci{bi.v, spin_[i], hot_[i].mass, inertia_[i], bi.radius};
    const CollisionBody<D> cj{bi.v - g, spin_[j], hot_[j].mass, inertia_[j], bj.radius};
    const CollisionOutcome<D> out = rough_collision<D>(n, ci, cj, elastic ? tc_elastic_law() : config_.law);
    J = out.impulse;
    bi.v += out.dv_i;
    bj.v += out.dv_j;
    spin_[i] += out.dw_i;
    spin_[j] += out.dw_j;
  }
  stress_.add_collision_impulse(s.r, J);
  ++count_[i];
  ++count_[j];
  last_collision_[i] = last_collision_[j] = now_;
  ++counts_.collisions;
  counts_.tc_elastic += elastic ? 1 : 0;
  ++window_collisions_;
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::cross(std::uint32_t i) {
  advance(i);
  Body& b = body_[i];
  const int axis = wall_[i].axis, dir = wall_[i].direction;
  const std::uint32_t old_cell = cell_[i];
  std::array<int, D> c = lattice_.coordinates_of(old_cell);
  c[axis] += dir;
  const int n = lattice_.cells(axis);
  if (c[axis] == n || c[axis] == -1) {
    c[axis] = dir > 0 ? 0 : n - 1;
    b.x[axis] -= dir * box_.length(axis);
    if (axis == 1 && box_.shear_rate() != 0.0) {
      // Lees-Edwards: re-enter as the image one box below (above), which lags (leads) by the offset
      // and moves slower (faster) by gammadot L_y; the peculiar velocity is unchanged. The crossing is
      // decided by the event, not by the rounded position (Box::wrap would round).
      const double Lx = box_.length(0);
      b.x.x() -= dir * box_.offset();
      b.x.x() -= Lx * std::floor(b.x.x() / Lx + 0.5);
      b.v.x() -= dir * box_.image_velocity();
      c[0] = lattice_.grid().cell_coordinates(b.x)[0];
      ++counts_.lees_edwards_crossings;
    }
  }
  const std::uint32_t new_cell = lattice_.index(c);
  lattice_.remove(i, old_cell);
  lattice_.insert(i, new_cell);
  cell_[i] = new_cell;
  ++counts_.cell_crossings;
  if (stale(i)) {
    predict(i);
    return;
  }
  cells_new_in(lattice_.stencil(old_cell), lattice_.stencil(new_cell), scratch_cells_);
  search_cells(i, scratch_cells_);
  predict_crossing(i);
  schedule(i);
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::shift_stencil() {
  const auto& boundary = lattice_.boundary_cells();
  std::vector<std::vector<std::uint32_t>> before;
  before.reserve(boundary.size());
  for (std::uint32_t c : boundary) before.push_back(lattice_.stencil(c));
  shift_count_ += box_.image_velocity() > 0.0 ? 1 : -1;
  const long nx = lattice_.cells(0);
  lattice_.set_shift(static_cast<int>(((shift_count_ % nx) + nx) % nx));
  for (std::size_t k = 0; k < boundary.size(); ++k) {
    cells_new_in(before[k], lattice_.stencil(boundary[k]), scratch_cells_);
    if (scratch_cells_.empty()) continue;
    std::vector<std::uint32_t> members;
    lattice_.for_each_in_cell(boundary[k], [&](std::uint32_t i) { members.push_back(i); });
    for (std::uint32_t i : members) {
      if (stale(i)) {
        predict(i);
      } else {
        search_cells(i, scratch_cells_);
        schedule(i);
      }
    }
  }
  ++counts_.stencil_shifts;
  next_shift_ = next_shift_time();
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::sample() {
  const ParticleSet<D>& p = particles();
  HardSample<D> s;
  s.time = now_;
  s.duration = now_ - window_start_;
  s.stress = stress_.finish(box_.volume(), s.duration);
  s.temperature = translational_temperature(p, box_);
  s.rotational_temperature = rotational_temperature(p);
  s.collision_rate = 2.0 * static_cast<double>(window_collisions_) / (static_cast<double>(p.size()) * s.duration);
  samples_.push_back(s);
  window_start_ = now_;
  window_collisions_ = 0;
  ++counts_.samples;
  ++samples_on_grid_;
  next_sample_ = sample_origin_ + static_cast<double>(samples_on_grid_ + 1) * config_.sample_interval;
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::begin_measurement() {
  (void)particles(); // every flight up to now into the window that closes here
  stress_.clear();
  window_start_ = now_;
  window_collisions_ = 0;
  sample_origin_ = now_;
  samples_on_grid_ = 0;
  next_sample_ = now_ + config_.sample_interval;
}

template <int D, class Calendar>
void HardEngine<D, Calendar>::watchdog() {
  // Collision rate per particle over the span since the last check against watchdog_factor times the
  // Enskog rate at the present temperature: a cooling gas slows down with its temperature, a collapsing
  // cluster (McNamara & Young) runs away from it, and a run whose time stands still is collapsed. The
  // rate must also come from at least least_collisions_ collisions: in a dilute gas a span expects far
  // less than one (N = 300 at nu = 1e-7: 1e-5), and the first collision was a rate a thousand times the
  // bound. A healthy span that expects mu collisions holds 20 or more with a probability below
  // mu^20 / 20! (4e-33 at mu = 0.2, where the bound, 100 mu, reaches 20), while a collapse makes nearly
  // every one of a span's 10^4 or more events a collision.
  events_since_check_ = 0;
  const double n = static_cast<double>(body_.size());
  const double dt = now_ - time_at_check_;
  const std::uint64_t collisions = counts_.collisions - collisions_at_check_;
  const double rate = 2.0 * static_cast<double>(collisions) / (n * dt);
  double sum_mc2 = 0.0, sum_m = 0.0;
  for (const std::uint32_t i : index_of_) { // in the caller's order: the sum does not depend on storage
    sum_mc2 += hot_[i].mass * box_.peculiar_velocity(position_now(i), body_[i].v).squaredNorm();
    sum_m += hot_[i].mass;
  }
  const double T = sum_mc2 / (D * sum_m);
  const double bound =
      config_.watchdog_factor * enskog_collision_rate<D>(n / box_.volume(), mean_diameter_, solid_fraction_, T);
  if (!(dt > 0.0) || (bound > 0.0 && rate > bound && collisions >= least_collisions_)) state_ = RunState::collapsed;
  time_at_check_ = now_;
  collisions_at_check_ = counts_.collisions;
}

template <int D, class Calendar>
RunState HardEngine<D, Calendar>::run(double t_end, std::uint64_t collision_target) {
  while (state_ == RunState::running && counts_.collisions < collision_target) {
    const CalendarEntry top = calendar_.top();
    const double t_global = std::min({next_shift_, next_sample_, t_end});
    if (top.time > t_global) {
      set_clock(t_global);
      if (t_global == next_shift_) shift_stencil();
      else if (t_global == next_sample_) sample();
      else break; // reached t_end
      continue;
    }
    set_clock(top.time);
    // The next events are known only to a calendar that can say them cheaply (HeapCalendar).
    if constexpr (requires(const Calendar& c) { c.following(); }) {
      if (prefetch_) {
        const auto next = calendar_.following();
        prefetch_own(next.third.particle);
        prefetch_event(next.second.particle);
      }
    }
    handle(top.particle);
    if (counts_.collisions >= next_reorder_) {
      reorder();
      next_reorder_ = first_reorder_after(counts_.collisions);
    }
    if (++events_since_check_ >= watchdog_events_) watchdog();
  }
  return state_;
}

template <int D, class Calendar>
RunState HardEngine<D, Calendar>::advance_to(double t) {
  require_in_range("advance_to.t", t, Range{now_, INFINITY, false, true});
  return run(t, ~std::uint64_t{0});
}

template <int D, class Calendar>
RunState HardEngine<D, Calendar>::advance_to(double t, std::uint64_t most_collisions) {
  require_in_range("advance_to.t", t, Range{now_, INFINITY, false, true});
  const std::uint64_t room = ~std::uint64_t{0} - counts_.collisions;
  return run(t, counts_.collisions + std::min(most_collisions, room));
}

template <int D, class Calendar>
RunState HardEngine<D, Calendar>::advance_collisions(std::uint64_t n) {
  return run(never, counts_.collisions + n);
}

template <int D, class Calendar>
const ParticleSet<D>& HardEngine<D, Calendar>::particles() {
  // In the caller's order: advance() adds each flight to the kinetic stress, and that sum's rounding
  // must not depend on where particles are stored.
  for (std::uint32_t i = 0; i < body_.size(); ++i) {
    const std::uint32_t k = index_of_[i];
    advance(k);
    // Positions in list mode may lie up to a shell outside the box until the next rebuild; the copy
    // handed out is wrapped (the same physical image).
    Vec<D> x = body_[k].x, v = body_[k].v;
    box_.wrap(x, v);
    particles_.position[i] = x;
    particles_.velocity[i] = v;
    particles_.spin[i] = spin_[k];
  }
  return particles_;
}

template <int D, class Calendar>
double HardEngine<D, Calendar>::min_gap() {
  double gap = never;
  for (std::uint32_t i = 0; i < body_.size(); ++i) {
    const Vec<D> xi = position_now(i);
    for (std::uint32_t c : lattice_.stencil(cell_[i]))
      lattice_.for_each_in_cell(c, [&](std::uint32_t j) {
        if (j <= i) return;
        const double sigma = body_[i].radius + body_[j].radius;
        gap = std::min(gap, box_.separation(xi, position_now(j)).r.norm() / sigma - 1.0);
      });
  }
  return gap;
}

template <int D, class Calendar>
std::string HardEngine<D, Calendar>::list_fault() const {
  if (!lists_) return {};
  const auto n = static_cast<std::uint32_t>(body_.size());
  std::vector<std::uint8_t> listed(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    std::fill(listed.begin(), listed.end(), std::uint8_t{0});
    for (const std::uint32_t* it = neighbours_.begin(i); it != neighbours_.end(i); ++it) {
      const std::uint32_t j = *it;
      if (j >= n || j == i) return fmt::format("particle {} lists {}", i, j);
      if (listed[j]++ != 0) return fmt::format("particle {} lists {} twice", i, j);
      if (std::find(neighbours_.begin(j), neighbours_.end(j), i) == neighbours_.end(j))
        return fmt::format("particle {} lists {}, which does not list it", i, j);
    }
    for (std::uint32_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double reach = body_[i].radius + body_[j].radius + 2.0 * shell_;
      const bool overlap = image_.squared_distance(shells_[i].centre, shells_[j].centre) < reach * reach;
      if (overlap != (listed[j] != 0))
        return fmt::format("particle {} {} {}, whose shell {} its own", i, overlap ? "misses" : "lists", j,
                           overlap ? "overlaps" : "does not overlap");
    }
  }
  return {};
}

template <int D, class Calendar>
double HardEngine<D, Calendar>::memory_bytes() const {
  const double n = static_cast<double>(body_.size());
  // Per particle: body, the hot record (predictions, mass), inertia, last collision, the crossing's wall,
  // spin, count and cell, the storage order both ways and the output copy; the calendar, the cells and the neighbour lists are counted
  // below.
  const double per_particle = sizeof(Body) + sizeof(Hot) + 2 * sizeof(double) + sizeof(Wall) + sizeof(Angular<D>) +
                              4 * sizeof(std::uint32_t) +
                              (2 * sizeof(Vec<D>) + sizeof(Angular<D>) + 3 * sizeof(double));
  const auto calendar = static_cast<double>(calendar_.bytes());
  const double cells =
      static_cast<double>(lattice_.cell_count()) * (sizeof(std::uint32_t) * (2.0 + lattice_.capacity()) +
                                                    30 * sizeof(std::uint32_t) + 24 + sizeof(std::array<int, D>));
  const double lists = lists_ ? static_cast<double>(neighbours_.bytes() + shells_.size() * sizeof(Shell) +
                                                    mark_.size() * sizeof(std::uint32_t))
                              : 0.0;
  return n * per_particle + calendar + cells + lists;
}

template <int D, class Calendar>
HardSummary HardEngine<D, Calendar>::summary(std::size_t skip) const {
  std::vector<double> p, pk, pc, tau, n1, n2, T, Tr, w;
  for (std::size_t k = skip; k < samples_.size(); ++k) {
    const HardSample<D>& s = samples_[k];
    p.push_back(s.stress.pressure());
    pk.push_back(s.stress.kinetic_pressure());
    pc.push_back(s.stress.contact_pressure());
    tau.push_back(s.stress.shear_stress());
    n1.push_back(s.stress.first_normal_difference());
    n2.push_back(s.stress.second_normal_difference());
    T.push_back(s.temperature);
    Tr.push_back(s.rotational_temperature);
    w.push_back(s.collision_rate);
  }
  return {block_average(p),  block_average(pk), block_average(pc), block_average(tau), block_average(n1),
          block_average(n2), block_average(T),  block_average(Tr), block_average(w)};
}

template class HardEngine<2>;
template class HardEngine<3>;
template class HardEngine<2, BoostHeapCalendar>;
template class HardEngine<3, BoostHeapCalendar>;
template class HardEngine<2, HeapCalendar>;
template class HardEngine<3, HeapCalendar>;
template class HardEngine<2, BucketCalendar>;
template class HardEngine<3, BucketCalendar>;
template double enskog_collision_rate<2>(double, double, double, double);
template double enskog_collision_rate<3>(double, double, double, double);
template double contact_radial_distribution<2>(double);
template double contact_radial_distribution<3>(double);

} // namespace bagnold::hard
