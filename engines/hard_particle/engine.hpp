#pragma once
// HardEngine<D, Calendar>: event-driven dynamics of hard disks (D = 2) and spheres (D = 3) in a periodic box with
// Lees-Edwards shear (DESIGN 4).
//
// Delayed states: each particle keeps its position at its own time and is moved only when an event
// touches it (x(t) = x + v (t - t_i) is exact in free flight). Each particle owns one calendar entry,
// the earlier of two predictions kept apart:
//   - its next collision {time, partner, partner's collision count at prediction}: an event whose
//     partner has collided since is stale and only triggers a new prediction (lazy invalidation);
//   - its next cell-wall crossing. A crossing changes no velocity, so the collision prediction is kept
//     and only the cells that came into view are searched; crossing y under shear is the Lees-Edwards
//     wrap (x shifted by the offset, v_x by gammadot L_y: same physical trajectory, nothing invalidated).
// Without shear, neighbour lists replace the cell search (HardEngineConfig::neighbour_lists): the cells
// then bin shell centres, and the shell exit takes the place of the cell crossing.
// Global events, outside the calendar: samples (every sample_interval) and the Lees-Edwards stencil
// shift (each time the offset crosses a multiple of the column width, boundary particles search the
// columns that came into view; see CellLattice).
// Storage: internal indices follow the Morton curve of the cells (neighbours close in memory), renewed
// every reorder_interval collisions per particle (reorder()). The renumbering changes no arithmetic: the
// calendar breaks ties by the caller's index, candidates keep their order, and sums over all particles
// run in the caller's order, so the event sequence does not depend on where particles are stored.
// Observables: kinetic stress integrated exactly over each free flight from the peculiar velocity
// (free_flight_kinetic_integral), collisional stress sum r_ij (x) dp_i, both in a StressAccumulator
// window closed at each sample; temperatures; collision rate per particle.
#include <cstdint>
#include <string>
#include <vector>

#include "common/box.hpp"
#include "common/observables/block_average.hpp"
#include "common/observables/stress.hpp"
#include "common/particles.hpp"
#include "engines/hard_particle/adaptive_calendar.hpp"
#include "engines/hard_particle/boost_calendar.hpp"
#include "engines/hard_particle/bucket_calendar.hpp"
#include "engines/hard_particle/calendar.hpp"
#include "engines/hard_particle/cell_lattice.hpp"
#include "engines/hard_particle/engine_config.hpp"
#include "engines/hard_particle/minimum_image.hpp"
#include "engines/hard_particle/neighbour_table.hpp"

namespace bagnold {
class CheckpointWriter;
class CheckpointReader;
} // namespace bagnold

namespace bagnold::hard {

// One measurement window, ending at `time`.
template <int D>
struct HardSample {
  double time = 0.0;
  double duration = 0.0;
  StressSample<D> stress;   // pressure tensor P over the window
  double temperature = 0.0; // translational, per unit mass, at `time`
  double rotational_temperature = 0.0;
  double collision_rate = 0.0; // collisions per particle per unit time (2 N_coll / (N duration))
};

struct EventCounts {
  std::uint64_t collisions = 0;
  std::uint64_t tc_elastic = 0; // collisions the TC model made elastic
  std::uint64_t cell_crossings = 0;
  std::uint64_t lees_edwards_crossings = 0;
  std::uint64_t stencil_shifts = 0;
  std::uint64_t list_rebuilds = 0; // neighbour-list shell exits
  std::uint64_t stale = 0;         // popped predictions whose partner had changed
  std::uint64_t samples = 0;
  [[nodiscard]] std::uint64_t events() const {
    return collisions + cell_crossings + stale + stencil_shifts + samples + list_rebuilds;
  }
};

// Block averages over the samples (after `skip` of them) of the quantities both engines report.
struct HardSummary {
  MeanAndError pressure, kinetic_pressure, collisional_pressure, shear_stress, first_normal_difference,
      second_normal_difference, temperature, rotational_temperature, collision_rate;
};

// Calendar: any EventCalendar (calendar.hpp); all give the identical event sequence. AdaptiveCalendar by
// default (HeapCalendar below 32768 particles, BucketCalendar from there); HeapCalendar, BucketCalendar
// and BoostHeapCalendar (boost::heap, slower beyond the caches) are also built (docs/hard-engine.md).
template <int D, class Calendar = AdaptiveCalendar>
class HardEngine {
  static_assert(EventCalendar<Calendar>);

public:
  // Particles must lie in the box without overlap (InputError otherwise); velocities are lab-frame.
  HardEngine(const ParticleSet<D>& particles, const Box<D>& box, const HardEngineConfig& config);
  // Throws the InputError the constructor would for a box too small for its cells, from the box and the
  // largest radius alone (before a packing is made).
  static void check_fits(const Box<D>& box, double largest_radius, std::size_t particle_count,
                         const HardEngineConfig& config);

