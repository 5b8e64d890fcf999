#include "engines/soft_particle/soft_engine.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "common/errors.hpp"
#include "common/observables/temperature.hpp"

namespace bagnold::soft {

namespace {
// out = g - w x n (component-wise as Eigen's cross).
template <int D>
inline void cross_into(const double* w, const double* n, const double* g, double* out) {
  if constexpr (D == 2) {
    // w x n = (-w n_y, w n_x)
    out[0] = g[0] - -w[0] * n[1];
    out[1] = g[1] - w[0] * n[0];
  } else {
    out[0] = g[0] - (w[1] * n[2] - w[2] * n[1]);
    out[1] = g[1] - (w[2] * n[0] - w[0] * n[2]);
    out[2] = g[2] - (w[0] * n[1] - w[1] * n[0]);
  }
}

// The sum of a[k] b[k] in the order Eigen's dot() and squaredNorm() add them for D = 2, 3.
template <int D>
inline double dot(const double* a, const double* b) {
  double s = a[0] * b[0];
  for (int k = 1; k < D; ++k) s += a[k] * b[k];
  return s;
}

// The components of an angular quantity (a double in 2D, a vector in 3D).
template <int D>
const double* components(const Angular<D>& w) {
  if constexpr (D == 2) return &w;
  else return w.data();
}

// A hint to fetch the cache line at p for reading or writing (no effect on results).
// These, and the force loop's lambda that calls them, are always inlined: without it GCC 12 (-O2 and
// -O3) dropped the lambda's calls with every prefetch in them during its interprocedural passes, and the
// object had not one prefetch instruction (check: objdump -d soft_engine.cpp.o | grep prefetch).
#if defined(__GNUC__)
#define BAGNOLD_SOFT_ALWAYS_INLINE __attribute__((always_inline))
#else
#define BAGNOLD_SOFT_ALWAYS_INLINE
#endif
BAGNOLD_SOFT_ALWAYS_INLINE inline void prefetch_read(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p, 0);
#else
  (void)p;
#endif
}
BAGNOLD_SOFT_ALWAYS_INLINE inline void prefetch_write(const void* p) {
#if defined(__GNUC__)
  __builtin_prefetch(p, 1);
#else
  (void)p;
#endif
}

// The force loop screens this many listed pairs at a time (see contact_loop).
constexpr std::size_t pair_chunk = 2048;

// How many particles ahead the force loop's streams ask for data (see contact_loop; 16 and 64 measured
// the same at N = 1e6).
constexpr std::size_t stream_lead = 64;

// Asks for every cache line of the bytes [begin, end).
BAGNOLD_SOFT_ALWAYS_INLINE inline void prefetch_lines(const void* begin, const void* end) {
  constexpr std::ptrdiff_t line = 64;
  const auto* first = static_cast<const char*>(begin);
  const std::ptrdiff_t bytes = static_cast<const char*>(end) - first;
  if (bytes <= 0) return;
  // One request a line from the first byte on, and one for the last byte, whose line the steps of 64
  // from an unaligned start may not reach.
  for (std::ptrdiff_t k = 0; k < bytes; k += line) prefetch_read(first + k);
  prefetch_read(first + bytes - 1);
}

// The contact law over a block of touching candidates in structure-of-arrays form.
constexpr std::size_t lane_block = 64;
template <int D>
struct Lanes {
  static constexpr int A = D == 2 ? 1 : 3;
  static constexpr std::size_t block = lane_block;
  double r[D][block], g[D][block], g_half[D][block], spring[D][block];
  double wi[A][block], wj[A][block], wi_half[A][block], wj_half[A][block];
  double dist2[block], reach[block], radius_i[block], radius_j[block], m_eff[block], r_eff[block];
  // out
  double overlap[block], arm_i[block], arm_j[block];
  double f[D][block], tau[A][block];
  double vn[block], fn[block], energy[block], spring_energy[block];
  double spring_energy_rotated[block]; // the spring's energy at this step's stiffness before it moves
  double normal_dissipation[block], tangential_dissipation[block];
};

struct LawSettings {
  double dt;
  double friction;
  double tangential_damping;
  bool clamp;
};

// Compiled three times on x86-64 with GCC, for AVX-512 (eight lanes per instruction), AVX2 (four) and
// the baseline (two), and chosen at load time. All give the same bits: the loop has only IEEE
// operations (+ - * / sqrt, compares and selects), and the library is compiled with -ffp-contract=off,
// so no a * b + c is fused even where the target has FMA (AVX-512F does).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define BAGNOLD_SOFT_LANE_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define BAGNOLD_SOFT_LANE_CLONES
#endif

template <int D, class Law>
BAGNOLD_SOFT_LANE_CLONES void contact_law(const Law& law, Lanes<D>& lanes, std::size_t touching_lanes,
                                          const LawSettings& settings) {
  constexpr int A = Lanes<D>::A;
  const double dt = settings.dt;
  const double friction = settings.friction;
  const double tangential_damping = settings.tangential_damping;
  const bool clamp = settings.clamp;
  // The contact law, lane by lane (component-wise, the same operations in the same order as the
  // vector expressions in the comments).
  for (std::size_t l = 0; l < touching_lanes; ++l) {
    // Geometry: |r|, n, the overlap and the lever arms to the contact point in the middle of the
    // overlap (with these the torques balance the moment of the tangential force pair exactly, so
    // angular momentum is conserved).
    const double dist = std::sqrt(lanes.dist2[l]);
    const double inverse = 1.0 / dist;
    double n[D], vc[D], g[D], g_half[D], w[A], w_half[A];
    for (int a = 0; a < D; ++a) {
      n[a] = lanes.r[a][l] * inverse;
      g[a] = lanes.g[a][l];
      g_half[a] = lanes.g_half[a][l];
    }
    const double overlap = lanes.reach[l] - dist;
    const double arm_i = lanes.radius_i[l] - 0.5 * overlap, arm_j = lanes.radius_j[l] - 0.5 * overlap;
    for (int a = 0; a < A; ++a) {
      w[a] = arm_i * lanes.wi[a][l] + arm_j * lanes.wj[a][l];
      w_half[a] = arm_i * lanes.wi_half[a][l] + arm_j * lanes.wj_half[a][l];
    }
    // Tangential spring: rotate into the current tangent plane keeping its length (scaling by 1
    // where it lies along n: exact, and no branch).
    double spring[D];
    for (int a = 0; a < D; ++a) spring[a] = lanes.spring[a][l];
    const double old_length2 = dot<D>(spring, spring);
    const double along = dot<D>(spring, n);
    for (int a = 0; a < D; ++a) spring[a] = spring[a] - along * n[a];
    const double in_plane2 = dot<D>(spring, spring);
    const double stretch = in_plane2 > 0.0 ? std::sqrt(old_length2 / in_plane2) : 1.0;
    for (int a = 0; a < D; ++a) spring[a] = spring[a] * stretch;
    // vc = g - w x n
    cross_into<D>(w, n, g, vc);
    double vn = vc[0] * n[0];
    for (int a = 1; a < D; ++a) vn += vc[a] * n[a];
    const NormalResponse response = law.normal(overlap, lanes.m_eff[l], lanes.r_eff[l]);
    const double fn_raw = response.force(-vn);
    const double fn = clamp ? std::max(fn_raw, 0.0) : fn_raw;
    double vt[D], vch[D];
    for (int a = 0; a < D; ++a) vt[a] = vc[a] - vn * n[a];
    const double ks = response.tangential_stiffness;
    double spring2 = spring[0] * spring[0];
    for (int a = 1; a < D; ++a) spring2 += spring[a] * spring[a];
    const double spring_energy_before = 0.5 * ks * spring2;
    // vc_half = g_half - w_half x n; spring += dt (vc_half - (vc_half . n) n)
    cross_into<D>(w_half, n, g_half, vch);
    double vch_n = vch[0] * n[0];
    for (int a = 1; a < D; ++a) vch_n += vch[a] * n[a];
    for (int a = 0; a < D; ++a) spring[a] = spring[a] + dt * (vch[a] - vch_n * n[a]);
    const double cs = tangential_damping * response.damping;
    double ft[D];
    for (int a = 0; a < D; ++a) ft[a] = -ks * spring[a] - cs * vt[a];
    const double cap = friction * std::abs(fn);
    double ft_norm2 = ft[0] * ft[0];
    for (int a = 1; a < D; ++a) ft_norm2 += ft[a] * ft[a];
    // Sliding: the force sits on the Coulomb cap and the spring is reset to give exactly that.
    const bool sliding = ft_norm2 > cap * cap;
    const double scale = cap / std::sqrt(ft_norm2);
    for (int a = 0; a < D; ++a) {
      const double capped = ft[a] * scale;
      const double divided = -(capped + cs * vt[a]) / ks; // computed always: no branch in the loop
      const double reset = ks > 0.0 ? divided : 0.0;
      ft[a] = sliding ? capped : ft[a];
      spring[a] = sliding ? reset : spring[a];
    }
    double spring2_after = spring[0] * spring[0];
    for (int a = 1; a < D; ++a) spring2_after += spring[a] * spring[a];
    const double spring_energy = 0.5 * ks * spring2_after;
    double ft_vt = ft[0] * vt[0];
    for (int a = 1; a < D; ++a) ft_vt += ft[a] * vt[a];
    for (int a = 0; a < D; ++a) {
      lanes.spring[a][l] = spring[a];
      lanes.f[a][l] = fn * n[a] + ft[a];
    }
    // tau = -n x ft
    if constexpr (D == 2) {
      lanes.tau[0][l] = -(n[0] * ft[1] - n[1] * ft[0]);
    } else {
      lanes.tau[0][l] = -(n[1] * ft[2] - n[2] * ft[1]);
      lanes.tau[1][l] = -(n[2] * ft[0] - n[0] * ft[2]);
      lanes.tau[2][l] = -(n[0] * ft[1] - n[1] * ft[0]);
    }
    lanes.vn[l] = vn;
    lanes.fn[l] = fn;
    lanes.overlap[l] = overlap;
    lanes.arm_i[l] = arm_i;
    lanes.arm_j[l] = arm_j;
    lanes.energy[l] = response.energy;
    lanes.spring_energy[l] = spring_energy;
    // The linear law's Ks is constant: no stiffness work (and no cost in its loop).
    if constexpr (!std::is_same_v<Law, LinearLaw>) lanes.spring_energy_rotated[l] = spring_energy_before;
    lanes.normal_dissipation[l] = (fn - response.elastic) * (-vn) * dt;
    lanes.tangential_dissipation[l] = -ft_vt * dt - (spring_energy - spring_energy_before);
  }
}

std::variant<LinearLaw, HertzLaw3> law_of(const Material& m) {
  if (m.hertz_law()) return HertzLaw3::from(m); // the Material admits Hertz for spheres only
  return LinearLaw::from(m);
}
} // namespace

