#pragma once
// Contact laws and the seed's formulas linking them.
//
// Soft contact of two spheres with reduced mass m_eff = m_i m_j / (m_i + m_j), overlap delta and
// approach rate d(delta)/dt (Cundall & Strack 1979):
//   normal    F_n = K delta + C d(delta)/dt            while delta > 0 (SpringDashpot)
//             F_n = k_H delta^(3/2) + damping            (HertzLaw)
//   tangent   F_t = -Ks xi (- Cs dxi/dt), |F_t| <= mu |F_n|   (TangentialSpring)
// For two equal particles of mass m_p (m_eff = m_p / 2) the linear law gives
//   e   = exp(-pi C / sqrt(2 m_p K - C^2))   seed eq. Npb1
//   t_c = pi m_p / sqrt(2 m_p K - C^2)       seed eq. Npb2
// which in reduced-mass form are e = exp(-beta t_c), t_c = pi / omega, beta = C / (2 m_eff),
// omega = sqrt(K / m_eff - beta^2); that form holds for unequal masses.
//
// Hard contact: an instantaneous collision with normal restitution e and, for rough spheres,
// Walton's Coulomb friction mu and tangential restitution beta0 (CollisionLaw).
#include <cmath>

namespace bagnold {

inline constexpr double pi = 3.14159265358979323846;

// The mass that enters a two-body contact. Keeps m_p (one particle) and m_eff (the pair) apart.
struct PairMass {
  double reduced;

  // Two particles of equal mass m_p: m_eff = m_p / 2.
  static PairMass equal(double particle_mass);
  // Particles of masses m_i and m_j.
  static PairMass of(double m_i, double m_j);
};

enum class ContactLawKind { linear, hertz };

// Linear spring K with normal dashpot C (force per approach speed).
struct SpringDashpot {
  double K = 0.0;
  double C = 0.0;

  // Checked: K > 0, 0 <= C and C^2 < 4 m_eff K (2 m_p K > C^2 for equal masses: otherwise no rebound).
  static SpringDashpot from_stiffness_and_damping(double K, double C, PairMass m);
  // C from Npb1 inverted: C = 2 sqrt(m_eff K) |ln e| / sqrt(pi^2 + ln^2 e).
  static SpringDashpot from_stiffness_and_restitution(double K, double e, PairMass m);
  // MercuryDPM-style: C = -2 m_eff ln(e) / t_c, K = m_eff ((pi / t_c)^2 + (C / (2 m_eff))^2).
  static SpringDashpot from_contact_time_and_restitution(double t_c, double e, PairMass m);

  [[nodiscard]] double restitution(PairMass m) const;  // Npb1
  [[nodiscard]] double contact_time(PairMass m) const; // Npb2
  // With the force clamped at zero (no attraction) the contact ends when K delta + C d(delta)/dt
  // reaches zero, before delta does: shorter contact, larger realised restitution (VALIDATION 8.1).
  [[nodiscard]] double clamped_contact_time(PairMass m) const;
  [[nodiscard]] double clamped_restitution(PairMass m) const;
  // How long the overlap of a clamped contact lasts: the force vanishes where K delta = -C delta',
  // and the spheres, free of force from then on, close the rest of the overlap at that rate in C/K.
  [[nodiscard]] double clamped_overlap_time(PairMass m) const { return clamped_contact_time(m) + C / K; }

  // Normal force (positive = repulsive) at overlap delta and approach rate d(delta)/dt.
  [[nodiscard]] double normal_force(double overlap, double approach_rate) const {
    return K * overlap + C * approach_rate;
  }
};

// Tangential spring on the accumulated tangential displacement, optional dashpot, Coulomb cap.
struct TangentialSpring {
  double Ks = 0.0;
  double Cs = 0.0;
  double mu = 0.0;

  // Ks = ks_over_k * K; checked: ks_over_k >= 0, mu >= 0, Cs >= 0.
  static TangentialSpring from_ratio(double K, double ks_over_k, double mu, double Cs = 0.0);
};

// Walton's sticking tangential restitution of an undamped linear contact whose tangential spring
// is ks_over_k of the normal one: the contact point oscillates with omega_t / omega_n =
// sqrt((1 + 1/q) Ks/K) (q = I / (m a^2)), and a contact lasting half a normal period leaves
// beta0 = -cos(pi omega_t / omega_n) (VALIDATION 7.2). An estimate: damping and stick-slip shift it.
double sticking_tangential_restitution(double ks_over_k, double inertia_factor);

// Hertz contact: F = k_H delta^(3/2) + damping * sqrt(m_eff k_H) delta^(1/4) d(delta)/dt.
// The delta^(1/4) damping (Tsuji, Tanaka & Ishida 1992) makes the restitution independent of the
// impact speed; `damping` is dimensionless and fixed by the restitution alone.
// The smallest restitution the Hertz law takes (HertzLaw::from_material).
inline constexpr double hertz_least_restitution = 1e-3;

struct HertzLaw {
  double effective_modulus = 0.0; // E* with 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j
  double damping = 0.0;

  // Same material on both sides. Checked: E > 0, -1 < poisson < 0.5, e in (0, 1].
  static HertzLaw from_material(double youngs_modulus, double poisson_ratio, double e);

  // k_H = (4/3) E* sqrt(R*), R* = R_i R_j / (R_i + R_j).
  [[nodiscard]] double stiffness(double effective_radius) const;
  // Largest overlap of an undamped impact at speed v: (15 m_eff v^2 / (16 E* sqrt(R*)))^(2/5).
  [[nodiscard]] double max_overlap(PairMass m, double effective_radius, double impact_speed) const;
  // Undamped contact time 2.9432 delta_max / v = 2.868 (m_eff^2 / (R* E*^2 v))^(1/5) (VALIDATION 7.3).
  [[nodiscard]] double elastic_contact_time(PairMass m, double effective_radius, double impact_speed) const;
  [[nodiscard]] double normal_force(double overlap, double approach_rate, PairMass m, double effective_radius) const;

  // The restitution this damping gives and its inverse, by integrating the scaled contact equation
  // x'' = -x^(3/2) - damping x^(1/4) x' (x(0) = 0, x'(0) = 1) and bisection. With the force clamped
  // at zero the contact ends when the (attractive) damping would take over, and e is larger.
  [[nodiscard]] double restitution(bool clamp_attraction = false) const;
  static double damping_for_restitution(double e);
};

// Scaled Hertz contact: returns {restitution, contact time in units of the elastic scale}.
struct ScaledHertzImpact {
  double restitution;
  double duration;
};
ScaledHertzImpact integrate_scaled_hertz_impact(double damping, bool clamp_attraction = false);

// Instantaneous collision law of the hard-particle engine (Walton 1993).
struct CollisionLaw {
  double e = 1.0;      // normal restitution, (0, 1]
  double mu = 0.0;     // Coulomb friction, >= 0
  double beta0 = -1.0; // tangential restitution when sticking, [-1, 1]; -1 = smooth

  static CollisionLaw smooth(double e);
  static CollisionLaw rough(double e, double mu, double beta0);

  // Walton's tangential restitution g_t' = -beta g_t for normal and tangential contact speeds:
  // beta = min(beta0, -1 + mu (1 + e) (1 + 1/q) |g_n| / |g_t|) (sliding beyond the crossover).
  [[nodiscard]] double tangential_restitution(double normal_speed, double tangential_speed,
                                              double inertia_factor) const;
};

} // namespace bagnold