  // Runs until time t (or until the watchdog finds the run collapsed) and returns the state.
  RunState advance_to(double t);
  // The same, but stops early once `most_collisions` more collisions have happened (time() < t then), so
  // that a caller can look up between bounded stretches; resumed with advance_to, the events are the same.
  RunState advance_to(double t, std::uint64_t most_collisions);
  // Runs until `n` more collisions have happened (benchmarks), or collapse.
  RunState advance_collisions(std::uint64_t n);
  // Opens a fresh stress window at time() and samples every sample_interval from here on (the end of a
  // run's warm-up; with HardEngineConfig::sample_from_start = false the first samples).
  void begin_measurement();

  [[nodiscard]] double time() const { return now_; }
  [[nodiscard]] RunState state() const { return state_; }
  [[nodiscard]] const Box<D>& box() const { return box_; }
  // All particles moved to time() (positions wrapped into the box), lab velocities, spins; in the
  // order they were given.
  const ParticleSet<D>& particles();
  [[nodiscard]] const std::vector<HardSample<D>>& samples() const { return samples_; }
  // When the next sample is due (never before begin_measurement without sample_from_start).
  [[nodiscard]] double next_sample_time() const { return next_sample_; }
  [[nodiscard]] const EventCounts& counts() const { return counts_; }
  [[nodiscard]] HardSummary summary(std::size_t skip = 0) const;
  [[nodiscard]] bool tc_model() const { return tc_ > 0.0; }
  // Bytes of engine state (particles, predictions, calendar, cells), for memory per particle.
  [[nodiscard]] double memory_bytes() const;
  // The neighbour-list shell in use, in largest diameters (HardEngineConfig::shell); 0 with cells.
  [[nodiscard]] double shell() const { return lists_ ? *config_.shell : 0.0; }
  // Smallest |r_ij| / (a_i + a_j) - 1 over all neighbour pairs at time() (negative = overlap).
  [[nodiscard]] double min_gap();
  // Test aid, O(N^2): empty when every neighbour list holds exactly the particles whose shells overlap
  // its particle's (|c_i - c_j| < a_i + a_j + 2 shell, minimum image), each once and never itself, and
  // the lists are symmetric; else the first discrepancy found. Always empty with cells.
  [[nodiscard]] std::string list_fault() const;

  // Complete state (hard_checkpoint.cpp), sections "hard.*": a restored engine continues with the
  // identical event sequence (particles, predictions, calendar, cells, lists, clocks, samples, stress
  // window, counts, watchdog). restore() replaces this engine's state with the checkpoint's; the
  // configuration (D, particle count, box, collision law, TC model, search mode, sampling, watchdog)
  // must match, else InputError naming the field, and a failed restore leaves the engine untouched. A
  // configuration that leaves the shell unset takes the checkpoint's (a run goes on with the lists it was
  // written with, also one saved before the default shell changed); one that sets it must match.
  void save(CheckpointWriter& out) const;
  void restore(const CheckpointReader& in);

private:
  // What a prediction reads of a partner, on one cache line.
  struct alignas(64) Body {
    Vec<D> x;
    double t;
    Vec<D> v;
    double radius;
  };
  struct CollisionPrediction {
    double time = never;
    std::uint32_t partner = 0;
    std::uint32_t partner_count = 0;
  };

