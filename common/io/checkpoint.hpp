#pragma once
// Checkpoints: a small binary container for the complete state of a simulation, shared by both
// engines. A checkpoint is a list of named, typed sections; each engine decides which sections it
// writes (save_particles / save_box below cover the shared layer).
//
// Format (version 1, every integer little-endian whatever the host):
//   "BAGNOLD-CHECKPOINT"          18 bytes magic
//   u32  format version           1
//   u64  total file length        including the checksum; tells truncation from corruption
//   sections, back to back:
//     u32 name length (1..255), name bytes, u8 type tag, u64 payload length, payload
//   u64  FNV-1a 64 checksum of every byte before it
// Doubles are stored as their raw IEEE-754 bits, so a round trip is bit-identical (NaN payloads,
// signed zeros and all).
//
// The reader treats its input as hostile: every length is checked against the bytes that remain
// before it is used, nothing is allocated beyond the input's own size, and every defect is an
// InputError naming the source and the reason.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/box.hpp"
#include "common/particles.hpp"
#include "common/random.hpp"

namespace bagnold {

inline constexpr std::uint32_t checkpoint_format_version = 1;

enum class CheckpointType : std::uint8_t { u64 = 1, f64 = 2, u64s = 3, f64s = 4, bytes = 5, string = 6 };

// "u64", "f64", "u64[]", "f64[]", "bytes", "string" (as used in error messages).
[[nodiscard]] std::string_view checkpoint_type_name(CheckpointType type);

class CheckpointWriter {
public:
  // Section names are 1..255 bytes and unique within a checkpoint; std::logic_error otherwise.
  void put_u64(std::string_view name, std::uint64_t value);
  void put_f64(std::string_view name, double value);
  void put_u64s(std::string_view name, std::span<const std::uint64_t> values);
  void put_f64s(std::string_view name, std::span<const double> values);
  void put_bytes(std::string_view name, std::span<const std::byte> bytes);
  void put_string(std::string_view name, std::string_view text);

  // The complete file content.
  [[nodiscard]] std::string bytes() const;
  // Writes bytes() atomically: an interrupted write leaves the previous checkpoint intact.
  void write(const std::filesystem::path& path) const;

private:
  void put_section(std::string_view name, CheckpointType type, std::string_view payload);

  std::string sections_;
  std::set<std::string, std::less<>> names_;
};

class CheckpointReader {
public:
  // Validates the whole container (magic, version, length, checksum, section layout) up front;
  // `source` names the input in error messages (usually the path).
  static CheckpointReader from_bytes(std::string bytes, std::string source);
  static CheckpointReader read(const std::filesystem::path& path);

  [[nodiscard]] bool has(std::string_view name) const;
  [[nodiscard]] std::vector<std::string> names() const;
  [[nodiscard]] const std::string& source() const { return source_; }

  // Each getter throws InputError 'missing section NAME' or 'section NAME has type X, expected Y'.
  [[nodiscard]] std::uint64_t get_u64(std::string_view name) const;
  [[nodiscard]] double get_f64(std::string_view name) const;
  [[nodiscard]] std::vector<std::uint64_t> get_u64s(std::string_view name) const;
  [[nodiscard]] std::vector<double> get_f64s(std::string_view name) const;
  [[nodiscard]] std::vector<std::byte> get_bytes(std::string_view name) const;
  [[nodiscard]] std::string get_string(std::string_view name) const;

  // Throws InputError("<source>: <reason>"): for callers that find the content inconsistent.
  [[noreturn]] void fail(std::string_view reason) const;

private:
  struct Section {
    CheckpointType type;
    std::size_t offset; // of the payload within bytes_
    std::size_t length;
  };

  CheckpointReader(std::string bytes, std::string source) : bytes_(std::move(bytes)), source_(std::move(source)) {}
  void parse();
  void parse_sections(std::size_t begin, std::size_t end);
  [[nodiscard]] const Section& section(std::string_view name, CheckpointType expected) const;

  std::string bytes_;
  std::string source_;
  std::map<std::string, Section, std::less<>> sections_;
};

// Particle state under "<prefix>.": dimension, count, position, velocity, spin, radius, mass,
// inertia. Loading replaces the content of `particles` (untouched if loading fails) and checks
// the dimension: 'checkpoint holds a 3D state, this run is 2D'.
template <int D>
void save_particles(CheckpointWriter& out, const ParticleSet<D>& particles, std::string_view prefix = "particles");
template <int D>
void load_particles(const CheckpointReader& in, ParticleSet<D>& particles, std::string_view prefix = "particles");

// Box state under "<prefix>.": dimension, lengths, shear_rate, offset (the Lees-Edwards offset is
// state: restoring it is what makes a restarted sheared run continue exactly).
template <int D>
void save_box(CheckpointWriter& out, const Box<D>& box, std::string_view prefix = "box");
template <int D>
[[nodiscard]] Box<D> load_box(const CheckpointReader& in, std::string_view prefix = "box");

// The generator's complete state (engine words and any cached normal), so that a restored run draws
// the same numbers it would have drawn.
void save_random(CheckpointWriter& out, const Random& rng, std::string_view prefix = "random");
void load_random(const CheckpointReader& in, Random& rng, std::string_view prefix = "random");

} // namespace bagnold
