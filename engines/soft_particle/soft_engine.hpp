#pragma once
// SoftEngine<D>: time-stepped soft spheres (disks) in a periodic Lees-Edwards box (Cundall & Strack 1979).
//
// Contact of touching particles i, j (r = x_i - x_j minimum image, n = r/|r|, overlap
// delta = a_i + a_j - |r|, contact-point velocity v_c = g_ij - (a_i w_i + a_j w_j) x n):
//   normal      F_n = law.normal(delta, -v_c.n) (contact_model.hpp); with clamp_attraction max(F_n, 0)
//   tangential  spring xi on the accumulated tangential displacement, rotated into the current tangent
//               plane every step: F_t = -Ks xi - Cs v_t, capped at mu |F_n| (the spring is reset to the
//               cap while sliding); torques -l_i n x F_t on i and -l_j n x F_t on j with the lever
//               arms l = a - delta/2 to the middle of the overlap (angular momentum is conserved).
// The contact ends when the overlap does; the spring is kept across neighbour-list rebuilds.
//
// Integrator: velocity Verlet (kick-drift-kick) for translation and rotation. Dashpots need the
// velocity at the end of the drift, not known yet; it is predicted as v_half + (2 a_n - a_(n-1)) dt/2,
// i.e. with the acceleration extrapolated from the last two steps. Between steps the engine holds the
// velocities and spins of the half step, v_(n+1/2) = (v_(n-1/2) + a_n dt/2) + a_n dt/2: the closing of
// a particle's force gives both half kicks while its data are at hand, and the drift then only moves
// positions (it streamed the velocities, spins and four accelerations through memory at large N).
// Every observable, particles() and the energies use the full-step v_n = v_(n+1/2) - a_n dt/2. Predicting with a_n alone leaves an
// O(dt^2) bias in the restitution (8e-4 at e = 0.5, dt = t_c/50); the extrapolation cuts it 10-30 fold.
// One collision still carries an O(dt) error for the contact phases where the force switches on or
// off just inside a step (docs/collide.md).
#include <cstdint>
#include <variant>
#include <vector>

#include "common/box.hpp"
#include "common/io/checkpoint.hpp"
#include "common/material.hpp"
#include "common/observables/contacts.hpp"
#include "common/observables/stress.hpp"
#include "common/particles.hpp"
#include "common/step_stability.hpp"
#include "engines/soft_particle/contact_model.hpp"
#include "engines/soft_particle/neighbour_list.hpp"

namespace bagnold::soft {

struct SoftSettings {
  double dt = 0.0;                    // time step (> 0)
  double skin = 0.2;                  // neighbour-list skin, a length
  double tangential_damping = 0.0;    // Cs as a fraction of the pair's normal damping coefficient
  double enduring_contact_time = 0.0; // contacts older than this count as enduring (e.g. 2 t_c)
  bool spatial_sort = true;           // reorder particles by cell at list rebuilds (cache locality)
  std::size_t sort_every_builds = 4;  // ... at every this many rebuilds
  // From this many particles on, the force loop takes its form for a state beyond the caches
  // (prefetches, load slots shared along the loop); the results are the same bit for bit.
  std::size_t large_state_from = 32768;
};

// Tallies since the last reset (for collision rate, contact durations, dissipation).
struct ContactTallies {
  std::uint64_t new_contacts = 0;
  std::uint64_t ended_contacts = 0;
  double duration_sum = 0.0;
  double duration_sum2 = 0.0;
  double normal_dissipation = 0.0;
  double tangential_dissipation = 0.0;
  // The energy a loaded tangential spring gains as its stiffness changes with the overlap (Hertz-Mindlin:
  // 1/2 (Ks_new - Ks_old) |xi|^2 a step): the model's own source and sink of energy, not a dissipation;
  // 0 (to round-off) for the linear law. An energy balance needs it.
  double stiffness_work = 0.0;
};

template <int D>
struct SoftSample {
  StressSample<D> stress;                   // kinetic (peculiar velocities) + contact virial, per volume
  Mat<D> enduring_contact = Mat<D>::Zero(); // the contact virial of contacts older than enduring_contact_time
  ContactSample contacts;
  double translational_temperature = 0.0;
  double rotational_temperature = 0.0;
  // The touching contacts whose normal and (with friction) contact-point modes took the largest share
  // of the explicit step's stability limit (step_stability.hpp), and the deepest overlap: Hertz contacts
  // stiffen as they deepen, so a step checked at the reference impact may not hold for a harder one.
  ModeStep stiffest_normal;
  ModeStep stiffest_tangential;
  double deepest_overlap = 0.0;
};

template <int D>
class SoftEngine {
public:
  // Particles inside the box; the Material must have a stiffness (linear or Hertz).
  SoftEngine(ParticleSet<D> particles, Box<D> box, const Material& material, SoftSettings settings);