template <int D>
SoftEngine<D>::SoftEngine(ParticleSet<D> particles, Box<D> box, const Material& material, SoftSettings settings)
    : particles_(std::move(particles)), box_(std::move(box)), settings_(settings), law_(law_of(material)),
      friction_(material.input().friction), clamp_(material.clamp_attraction()),
      list_(largest_contact_distance(particles_.radius), settings.skin) {
  require_in_range("engine time step", settings_.dt, Range::positive());
  require_in_range("material.tangential_damping", settings_.tangential_damping, Range::closed(0.0, 1e6));
  if (material.dimension() != D)
    throw InputError(fmt::format("the material is {}D but the particles are {}D", material.dimension(), D));
  const std::size_t n = particles_.size();
  acceleration_.assign(n, Vec<D>::Zero());
  angular_acceleration_.assign(n, angular_zero<D>());
  increment_.assign(n, Increment{});
  contacts_per_particle_.assign(n, 0);
  id_.resize(n);
  for (std::size_t i = 0; i < n; ++i) id_[i] = static_cast<std::uint32_t>(i);
  if (settings_.sort_every_builds == 0) throw std::invalid_argument("SoftSettings::sort_every_builds must be >= 1");
  if (n >= NeighbourPair<D>::max_particles)
    throw InputError(
        fmt::format("the soft engine takes fewer than {} particles, not {}", NeighbourPair<D>::max_particles, n));
  set_pair_constants();
  rebuild();
  observe_ = true;
  compute_forces(false);
  // The state starts at rest in time: no acceleration history to extrapolate from.
  open_half_kick(acceleration_, angular_acceleration_);
}

