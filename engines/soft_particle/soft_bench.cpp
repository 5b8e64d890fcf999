#include "engines/soft_particle/soft_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/packing.hpp"
#include "common/random.hpp"
#include "common/step_stability.hpp"
#include "engines/soft_particle/soft_engine.hpp"

namespace bagnold::soft {

namespace {
// CPU time of the calling thread: time slicing on a shared machine does not disturb it (the wall clock
// does), so it is the one to compare builds by.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// `spec.steps` timed steps of the engine, and the counts and sizes at their end.
template <int D>
BenchResult time_window(SoftEngine<D>& engine, const BenchSpec& spec) {
  const std::size_t builds_before = engine.list_builds();
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = thread_cpu_seconds();
  for (long k = 0; k < spec.steps; ++k) engine.step();
  const double cpu_seconds = thread_cpu_seconds() - cpu_start;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::size_t timed_builds = engine.list_builds() - builds_before;
  engine.step(true); // untimed: records the contacts reported below

  const double n = static_cast<double>(spec.N);
  BenchResult r;
  r.seconds = seconds;
  r.particle_steps_per_second = n * static_cast<double>(spec.steps) / seconds;
  r.cpu_seconds = cpu_seconds;
  r.cpu_particle_steps_per_second = n * static_cast<double>(spec.steps) / cpu_seconds;
  r.pairs_per_particle = static_cast<double>(engine.neighbour_pairs()) / n;
  r.contacts_per_particle = static_cast<double>(engine.sample().contacts.contacts) / n;
  r.list_builds = timed_builds; // of the timed steps
  // Per particle: position, velocity, linear and angular acceleration, spin, the predictor's velocity
  // and spin increments, radius, mass, inertia, list displacement, contact count and id, and the list
  // build's cell of each particle and particles by cell (its 4 bytes per cell, about 0.6 cells per
  // particle at nu = 0.55, are left out); the force and torque scratch, a record per particle or fewer
  // where the loop shares them (large N); per listed pair: the list entry and its touching flag; per
  // touching contact: its history (spring, start, spring energy), twice (the force loop writes the
  // step's contacts into a second array). In 2D the force-torque and increment records
  // ({Vector2d, double}) are padded to 32 bytes by the vector's 16-byte alignment.
  const double angular = D == 2 ? 1 : 3;
  const double record_padding = D == 2 ? sizeof(double) : 0.0;
  const double per_particle = sizeof(double) * (D * 5 + angular * 3 + 3) + record_padding + 4 * sizeof(std::uint32_t);
  const double per_load = sizeof(double) * (D + angular) + record_padding;
  const double per_pair = sizeof(NeighbourPair<D>) + sizeof(std::uint8_t);
  const double per_contact = 2 * sizeof(double) * (D + 2);
  r.bytes_per_particle = per_particle + per_load * static_cast<double>(engine.load_slots()) / n +
                         r.pairs_per_particle * per_pair + r.contacts_per_particle * per_contact;
  return r;
}

// The least restitution whose normal dashpot a step of dt_fraction t_c integrates stably, bisected in
// log e between in.restitution (unstable) and 1 (no dashpot: stable for dt_fraction <= 0.2); rounded up.
double least_stable_restitution(MaterialInput in, double dt_fraction) {
  const auto stable_at = [&](double e) {
    in.restitution = e;
    const Material m(in);
    return normal_mode_step(m, dt_fraction * m.contact_time()).stable();
  };
  double unstable = in.restitution, stable = 1.0;
  for (int k = 0; k < 60; ++k) {
    const double mid = std::sqrt(unstable * stable);
    (stable_at(mid) ? stable : unstable) = mid;
  }
  return stable * (1.0 + 1e-9);
}

// The standard sheared state of `spec`, warmed up.
template <int D>
std::unique_ptr<SoftEngine<D>> warmed_up_engine(const BenchSpec& spec) {
  require_in_range("--steps", static_cast<double>(spec.steps), Range{1.0, 1e12});
  require_in_range("--windows", static_cast<double>(spec.windows), Range{1.0, 1000.0});
  // Before the packing, which would take long and much memory to reach the engine's refusal.
  if (spec.N >= NeighbourPair<D>::max_particles)
    throw InputError(fmt::format(
        "N = {} (--N or a --scaling size) is outside the allowed range [2, {}] (the soft engine's particle limit)",
        spec.N, NeighbourPair<D>::max_particles - 1));
  MaterialInput in;
  in.dimension = D;
  in.restitution = spec.e;
  in.friction = spec.mu;
  in.ks_over_k = spec.ks_over_k;
  in.kstar = spec.kstar;
  const double dt_fraction = require_in_range("--dt-fraction", spec.dt_fraction, Range::open_closed(0.0, 0.2));
  const Material material(in);
  // As a run checks its case: an unstable step makes energy, and its rate would be timed as if it were
  // a flow's (--e 1e-6 had reported 4.9e9 particle-steps a second, the state blown apart). The bench's
  // step is fixed, so the message names the least --e it integrates.
  if (!normal_mode_step(material, dt_fraction * material.contact_time()).stable())
    throw InputError(fmt::format("--e = {} makes the normal dashpot unstable at the bench's step (t_c / {:.0f}): the "
                                 "state would gain energy and blow apart; allowed: --e at least {:.3g}",
                                 spec.e, 1.0 / dt_fraction, least_stable_restitution(in, dt_fraction)));
  const SoftSettings defaults;
  require_stable_step(material, dt_fraction, defaults.tangential_damping,
                      {"the bench's dt / t_c", "--e", "its tangential damping", "its Ks / K (2/7)"});
  Random rng(spec.seed);
  InitialState<D> state = make_packing<D>({spec.N, spec.nu}, rng, 1.0);
  Random velocities(spec.seed, 1);
  set_maxwellian_velocities(state.particles, velocities, 0.1);
  add_shear_profile(state.particles, state.box);
  SoftSettings settings;
  settings.dt = dt_fraction * material.contact_time();
  settings.skin = spec.skin;
  settings.enduring_contact_time = 2.0 * material.contact_time();
  auto engine = std::make_unique<SoftEngine<D>>(std::move(state.particles), state.box, material, settings);
  for (long k = 0; k < spec.warmup_steps; ++k) engine->step();
  return engine;
}

template <int D>
std::vector<BenchResult> run(const BenchSpec& spec) {
  const auto engine = warmed_up_engine<D>(spec);
  std::vector<BenchResult> windows;
  for (long w = 0; w < spec.windows; ++w) windows.push_back(time_window(*engine, spec));
  return windows;
}

template <int D>
std::vector<ScalingWindow> run_scaling(const BenchSpec& spec, const std::vector<std::size_t>& sizes) {
  if (sizes.empty()) throw InputError("--scaling: no sizes given");
  const std::size_t largest = *std::max_element(sizes.begin(), sizes.end());
  struct Case {
    BenchSpec spec;
    std::unique_ptr<SoftEngine<D>> engine;
  };
  require_in_range("--steps", static_cast<double>(spec.steps), Range{1.0, 1e12});
  std::vector<Case> cases(sizes.size());
  // Largest first, so that a size the memory cannot hold fails before the others were set up.
  for (std::size_t k = sizes.size(); k-- > 0;) {
    BenchSpec s = spec;
    s.N = sizes[k];
    // The same particle-steps in every window: spec.steps at the largest size, more steps at smaller ones.
    const double steps =
        std::ceil(static_cast<double>(spec.steps) * static_cast<double>(largest) / static_cast<double>(s.N));
    if (steps > 1e12)
      throw InputError(fmt::format("--steps x (largest / smallest size) = {:g} steps at N = {} is above 1e12: lower "
                                   "--steps or narrow --scaling",
                                   steps, s.N));
    s.steps = static_cast<long>(steps);
    cases[k] = {s, warmed_up_engine<D>(s)};
  }
  std::vector<ScalingWindow> out;
  for (long w = 0; w < spec.windows; ++w)
    for (std::size_t k = 0; k < cases.size(); ++k) {
      // Smallest first in odd windows, largest first in even ones: no size always follows the same one.
      Case& c = cases[w % 2 == 0 ? k : cases.size() - 1 - k];
      out.push_back({c.spec.N, c.spec.steps, w + 1, time_window(*c.engine, c.spec)});
    }
  return out;
}
} // namespace

std::vector<BenchResult> bench_soft(const BenchSpec& spec) { return spec.dimension == 2 ? run<2>(spec) : run<3>(spec); }

std::vector<ScalingWindow> bench_soft_scaling(const BenchSpec& spec, const std::vector<std::size_t>& sizes) {
  return spec.dimension == 2 ? run_scaling<2>(spec, sizes) : run_scaling<3>(spec, sizes);
}

} // namespace bagnold::soft
