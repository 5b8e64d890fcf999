// SoftEngine::save / restore: the complete state, so that a restored engine continues bit for bit.
// Positions are saved unwrapped, with the neighbour list that refers to them, the half-step velocities
// and spins the engine holds (format 3 on; formats 1 and 2 held those of the full step), the
// accelerations and the velocity predictor's increments, every contact's tangential spring and the
// tallies.
#include <cmath>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "engines/soft_particle/soft_engine.hpp"

namespace bagnold::soft {

namespace {
template <int D>
std::vector<double> flatten(const std::vector<Vec<D>>& v) {
  std::vector<double> out;
  out.reserve(v.size() * D);
  for (const auto& x : v)
    for (int k = 0; k < D; ++k) out.push_back(x[k]);
  return out;
}

template <int D>
std::vector<Vec<D>> unflatten(const CheckpointReader& in, const std::string& name, std::size_t count) {
  const std::vector<double> flat = in.get_f64s(name);
  if (flat.size() != count * D)
    in.fail(fmt::format("section {} has {} values, expected {}", name, flat.size(), count * D));
  std::vector<Vec<D>> out(count);
  for (std::size_t i = 0; i < count; ++i)
    for (int k = 0; k < D; ++k) out[i][k] = flat[i * D + k];
  return out;
}

template <int D>
std::vector<double> flatten_angular(const std::vector<Angular<D>>& v) {
  if constexpr (D == 2) return v;
  else return flatten<3>(v);
}

template <int D>
std::vector<Angular<D>> unflatten_angular(const CheckpointReader& in, const std::string& name, std::size_t count) {
  if constexpr (D == 2) {
    std::vector<double> flat = in.get_f64s(name);
    if (flat.size() != count) in.fail(fmt::format("section {} has {} values, expected {}", name, flat.size(), count));
    return flat;
  } else {
    return unflatten<3>(in, name, count);
  }
}

template <int D>
std::vector<double> flatten_matrix(const Mat<D>& m) {
  return std::vector<double>(m.data(), m.data() + D * D);
}

template <int D>
Mat<D> unflatten_matrix(const CheckpointReader& in, const std::string& name) {
  const std::vector<double> flat = in.get_f64s(name);
  if (flat.size() != static_cast<std::size_t>(D * D))
    in.fail(fmt::format("section {} has {} values, expected {}", name, flat.size(), D * D));
  Mat<D> m;
  for (int k = 0; k < D * D; ++k) m.data()[k] = flat[k];
  return m;
}
// Format 3: the velocities and spins of the half step, the accelerations and the predictor's
// increments (soft.increment.*). Format 2 (and 1) saved the full step's velocities and spins with the
// accelerations of the last two steps, from which a restore works out the same state bit for bit.
// Format 2 on: a listed pair names its periodic image by a code (ImageCode) and the list saves the box's
// offset at its build, from which every image's shift follows. Format 1 saved each pair's shift.
constexpr std::uint64_t soft_format = 3;

// Format 1 did not save the offset at the build: it is the offset now, taken back by the offset's
// growth since (to round-off, which the image codes below do not feel).
template <int D>
double format1_build_offset(const Box<D>& box, double time, double build_time) {
  const double offset = box.offset() - box.image_velocity() * (time - build_time);
  if (!std::isfinite(offset)) return offset; // refused by the caller
  return Box<D>(box.lengths(), box.shear_rate(), offset).offset();
}

// A format-1 pair's image from its y-image and shift: n_z = s_z / L_z, n_x = (s_x - n_y offset) / L_x,
// each a whole number to round-off, else the file is damaged. The pairs' separations then differ from
// the ones format 1 used by round-off: the run continues, though not bit for bit as it would have.
template <int D>
std::vector<std::uint32_t> format1_images(const CheckpointReader& in, const std::vector<std::uint64_t>& ids,
                                          const Box<D>& box, double build_offset) {
  const std::vector<double> shifts = in.get_f64s("soft.list.shifts");
  const std::size_t pairs = ids.size() / 3;
  if (shifts.size() != D * pairs) in.fail("the neighbour-list sections disagree in length");
  std::vector<std::uint32_t> images(pairs);
  for (std::size_t k = 0; k < pairs; ++k) {
    if (ids[3 * k + 2] > 2) in.fail(fmt::format("neighbour pair {} has y-image code {}, beyond 2", k, ids[3 * k + 2]));
    const int ny = static_cast<int>(ids[3 * k + 2]) - 1;
    const double* s = shifts.data() + D * k;
    const double fx = (s[0] - ny * build_offset) / box.length(0);
    const double fy = s[1] / box.length(1) - ny;
    const double fz = D == 3 ? s[D - 1] / box.length(D - 1) : 0.0;
    const double nx = std::round(fx), nz = std::round(fz);
    const double tolerance = 1e-9;
    if (!(std::abs(fx - nx) < tolerance && std::abs(fy) < tolerance && std::abs(fz - nz) < tolerance &&
          std::abs(nx) <= 2 && std::abs(nz) <= 1))
      in.fail(fmt::format("neighbour pair {}'s shift is not a periodic image of the box", k));
    images[k] = ImageCode<D>::encode(static_cast<int>(nx), ny, static_cast<int>(nz));
  }
  return images;
}
} // namespace

template <int D>
void SoftEngine<D>::save(CheckpointWriter& out) const {
  out.put_u64("soft.format", soft_format);
  save_particles(out, particles_, "soft.particles");
  save_box(out, box_, "soft.box");
  out.put_f64("soft.time", time_);
  out.put_u64("soft.steps", steps_);
  out.put_f64("soft.dt", settings_.dt);
  out.put_f64s("soft.acceleration", flatten<D>(acceleration_));
  out.put_f64s("soft.angular_acceleration", flatten_angular<D>(angular_acceleration_));
  std::vector<Vec<D>> velocity_increment(increment_.size());
  std::vector<Angular<D>> spin_increment(increment_.size());
  for (std::size_t i = 0; i < increment_.size(); ++i) {
    velocity_increment[i] = increment_[i].velocity;
    spin_increment[i] = increment_[i].spin;
  }
  out.put_f64s("soft.increment.velocity", flatten<D>(velocity_increment));
  out.put_f64s("soft.increment.spin", flatten_angular<D>(spin_increment));

  const auto list = list_.state();
  const auto contacts = contacts_per_pair();
  std::vector<std::uint64_t> pair_ids;
  std::vector<double> springs, starts, energies;
  for (std::size_t k = 0; k < list.pairs.size(); ++k) {
    const auto& pair = list.pairs[k];
    pair_ids.push_back(pair.i);
    pair_ids.push_back(pair.j());
    pair_ids.push_back(pair.image());
    for (int c = 0; c < D; ++c) springs.push_back(contacts[k].spring[c]);
    starts.push_back(contacts[k].start);
    energies.push_back(contacts[k].spring_energy);
  }
  out.put_u64s("soft.list.pairs", pair_ids);
  out.put_f64("soft.list.build_offset", list.build_offset);
  out.put_f64s("soft.list.displacement", flatten<D>(list.displacement));
  out.put_f64("soft.list.max_displacement2", list.max_displacement2);
  out.put_f64("soft.list.build_time", list.build_time);
  out.put_u64("soft.list.builds", list.builds);
  out.put_f64s("soft.contacts.spring", springs);
  out.put_f64s("soft.contacts.start", starts);
  out.put_f64s("soft.contacts.spring_energy", energies);

  out.put_u64s("soft.tallies.counts", std::vector<std::uint64_t>{tallies_.new_contacts, tallies_.ended_contacts});
  out.put_f64s("soft.tallies.sums", std::vector<double>{tallies_.duration_sum, tallies_.duration_sum2,
                                                        tallies_.normal_dissipation, tallies_.tangential_dissipation});
  out.put_f64("soft.tallies.stiffness_work", tallies_.stiffness_work);
  out.put_f64s("soft.sample.contact_virial", flatten_matrix<D>(contact_virial_));
  out.put_f64s("soft.sample.enduring_virial", flatten_matrix<D>(enduring_virial_));
  out.put_u64("soft.sample.virial_evaluations", virial_evaluations_);
  out.put_u64s("soft.sample.contacts_per_particle",
               std::vector<std::uint64_t>(contacts_per_particle_.begin(), contacts_per_particle_.end()));
  out.put_u64("soft.sample.touching", touching_);
  out.put_u64("soft.sample.observed", observed_ ? 1 : 0);
  out.put_u64s("soft.ids", std::vector<std::uint64_t>(id_.begin(), id_.end()));
  out.put_f64s("soft.sample.elastic_energy", std::vector<double>{normal_elastic_energy_, tangential_elastic_energy_});
}

template <int D>
void SoftEngine<D>::restore(const CheckpointReader& in) {
  ParticleSet<D> particles;
  load_particles(in, particles, "soft.particles");
  Box<D> box = load_box<D>(in, "soft.box");
  const double dt = in.get_f64("soft.dt");
  if (dt != settings_.dt)
    in.fail(fmt::format("the checkpoint was written with time step {}, this run uses {}", dt, settings_.dt));
  const std::size_t n = particles.size();
  if (n >= NeighbourPair<D>::max_particles) in.fail(fmt::format("{} particles, more than the engine takes", n));

  const std::uint64_t format = in.has("soft.format") ? in.get_u64("soft.format") : 1;
  if (format < 1 || format > soft_format)
    in.fail(fmt::format("soft-particle checkpoint format {} (this build reads formats 1 to {})", format, soft_format));
  const double time = in.get_f64("soft.time");
  typename NeighbourList<D>::State list;
  list.build_time = in.get_f64("soft.list.build_time");
  // The image shifts grow with time - build_time: a NaN or infinite one would make every separation NaN.
  if (!(std::isfinite(time) && std::isfinite(list.build_time) && list.build_time <= time))
    in.fail(fmt::format("the list's build time {} and the time {} must be finite, the build not later", list.build_time,
                        time));
  list.box_lengths = box.lengths();
  const auto ids = in.get_u64s("soft.list.pairs");
  const auto springs = in.get_f64s("soft.contacts.spring");
  const auto starts = in.get_f64s("soft.contacts.start");
  const auto spring_energies = in.get_f64s("soft.contacts.spring_energy");
  const std::size_t pairs = starts.size();
  if (ids.size() != 3 * pairs || springs.size() != D * pairs || spring_energies.size() != pairs)
    in.fail("the neighbour-list sections disagree in length");
  // Each pair's image code (format 2), or (format 1) its image found again from its own shift.
  std::vector<std::uint32_t> images(pairs);
  if (format >= 2) {
    list.build_offset = in.get_f64("soft.list.build_offset");
    for (std::size_t k = 0; k < pairs; ++k) {
      if (ids[3 * k + 2] >= ImageCode<D>::count)
        in.fail(fmt::format("neighbour pair {} names image {}, beyond the {} there are", k, ids[3 * k + 2],
                            ImageCode<D>::count));
      images[k] = static_cast<std::uint32_t>(ids[3 * k + 2]);
    }
    // The box's offset at the build, as Box keeps offsets: a damaged one would shift every y-image.
    if (!(list.build_offset >= 0.0 && list.build_offset < box.length(0)))
      in.fail(fmt::format("section soft.list.build_offset holds {}, outside [0, L_x = {})", list.build_offset,
                          box.length(0)));
  } else {
    list.build_offset = format1_build_offset(box, time, list.build_time);
    if (!std::isfinite(list.build_offset)) in.fail("the offset at the list's build is not finite");
    images = format1_images<D>(in, ids, box, list.build_offset);
  }
  std::vector<Contact> contacts(pairs);
  for (std::size_t k = 0; k < pairs; ++k) {
    if (ids[3 * k] >= n || ids[3 * k + 1] >= n)
      in.fail(fmt::format("neighbour pair {} refers to particle {} of {}", k, std::max(ids[3 * k], ids[3 * k + 1]), n));
    const auto p = NeighbourPair<D>::make(static_cast<std::uint32_t>(ids[3 * k]),
                                          static_cast<std::uint32_t>(ids[3 * k + 1]), images[k]);
    for (int c = 0; c < D; ++c) contacts[k].spring[c] = springs[D * k + c];
    contacts[k].start = starts[k];
    contacts[k].spring_energy = spring_energies[k];
    list.pairs.push_back(p);
  }
  list.displacement = unflatten<D>(in, "soft.list.displacement", n);
  list.max_displacement2 = in.get_f64("soft.list.max_displacement2");
  list.builds = in.get_u64("soft.list.builds");

  auto acceleration = unflatten<D>(in, "soft.acceleration", n);
  auto angular = unflatten_angular<D>(in, "soft.angular_acceleration", n);
  // Format 3: the predictor's increments; before: the accelerations of the step before, to work them
  // out from (with the opening half kick the full-step velocities then need).
  const bool half_step = format >= 3;
  auto velocity_increment = unflatten<D>(in, half_step ? "soft.increment.velocity" : "soft.previous_acceleration", n);
  auto spin_increment =
      unflatten_angular<D>(in, half_step ? "soft.increment.spin" : "soft.previous_angular_acceleration", n);
  const auto counts = in.get_u64s("soft.tallies.counts");
  const auto sums = in.get_f64s("soft.tallies.sums");
  const auto per_particle = in.get_u64s("soft.sample.contacts_per_particle");
  const auto energies = in.get_f64s("soft.sample.elastic_energy");
  if (counts.size() != 2 || sums.size() != 4 || per_particle.size() != n || energies.size() != 2)
    in.fail("the tally sections have the wrong length");
  const std::uint64_t steps = in.get_u64("soft.steps");
  // Checkpoints from before 2026-12-18 have no such tally: counted from the restore on.
  const double stiffness_work = in.has("soft.tallies.stiffness_work") ? in.get_f64("soft.tallies.stiffness_work") : 0.0;
  const Mat<D> contact_virial = unflatten_matrix<D>(in, "soft.sample.contact_virial");
  const Mat<D> enduring_virial = unflatten_matrix<D>(in, "soft.sample.enduring_virial");
  const std::uint64_t virial_evaluations = in.get_u64("soft.sample.virial_evaluations");
  const std::uint64_t touching = in.get_u64("soft.sample.touching");
  const bool observed = in.get_u64("soft.sample.observed") == 1;
  const auto original_index = in.get_u64s("soft.ids");
  if (original_index.size() != n) in.fail("section soft.ids has the wrong length");
  // The list's reach follows the restored particles (the engine may have been built with others); made
  // here, where a bad radius still leaves the engine untouched.
  NeighbourList<D> restored_list(largest_contact_distance(particles.radius), settings_.skin);
  restored_list.set_state(std::move(list));

  // Everything read and checked: now replace the state.
  particles_ = std::move(particles);
  set_pair_constants();
  box_ = box;
  time_ = time;
  steps_ = steps;
  list_ = std::move(restored_list);
  set_contacts_per_pair(std::move(contacts));
  size_load_window();
  acceleration_ = std::move(acceleration);
  angular_acceleration_ = std::move(angular);
  increment_.assign(particles_.size(), Increment{});
  if (half_step) {
    for (std::size_t i = 0; i < n; ++i) increment_[i] = {velocity_increment[i], spin_increment[i]};
  } else {
    open_half_kick(velocity_increment, spin_increment); // the previous step's accelerations
  }
  tallies_ = {counts[0], counts[1], sums[0], sums[1], sums[2], sums[3], stiffness_work};
  contact_virial_ = contact_virial;
  enduring_virial_ = enduring_virial;
  virial_evaluations_ = virial_evaluations;
  contacts_per_particle_.assign(per_particle.begin(), per_particle.end());
  touching_ = touching;
  observed_ = observed;
  id_.assign(original_index.begin(), original_index.end());
  normal_elastic_energy_ = energies[0];
  tangential_elastic_energy_ = energies[1];
}

template void SoftEngine<2>::save(CheckpointWriter&) const;
template void SoftEngine<3>::save(CheckpointWriter&) const;
template void SoftEngine<2>::restore(const CheckpointReader&);
template void SoftEngine<3>::restore(const CheckpointReader&);

} // namespace bagnold::soft