template <int D>
void SoftEngine<D>::open_half_kick(const std::vector<Vec<D>>& previous_acceleration,
                                   const std::vector<Angular<D>>& previous_angular_acceleration) {
  // The first step's opening half kick (later steps get theirs in the closing of the step before) and
  // its predictor increment, with the expressions of the closing.
  auto& p = particles_;
  const double half = 0.5 * settings_.dt;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] += half * acceleration_[i];
    p.spin[i] += half * angular_acceleration_[i];
    increment_[i].velocity = half * (2.0 * acceleration_[i] - previous_acceleration[i]);
    increment_[i].spin = half * (2.0 * angular_acceleration_[i] - previous_angular_acceleration[i]);
  }
}

template <int D>
void SoftEngine<D>::set_pair_constants() {
  const auto& p = particles_;
  monodisperse_ = !p.radius.empty() &&
                  std::all_of(p.radius.begin(), p.radius.end(), [&](double a) { return a == p.radius[0]; }) &&
                  std::all_of(p.mass.begin(), p.mass.end(), [&](double m) { return m == p.mass[0]; });
  if (!monodisperse_) return;
  pair_mass_ = p.mass[0] * p.mass[0] / (2.0 * p.mass[0]);
  pair_radius_ = p.radius[0] * p.radius[0] / (2.0 * p.radius[0]);
  pair_reach_ = 2.0 * p.radius[0];
  particle_radius_ = p.radius[0];
}

namespace {
template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& order) {
  std::vector<T> out;
  out.reserve(v.size());
  for (std::uint32_t old : order) out.push_back(v[old]);
  v = std::move(out);
}
} // namespace

template <int D>
void SoftEngine<D>::sort_particles() {
  // Order the particles by cell so that neighbours sit close in memory (the force loop then misses
  // the cache far less at large N). order[new] = old. The cells go plane by plane across y, the shear's
  // gradient axis, row by row along the last axis within a plane: a pair across the Lees-Edwards
  // boundary (y) then joins the first plane to the last, as one across any periodic boundary does,
  // while with x outermost its partners would lie as many x-planes apart as the box's offset spans
  // cells (up to half of all the particles, growing and shrinking with the offset).
  auto& p = particles_;
  for (std::size_t i = 0; i < p.size(); ++i) box_.wrap(p.position[i], p.velocity[i]);
  CellGrid<D> grid(box_, CellGrid<D>::dilute_width(box_, list_.cutoff() + list_.skin(), p.size()));
  const auto& cells = grid.cells_per_side();
  std::vector<std::pair<std::size_t, std::uint32_t>> keyed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::array<int, D> c = grid.cell_coordinates(p.position[i]);
    std::size_t key =
        static_cast<std::size_t>(c[1]) * static_cast<std::size_t>(cells[0]) + static_cast<std::size_t>(c[0]);
    if constexpr (D == 3) key = key * static_cast<std::size_t>(cells[2]) + static_cast<std::size_t>(c[2]);
    keyed[i] = {key, static_cast<std::uint32_t>(i)};
  }
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::uint32_t> order(p.size()), position_of(p.size());
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    order[k] = keyed[k].second;
    position_of[keyed[k].second] = static_cast<std::uint32_t>(k);
  }
  permute(p.position, order);
  permute(p.velocity, order);
  permute(p.spin, order);
  permute(p.radius, order);
  permute(p.mass, order);
  permute(p.inertia, order);
  permute(acceleration_, order);
  permute(angular_acceleration_, order);
  permute(increment_, order);
  permute(id_, order);
  // The old list's pairs now refer to new indices; keep them sorted by (i, j), i < j, for the merge.
  // Only the touching pairs are kept: the list is rebuilt next and takes their histories over.
  auto state = list_.state();
  std::vector<std::pair<NeighbourPair<D>, Contact>> touching;
  touching.reserve(contacts_.size());
  std::size_t next = 0;
  for (std::size_t k = 0; k < state.pairs.size(); ++k) {
    if (touching_flag_[k] == 0) continue;
    NeighbourPair<D> pair = state.pairs[k];
    Contact contact = contacts_[next++];
    const std::uint32_t i = position_of[pair.i], j = position_of[pair.j()];
    pair = NeighbourPair<D>::make(i, j, pair.image());
    if (i > j) {
      // Seen from the other particle: r, the image and the relative tangential displacement flip.
      pair = NeighbourPair<D>::make(j, i, ImageCode<D>::opposite(pair.image()));
      contact.spring = -contact.spring;
    }
    touching.emplace_back(pair, contact);
  }
  std::sort(touching.begin(), touching.end(), [](const auto& a, const auto& b) {
    return a.first.i != b.first.i ? a.first.i < b.first.i : a.first.j() < b.first.j();
  });
  state.pairs.clear();
  contacts_.clear();
  for (auto& [pair, contact] : touching) {
    state.pairs.push_back(pair);
    contacts_.push_back(contact);
  }
  touching_flag_.assign(contacts_.size(), 1);
  list_.set_state(std::move(state));
}

template <int D>
void SoftEngine<D>::rebuild() {
  // Positions no longer finite (an unstable step blew the state up) cannot be binned or given periodic
  // images (the image codes of a NaN separation had indexed out of the image table): the engine stops
  // moving the state instead.
  // Between builds a particle moves less than the skin, so one far beyond the box (or NaN) has been
  // thrown by such a step too.
  const Vec<D> far = 1e6 * box_.lengths();
  for (const Vec<D>& x : particles_.position)
    if (!(x.cwiseAbs().array() < far.array()).all()) {
      diverged_ = true;
      return;
    }
  if (settings_.spatial_sort && (list_.builds() % settings_.sort_every_builds == 0)) sort_particles();
  const auto key = [](const NeighbourPair<D>& p) { return (static_cast<std::uint64_t>(p.i) << 32) | p.j(); };
  // The touching pairs, in list order (the order of contacts_).
  std::vector<std::uint64_t> touching;
  touching.reserve(contacts_.size());
  const auto& old_pairs = list_.pairs();
  for (std::size_t m = 0; m < old_pairs.size(); ++m)
    if (touching_flag_[m] != 0) touching.push_back(key(old_pairs[m]));
  list_.build(box_, particles_.position, particles_.velocity, time_);
  // Carry every touching contact's history over: both lists are sorted by (i, j), so the contacts keep
  // their order and only the flags move.
  const auto& pairs = list_.pairs();
  touching_flag_.assign(pairs.size(), 0);
  std::size_t k = 0, kept = 0;
  for (std::size_t m = 0; m < touching.size(); ++m) {
    while (k < pairs.size() && key(pairs[k]) < touching[m]) ++k;
    // A touching pair is always within the cutoff, so it is always listed again; were it not, its
    // contact would be dropped.
    if (k < pairs.size() && key(pairs[k]) == touching[m]) {
      touching_flag_[k] = 1;
      contacts_[kept++] = contacts_[m];
    }
  }
  contacts_.resize(kept);
  // The build wrapped particles back into the box (under shear a wrap across y changes v_x by the
  // image velocity, not the predictor's increment, which the force loop adds to v_x as it is now).
  size_load_window();
}