  RunState run(double t_end, std::uint64_t collision_target);
  void set_clock(double t);
  void advance(std::uint32_t i);
  [[nodiscard]] Vec<D> position_now(std::uint32_t j) const { return body_[j].x + body_[j].v * (now_ - body_[j].t); }
  void predict(std::uint32_t i);
  void predict_crossing(std::uint32_t i);
  void search_cells(std::uint32_t i, const std::vector<std::uint32_t>& cells);
  void search_candidates(std::uint32_t i, const std::uint32_t* candidates, std::size_t m);
  // Candidates j0 and j1 against i (at xi with vi and radius ai) in the two lanes of a vector register:
  // relative position and velocity now, and the contact distance; each lane bit for bit the scalar pair.
  struct PairLanes {
    typename MinimumImage<D>::template PairOf<Lanes> pair;
    Lanes sigma;
  };
  [[nodiscard]] PairLanes pair_lanes(const Vec<D>& xi, const Vec<D>& vi, double ai, std::uint32_t j0,
                                     std::uint32_t j1) const;
  void build_lists();
  void exit_shell(std::uint32_t i);
  void predict_shell_exit(std::uint32_t i);
  void schedule(std::uint32_t i) { calendar_.update(i, std::min(hot_[i].collision.time, hot_[i].crossing_time)); }
  [[nodiscard]] bool stale(std::uint32_t i) const {
    return hot_[i].collision.time != never && count_[hot_[i].collision.partner] != hot_[i].collision.partner_count;
  }
  void handle(std::uint32_t i);
  void prefetch_own(std::uint32_t i) const;
  void prefetch_listed_bodies(std::uint32_t i) const;
  void prefetch_event(std::uint32_t i) const;
  void collide(std::uint32_t i, std::uint32_t j);
  void cross(std::uint32_t i);
  void shift_stencil();
  void sample();
  void watchdog();
  [[nodiscard]] double next_shift_time() const;
  [[nodiscard]] std::uint32_t cell_of(const Vec<D>& x) const;
  void reorder();
  void invert_order(); // index_of_ from order_
  [[nodiscard]] std::uint64_t first_reorder_after(std::uint64_t collisions) const;