  // One time step. With observe, the force evaluation also records what sample() reports (the
  // contact virial and contact counts), which costs a little; tallies and energies are always kept.
  void step(bool observe = false);
  // Steps until time() >= t (whole steps), observing the last one.
  void advance_to(double t);

  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  [[nodiscard]] double dt() const { return settings_.dt; }
  // The particles at time() in the engine's order, which spatial sorting changes, with the velocities
  // and spins of the full step (a copy); ids()[k] is the index the particle k had in the ParticleSet
  // given to the constructor.
  [[nodiscard]] ParticleSet<D> particles() const;
  [[nodiscard]] const std::vector<std::uint32_t>& ids() const { return id_; }
  [[nodiscard]] const Box<D>& box() const { return box_; }
  [[nodiscard]] std::size_t neighbour_pairs() const { return list_.pairs().size(); }
  [[nodiscard]] std::size_t list_builds() const { return list_.builds(); }
  // Records the force loop accumulates forces in: one per particle, or fewer where it shares them.
  [[nodiscard]] std::size_t load_slots() const { return load_.size(); }
  // Positions wrapped into the box (the engine keeps them unwrapped between list rebuilds).
  [[nodiscard]] ParticleSet<D> wrapped_particles() const;

  // The state after the last step. Kinetic stress, temperatures and contact counts are those of the
  // last force evaluation, which must have been observed (step(true), advance_to, or the
  // constructor; std::logic_error otherwise); the contact stress is the mean over every force
  // evaluation since reset_stress_average() (or construction).
  [[nodiscard]] SoftSample<D> sample() const;
  void reset_stress_average();
  [[nodiscard]] const ContactTallies& tallies() const { return tallies_; }
  void reset_tallies() { tallies_ = {}; }
  // Total kinetic energy (translational + rotational) in the lab frame and total momentum.
  [[nodiscard]] double kinetic_energy() const;
  [[nodiscard]] Vec<D> momentum() const;
  // Kinetic energy of the motion relative to the mean shear flow (peculiar velocities C = v - shear_rate
  // y e_x with wrapped y, and spins): the energy the shear's work and the dissipation change.
  [[nodiscard]] double peculiar_kinetic_energy() const;
  // Elastic energy stored in the contacts (normal springs; tangential springs).
  [[nodiscard]] double elastic_energy() const;

  void save(CheckpointWriter& out) const;
  // Replaces the whole state by a checkpoint written by save() of an engine with the same settings.
  void restore(const CheckpointReader& in);

private:
  struct Contact {
    Vec<D> spring = Vec<D>::Zero();
    double start = -1.0;        // time the contact began; < 0: not touching
    double spring_energy = 0.0; // stored in the tangential spring at the last evaluation
  };

  void rebuild();
  void sort_particles();
  // monodisperse_ and the shared pair values, from the particles (constructor and restore).
  void set_pair_constants();
  // The contact of every listed pair (Contact{} where not touching), for checkpoints; and back.
  [[nodiscard]] std::vector<Contact> contacts_per_pair() const;
  void set_contacts_per_pair(std::vector<Contact> per_pair);
  // kick: finish the step's velocity Verlet with its closing half kick and give the next opening one
  void compute_forces(bool kick);
  // Prefetch: ask for the partners' data ahead (large N only; compute_forces chooses).
  template <bool Prefetch, class Law>
  void contact_loop(const Law& law, bool kick);