template <int D>
void SoftEngine<D>::size_load_window() {
  // A particle's load is in use only while it is open: from the first pair that names it to its
  // closing, once the loop has passed its last pair. In the plane-by-plane cell order the open ones
  // are those from the lowest unclosed index to the highest one named so far, about two cell planes
  // and a chunk apart whatever N (a pair across the periodic boundary within the next plane spans
  // almost two), and the particles of the last plane, which the first plane's pairs name across the
  // periodic boundary at the very start. Those get a slot each; the others share a ring of
  // slots (a power of two, at least the window), taken by index modulo its size. At large N the loads
  // then stay in the caches instead of a whole array's lines going to memory and back every step
  // (48 MB at N = 1e6). Every slot holds one open load at a time, so every force is summed exactly as
  // with a slot per particle; a particle the loop never names reads a slot left zero by the closing of
  // the particle before it there. A list out of (i, j), i < j order (a damaged checkpoint) keeps a
  // slot per particle.
  const auto& pairs = list_.pairs();
  const std::size_t n = particles_.size();
  bool ordered = true;
  std::size_t own_from = n; // the first particle with a slot of its own
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::size_t i = pairs[k].i, j = pairs[k].j();
    ordered = ordered && i < j && (k == 0 || i >= pairs[k - 1].i);
    if (j - i > n / 2) own_from = std::min(own_from, j);
  }
  // The largest reach ahead in memory of a pair's partner, j - i, over the pairs within the shared
  // slots (the force loop asks for the partners' positions this far ahead of the pair it screens).
  stream_span_ = 0;
  for (std::size_t k = 0; k < pairs.size() && ordered; ++k)
    if (pairs[k].j() < own_from) stream_span_ = std::max<std::size_t>(stream_span_, pairs[k].j() - pairs[k].i);
  std::size_t closed = 0, highest = 0, window = 1;
  for (std::size_t k0 = 0; k0 < pairs.size() && ordered; k0 += pair_chunk) {
    const std::size_t k1 = std::min(pairs.size(), k0 + pair_chunk);
    if (k0 > 0) closed = pairs[k0].i;
    for (std::size_t k = k0; k < k1; ++k) {
      if (pairs[k].i < own_from) highest = std::max<std::size_t>(highest, pairs[k].i);
      if (pairs[k].j() < own_from) highest = std::max<std::size_t>(highest, pairs[k].j());
    }
    if (highest >= closed) window = std::max(window, highest - closed + 1);
  }
  const std::size_t ring = std::bit_ceil(window);
  if (!ordered || n < settings_.large_state_from || ring + (n - own_from) >= n) {
    stream_span_ = 0;
    load_slots_ = {0, 0, 0};
    load_.assign(n, Load{});
  } else {
    load_slots_ = {own_from, ring - 1, ring};
    load_.assign(ring + (n - own_from), Load{});
  }
}

template <int D>
std::vector<typename SoftEngine<D>::Contact> SoftEngine<D>::contacts_per_pair() const {
  std::vector<Contact> out(touching_flag_.size());
  std::size_t next = 0;
  for (std::size_t k = 0; k < out.size(); ++k)
    if (touching_flag_[k] != 0) out[k] = contacts_[next++];
  return out;
}

template <int D>
void SoftEngine<D>::set_contacts_per_pair(std::vector<Contact> per_pair) {
  touching_flag_.resize(per_pair.size());
  contacts_.clear();
  for (std::size_t k = 0; k < per_pair.size(); ++k) {
    touching_flag_[k] = per_pair[k].start >= 0.0 ? 1 : 0;
    if (touching_flag_[k] != 0) contacts_.push_back(per_pair[k]);
  }
}

template <int D>
void SoftEngine<D>::step(bool observe) {
  observe_ = observe;
  const double dt = settings_.dt;
  if (diverged_) {
    // A state an unstable step blew up is left as it is: its clock runs on so that a run reaches its
    // end, and its samples read non-finite, which the run reports (state unstable-step).
    observed_ = observe;
    time_ += dt;
    ++steps_;
    box_.advance_offset(dt);
    return;
  }
  const double shear_rate = box_.shear_rate();
  auto& p = particles_;
  // Local pointers and a local running maximum: with the members the compiler reloaded every array's
  // address after each store (they might alias), and the maximum went through memory every particle.
  // The velocities are those of the half step already (the closing kicked them), so the drift only
  // moves the particles.
  const std::size_t n = p.size();
  Vec<D>* position = p.position.data();
  const Vec<D>* velocity = p.velocity.data();
  Vec<D>* displacement = list_.displacement_data();
  double max_displacement2 = list_.max_displacement2();
  for (std::size_t i = 0; i < n; ++i) {
    // Written in scalars: Eigen temporaries with one component changed stall store forwarding here.
    const double* v = velocity[i].data();
    double* x = position[i].data();
    double peculiar[D];
    for (int k = 0; k < D; ++k) peculiar[k] = dt * v[k];
    peculiar[0] -= shear_rate * (x[1] + 0.5 * peculiar[1]) * dt;
    x[0] += dt * v[0];
    for (int k = 1; k < D; ++k) x[k] += peculiar[k];
    displacement[i] += Eigen::Map<const Vec<D>>(peculiar);
    // The largest peculiar displacement since the build (for the rebuild rule), without a branch.
    max_displacement2 = std::max(max_displacement2, displacement[i].squaredNorm());
  }
  list_.set_max_displacement2(max_displacement2);
  time_ += dt;
  ++steps_;
  box_.advance_offset(dt);
  if (list_.needs_rebuild(shear_rate, time_)) rebuild();
  compute_forces(true); // with the closing half kick and the next step's opening one
}