  Box<D> box_;
  MinimumImage<D> image_;
  HardEngineConfig config_;
  bool smooth_;
  bool lists_;         // neighbour-list mode
  bool prefetch_;      // list mode beyond the caches: prefetch two events ahead
  bool shell_fitted_;  // the configuration left the shell to the engine (a restore then takes the saved one)
  double shell_ = 0.0; // shell radius s
  double tc_ = 0.0;
  std::vector<Body> body_;
  std::vector<std::uint32_t> order_;        // internal index -> the caller's index
  std::vector<std::uint32_t> index_of_;     // the caller's index -> internal index
  std::vector<std::uint32_t> morton_cells_; // cells along the Morton curve (the storage order)
  std::uint64_t reorder_every_ = 0;         // collisions between re-sorts (0: never)
  std::uint64_t next_reorder_ = 0;
  // What an event reads of its own particles, two to a cache line: beyond the caches every line of a
  // particle's is a miss and a page walk of its own, and in separate arrays these were three. 32 bytes,
  // not a line each with everything a particle owns: within the caches a neighbour's record then shares
  // the line (a 64-byte record was 1-2 % slower at N = 4000 for 4 % faster at 1e6).
  struct alignas(32) Hot {
    CollisionPrediction collision;
    double crossing_time = never; // the shell exit (lists) or the cell crossing (cells)
    double mass = 0.0;
  };
  // The wall a cell crossing goes through (cells mode).
  struct Wall {
    int axis = 0;
    int direction = 0;
  };
  std::vector<Hot> hot_;
  std::vector<double> inertia_, last_collision_; // the last one read only with the TC model
  std::vector<Wall> wall_;
  std::vector<std::uint32_t> cell_;
  std::vector<Angular<D>> spin_;
  // Apart from Hot: a stale check and a prediction read the partner's count, and 16 counts to a line
  // make a neighbourhood's counts a few lines.
  std::vector<std::uint32_t> count_;
  CellLattice<D> lattice_;
  Calendar calendar_;
  std::vector<std::uint32_t> scratch_cells_;
  std::vector<std::uint32_t> candidates_;
  std::vector<std::uint32_t> approaching_; // candidates that passed the screen of search_candidates
  // Shell centre and radius of each particle (list mode): a list rebuild reads both for ~40 candidates,
  // and side by side they are one cache line, not two (the radius otherwise comes from Body); aligned
  // to 32 bytes so that none straddles two lines.
  struct alignas(32) Shell {
    Vec<D> centre;
    double radius;
  };
  std::vector<Shell> shells_;
  NeighbourTable neighbours_;               // symmetric lists (list mode)
  std::vector<std::uint32_t> mark_, fresh_; // old-neighbour stamps, new neighbours of a rebuild
  std::uint32_t epoch_ = 0;
  static constexpr std::uint32_t none_ = CellLattice<D>::none;

  double now_ = 0.0;
  // Lees-Edwards: offset(t) = offset_ref_ + gammadot L_y (t - t_ref_) unwrapped, whole shifts counted.
  double offset_ref_ = 0.0, t_ref_ = 0.0;
  long shift_count_ = 0;
  double next_shift_ = never;

  double next_sample_ = never;
  // Sample times sample_origin_ + k sample_interval (k = samples_on_grid_ + 1 next): a sum of intervals
  // would drift by rounding, and the measurement's last sample land past the run's end.
  double sample_origin_ = 0.0;
  std::uint64_t samples_on_grid_ = 0;
  double window_start_ = 0.0;
  std::uint64_t window_collisions_ = 0;
  StressAccumulator<D> stress_;
  std::vector<HardSample<D>> samples_;

  RunState state_ = RunState::running;
  std::uint64_t watchdog_events_ = 0, events_since_check_ = 0, collisions_at_check_ = 0;
  static constexpr std::uint64_t least_collisions_ = 20; // for the watchdog's rate (watchdog())
  double time_at_check_ = 0.0, mean_diameter_ = 0.0, solid_fraction_ = 0.0;

  EventCounts counts_;
  ParticleSet<D> particles_;
};

// Enskog collision rate per particle (VALIDATION 4): 3D 4 sqrt(pi) n d^2 g0 sqrt(T), 2D 2 sqrt(pi) n d g0
// sqrt(T), T per unit mass, g0 Carnahan-Starling (3D) or Henderson (2D) at solid fraction nu.
template <int D>
double enskog_collision_rate(double number_density, double diameter, double nu, double temperature);
// Contact value of the radial distribution: 3D (1 - nu/2)/(1 - nu)^3, 2D (1 - 7 nu/16)/(1 - nu)^2.
template <int D>
double contact_radial_distribution(double nu);

extern template class HardEngine<2>;
extern template class HardEngine<3>;
extern template class HardEngine<2, BoostHeapCalendar>;
extern template class HardEngine<3, BoostHeapCalendar>;
extern template class HardEngine<2, HeapCalendar>;
extern template class HardEngine<3, HeapCalendar>;
extern template class HardEngine<2, BucketCalendar>;
extern template class HardEngine<3, BucketCalendar>;

} // namespace bagnold::hard
