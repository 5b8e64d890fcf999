#include "common/material.hpp"

#include <cmath>

#include "common/errors.hpp"
#include "common/geometry.hpp"

namespace bagnold {

double particle_mass(int dimension, double diameter, double density) {
  const double a = 0.5 * diameter;
  return density * (dimension == 2 ? ball_volume<2>(a) : ball_volume<3>(a));
}

namespace {
void check_input(const MaterialInput& in) {
  if (in.dimension != 2 && in.dimension != 3)
    throw InputError(fmt::format("state.D = {} is invalid: expected 2 or 3", in.dimension));
  require_in_range("material.d", in.diameter, Range::positive());
  require_in_range("material.rho_p", in.density, Range::positive());
  require_in_range("material.e", in.restitution, Range::open_closed(0.0, 1.0));
  require_in_range("material.mu", in.friction, Range::non_negative());
  // Bounded so that Ks stays finite: an infinite one made the tangential force NaN even without friction
  // (inf x 0), and a collision that never ended.
  require_in_range("material.ks_over_k", in.ks_over_k, Range::closed(0.0, 1e6));
  require_in_range("flow.shear_rate", in.shear_rate, Range::non_negative());
  const bool hertz = in.law == ContactLawKind::hertz;
  if (hertz && in.dimension != 3)
    throw InputError("material.law = hertz is the law of spheres: use state.D = 3, or the linear law for disks");
  if (hertz && !(in.youngs_modulus && in.poisson_ratio))
    throw InputError("material.law = hertz needs material.youngs_modulus and material.poisson_ratio");
  if (!hertz && (in.youngs_modulus || in.poisson_ratio))
    throw InputError("material.youngs_modulus and material.poisson_ratio apply only to material.law = hertz");
  if (hertz && (in.kstar || in.stiffness))
    throw InputError("material.law = hertz takes its stiffness from material.youngs_modulus: "
                     "remove flow.kstar / flow.K");
  if (!hertz && in.kstar && in.stiffness)
    throw InputError("flow.kstar and flow.K are both given: give exactly one of them");
  if (!hertz && !in.kstar && !in.stiffness && in.stiffness_required)
    throw InputError("the linear law needs a stiffness: give flow.kstar or flow.K");
  if (in.kstar) {
    require_in_range("flow.kstar", *in.kstar, Range::positive());
    if (in.shear_rate == 0.0)
      throw InputError("flow.kstar needs flow.shear_rate > 0 (k* = K / (rho_p d^D shear_rate^2)): give flow.K");
  }
  if (in.stiffness) require_in_range("flow.K", *in.stiffness, Range::positive());
}
} // namespace

Material::Material(const MaterialInput& input) : input_(input) {
  check_input(input_);
  particle_mass_ = bagnold::particle_mass(input_.dimension, input_.diameter, input_.density);
  const PairMass pair = reference_pair();
  const double d = input_.diameter;
  if (input_.law == ContactLawKind::hertz) {
    hertz_ = HertzLaw::from_material(*input_.youngs_modulus, *input_.poisson_ratio, input_.restitution);
    // The linear equivalent: secant stiffness at the largest overlap of an impact at gammadot d
    // (or at unit speed without shear) -- the project's own convention for k* of Hertz contacts.
    const double R = 0.25 * d; // R* of two spheres of radius d/2
    const double v = reference_impact_speed();
    const double delta = hertz_->max_overlap(pair, R, v);
    normal_ = SpringDashpot::from_stiffness_and_restitution(hertz_->stiffness(R) * std::sqrt(delta), input_.restitution,
                                                            pair);
    contact_time_ = hertz_->elastic_contact_time(pair, R, v);
    realised_restitution_ = input_.clamp_attraction ? hertz_->restitution(true) : input_.restitution;
  } else if (input_.kstar || input_.stiffness) {
    const double K = input_.stiffness ? *input_.stiffness
                                      : *input_.kstar * input_.density * std::pow(d, input_.dimension) *
                                            input_.shear_rate * input_.shear_rate;
    normal_ = SpringDashpot::from_stiffness_and_restitution(K, input_.restitution, pair);
    contact_time_ = input_.clamp_attraction ? normal_->clamped_contact_time(pair) : normal_->contact_time(pair);
    realised_restitution_ = input_.clamp_attraction ? normal_->clamped_restitution(pair) : normal_->restitution(pair);
  } else {
    // Rigid: the clamped realisation depends on e alone (beta / omega is fixed by e), so any spring
    // gives it.
    const auto unit = SpringDashpot::from_stiffness_and_restitution(1.0, input_.restitution, pair);
    realised_restitution_ = input_.clamp_attraction ? unit.clamped_restitution(pair) : input_.restitution;
  }
  if (normal_) tangential_ = TangentialSpring::from_ratio(normal_->K, input_.ks_over_k, input_.friction);
}

namespace {
[[noreturn]] void no_stiffness(const char* what) {
  throw InputError(fmt::format("the material has no stiffness (give flow.kstar or flow.K), so it has no {}", what));
}
} // namespace

const SpringDashpot& Material::normal_law() const {
  if (!normal_) no_stiffness("soft contact law");
  return *normal_;
}

const TangentialSpring& Material::tangential_law() const {
  if (!tangential_) no_stiffness("tangential spring");
  return *tangential_;
}

double Material::contact_time() const {
  if (!normal_) no_stiffness("contact time");
  return contact_time_;
}

double Material::inertia_factor() const {
  return input_.dimension == 2 ? bagnold::inertia_factor<2> : bagnold::inertia_factor<3>;
}

std::optional<double> Material::kstar() const {
  if (input_.shear_rate == 0.0 || !normal_) return std::nullopt;
  return normal_->K /
         (input_.density * std::pow(input_.diameter, input_.dimension) * input_.shear_rate * input_.shear_rate);
}

double Material::sticking_tangential_restitution() const {
  if (!normal_ || hertz_) return bagnold::sticking_tangential_restitution(input_.ks_over_k, inertia_factor());
  // The contact point oscillates at omega_t = sqrt((1 + 1/q) Ks / m_eff) for as long as the contact
  // lasts; damping (and clamping) change that duration, not omega_t.
  const double omega_t = std::sqrt((1.0 + 1.0 / inertia_factor()) * tangential_->Ks / reference_pair().reduced);
  return -std::cos(omega_t * contact_time_);
}

CollisionLaw Material::hard_law() const {
  if (input_.friction == 0.0) return CollisionLaw::smooth(realised_restitution_);
  return CollisionLaw::rough(realised_restitution_, input_.friction, sticking_tangential_restitution());
}

double Material::bagnold_stress_scale() const {
  const double d = input_.diameter;
  return input_.density * d * d * input_.shear_rate * input_.shear_rate;
}

double Material::elastic_stress_scale() const {
  return normal_law().K / std::pow(input_.diameter, input_.dimension - 2);
}

} // namespace bagnold
