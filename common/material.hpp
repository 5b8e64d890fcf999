#pragma once
// Material: from what a user knows (d, rho_p, e, mu, Ks/K and k* or K) to the contact laws of both
// engines. A matched hard/soft pair of runs is built from one Material, so the two cannot drift apart.
//
// Units and scalings (stated once, used everywhere):
//   m_p = rho_p * volume of a ball of diameter d (rho_p is a mass per area in 2D, so m_p = rho_p pi d^2/4);
//   k* = K / (rho_p d^D gammadot^2)  (Campbell 2002: K / (rho_p d^3 gammadot^2) in 3D);
//   Bagnold stress scale rho_p d^2 gammadot^2 (both D); elastic stress scale K / d^(D-2).
#include <optional>

#include "common/contact_laws.hpp"

namespace bagnold {

struct MaterialInput {
  int dimension = 3;
  double diameter = 1.0;
  double density = 1.0;     // rho_p
  double restitution = 0.0; // e, required
  double friction = 0.0;    // mu
  double ks_over_k = 2.0 / 7.0;
  ContactLawKind law = ContactLawKind::linear;
  std::optional<double> youngs_modulus; // hertz
  std::optional<double> poisson_ratio;  // hertz
  bool clamp_attraction = false;
  double shear_rate = 1.0;
  std::optional<double> kstar; // exactly one of kstar and K for the linear law
  std::optional<double> stiffness;
  // A hard-particle run whose TC model has its own t_c (or is off) needs no stiffness: then the
  // Material yields the hard law only.
  bool stiffness_required = true;
};

class Material {
public:
  // Checks every field and the combination; throws InputError naming the field, value and range.
  explicit Material(const MaterialInput& input);

  [[nodiscard]] const MaterialInput& input() const { return input_; }
  [[nodiscard]] int dimension() const { return input_.dimension; }
  [[nodiscard]] double diameter() const { return input_.diameter; }
  [[nodiscard]] double density() const { return input_.density; }
  [[nodiscard]] double shear_rate() const { return input_.shear_rate; }
  [[nodiscard]] double particle_mass() const { return particle_mass_; }
  // Moment of inertia factor q (I = q m a^2) of the particle shape.
  [[nodiscard]] double inertia_factor() const;
  // Two particles of diameter d: the pair for which e and t_c are quoted.
  [[nodiscard]] PairMass reference_pair() const { return PairMass::equal(particle_mass_); }

  // False for a rigid material (no stiffness given): then only hard_law() and the geometry apply,
  // and the soft-law accessors throw InputError.
  [[nodiscard]] bool has_stiffness() const { return normal_.has_value(); }
  // The impact speed at which a Hertz contact's linear equivalent and contact time are quoted:
  // shear_rate d, or 1 without shear (the project's convention for k* of Hertz contacts).
  [[nodiscard]] double reference_impact_speed() const {
    return input_.shear_rate > 0.0 ? input_.shear_rate * input_.diameter : 1.0;
  }
  // Linear law (for Hertz: the secant stiffness at the overlap of an impact at reference_impact_speed()).
  [[nodiscard]] double stiffness() const { return normal_law().K; }
  // k* = K / (rho_p d^D gammadot^2); absent without shear.
  [[nodiscard]] std::optional<double> kstar() const;
  [[nodiscard]] const SpringDashpot& normal_law() const;
  [[nodiscard]] const std::optional<HertzLaw>& hertz_law() const { return hertz_; }
  [[nodiscard]] const TangentialSpring& tangential_law() const;
  [[nodiscard]] bool clamp_attraction() const { return input_.clamp_attraction; }

  // Contact duration of the reference pair (Npb2; the clamped or Hertz value where that applies).
  [[nodiscard]] double contact_time() const;
  // The restitution the soft law realises (= e unless the force is clamped at zero).
  [[nodiscard]] double realised_restitution() const { return realised_restitution_; }
  // Walton's beta0 for the tangential spring: -cos(omega_t t_c) with the contact point's frequency
  // omega_t = sqrt((1 + 1/q) Ks / m_eff) and the (damped, clamped) contact time; for Hertz and rigid
  // materials the undamped linear estimate -cos(pi sqrt((1 + 1/q) Ks/K)).
  [[nodiscard]] double sticking_tangential_restitution() const;
  // The matched hard-particle law: realised e, mu, and beta0 (smooth, beta0 = -1, when mu = 0).
  [[nodiscard]] CollisionLaw hard_law() const;

  // Stress scales: sigma / bagnold_stress_scale() = sigma*; sigma / elastic_stress_scale() = sigma d/K.
  [[nodiscard]] double bagnold_stress_scale() const;
  [[nodiscard]] double elastic_stress_scale() const;

private:
  MaterialInput input_;
  double particle_mass_ = 0.0;
  std::optional<SpringDashpot> normal_;
  std::optional<HertzLaw> hertz_;
  std::optional<TangentialSpring> tangential_;
  double contact_time_ = 0.0;
  double realised_restitution_ = 0.0;
};

// Mass of a ball (disk in 2D) of diameter d and density rho_p.
double particle_mass(int dimension, double diameter, double density);

} // namespace bagnold
