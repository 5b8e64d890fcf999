#pragma once
// Reproducible initial states: a random non-overlapping packing at a target solid fraction nu, then
// velocities (Maxwellian peculiar velocities plus the shear profile).
//
// Packing algorithm. Random sequential addition stalls near nu ~ 0.38 (3D) / 0.55 (2D), so the
// packing is made by an energy quench instead (as in O'Hern, Silbert, Liu & Nagel 2003):
//   1. diameters uniform in d [1 - p, 1 + p]; the cubic (square) box side L is set from the drawn radii
//      so that sum of volumes / L^D = nu exactly;
//   2. centres uniform in the box, overlaps allowed;
//   3. the radii are inflated by a factor 1 + packing_inflation and the harmonic overlap energy
//      U = sum_pairs (sigma_ij - r_ij)^2 / 2 is minimised with FIRE (Bitzek, Koskinen, Gaehler, Moseler
//      & Gumbsch 2006, PRL 97 170201; semi-implicit Euler steps as recommended for FIRE 2.0 by
//      Guenole et al. 2020), neighbours from a Verlet list over CellGrid<D> (skin 0.3 mean diameters)
//      rebuilt on displacement, the particles quenched in cell order (and returned in drawing order);
//   4. it stops as soon as every pair is separated by at least (1 + packing_clearance) times the sum of
//      its true radii: the state has strictly no overlap, with that margin;
//   5. a quench that jams first (zero net force, or no progress for packing_stall_steps) is restarted
//      from new random centres, up to packing_max_attempts times; then std::runtime_error. Never hangs.
// The inflated system stays below its jamming point (random close packing, ~0.64 in 3D and ~0.84 for
// disks) up to the largest accepted nu, packing_max_nu<D> = 0.62 (3D) / 0.83 (2D); larger nu is
// rejected with an InputError on 'state.nu'. Measured in a Release build, N = 1000, monodisperse or
// polydispersity 0.2: ~0.04 s at nu = 0.60 (3D), ~0.02 s at 0.82 (2D), a few hundred FIRE steps;
// < 0.1 s at the limits; cost grows about linearly in N (N = 20000: ~2 s at the limits). At nu = 0.55
// (3D): N = 2e5 4.9 s, 1e6 26 s (before the cell order and the wider skin: 6.7 s, 58-76 s; in drawing
// order every pair's data was a cache miss).
// Limits: the jamming density of a small system fluctuates by ~N^-1/2, so near packing_max_nu a
// system of a few tens of particles may fail all attempts (runtime_error: lower nu or use more
// particles); from N ~ 50 up it did not fail in our trials. The box must be at least 2.2 largest
// contact distances wide for minimum image, which sets a smallest N at each nu ('state.N').
// Monodisperse disks above nu ~ 0.7 partly order into hexagonal patches (they are not a glass former);
// use polydispersity >= 0.1 for an amorphous 2D state. The particle order is the order of drawing, not
// spatially sorted.
// The same spec and generator state give bit-identical particles on one platform (the quench is a
// fixed sequence of floating-point operations; only uniform() draws are used).
#include <cstddef>
#include <functional>

#include "common/box.hpp"
#include "common/particles.hpp"
#include "common/random.hpp"

namespace bagnold {

struct PackingSpec {
  std::size_t N;               // number of particles, >= 2 (and enough for the box to exceed two diameters)
  double nu;                   // solid fraction, in (0, packing_max_nu<D>]
  double diameter = 1.0;       // mean diameter d
  double polydispersity = 0.0; // p in [0, 0.5]: diameters uniform in d [1 - p, 1 + p]
  double density = 1.0;        // material density rho_p (mass per area in 2D)
};

// Largest solid fraction make_packing accepts, set by measurement: at 0.63 (3D) and 0.84 (2D, p = 0.2)
// quenches of N = 1000 often jam before reaching the clearance.
template <int D>
inline constexpr double packing_max_nu = D == 2 ? 0.83 : 0.62;

// Relative radius inflation used during the quench, and the relative clearance the result keeps.
inline constexpr double packing_inflation = 4e-3;
inline constexpr double packing_clearance = 1e-3;

// Cap on FIRE steps, and on steps without a new fewest number of too-close pairs: past either
// the attempt ends. At N = 1000 accepted inputs take a few hundred to a few thousand steps.
inline constexpr int packing_max_steps = 200000;
inline constexpr int packing_stall_steps = 20000;
// A quench that jams is restarted from new random centres (same radii and box) up to this many times.
inline constexpr int packing_max_attempts = 10;

template <int D>
struct InitialState {
  ParticleSet<D> particles;
  Box<D> box;
};

// A random packing as described above, in a box with the given shear rate and Lees-Edwards offset 0.
// Velocities and spins are zero; masses and inertia follow from the radius and spec.density.
// Throws InputError for an invalid spec (fields 'state.N', 'state.nu', 'material.d',
// 'state.polydispersity', 'material.rho_p') and std::runtime_error if the quench does not finish.
// `stop_requested`, if given, is asked before each quench step; when it says yes, StopRequested is thrown
// (a large packing takes minutes, and a stop must not wait for it).
template <int D>
InitialState<D> make_packing(const PackingSpec& spec, Random& rng, double shear_rate,
                             const std::function<bool()>& stop_requested = {});

// The checks make_packing makes before it draws anything (fields and a box wide enough for the mean
// diameters), so that a case can be rejected before a run starts.
template <int D>
void check_packing_spec(const PackingSpec& spec);

// The box side and the extreme radii make_packing draws for this spec from this generator state (the
// radii are its first draws), without the packing: what the box must hold (an engine's cells, the
// lightest pair's step) can be checked before minutes go into packing it. O(N); fields and the box's
// room for minimum image checked as make_packing checks them.
struct PackingDraw {
  double side;
  double smallest_radius;
  double largest_radius;
};
template <int D>
PackingDraw draw_packing_box(const PackingSpec& spec, Random rng);

// Replaces the velocities by Maxwellian peculiar velocities at temperature per unit mass
//   T = sum_i m_i |c_i|^2 / (D sum_i m_i).
// Equipartition: component variance proportional to 1 / m_i (m_i <c_ik^2> = T <m>). The mass-weighted
// mean is then removed (total momentum zero to round-off) and the velocities rescaled so that T holds
// exactly. These are peculiar velocities: add_shear_profile adds the mean flow. temperature >= 0
// ('state.temperature'); a single particle admits only T = 0. Spins are left as they are.
template <int D>
void set_maxwellian_velocities(ParticleSet<D>& particles, Random& rng, double temperature);

// Adds the streaming velocity box.streaming_velocity(x) = shear_rate y e_x to every particle.
template <int D>
void add_shear_profile(ParticleSet<D>& particles, const Box<D>& box);

extern template void check_packing_spec<2>(const PackingSpec&);
extern template PackingDraw draw_packing_box<2>(const PackingSpec&, Random);
extern template PackingDraw draw_packing_box<3>(const PackingSpec&, Random);
extern template void check_packing_spec<3>(const PackingSpec&);
extern template InitialState<2> make_packing<2>(const PackingSpec&, Random&, double, const std::function<bool()>&);
extern template InitialState<3> make_packing<3>(const PackingSpec&, Random&, double, const std::function<bool()>&);
extern template void set_maxwellian_velocities<2>(ParticleSet<2>&, Random&, double);
extern template void set_maxwellian_velocities<3>(ParticleSet<3>&, Random&, double);
extern template void add_shear_profile<2>(ParticleSet<2>&, const Box<2>&);
extern template void add_shear_profile<3>(ParticleSet<3>&, const Box<3>&);

} // namespace bagnold
