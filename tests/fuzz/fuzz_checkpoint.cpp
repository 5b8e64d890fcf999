// libFuzzer target: the checkpoint reader (common/io/checkpoint.hpp), which must treat its input as
// hostile. Bad bytes must raise InputError, nothing else. When the first byte is odd the input's
// checksum is repaired first, so that the fuzzer reaches the section parser and the loaders behind
// the checksum instead of stopping at it.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "common/errors.hpp"
#include "common/io/checkpoint.hpp"

namespace {

// FNV-1a 64 of every byte before the last eight, written little-endian into them (the file layout
// of common/io/checkpoint.hpp).
void repair_checksum(std::string& bytes) {
  if (bytes.size() < 8) return;
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < bytes.size() - 8; ++i) {
    h ^= static_cast<unsigned char>(bytes[i]);
    h *= 0x100000001b3ULL;
  }
  for (int k = 0; k < 8; ++k) bytes[bytes.size() - 8 + k] = static_cast<char>((h >> (8 * k)) & 0xff);
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) repair_checksum(bytes);
  try {
    const auto reader = bagnold::CheckpointReader::from_bytes(bytes, "fuzz");
    // Read back what a run would: the run's case text and the particles and box of either dimension.
    if (reader.has("run.case")) (void)reader.get_string("run.case");
    for (const char* name : {"run.pieces_done", "run.snapshots", "run.skip"})
      if (reader.has(name)) (void)reader.get_u64(name);
    bagnold::ParticleSet<3> p3;
    bagnold::load_particles(reader, p3);
    bagnold::ParticleSet<2> p2;
    bagnold::load_particles(reader, p2);
  } catch (const bagnold::InputError&) {}
  try {
    const auto reader = bagnold::CheckpointReader::from_bytes(bytes, "fuzz");
    (void)bagnold::load_box<3>(reader);
    (void)bagnold::load_box<2>(reader);
    bagnold::Random rng(1, 0);
    bagnold::load_random(reader, rng);
  } catch (const bagnold::InputError&) {}
  return 0;
}
