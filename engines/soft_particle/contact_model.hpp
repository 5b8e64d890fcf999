#pragma once
// The normal force laws of the soft engine as small value types: the contact loop is written once
// (soft_engine.cpp) and instantiated for each law, which the compiler inlines (HOOMD-style evaluators).
//
// Every law gives, for one touching pair, the elastic (conservative) normal force, the dashpot
// coefficient (force = elastic + damping * approach rate; positive = repulsive, before any clamp), the
// stored elastic energy and the tangential spring stiffness.
// Damping is set per pair from the pair's reduced mass so that every pair, equal or not, has the
// material's restitution e:
//   linear: C_ij = 2 sqrt(m_eff K) |ln e| / sqrt(pi^2 + ln^2 e)      (Npb1 inverted, reduced-mass form)
//   Hertz:  F_d = alpha sqrt(m_eff k_H) delta^(1/4) d(delta)/dt       (Tsuji et al. 1992; alpha from e)
// Tangential stiffness: linear Ks = (Ks/K) K; Hertz (Mindlin-type) Ks = (Ks/K) dF_el/d(delta) =
// (Ks/K) (3/2) k_H sqrt(delta), so the ratio of tangential to normal stiffness is the same for both.
#include <cmath>

#include "common/material.hpp"

namespace bagnold::soft {

struct NormalResponse {
  double elastic; // the conservative part of the normal force
  double damping; // the dashpot coefficient: force = elastic + damping * approach rate
  double energy;  // the elastic energy stored at this overlap
  double tangential_stiffness;
  double stiffness; // dF_el / d(delta): the normal mode's spring at this overlap
  [[nodiscard]] double force(double approach_rate) const { return elastic + damping * approach_rate; }
};

struct LinearLaw {
  double K;
  double damping_per_sqrt_mass; // C_ij = this * sqrt(m_eff)
  double ks_over_k;

  static LinearLaw from(const Material& m) {
    const double ln_e = std::log(m.input().restitution);
    return {m.stiffness(), 2.0 * std::sqrt(m.stiffness()) * (-ln_e) / std::sqrt(pi * pi + ln_e * ln_e),
            m.input().ks_over_k};
  }
  [[nodiscard]] NormalResponse normal(double overlap, double m_eff, double /*r_eff*/) const {
    const double elastic = K * overlap;
    return {elastic, damping_per_sqrt_mass * std::sqrt(m_eff), 0.5 * elastic * overlap, ks_over_k * K, K};
  }
};

struct HertzLaw3 {
  double modulus_factor; // (4/3) E*: k_H = modulus_factor * sqrt(R*)
  double alpha;          // dimensionless damping
  double ks_over_k;

  static HertzLaw3 from(const Material& m) {
    const auto& h = *m.hertz_law();
    return {4.0 / 3.0 * h.effective_modulus, h.damping, m.input().ks_over_k};
  }
  [[nodiscard]] NormalResponse normal(double overlap, double m_eff, double r_eff) const {
    const double k = modulus_factor * std::sqrt(r_eff);
    const double root = std::sqrt(overlap);
    const double elastic = k * overlap * root;
    return {elastic, alpha * std::sqrt(m_eff * k) * std::sqrt(root), 0.4 * elastic * overlap,
            ks_over_k * 1.5 * k * root, 1.5 * k * root};
  }
};

} // namespace bagnold::soft