template <int D>
void SoftEngine<D>::advance_to(double t) {
  while (time_ < t) step(time_ + settings_.dt >= t);
}

template <int D>
void SoftEngine<D>::compute_forces(bool kick) {
  // From SoftSettings::large_state_from particles on (32768 by default, about 420 bytes a particle: 14 MB)
  // the state is beyond the caches, and the loop takes its form for memory: prefetches and shared load
  // slots. Below, the data stay in cache and that form was slower (the prefetches 4 % at N = 1000 and
  // 2000, 1.5 % even compiled in and branched around; from there they win, +11 % at N = 1e5).
  const bool prefetch = particles_.size() >= settings_.large_state_from;
  std::visit(
      [this, kick, prefetch](const auto& law) {
        if (prefetch) this->template contact_loop<true>(law, kick);
        else this->template contact_loop<false>(law, kick);
      },
      law_);
}

template <int D>
template <bool Prefetch, class Law>
void SoftEngine<D>::contact_loop(const Law& law, bool kick) {
  auto& p = particles_;
  const std::size_t n = p.size();
  const double dt = settings_.dt;
  const double half = 0.5 * dt;
  // Forces accumulate here and become accelerations as each particle is closed (the end-of-drift
  // velocities the dashpots use are the half-step ones plus the increments the last closing left).
  // Zero between evaluations: the closing loop clears them as it reads them. Particle i's is at
  // slot(i): shared slots in the form for large states (size_load_window), else one per particle.
  Load* load = load_.data();
  const LoadSlots slots = load_slots_;
  const auto slot = [slots](std::size_t i) BAGNOLD_SOFT_ALWAYS_INLINE {
    if constexpr (Prefetch) {
      return slots(i);
    } else {
      (void)slots;
      return i;
    }
  };
  const bool observe = observe_;
  if (observe) {
    std::fill(contacts_per_particle_.begin(), contacts_per_particle_.end(), 0u);
    stiffest_normal_ = stiffest_tangential_ = ModeStep{};
    deepest_overlap_ = 0.0;
  }
  ++virial_evaluations_;
  observed_ = observe;
  touching_ = 0;
  normal_elastic_energy_ = 0.0;
  tangential_elastic_energy_ = 0.0;

  const double image_velocity = box_.image_velocity();
  // Every periodic image's shift and extra velocity now (a pair names its image by a code).
  alignas(64) double images[image_terms_stride * ImageCode<D>::count];
  list_.image_terms(image_velocity, time_, images);
  const auto& pairs = list_.pairs();
  // Pass 1: most listed pairs do not touch. A branch-free distance pass lists the pairs that touch
  // now or touched at the last evaluation (whose contact may just have ended); only those go on to
  // the force law. The branch on "touching" mispredicted often when it sat in the force loop.
  const std::size_t listed = pairs.size();
  // Screened a chunk of pairs at a time: the candidate list stays small and the positions the
  // screen read are still in cache when the forces need them.
  constexpr std::size_t chunk = pair_chunk;
  std::uint32_t candidate[chunk];
  std::size_t candidates = 0;
  // At large N two streams of requests run ahead as the screen goes, every line once and in order:
  //   the partners' positions, stream_lead particles beyond the farthest partner that the pairs being
  //     screened can name (stream_span_ beyond i): the screen's first read of a partner a cell plane
  //     ahead waited on memory (+2.3 % at N = 1e6; asking for each pair's partner 64 pairs ahead had
  //     gained nothing);
  //   the particles' own half-step velocities, spins and increments, 2 stream_lead particles beyond
  //     i, which the gather reads for i a cell plane after the partners' reads, and which have left the
  //     nearer caches by then (+1.2 %).
  // The partners' velocities, spins and increments asked for in the same stream instead of for each
  // candidate (below) were 14 % slower at 1e6: most of the requests went out for particles no contact
  // needed, in bursts.
  std::size_t streamed = 0, stream_end = 0; // [0, streamed): asked for; the stream stops at stream_end
  if constexpr (Prefetch)
    if (stream_span_ > 0) {
      stream_end = slots.own_from;
      streamed = std::min(stream_end, stream_span_);
    }
  const auto stream_to = [&](std::size_t to) BAGNOLD_SOFT_ALWAYS_INLINE {
    to = std::min(to, stream_end);
    if (to <= streamed) return;
    prefetch_lines(p.position.data() + streamed, p.position.data() + to);
    streamed = to;
  };
  std::size_t own_streamed = 0;
  const auto own_stream_to = [&](std::size_t to) BAGNOLD_SOFT_ALWAYS_INLINE {
    to = std::min(to, n);
    if (to <= own_streamed) return;
    prefetch_lines(p.velocity.data() + own_streamed, p.velocity.data() + to);
    prefetch_lines(p.spin.data() + own_streamed, p.spin.data() + to);
    prefetch_lines(increment_.data() + own_streamed, increment_.data() + to);
    own_streamed = to;
  };
  const auto screen = [&](auto mono, std::size_t begin, std::size_t end) {
    const Vec<D>* position = p.position.data();
    const NeighbourPair<D>* pair = pairs.data();
    const std::uint8_t* flag = touching_flag_.data();
    const double* radius = p.radius.data();
    const double mono_reach = pair_reach_;
    for (std::size_t k = begin; k < end; ++k) {
      // The list is read in order, yet perf put 7 % of the force loop at N = 1e5 on loading its
      // entries when they were 32 bytes (presumably the hardware's stream prefetch, which stays within
      // a 4 kB page, starting over late on every page). Asked for a page ahead they were in: +5 % at
      // 1e5 for 2 kB ahead, about as much again for 4 kB. Now 8-byte entries: one request per 64-byte
      // line, a page (512 entries) ahead; at 1e5 the same as 1 kB ahead, every entry.
      if constexpr (Prefetch) {
        if ((k & 7) == 0 && k + 512 < listed) prefetch_read(pair + k + 512);
        if ((k & 31) == 0) {
          stream_to(pair[k].i + stream_span_ + stream_lead);
          if (stream_span_ > 0) own_stream_to(pair[k].i + 2 * stream_lead);
        }
      }
      const std::size_t i = pair[k].i, j = pair[k].j();
      const double* xi = position[i].data();
      const double* xj = position[j].data();
      const double* shift = images + image_terms_stride * pair[k].image();
      double r0 = xi[0] - xj[0] - shift[0];
      double dist2 = r0 * r0;
      for (int a = 1; a < D; ++a) {
        const double ra = xi[a] - xj[a] - shift[a];
        dist2 += ra * ra;
      }
      double reach;
      if constexpr (decltype(mono)::value) reach = mono_reach;
      else reach = radius[i] + radius[j];
      candidate[candidates] = static_cast<std::uint32_t>(k);
      candidates += static_cast<std::size_t>(!(dist2 >= reach * reach) | (flag[k] != 0));
    }
  };
  // Pass 2, in blocks of candidates, in list order (every sum is added in the same order as by one
  // loop over the pairs, so the result does not depend on the blocking).
  //   gather (per candidate): r, |r|, n, the spring rotated into the tangent plane (keeping its
  //     length), the relative and spin velocities the law needs;
  //   law (over the touching candidates of the block, in structure-of-arrays form with no branches,
  //     so that the compiler vectorises it): normal and tangential forces, the Coulomb cap;
  //   tally (per candidate, in order): contacts that ended or began, springs, virial, tallies;
  //   scatter: forces and torques onto the particles.
  // A contact's force is a long chain of dependent operations (sqrt and divisions for the normal, the
  // spring's rotation and the Coulomb cap); the short loops let the chains of many contacts overlap.
  constexpr int A = D == 2 ? 1 : 3; // components of an angular vector
  constexpr std::size_t block = lane_block;
  alignas(64) Lanes<D> lanes;
  const LawSettings settings{dt, friction_, settings_.tangential_damping, clamp_};
  struct Geometry {
    Vec<D> r;
    double dist2;
    std::size_t old; // the pair's contact in contacts_, none if it did not touch
    bool touching;
  };
  constexpr std::size_t none = ~std::size_t{0};
  const Contact fresh{};
  std::size_t old_next = 0; // the next contact of contacts_ (they come in list order)
  next_contacts_.clear();
  // Room for a quarter more contacts than now; when short, half as many more, so that the two arrays
  // (swapped every step) are not reallocated every other step as the count fluctuates (at N = 1e6 each
  // reallocation was a fresh mapping of tens of megabytes and its page faults).
  if (next_contacts_.capacity() < contacts_.size() + contacts_.size() / 4 + 16)
    next_contacts_.reserve(contacts_.size() + contacts_.size() / 2 + 16);
  struct Push {
    std::uint32_t i, j;
    Vec<D> f;
    Angular<D> tau;
    double arm_i, arm_j;
  };
  Geometry geometry[block];
  Push push[block];
  const double enduring_time = settings_.enduring_contact_time;
  double* virial = contact_virial_.data();
  double* enduring_virial = enduring_virial_.data();
  // Closing a particle: its force becomes its acceleration, written over the previous one once the
  // predictor's increment has read it, the force arrays are cleared and (in a step) the two half kicks
  // follow, this step's closing one and the next step's opening one. A particle is closed
  // as soon as the loop has passed its last pair: pairs (i, j) have i < j and come sorted by i, so once
  // every pair before the first one of particle f is done, so are all the pairs of the particles below
  // f. Their data are then still in cache, and no pass of its own over every particle is needed.
  std::size_t closed = 0;
  const auto close = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      Load& l = load[slot(i)];
      const Vec<D> a = l.force / p.mass[i];
      const Angular<D> alpha = l.torque / p.inertia[i];
      l = Load{};
      if (kick) {
        // The step's closing half kick and the next step's opening one, and the predictor's increment
        // for the end of the next drift from this acceleration and the one before, read just before
        // it is overwritten (the same expressions, in the same order, as two separate passes).
        double* v = p.velocity[i].data();
        double* dv = increment_[i].velocity.data();
        const double* a_before = acceleration_[i].data();
        for (int c = 0; c < D; ++c) {
          v[c] += half * a[c];
          v[c] += half * a[c];
          dv[c] = half * (2.0 * a[c] - a_before[c]);
        }
        Angular<D>& w = p.spin[i];
        w += half * alpha;
        w += half * alpha;
        increment_[i].spin = half * (2.0 * alpha - angular_acceleration_[i]);
      }
      acceleration_[i] = a;
      angular_acceleration_[i] = alpha;
    }
  };
  for (std::size_t k0 = 0; k0 < listed; k0 += chunk) {
    const std::size_t k1 = std::min(listed, k0 + chunk);
    if (k0 > 0) {
      const std::size_t first = pairs[k0].i; // every pair before k0 is done
      close(closed, first);
      closed = first;
    }
    candidates = 0;
    if (monodisperse_) screen(std::true_type{}, k0, k1);
    else screen(std::false_type{}, k0, k1);
    // The partner j of a candidate lies up to a cell plane (a cell row in 2D) beyond i in memory (the
    // particles are in row-by-row cell order), and at large N the gather waited on its data: asked for
    // 16 candidates ahead, it is there in time.
    const auto prefetch = [&](std::size_t q) BAGNOLD_SOFT_ALWAYS_INLINE {
      const std::size_t j = pairs[candidate[q]].j();
      prefetch_read(p.velocity[j].data());
      prefetch_read(components<D>(p.spin[j]));
      prefetch_read(&increment_[j]);
      prefetch_read(reinterpret_cast<const char*>(&increment_[j]) + sizeof(Increment) - 1);
      prefetch_write(&load[slot(j)]);
      prefetch_write(reinterpret_cast<const char*>(&load[slot(j)]) + sizeof(Load) - 1);
    };
    constexpr std::size_t ahead = 16;
    if constexpr (Prefetch)
      for (std::size_t q = 0; q < std::min(candidates, ahead); ++q) prefetch(q);
    for (std::size_t q0 = 0; q0 < candidates; q0 += block) {
      const std::size_t count = std::min(block, candidates - q0);
      const std::uint32_t* ks_of = candidate + q0;
      std::size_t lane = 0;
      for (std::size_t q = 0; q < count; ++q) {
        if constexpr (Prefetch)
          if (q0 + q + ahead < candidates) prefetch(q0 + q + ahead);
        const std::size_t k = ks_of[q];
        const auto& pair = pairs[k];
        const std::size_t i = pair.i, j = pair.j();
        const double* xi = p.position[i].data();
        const double* xj = p.position[j].data();
        const double* shift = images + image_terms_stride * pair.image();
        const double image_velocity_x = shift[3];
        Geometry& geo = geometry[q];
        double* r_c = geo.r.data();
        r_c[0] = xi[0] - xj[0] - shift[0];
        double dist2 = r_c[0] * r_c[0];
        for (int a = 1; a < D; ++a) {
          r_c[a] = xi[a] - xj[a] - shift[a];
          dist2 += r_c[a] * r_c[a];
        }
        geo.dist2 = dist2;
        geo.old = touching_flag_[k] != 0 ? old_next++ : none;
        const double reach = monodisperse_ ? pair_reach_ : p.radius[i] + p.radius[j];
        geo.touching = !(dist2 >= reach * reach);
        if (!geo.touching) continue; // ended: handled in the tally loop
        // Only loads here: the square roots and divisions of the geometry (|r|, n, the spring's
        // rotation into the tangent plane, the lever arms) follow in the law loop, where they vectorise.
        const Contact& c = geo.old != none ? contacts_[geo.old] : fresh;
        // Predicted velocities at the end of the drift: half-step velocity plus increment (increment_,
        // see the header). Component by component: as a vector expression followed by vj.x() += image
        // velocity, GCC stored vj's x and y as one 16-byte pair, then x alone, and read the pair back for
        // vi - vj, a load that no single store can forward (about 14 % of the time at N = 2000).
        Vec<D> g;
        {
          const double* vi = p.velocity[i].data();
          const double* dvi = increment_[i].velocity.data();
          const double* v = p.velocity[j].data();
          const double* dvj = increment_[j].velocity.data();
          for (int a = 0; a < D; ++a) {
            double vj = v[a] + dvj[a];
            if (a == 0) vj += image_velocity_x;
            g[a] = (vi[a] + dvi[a]) - vj;
          }
        }
        const Angular<D> wi = p.spin[i] + increment_[i].spin;
        const Angular<D> wj = p.spin[j] + increment_[j].spin;
        // The spring stretches by the contact point's actual displacement over the step, which the
        // half-step velocities made (second order); the dashpots use the predicted velocities.
        Vec<D> g_half = p.velocity[i] - p.velocity[j];
        g_half.x() -= image_velocity_x;
        for (int a = 0; a < D; ++a) {
          lanes.r[a][lane] = r_c[a];
          lanes.g[a][lane] = g[a];
          lanes.g_half[a][lane] = g_half[a];
          lanes.spring[a][lane] = c.spring[a];
        }
        const double* wi_c = components<D>(wi);
        const double* wj_c = components<D>(wj);
        const double* wi_half = components<D>(p.spin[i]);
        const double* wj_half = components<D>(p.spin[j]);
        for (int a = 0; a < A; ++a) {
          lanes.wi[a][lane] = wi_c[a];
          lanes.wj[a][lane] = wj_c[a];
          lanes.wi_half[a][lane] = wi_half[a];
          lanes.wj_half[a][lane] = wj_half[a];
        }
        lanes.dist2[lane] = dist2;
        lanes.reach[lane] = reach;
        // Equal particles: the radius without a load (at large N, radius[j] a cell plane ahead missed).
        lanes.radius_i[lane] = monodisperse_ ? particle_radius_ : p.radius[i];
        lanes.radius_j[lane] = monodisperse_ ? particle_radius_ : p.radius[j];
        // Equal particles share one reduced mass and radius: skip two divisions per contact.
        lanes.m_eff[lane] = monodisperse_ ? pair_mass_ : p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
        lanes.r_eff[lane] = monodisperse_ ? pair_radius_ : p.radius[i] * p.radius[j] / reach;
        ++lane;
      }
      const std::size_t touching_lanes = lane;
      contact_law<D>(law, lanes, touching_lanes, settings);
      if (observe) {
        // The stiffest contacts of this evaluation (SoftSample::stiffest_*), from the law at each
        // lane's overlap: the contact point's inverse mass is (1 + 1/q) / m_eff.
        constexpr double contact_point = 1.0 + 1.0 / inertia_factor<D>;
        for (std::size_t l = 0; l < touching_lanes; ++l) {
          const NormalResponse response = law.normal(lanes.overlap[l], lanes.m_eff[l], lanes.r_eff[l]);
          const double inverse_mass = 1.0 / lanes.m_eff[l];
          const ModeStep normal = ModeStep::of(response.stiffness, response.damping, inverse_mass, dt);
          keep_stiffer(stiffest_normal_, normal);
          if (friction_ > 0.0)
            keep_stiffer(stiffest_tangential_,
                         ModeStep::of(response.tangential_stiffness, settings_.tangential_damping * response.damping,
                                      contact_point * inverse_mass, dt));
          // A NaN overlap (a state gone non-finite) stays.
          if (!(lanes.overlap[l] <= deepest_overlap_) && !std::isnan(deepest_overlap_))
            deepest_overlap_ = lanes.overlap[l];
        }
      }
      std::size_t pushes = 0;
      lane = 0;
      for (std::size_t q = 0; q < count; ++q) {
        const std::size_t k = ks_of[q];
        const auto& pair = pairs[k];
        const std::size_t i = pair.i, j = pair.j();
        const Geometry& geo = geometry[q];
        Contact c = geo.old != none ? contacts_[geo.old] : fresh;
        if (!geo.touching) {
          // The contact ended during this step: interpolate the instant of release.
          const double reach = monodisperse_ ? pair_reach_ : p.radius[i] + p.radius[j];
          const double dist = std::sqrt(geo.dist2);
          Vec<D> g = p.velocity[i] - p.velocity[j];
          g.x() -= images[image_terms_stride * pair.image() + 3];
          const double separating = g.dot(geo.r) / dist;
          const double end = time_ - (separating > 0.0 ? std::min(dt, (dist - reach) / separating) : half);
          const double duration = end - c.start;
          ++tallies_.ended_contacts;
          tallies_.duration_sum += duration;
          tallies_.duration_sum2 += duration * duration;
          // The energy left in the tangential spring is lost with the contact: friction dissipated it.
          tallies_.tangential_dissipation += c.spring_energy;
          touching_flag_[k] = 0;
          continue;
        }
        const std::size_t l = lane++;
        if (c.start < 0.0) {
          // First touch: back-extrapolate to the instant of zero overlap (accurate to O(dt^2)).
          const double vn = lanes.vn[l], overlap = lanes.overlap[l];
          c.start = time_ - (vn < 0.0 ? std::min(dt, overlap / -vn) : half);
          touching_flag_[k] = 1;
          ++tallies_.new_contacts;
        }
        Vec<D> f;
        for (int a = 0; a < D; ++a) {
          c.spring[a] = lanes.spring[a][l];
          f[a] = lanes.f[a][l];
        }
        // The rotation keeps the spring's length, so this is what its stiffness's change added.
        if constexpr (!std::is_same_v<Law, LinearLaw>)
          tallies_.stiffness_work += lanes.spring_energy_rotated[l] - c.spring_energy;
        c.spring_energy = lanes.spring_energy[l];
        next_contacts_.push_back(c);
        Push& out = push[pushes++];
        out.i = static_cast<std::uint32_t>(i);
        out.j = static_cast<std::uint32_t>(j);
        out.f = f;
        if constexpr (D == 2) out.tau = lanes.tau[0][l];
        else
          for (int a = 0; a < A; ++a) out.tau[a] = lanes.tau[a][l];
        out.arm_i = lanes.arm_i[l];
        out.arm_j = lanes.arm_j[l];

        // Observables. The contact virial is summed over every evaluation: collisions are brief, and an
        // instantaneous virial would be a poor, spiky estimate of the stress.
        const bool enduring = time_ - c.start > enduring_time;
        for (int b = 0; b < D; ++b)
          for (int a = 0; a < D; ++a) {
            const double rf = geo.r[a] * f[b]; // column-major: (a, b) at a + D b
            virial[a + D * b] += rf;
            if (enduring) enduring_virial[a + D * b] += rf;
          }
        if (observe) {
          ++contacts_per_particle_[i];
          ++contacts_per_particle_[j];
        }
        ++touching_;
        normal_elastic_energy_ += lanes.energy[l];
        tangential_elastic_energy_ += lanes.spring_energy[l];
        tallies_.normal_dissipation += lanes.normal_dissipation[l];
        tallies_.tangential_dissipation += lanes.tangential_dissipation[l];
      }
      for (std::size_t q = 0; q < pushes; ++q) {
        const Push& in = push[q];
        Load& li = load[slot(in.i)];
        Load& lj = load[slot(in.j)];
        li.force += in.f;
        lj.force -= in.f;
        li.torque += in.arm_i * in.tau;
        lj.torque += in.arm_j * in.tau;
      }
    }
  }
  std::swap(contacts_, next_contacts_);
  close(closed, n);
}