  ParticleSet<D> particles_;
  Box<D> box_;
  SoftSettings settings_;
  std::variant<LinearLaw, HertzLaw3> law_;
  double friction_;
  bool clamp_;
  NeighbourList<D> list_;
  // The touching contacts only, in list order: the k-th listed pair with touching_flag_ set owns the
  // next one. The force loop reads them in order and writes the step's contacts in order into
  // next_contacts_ (then swapped): a sequential stream instead of a sparse walk over one record per
  // listed pair (most listed pairs do not touch), and 40 bytes per contact instead of per pair.
  std::vector<Contact> contacts_;
  std::vector<Contact> next_contacts_;
  std::vector<std::uint8_t> touching_flag_; // parallel to list_.pairs(): the pair touched at the last evaluation
  std::vector<Vec<D>> acceleration_;
  // What the force loop adds to a particle, force and torque, in one record: the scatter onto a
  // partner a cell plane ahead then touches one array, and the prefetch asks for one record (+4.5 % at
  // N = 1e5; with the prefetches missing from the binary it was 2 % slower). Scratch of the force loop
  // (zero between evaluations), kept to avoid reallocating every step.
  struct Load {
    Vec<D> force = Vec<D>::Zero();
    Angular<D> torque = angular_zero<D>();
  };
  std::vector<Load> load_;
  // Particle i's load is load_[slot(i)]: a ring shared by index modulo its size below own_from, a
  // slot of its own from there (size_load_window; all zero: a slot per particle).
  struct LoadSlots {
    std::size_t own_from, mask, ring;
    [[nodiscard]] std::size_t operator()(std::size_t i) const {
      return i < own_from ? (i & mask) : ring + (i - own_from);
    }
  };
  LoadSlots load_slots_{0, 0, 0};
  // With shared slots (large states), the largest j - i of a pair below them: the force loop asks for
  // the partners' positions that far ahead (0: no streams). Set with the slots.
  std::size_t stream_span_ = 0;
  void size_load_window(); // load_ and load_slots_ for the list (after every build and restore)
  // What the predictor adds to the half-step velocity and spin for the end of the drift (the dashpots'
  // velocities, see the header), (2 a_n - a_(n-1)) dt/2, worked out once per particle in the closing,
  // where a_(n-1) is read just before a_n is written over it (so no second acceleration history is
  // kept). The force loop adds it to the partner's half-step velocity, which it reads anyway, and it
  // stays valid through a list build's wraps (which change v_x, not the increment).
  struct Increment {
    Vec<D> velocity = Vec<D>::Zero();
    Angular<D> spin = angular_zero<D>();
  };
  std::vector<Increment> increment_;
  // The first step's opening half kick and increment (constructor; restore from a checkpoint that held
  // the full-step velocities).
  void open_half_kick(const std::vector<Vec<D>>& previous_acceleration,
                      const std::vector<Angular<D>>& previous_angular_acceleration);
  std::vector<std::uint32_t> id_; // constructor index of each particle
  bool monodisperse_ = false;     // all particles alike: one reduced mass and radius for every pair
  double pair_mass_ = 0.0;
  double pair_radius_ = 0.0;
  double pair_reach_ = 0.0;
  double particle_radius_ = 0.0;
  bool diverged_ = false; // positions went non-finite: the state is no longer stepped (rebuild)
  bool observe_ = false;  // record observables in the next force evaluation
  bool observed_ = false; // the last force evaluation recorded them
  std::vector<Angular<D>> angular_acceleration_;
  double time_ = 0.0;
  std::uint64_t steps_ = 0;
  ContactTallies tallies_;

  // For sample(): virial sums since reset_stress_average(), and the last evaluation's counts.
  Mat<D> contact_virial_ = Mat<D>::Zero();
  Mat<D> enduring_virial_ = Mat<D>::Zero();
  std::uint64_t virial_evaluations_ = 0;
  std::vector<std::uint32_t> contacts_per_particle_;
  std::size_t touching_ = 0;
  ModeStep stiffest_normal_;
  ModeStep stiffest_tangential_;
  double deepest_overlap_ = 0.0;
  double normal_elastic_energy_ = 0.0;
  double tangential_elastic_energy_ = 0.0;
};

extern template class SoftEngine<2>;
extern template class SoftEngine<3>;

} // namespace bagnold::soft
