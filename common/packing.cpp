#include "common/packing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/cell_grid.hpp"
#include "common/errors.hpp"

namespace bagnold {

namespace {

template <int D>
void validate_fields(const PackingSpec& spec) {
  require_in_range("state.N", static_cast<double>(spec.N), Range{2.0, 4294967295.0}); // 32-bit cell indices
  require_in_range("state.nu", spec.nu, Range::open_closed(0.0, packing_max_nu<D>));
  require_in_range("material.d", spec.diameter, Range::positive());
  require_in_range("state.polydispersity", spec.polydispersity, Range::closed(0.0, 0.5));
  require_in_range("material.rho_p", spec.density, Range::positive());
}

// Diameters uniform in d [1 - p, 1 + p].
std::vector<double> draw_radii(const PackingSpec& spec, Random& rng) {
  std::vector<double> radius(spec.N);
  const double p = spec.polydispersity;
  for (double& a : radius) a = 0.5 * spec.diameter * (1.0 + p * (2.0 * rng.uniform() - 1.0));
  return radius;
}

// Side of the cube (square) holding these particles at solid fraction nu: L^D = sum v_i / nu.
template <int D>
double box_side(const std::vector<double>& radius, double nu) {
  double solid = 0.0;
  for (double a : radius) solid += ball_volume<D>(a);
  return std::pow(solid / nu, 1.0 / D);
}

// Minimum image sees only the nearest image of each partner, so a contact range above half the box
// could hide a second overlapping image. Few particles at high nu make such a small box.
template <int D>
void require_box_fits(const PackingSpec& spec, double side, double contact_range) {
  const double needed = 2.2 * contact_range;
  if (side >= needed) return;
  const double n_min = std::ceil(static_cast<double>(spec.N) * std::pow(needed / side, D));
  fail_input("state.N", fmt::format("{}", spec.N),
             fmt::format("a box side of at least {:.4g} (2.2 largest contact distances) for minimum image; "
                         "at state.nu = {} that needs about N >= {}",
                         needed, spec.nu, n_min));
}

// FIRE minimisation of the harmonic overlap energy at inflated radii (unit masses and stiffness, so the
// dynamics is free of units: all lengths scale together). Stops once every pair clears the true
// radii by the clearance margin.
template <int D>
class Quench {
public:
  Quench(const Box<D>& box, std::vector<Vec<D>>& x, const std::vector<double>& radius,
         const std::function<bool()>& stop_requested)
      : box_(box), x_(x), radius_(radius), stop_requested_(stop_requested), force_(x.size()),
        velocity_(x.size(), Vec<D>::Zero()), moved_(x.size(), Vec<D>::Zero()) {
    double a_max = 0.0;
    for (double a : radius_) a_max = std::max(a_max, a);
    a_mean_ = 0.0;
    for (double a : radius_) a_mean_ += a / static_cast<double>(radius_.size());
    range_ = 2.0 * a_max * (1.0 + packing_inflation);
    side_ = box.length(0);
    half_side_ = 0.5 * side_;
    skin_ = std::min(0.6 * a_mean_, half_side_ - range_);
  }

  // Whether the clearance was reached, and after how many FIRE steps; if not, why not.
  struct Outcome {
    bool done;
    int steps;
    std::size_t violations;
    const char* why;
  };
  Outcome run();

private:
  void rebuild_pairs();
  // Forces into force_; returns the number of pairs closer than the clearance allows.
  std::size_t compute_forces();
  bool displaced_beyond_skin() const;
  // Asked at every step: a step of 3 x 10^5 particles takes a few tenths of a second in the sanitizer
  // build, so asking every 16 steps had let a stop wait some 5 s there.
  void throw_if_stop_requested() const {
    if (stop_requested_ && stop_requested_()) throw StopRequested("stopped during the packing, before the run began");
  }
  // Minimum image in the quench box. Its offset is 0, so it is plain periodic and, both points being
  // inside the box, one conditional shift per direction suffices (Box::separation's std::round calls
  // dominated the step time).
  Vec<D> separation(std::size_t i, std::size_t j) const {
    Vec<D> r = x_[i] - x_[j];
    for (int k = 0; k < D; ++k) {
      if (r[k] >= half_side_) r[k] -= side_;
      else if (r[k] < -half_side_) r[k] += side_;
    }
    return r;
  }

