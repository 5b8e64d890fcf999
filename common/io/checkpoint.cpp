#include "common/io/checkpoint.hpp"

#include <bit>
#include <stdexcept>

#include <fmt/format.h>

#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"

namespace bagnold {

namespace {

constexpr std::string_view magic = "BAGNOLD-CHECKPOINT";
constexpr std::size_t header_size = magic.size() + 4 + 8; // magic, version, total length
constexpr std::size_t checksum_size = 8;
constexpr std::size_t max_name_length = 255;

// ---- little-endian encoding, independent of the host byte order ----

void put_le(std::string& out, std::uint64_t value, int bytes) {
  for (int k = 0; k < bytes; ++k) out += static_cast<char>((value >> (8 * k)) & 0xffu);
}

std::uint64_t get_le(std::string_view in, std::size_t at, int bytes) {
  std::uint64_t value = 0;
  for (int k = 0; k < bytes; ++k) value |= std::uint64_t{static_cast<unsigned char>(in[at + k])} << (8 * k);
  return value;
}

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

bool known_type(std::uint8_t tag) { return tag >= 1 && tag <= 6; }

// Scalars have a fixed size, arrays a fixed element size; "" if the length fits the type.
std::string length_problem(CheckpointType type, std::uint64_t length) {
  switch (type) {
  case CheckpointType::u64:
  case CheckpointType::f64:
    return length == 8 ? "" : fmt::format("has length {}, expected 8", length);
  case CheckpointType::u64s:
  case CheckpointType::f64s:
    return length % 8 == 0 ? "" : fmt::format("has length {}, expected a multiple of 8", length);
  case CheckpointType::bytes:
  case CheckpointType::string:
    return "";
  }
  return "has an unknown type";
}

std::string section_key(std::string_view prefix, std::string_view field) { return fmt::format("{}.{}", prefix, field); }

} // namespace

std::string_view checkpoint_type_name(CheckpointType type) {
  switch (type) {
  case CheckpointType::u64:
    return "u64";
  case CheckpointType::f64:
    return "f64";
  case CheckpointType::u64s:
    return "u64[]";
  case CheckpointType::f64s:
    return "f64[]";
  case CheckpointType::bytes:
    return "bytes";
  case CheckpointType::string:
    return "string";
  }
  return "unknown";
}

// ---------------------------------------------------------------- writer

void CheckpointWriter::put_section(std::string_view name, CheckpointType type, std::string_view payload) {
  if (name.empty() || name.size() > max_name_length)
    throw std::logic_error(fmt::format("checkpoint section name '{}' must be 1..{} bytes", name, max_name_length));
  if (!names_.emplace(name).second) throw std::logic_error(fmt::format("checkpoint section '{}' written twice", name));
  put_le(sections_, name.size(), 4);
  sections_ += name;
  put_le(sections_, static_cast<std::uint8_t>(type), 1);
  put_le(sections_, payload.size(), 8);
  sections_ += payload;
}

void CheckpointWriter::put_u64(std::string_view name, std::uint64_t value) {
  std::string payload;
  put_le(payload, value, 8);
  put_section(name, CheckpointType::u64, payload);
}

void CheckpointWriter::put_f64(std::string_view name, double value) {
  std::string payload;
  put_le(payload, std::bit_cast<std::uint64_t>(value), 8);
  put_section(name, CheckpointType::f64, payload);
}

void CheckpointWriter::put_u64s(std::string_view name, std::span<const std::uint64_t> values) {
  std::string payload;
  payload.reserve(8 * values.size());
  for (std::uint64_t v : values) put_le(payload, v, 8);
  put_section(name, CheckpointType::u64s, payload);
}

void CheckpointWriter::put_f64s(std::string_view name, std::span<const double> values) {
  std::string payload;
  payload.reserve(8 * values.size());
  for (double v : values) put_le(payload, std::bit_cast<std::uint64_t>(v), 8);
  put_section(name, CheckpointType::f64s, payload);
}

void CheckpointWriter::put_bytes(std::string_view name, std::span<const std::byte> bytes) {
  put_section(name, CheckpointType::bytes, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

void CheckpointWriter::put_string(std::string_view name, std::string_view text) {
  put_section(name, CheckpointType::string, text);
}

std::string CheckpointWriter::bytes() const {
  std::string out;
  out.reserve(header_size + sections_.size() + checksum_size);
  out += magic;
  put_le(out, checkpoint_format_version, 4);
  put_le(out, header_size + sections_.size() + checksum_size, 8);
  out += sections_;
  put_le(out, fnv1a64(out), 8);
  return out;
}

void CheckpointWriter::write(const std::filesystem::path& path) const { write_file_atomically(path, bytes()); }

// ---------------------------------------------------------------- reader

CheckpointReader CheckpointReader::from_bytes(std::string bytes, std::string source) {
  CheckpointReader reader(std::move(bytes), std::move(source));
  reader.parse();
  return reader;
}

CheckpointReader CheckpointReader::read(const std::filesystem::path& path) {
  return from_bytes(read_file(path), path.string());
}

void CheckpointReader::fail(std::string_view reason) const { throw InputError(fmt::format("{}: {}", source_, reason)); }

// Order matters for the messages: a file cut short must say "truncated", not "checksum mismatch",
// so the header (magic, version, declared length) is checked before the checksum.
void CheckpointReader::parse() {
  const std::string_view in = bytes_;
  const std::size_t size = in.size();
  const std::size_t magic_seen = std::min(size, magic.size());
  if (in.substr(0, magic_seen) != magic.substr(0, magic_seen)) fail("not a bagnold checkpoint (bad magic)");
  if (size < magic.size() + 4) fail(fmt::format("truncated at byte {}", size));
  const auto version = get_le(in, magic.size(), 4);
  if (version != checkpoint_format_version)
    fail(fmt::format("unsupported checkpoint version {} (this build reads {})", version, checkpoint_format_version));
  if (size < header_size) fail(fmt::format("truncated at byte {}", size));
  const std::uint64_t declared = get_le(in, magic.size() + 4, 8);
  if (declared < header_size + checksum_size)
    fail(fmt::format("declared length {} is shorter than an empty checkpoint (corrupted)", declared));
  if (size < declared) fail(fmt::format("truncated at byte {} (the header says {} bytes)", size, declared));
  if (size > declared) fail(fmt::format("{} unexpected bytes after the end at byte {}", size - declared, declared));
  const std::size_t body_end = size - checksum_size;
  if (fnv1a64(in.substr(0, body_end)) != get_le(in, body_end, 8)) fail("checksum mismatch (file corrupted)");
  parse_sections(header_size, body_end);
}

// Past the checksum the layout can only be wrong if the file was forged or a writer is broken;
// still, every length is checked before it is used.
void CheckpointReader::parse_sections(std::size_t begin, std::size_t end) {
  const std::string_view in = bytes_;
  std::size_t at = begin;
  auto need = [&](std::uint64_t n, std::size_t start) {
    if (n > end - at) fail(fmt::format("malformed section at byte {}: truncated at byte {}", start, end));
  };
  while (at < end) {
    const std::size_t start = at;
    need(4, start);
    const std::uint64_t name_length = get_le(in, at, 4);
    at += 4;
    if (name_length == 0 || name_length > max_name_length)
      fail(fmt::format("malformed section at byte {}: name length {}", start, name_length));
    need(name_length, start);
    std::string name(in.substr(at, name_length));
    at += name_length;
    need(1 + 8, start);
    const auto tag = static_cast<std::uint8_t>(in[at]);
    if (!known_type(tag)) fail(fmt::format("section {} has unknown type tag {}", name, tag));
    const auto type = static_cast<CheckpointType>(tag);
    const std::uint64_t length = get_le(in, at + 1, 8);
    at += 9;
    need(length, start);
    if (auto problem = length_problem(type, length); !problem.empty())
      fail(fmt::format("section {} {}", name, problem));
    if (!sections_.emplace(name, Section{type, at, length}).second) fail(fmt::format("duplicate section {}", name));
    at += length;
  }
}

bool CheckpointReader::has(std::string_view name) const { return sections_.find(name) != sections_.end(); }

std::vector<std::string> CheckpointReader::names() const {
  std::vector<std::string> out;
  out.reserve(sections_.size());
  for (const auto& entry : sections_) out.push_back(entry.first);
  return out;
}

const CheckpointReader::Section& CheckpointReader::section(std::string_view name, CheckpointType expected) const {
  const auto it = sections_.find(name);
  if (it == sections_.end()) fail(fmt::format("missing section {}", name));
  if (it->second.type != expected)
    fail(fmt::format("section {} has type {}, expected {}", name, checkpoint_type_name(it->second.type),
                     checkpoint_type_name(expected)));
  return it->second;
}

std::uint64_t CheckpointReader::get_u64(std::string_view name) const {
  return get_le(bytes_, section(name, CheckpointType::u64).offset, 8);
}

double CheckpointReader::get_f64(std::string_view name) const {
  return std::bit_cast<double>(get_le(bytes_, section(name, CheckpointType::f64).offset, 8));
}

std::vector<std::uint64_t> CheckpointReader::get_u64s(std::string_view name) const {
  const Section& s = section(name, CheckpointType::u64s);
  std::vector<std::uint64_t> out(s.length / 8);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = get_le(bytes_, s.offset + 8 * i, 8);
  return out;
}

std::vector<double> CheckpointReader::get_f64s(std::string_view name) const {
  const Section& s = section(name, CheckpointType::f64s);
  std::vector<double> out(s.length / 8);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = std::bit_cast<double>(get_le(bytes_, s.offset + 8 * i, 8));
  return out;
}

std::vector<std::byte> CheckpointReader::get_bytes(std::string_view name) const {
  const Section& s = section(name, CheckpointType::bytes);
  const auto* first = reinterpret_cast<const std::byte*>(bytes_.data() + s.offset);
  return {first, first + s.length};
}

std::string CheckpointReader::get_string(std::string_view name) const {
  const Section& s = section(name, CheckpointType::string);
  return bytes_.substr(s.offset, s.length);
}

// ---------------------------------------------------------------- shared state

namespace {

template <int D>
void check_dimension(const CheckpointReader& in, std::string_view prefix) {
  const std::uint64_t stored = in.get_u64(section_key(prefix, "dimension"));
  if (stored != static_cast<std::uint64_t>(D))
    in.fail(fmt::format("checkpoint holds a {}D state, this run is {}D", stored, D));
}

template <int D>
std::vector<double> flatten(const std::vector<Vec<D>>& vectors) {
  std::vector<double> out;
  out.reserve(D * vectors.size());
  for (const auto& v : vectors)
    for (int k = 0; k < D; ++k) out.push_back(v[k]);
  return out;
}

inline void append_angular(std::vector<double>& out, double w) { out.push_back(w); }
inline void append_angular(std::vector<double>& out, const Eigen::Vector3d& w) {
  out.insert(out.end(), {w.x(), w.y(), w.z()});
}

template <int D>
Angular<D> angular_at(const std::vector<double>& flat, std::size_t i) {
  if constexpr (D == 2) return flat[i];
  else return Eigen::Vector3d(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
}

// An array section holding `per` values for each of `count` particles. The comparison is done by
// division so that a hostile count cannot overflow.
std::vector<double> particle_array(const CheckpointReader& in, const std::string& name, std::uint64_t count,
                                   std::size_t per) {
  std::vector<double> values = in.get_f64s(name);
  if (values.size() % per != 0 || values.size() / per != count)
    in.fail(
        fmt::format("section {} has length {} values, expected {} particles x {}", name, values.size(), count, per));
  return values;
}

} // namespace

template <int D>
void save_particles(CheckpointWriter& out, const ParticleSet<D>& p, std::string_view prefix) {
  out.put_u64(section_key(prefix, "dimension"), D);
  out.put_u64(section_key(prefix, "count"), p.size());
  out.put_f64s(section_key(prefix, "position"), flatten<D>(p.position));
  out.put_f64s(section_key(prefix, "velocity"), flatten<D>(p.velocity));
  std::vector<double> spin;
  spin.reserve(rotational_dof<D> * p.size());
  for (const auto& w : p.spin) append_angular(spin, w);
  out.put_f64s(section_key(prefix, "spin"), spin);
  out.put_f64s(section_key(prefix, "radius"), p.radius);
  out.put_f64s(section_key(prefix, "mass"), p.mass);
  out.put_f64s(section_key(prefix, "inertia"), p.inertia);
}

template <int D>
void load_particles(const CheckpointReader& in, ParticleSet<D>& particles, std::string_view prefix) {
  check_dimension<D>(in, prefix);
  const std::uint64_t n = in.get_u64(section_key(prefix, "count"));
  const auto position = particle_array(in, section_key(prefix, "position"), n, D);
  const auto velocity = particle_array(in, section_key(prefix, "velocity"), n, D);
  const auto spin = particle_array(in, section_key(prefix, "spin"), n, rotational_dof<D>);
  ParticleSet<D> p; // built aside, so that a failure leaves the caller's set untouched
  p.radius = particle_array(in, section_key(prefix, "radius"), n, 1);
  p.mass = particle_array(in, section_key(prefix, "mass"), n, 1);
  p.inertia = particle_array(in, section_key(prefix, "inertia"), n, 1);
  p.position.resize(n);
  p.velocity.resize(n);
  p.spin.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < D; ++k) {
      p.position[i][k] = position[D * i + k];
      p.velocity[i][k] = velocity[D * i + k];
    }
    p.spin[i] = angular_at<D>(spin, i);
  }
  particles = std::move(p);
}

template <int D>
void save_box(CheckpointWriter& out, const Box<D>& box, std::string_view prefix) {
  out.put_u64(section_key(prefix, "dimension"), D);
  out.put_f64s(section_key(prefix, "lengths"), std::span<const double>(box.lengths().data(), D));
  out.put_f64(section_key(prefix, "shear_rate"), box.shear_rate());
  out.put_f64(section_key(prefix, "offset"), box.offset());
}

template <int D>
Box<D> load_box(const CheckpointReader& in, std::string_view prefix) {
  check_dimension<D>(in, prefix);
  const std::string name = section_key(prefix, "lengths");
  const std::vector<double> lengths = in.get_f64s(name);
  if (lengths.size() != static_cast<std::size_t>(D))
    in.fail(fmt::format("section {} has length {} values, expected {}", name, lengths.size(), D));
  Vec<D> L;
  for (int k = 0; k < D; ++k) L[k] = lengths[k];
  const double shear_rate = in.get_f64(section_key(prefix, "shear_rate"));
  const double offset = in.get_f64(section_key(prefix, "offset"));
  try {
    // The constructor validates lengths and offset; an offset saved from a Box is already in
    // [0, L_x), which set_offset keeps bit for bit.
    return Box<D>(L, shear_rate, offset);
  } catch (const InputError& e) {
    in.fail(e.what());
  }
}

void save_random(CheckpointWriter& out, const Random& rng, std::string_view prefix) {
  const RandomState st = rng.state();
  out.put_u64s(section_key(prefix, "state"), st.s);
  out.put_u64(section_key(prefix, "has_cached_normal"), st.has_cached_normal ? 1 : 0);
  out.put_f64(section_key(prefix, "cached_normal"), st.cached_normal);
}

void load_random(const CheckpointReader& in, Random& rng, std::string_view prefix) {
  const std::string name = section_key(prefix, "state");
  const std::vector<std::uint64_t> words = in.get_u64s(name);
  RandomState st;
  if (words.size() != st.s.size())
    in.fail(fmt::format("section {} has length {} values, expected {}", name, words.size(), st.s.size()));
  std::copy(words.begin(), words.end(), st.s.begin());
  const std::uint64_t cached = in.get_u64(section_key(prefix, "has_cached_normal"));
  if (cached > 1)
    in.fail(fmt::format("section {} is {}, expected 0 or 1", section_key(prefix, "has_cached_normal"), cached));
  st.has_cached_normal = cached == 1;
  st.cached_normal = in.get_f64(section_key(prefix, "cached_normal"));
  try {
    rng.set_state(st);
  } catch (const InputError& e) {
    in.fail(e.what());
  }
}

template void save_particles<2>(CheckpointWriter&, const ParticleSet<2>&, std::string_view);
template void save_particles<3>(CheckpointWriter&, const ParticleSet<3>&, std::string_view);
template void load_particles<2>(const CheckpointReader&, ParticleSet<2>&, std::string_view);
template void load_particles<3>(const CheckpointReader&, ParticleSet<3>&, std::string_view);
template void save_box<2>(CheckpointWriter&, const Box<2>&, std::string_view);
template void save_box<3>(CheckpointWriter&, const Box<3>&, std::string_view);
template Box<2> load_box<2>(const CheckpointReader&, std::string_view);
template Box<3> load_box<3>(const CheckpointReader&, std::string_view);

} // namespace bagnold
