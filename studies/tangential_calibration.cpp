#include "studies/tangential_calibration.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include "engines/soft_particle/pair_collision.hpp"

namespace bagnold::studies {

namespace {

constexpr int angles = 64;                                          // midpoints of (0, pi/2)
constexpr std::array<double, 4> phases{0.125, 0.375, 0.625, 0.875}; // contact start within a step

double weight(double psi, int dimension) { return dimension == 3 ? std::sin(psi) * std::cos(psi) : std::cos(psi); }

// <(1 - beta^2) sin^2 psi>_w for a beta(psi) given at the sample angles.
template <class Beta>
double weighted_loss(const std::vector<double>& psi, int dimension, Beta&& beta) {
  double loss = 0.0, norm = 0.0;
  for (std::size_t i = 0; i < psi.size(); ++i) {
    const double w = weight(psi[i], dimension);
    const double b = beta(i);
    loss += w * (1.0 - b * b) * std::sin(psi[i]) * std::sin(psi[i]);
    norm += w;
  }
  return loss / norm;
}

} // namespace

TangentialCalibration calibrate_tangential_restitution(const Material& material, double dt_fraction,
                                                       double tangential_damping) {
  TangentialCalibration out;
  out.beta0_closed_form = material.sticking_tangential_restitution();
  const CollisionLaw closed = material.hard_law();
  const double q = material.inertia_factor();
  const double speed = material.shear_rate() > 0 ? material.shear_rate() * material.diameter() : 1.0;
  std::vector<double> psi;
  psi.reserve(static_cast<std::size_t>(angles));
  for (int i = 0; i < angles; ++i) psi.push_back((i + 0.5) * 0.5 * std::numbers::pi / angles);
  for (const double a : psi) {
    double beta = 0.0;
    for (const double phase : phases) {
      soft::PairCollisionSetup setup;
      setup.approach_speed = speed;
      setup.angle = a;
      setup.dt_fraction = dt_fraction;
      setup.phase = phase;
      setup.dimension = material.dimension();
      setup.tangential_damping = tangential_damping;
      beta += soft::simulate_pair_collision(material, setup).tangential_restitution / phases.size();
    }
    out.samples.push_back({a, beta, closed.tangential_restitution(std::cos(a), std::sin(a), q)});
  }
  if (closed.mu == 0.0) { // smooth: no tangential impulse in either model
    out.beta0 = -1.0;
    return out;
  }
  const int D = material.dimension();
  out.loss_soft = weighted_loss(psi, D, [&](std::size_t i) { return out.samples[i].beta_soft; });
  out.loss_closed_form = weighted_loss(psi, D, [&](std::size_t i) { return out.samples[i].beta_walton_closed_form; });
  // Walton's loss as a function of beta0 on the closed form's side of 0 (where 1 - beta^2 is monotone).
  const auto walton_loss = [&](double beta0) {
    const CollisionLaw law = CollisionLaw::rough(closed.e, closed.mu, beta0);
    return weighted_loss(
        psi, D, [&](std::size_t i) { return law.tangential_restitution(std::cos(psi[i]), std::sin(psi[i]), q); });
  };
  const double sign = out.beta0_closed_form >= 0 ? 1.0 : -1.0;
  double lo = 0.0, hi = sign; // loss(lo) is the largest Walton's model can lose on this side
  if (out.loss_soft >= walton_loss(lo)) {
    out.beta0 = lo;
    return out;
  }
  if (out.loss_soft <= walton_loss(hi)) {
    out.beta0 = hi;
    return out;
  }
  for (int k = 0; k < 60; ++k) { // bisection to double precision
    const double mid = 0.5 * (lo + hi);
    (walton_loss(mid) > out.loss_soft ? lo : hi) = mid;
  }
  out.beta0 = 0.5 * (lo + hi);
  return out;
}

} // namespace bagnold::studies