template <int D>
SoftSample<D> SoftEngine<D>::sample() const {
  if (!observed_) throw std::logic_error("SoftEngine::sample() needs the last step to be step(true) or advance_to()");
  SoftSample<D> s;
  const ParticleSet<D> at_step = particles();
  StressAccumulator<D> acc;
  for (std::size_t i = 0; i < at_step.size(); ++i)
    acc.add_kinetic(at_step.mass[i], box_.peculiar_velocity(at_step.position[i], at_step.velocity[i]));
  s.stress = acc.finish(box_.volume(), 1.0);
  const double evaluations = std::max<double>(1.0, static_cast<double>(virial_evaluations_));
  s.stress.contact = contact_virial_ / (box_.volume() * evaluations);
  s.enduring_contact = enduring_virial_ / (box_.volume() * evaluations);
  const std::size_t n = particles_.size();
  s.contacts.contacts = touching_;
  s.contacts.coordination = n ? 2.0 * static_cast<double>(touching_) / static_cast<double>(n) : 0.0;
  const auto multi = std::count_if(contacts_per_particle_.begin(), contacts_per_particle_.end(),
                                   [](std::uint32_t c) { return c >= 2; });
  s.contacts.multi_contact_fraction = n ? static_cast<double>(multi) / static_cast<double>(n) : 0.0;
  s.stiffest_normal = stiffest_normal_;
  s.stiffest_tangential = stiffest_tangential_;
  s.deepest_overlap = deepest_overlap_;
  s.translational_temperature = diverged_ ? NAN : translational_temperature(at_step, box_);
  s.rotational_temperature = rotational_temperature(at_step);
  return s;
}