  const Box<D>& box_;
  std::vector<Vec<D>>& x_;
  const std::vector<double>& radius_;
  const std::function<bool()>& stop_requested_;
  std::vector<Vec<D>> force_, velocity_, moved_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs_;
  double a_mean_ = 0.0, range_ = 0.0, skin_ = 0.0, side_ = 0.0, half_side_ = 0.0;
};

template <int D>
void Quench<D>::rebuild_pairs() {
  // Cells no narrower than the list reach, and no more of them than about N: a dilute packing would
  // otherwise allocate (L / reach)^D mostly empty cells.
  const double per_side = std::max(3.0, std::floor(std::pow(static_cast<double>(x_.size()), 1.0 / D)));
  CellGrid<D> grid(box_, std::max(range_ + skin_, side_ / per_side));
  grid.build(box_, x_);
  pairs_.clear();
  const double reach2 = (range_ + skin_) * (range_ + skin_);
  grid.for_each_pair([&](std::size_t i, std::size_t j) {
    if (separation(i, j).squaredNorm() < reach2)
      pairs_.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  });
  for (auto& m : moved_) m.setZero();
}

template <int D>
bool Quench<D>::displaced_beyond_skin() const {
  // A pair leaves the list's guarantee only after the two together moved more than the skin.
  const double half2 = 0.25 * skin_ * skin_;
  for (const auto& m : moved_)
    if (m.squaredNorm() > half2) return true;
  return false;
}

template <int D>
std::size_t Quench<D>::compute_forces() {
  for (auto& f : force_) f.setZero();
  std::size_t violations = 0;
  const double grow = 1.0 + packing_inflation;
  const double clear2 = (1.0 + packing_clearance) * (1.0 + packing_clearance);
  for (const auto& [i, j] : pairs_) {
    const Vec<D> r = separation(i, j);
    const double r2 = r.squaredNorm();
    const double contact = radius_[i] + radius_[j];
    if (r2 < clear2 * contact * contact) ++violations;
    const double sigma = grow * contact;
    if (r2 >= sigma * sigma) continue;
    const double dist = std::sqrt(r2);
    // Coincident centres (probability ~0) are pushed apart along x rather than divided by zero.
    Vec<D> n = Vec<D>::UnitX();
    if (dist > 0.0) n = r / dist;
    const Vec<D> f = (sigma - dist) * n;
    force_[i] += f;
    force_[j] -= f;
  }
  return violations;
}

template <int D>
typename Quench<D>::Outcome Quench<D>::run() {
  // FIRE parameters of Bitzek et al. (2006), with times in units of sqrt(m / k).
  constexpr int n_min = 5;
  constexpr double f_inc = 1.1, f_dec = 0.5, alpha_start = 0.1, f_alpha = 0.99;
  constexpr double dt_start = 0.05, dt_max = 0.5;
  double dt = dt_start, alpha = alpha_start;
  int positive_steps = 0;
  // Stall watch: a jammed quench stops improving long before the step cap.
  std::size_t fewest_violations = SIZE_MAX;
  int last_improvement = 0;

  throw_if_stop_requested();
  rebuild_pairs();
  std::size_t violations = compute_forces();
  for (int step = 0; step < packing_max_steps; ++step) {
    if (violations == 0) return {true, step, 0, ""};
    if (violations < fewest_violations) {
      fewest_violations = violations;
      last_improvement = step;
    }
    if (step - last_improvement > packing_stall_steps) return {false, step, violations, "stopped improving"};
    throw_if_stop_requested();
    double power = 0.0, v2 = 0.0, f2 = 0.0;
    for (std::size_t i = 0; i < x_.size(); ++i) {
      power += force_[i].dot(velocity_[i]);
      v2 += velocity_[i].squaredNorm();
      f2 += force_[i].squaredNorm();
    }
    if (f2 < 1e-28 * a_mean_ * a_mean_) return {false, step, violations, "jammed"};
    if (power > 0.0) {
      // Steer the velocity towards the force, keeping its magnitude; accelerate after n_min good steps.
      const double mix = alpha * std::sqrt(v2 / f2);
      for (std::size_t i = 0; i < x_.size(); ++i) velocity_[i] = (1.0 - alpha) * velocity_[i] + mix * force_[i];
      if (++positive_steps > n_min) {
        dt = std::min(dt * f_inc, dt_max);
        alpha *= f_alpha;
      }
    } else {
      positive_steps = 0;
      dt *= f_dec;
      alpha = alpha_start;
      for (auto& v : velocity_) v.setZero();
    }
    for (std::size_t i = 0; i < x_.size(); ++i) {
      velocity_[i] += dt * force_[i];
      const Vec<D> dx = dt * velocity_[i];
      x_[i] += dx;
      moved_[i] += dx;
      box_.wrap_position(x_[i]);
    }
    if (displaced_beyond_skin()) rebuild_pairs();
    violations = compute_forces();
  }
  return {false, packing_max_steps, violations, "reached the step cap"};
}

} // namespace

namespace {
// The particles' indices ordered by the cell (of about `width`) their centre lies in; order[k] = old.
template <int D>
std::vector<std::uint32_t> cell_order(const Box<D>& box, const std::vector<Vec<D>>& x, double width) {
  const CellGrid<D> grid(box, width);
  std::vector<std::pair<std::size_t, std::uint32_t>> keyed(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    keyed[i] = {grid.cell_index(grid.cell_coordinates(x[i])), static_cast<std::uint32_t>(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) order[k] = keyed[k].second;
  return order;
}
} // namespace

template <int D>
void check_packing_spec(const PackingSpec& spec) {
  validate_fields<D>(spec);
  // The box of the mean diameters against the largest contact distance: make_packing repeats the
  // check with the drawn radii.
  const double a_max = 0.5 * spec.diameter * (1.0 + spec.polydispersity);
  const double side = std::pow(static_cast<double>(spec.N) * ball_volume<D>(0.5 * spec.diameter) / spec.nu, 1.0 / D);
  require_box_fits<D>(spec, side, 2.0 * a_max * (1.0 + packing_inflation));
}

template <int D>
PackingDraw draw_packing_box(const PackingSpec& spec, Random rng) {
  validate_fields<D>(spec);
  const std::vector<double> radius = draw_radii(spec, rng);
  const auto [smallest, largest] = std::minmax_element(radius.begin(), radius.end());
  const double side = box_side<D>(radius, spec.nu);
  require_box_fits<D>(spec, side, 2.0 * *largest * (1.0 + packing_inflation)); // as make_packing checks it
  return {side, *smallest, *largest};
}

template <int D>
InitialState<D> make_packing(const PackingSpec& spec, Random& rng, double shear_rate,
                             const std::function<bool()>& stop_requested) {
  validate_fields<D>(spec);
  const std::vector<double> radius = draw_radii(spec, rng);
  const double side = box_side<D>(radius, spec.nu);
  const double a_max = *std::max_element(radius.begin(), radius.end());
  require_box_fits<D>(spec, side, 2.0 * a_max * (1.0 + packing_inflation));
  const Box<D> box(Vec<D>::Constant(side), shear_rate);

  // A small system jams at a density that fluctuates from sample to sample (by ~N^-1/2), so a quench
  // that jams before the clearance is reached is retried from fresh random centres.
  std::vector<Vec<D>> x(spec.N);
  typename Quench<D>::Outcome outcome{};
  for (int attempt = 0; attempt < packing_max_attempts && !outcome.done; ++attempt) {
    for (auto& xi : x) {
      for (int k = 0; k < D; ++k) xi[k] = rng.uniform(-0.5 * side, 0.5 * side);
      box.wrap_position(xi); // uniform(a, b) may round up to b
    }
    // Quenched in cell order: random centres in the caller's order made every pair and force access a
    // cache miss (at N = 1e6 the quench took about 2 minutes). The particles keep their index and radius.
    // Cells of a diameter, or wider in a dilute box (at most about 64 a particle: below nu of about 0.008
    // the cells of a diameter would be mostly empty and their number unbounded).
    const double order_width =
        std::max(2.0 * a_max, std::pow(box.volume() / (64.0 * static_cast<double>(spec.N)), 1.0 / D));
    const std::vector<std::uint32_t> order = cell_order(box, x, order_width);
    std::vector<Vec<D>> x_sorted(spec.N);
    std::vector<double> radius_sorted(spec.N);
    for (std::size_t k = 0; k < spec.N; ++k) {
      x_sorted[k] = x[order[k]];
      radius_sorted[k] = radius[order[k]];
    }
    outcome = Quench<D>(box, x_sorted, radius_sorted, stop_requested).run();
    for (std::size_t k = 0; k < spec.N; ++k) x[order[k]] = x_sorted[k];
  }
  if (!outcome.done)
    throw std::runtime_error(fmt::format(
        "make_packing: no packing of {} particles at nu = {} in {} attempts: the last quench {} after {} FIRE "
        "steps with {} pairs still closer than {} times their contact distance; lower state.nu, use more "
        "particles or add polydispersity",
        spec.N, spec.nu, packing_max_attempts, outcome.why, outcome.steps, outcome.violations,
        1.0 + packing_clearance));

  InitialState<D> state{ParticleSet<D>{}, box};
  state.particles.reserve(spec.N);
  for (std::size_t i = 0; i < spec.N; ++i) state.particles.add(x[i], Vec<D>::Zero(), radius[i], spec.density);
  return state;
}

template <int D>
void set_maxwellian_velocities(ParticleSet<D>& particles, Random& rng, double temperature) {
  require_in_range("state.temperature", temperature, Range::non_negative());
  if (temperature == 0.0) {
    for (auto& v : particles.velocity) v.setZero();
    return;
  }
  if (particles.empty()) return;
  if (particles.size() == 1)
    fail_input("state.temperature", fmt::format("{}", temperature),
               "0 for a single particle (zero total momentum leaves it at rest)");
  // Equipartition: component variance proportional to 1 / m_i (m_i <c_ik^2> the same for all); the
  // overall scale is fixed exactly by the rescaling below.
  for (std::size_t i = 0; i < particles.size(); ++i)
    particles.velocity[i] = rng.normal_vector<D>() / std::sqrt(particles.mass[i]);
  const Vec<D> mean = particles.mean_velocity();
  double kinetic = 0.0; // sum m |c|^2
  for (std::size_t i = 0; i < particles.size(); ++i) {
    particles.velocity[i] -= mean;
    kinetic += particles.mass[i] * particles.velocity[i].squaredNorm();
  }
  const double current = kinetic / (D * particles.total_mass());
  const double scale = std::sqrt(temperature / current);
  for (auto& v : particles.velocity) v *= scale;
}

template <int D>
void add_shear_profile(ParticleSet<D>& particles, const Box<D>& box) {
  for (std::size_t i = 0; i < particles.size(); ++i)
    particles.velocity[i] += box.streaming_velocity(particles.position[i]);
}

template void check_packing_spec<2>(const PackingSpec&);
template PackingDraw draw_packing_box<2>(const PackingSpec&, Random);
template PackingDraw draw_packing_box<3>(const PackingSpec&, Random);
template void check_packing_spec<3>(const PackingSpec&);
template InitialState<2> make_packing<2>(const PackingSpec&, Random&, double, const std::function<bool()>&);
template InitialState<3> make_packing<3>(const PackingSpec&, Random&, double, const std::function<bool()>&);
template void set_maxwellian_velocities<2>(ParticleSet<2>&, Random&, double);
template void set_maxwellian_velocities<3>(ParticleSet<3>&, Random&, double);
template void add_shear_profile<2>(ParticleSet<2>&, const Box<2>&);
template void add_shear_profile<3>(ParticleSet<3>&, const Box<3>&);

} // namespace bagnold