template <int D>
void SoftEngine<D>::reset_stress_average() {
  contact_virial_.setZero();
  enduring_virial_.setZero();
  virial_evaluations_ = 0;
}

template <int D>
ParticleSet<D> SoftEngine<D>::particles() const {
  // v_n = v_(n+1/2) - a_n dt/2 (the engine holds the half step's, see the header).
  ParticleSet<D> p = particles_;
  const double half = 0.5 * settings_.dt;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] -= half * acceleration_[i];
    p.spin[i] -= half * angular_acceleration_[i];
  }
  return p;
}

template <int D>
ParticleSet<D> SoftEngine<D>::wrapped_particles() const {
  ParticleSet<D> p = particles();
  for (std::size_t i = 0; i < p.size(); ++i) box_.wrap(p.position[i], p.velocity[i]);
  return p;
}

template <int D>
double SoftEngine<D>::kinetic_energy() const {
  const ParticleSet<D> p = particles();
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    e += 0.5 * p.mass[i] * p.velocity[i].squaredNorm() + 0.5 * p.inertia[i] * angular_norm2(p.spin[i]);
  return e;
}

template <int D>
double SoftEngine<D>::peculiar_kinetic_energy() const {
  const ParticleSet<D> p = particles();
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    e += 0.5 * p.mass[i] * box_.peculiar_velocity(p.position[i], p.velocity[i]).squaredNorm() +
         0.5 * p.inertia[i] * angular_norm2(p.spin[i]);
  return e;
}

template <int D>
Vec<D> SoftEngine<D>::momentum() const {
  const ParticleSet<D> p = particles();
  Vec<D> m = Vec<D>::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.velocity[i];
  return m;
}

template <int D>
double SoftEngine<D>::elastic_energy() const {
  return normal_elastic_energy_ + tangential_elastic_energy_;
}

template class SoftEngine<2>;
template class SoftEngine<3>;

} // namespace bagnold::soft
