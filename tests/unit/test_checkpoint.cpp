#include <catch2/catch.hpp>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <fmt/format.h>

#include "common/box.hpp"
#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"
#include "common/io/checkpoint.hpp"
#include "common/particles.hpp"
#include "tests/support/scratch_dir.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
namespace fs = std::filesystem;

namespace {

using test::ScratchDir;

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

template <int D>
Box<D> test_box() {
  Vec<D> L;
  L[0] = 7.3;
  L[1] = 5.1;
  if constexpr (D == 3) L[2] = 6.2;
  Box<D> box(L, 1.3);
  box.advance_offset(2.71828); // an offset that is not a short decimal
  return box;
}

// Random state plus the awkward values a text format would lose: -0, denormals, a NaN payload.
template <int D>
ParticleSet<D> test_particles(const Box<D>& box, int n) {
  test::TestRandom rng(31);
  ParticleSet<D> p;
  for (int i = 0; i < n; ++i) {
    p.add(rng.in_box<D>(box.lengths()), rng.in_box<D>(box.lengths()), rng.uniform(0.4, 0.6), rng.uniform(1, 2));
    if constexpr (D == 2) p.spin[i] = rng.uniform(-2, 2);
    else p.spin[i] = Eigen::Vector3d(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
  }
  if (n >= 2) {
    p.velocity[0].x() = -0.0;
    p.velocity[1].y() = 4.9e-324;
    p.position[1].x() = std::bit_cast<double>(std::uint64_t{0x7ff8000000c0ffeeull}); // NaN with a payload
  }
  return p;
}

template <int D>
void require_bit_identical(const Vec<D>& a, const Vec<D>& b) {
  for (int k = 0; k < D; ++k) REQUIRE(bits(a[k]) == bits(b[k]));
}

inline void require_bit_identical(double a, double b) { REQUIRE(bits(a) == bits(b)); }

template <int D>
void require_bit_identical(const ParticleSet<D>& a, const ParticleSet<D>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    require_bit_identical<D>(a.position[i], b.position[i]);
    require_bit_identical<D>(a.velocity[i], b.velocity[i]);
    if constexpr (D == 2) require_bit_identical(a.spin[i], b.spin[i]);
    else require_bit_identical<3>(a.spin[i], b.spin[i]);
    require_bit_identical(a.radius[i], b.radius[i]);
    require_bit_identical(a.mass[i], b.mass[i]);
    require_bit_identical(a.inertia[i], b.inertia[i]);
  }
}

template <int D>
std::string state_bytes(int n = 6) {
  const Box<D> box = test_box<D>();
  CheckpointWriter out;
  out.put_f64("time", 123.5);
  save_box(out, box);
  save_particles(out, test_particles<D>(box, n));
  return out.bytes();
}

// The same FNV-1a 64 the format specifies, so that tests can forge a valid checksum and reach the
// section parser with hostile content (as a fuzzer that knows the format would).
std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

void put_le(std::string& s, std::size_t at, std::uint64_t value, int n) {
  for (int k = 0; k < n; ++k) s[at + k] = static_cast<char>((value >> (8 * k)) & 0xffu);
}

// Fixes the declared length and checksum after a tampering.
void reseal(std::string& s) {
  put_le(s, 22, s.size(), 8);
  put_le(s, s.size() - 8, fnv1a64(std::string_view(s).substr(0, s.size() - 8)), 8);
}

} // namespace

TEMPLATE_TEST_CASE_SIG("particles and box survive a checkpoint bit for bit", "[io][checkpoint]", ((int D), D), 2, 3) {
  const Box<D> box = test_box<D>();
  const ParticleSet<D> particles = test_particles<D>(box, 40);
  CheckpointWriter out;
  save_particles(out, particles);
  save_box(out, box);
  ScratchDir dir;
  out.write(dir / "state.ckpt");
  const CheckpointReader in = CheckpointReader::read(dir / "state.ckpt");
  REQUIRE(in.source() == (dir / "state.ckpt").string());

  ParticleSet<D> restored;
  load_particles(in, restored);
  require_bit_identical(particles, restored);
  const Box<D> box2 = load_box<D>(in);
  require_bit_identical<D>(box.lengths(), box2.lengths());
  require_bit_identical(box.shear_rate(), box2.shear_rate());
  require_bit_identical(box.offset(), box2.offset());
  // Saving the restored state gives the same bytes: nothing was normalised on the way.
  CheckpointWriter again;
  save_particles(again, restored);
  save_box(again, box2);
  REQUIRE(again.bytes() == out.bytes());
}

TEMPLATE_TEST_CASE_SIG("an empty particle set round-trips", "[io][checkpoint]", ((int D), D), 2, 3) {
  CheckpointWriter out;
  save_particles(out, ParticleSet<D>{});
  ParticleSet<D> restored = test_particles<D>(test_box<D>(), 3);
  load_particles(CheckpointReader::from_bytes(out.bytes(), "mem"), restored);
  REQUIRE(restored.empty());
}

TEST_CASE("every section type round-trips and is looked up by name and type", "[io][checkpoint]") {
  CheckpointWriter out;
  const std::vector<std::uint64_t> counts = {0, 1, 0xffffffffffffffffull};
  const std::vector<double> xs = {-0.0, 1e-310, INFINITY};
  const std::vector<std::byte> raw = {std::byte{0}, std::byte{0xff}, std::byte{'\n'}};
  out.put_u64("step", 0x0123456789abcdefull);
  out.put_f64("time", 0.1);
  out.put_u64s("counts", counts);
  out.put_f64s("xs", xs);
  out.put_bytes("raw", raw);
  out.put_string("case", "[flow]\nshear_rate = 1\n");
  out.put_f64s("empty", {});
  const auto in = CheckpointReader::from_bytes(out.bytes(), "mem.ckpt");
  REQUIRE(in.get_u64("step") == 0x0123456789abcdefull);
  REQUIRE(bits(in.get_f64("time")) == bits(0.1));
  REQUIRE(in.get_u64s("counts") == counts);
  const auto xs2 = in.get_f64s("xs");
  REQUIRE(xs2.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) REQUIRE(bits(xs2[i]) == bits(xs[i]));
  REQUIRE(in.get_bytes("raw") == raw);
  REQUIRE(in.get_string("case") == "[flow]\nshear_rate = 1\n");
  REQUIRE(in.get_f64s("empty").empty());
  REQUIRE(in.has("xs"));
  REQUIRE_FALSE(in.has("x"));
  REQUIRE(in.names() == std::vector<std::string>{"case", "counts", "empty", "raw", "step", "time", "xs"});
  REQUIRE_THROWS_WITH(in.get_u64("missing"), "mem.ckpt: missing section missing");
  REQUIRE_THROWS_WITH(in.get_u64("time"), "mem.ckpt: section time has type f64, expected u64");
  REQUIRE_THROWS_WITH(in.get_f64s("counts"), "mem.ckpt: section counts has type u64[], expected f64[]");
}

TEST_CASE("the writer rejects duplicate and unusable section names", "[io][checkpoint]") {
  CheckpointWriter out;
  out.put_u64("a", 1);
  REQUIRE_THROWS_AS(out.put_f64("a", 1.0), std::logic_error);
  REQUIRE_THROWS_AS(out.put_u64("", 1), std::logic_error);
  REQUIRE_THROWS_AS(out.put_u64(std::string(256, 'n'), 1), std::logic_error);
  out.put_u64(std::string(255, 'n'), 1);
  REQUIRE(CheckpointReader::from_bytes(out.bytes(), "mem").has(std::string(255, 'n')));
}

TEST_CASE("the format is little-endian with the documented header", "[io][checkpoint]") {
  CheckpointWriter out;
  out.put_u64("n", 0x0102030405060708ull);
  const std::string b = out.bytes();
  REQUIRE(b.substr(0, 18) == "BAGNOLD-CHECKPOINT");
  REQUIRE(b.substr(18, 4) == std::string("\x01\x00\x00\x00", 4));
  REQUIRE(static_cast<unsigned char>(b[22]) == b.size()); // total length, low byte first
  // name length (u32) "n", type tag u64 = 1, payload length 8, payload
  REQUIRE(b.substr(30, 4 + 1 + 1 + 8) == std::string("\x01\x00\x00\x00n\x01\x08\x00\x00\x00\x00\x00\x00\x00", 14));
  REQUIRE(b.substr(44, 8) == "\x08\x07\x06\x05\x04\x03\x02\x01");
  REQUIRE(b.size() == 44 + 8 + 8);
}

TEST_CASE("a checkpoint cut at any length is reported as truncated, never a crash", "[io][checkpoint]") {
  const std::string full = state_bytes<3>();
  for (std::size_t n = 0; n < full.size(); ++n) {
    INFO("length " << n);
    REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(full.substr(0, n), "cut.ckpt"),
                        Catch::StartsWith("cut.ckpt: truncated at byte " + std::to_string(n)));
  }
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(full + "x", "long.ckpt"),
                      Catch::Contains("1 unexpected bytes after the end"));
}

TEST_CASE("a flipped byte anywhere is detected", "[io][checkpoint]") {
  const std::string full = state_bytes<2>();
  for (std::size_t i = 0; i < full.size(); ++i) {
    for (unsigned char mask : {0x01u, 0x80u, 0xffu}) {
      std::string bad = full;
      bad[i] = static_cast<char>(static_cast<unsigned char>(bad[i]) ^ mask);
      INFO("byte " << i << " mask " << int(mask));
      REQUIRE_THROWS_AS(CheckpointReader::from_bytes(bad, "flip.ckpt"), InputError);
    }
  }
  std::string bad = full;
  bad[full.size() / 2] ^= 0x10;
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(bad, "flip.ckpt"), "flip.ckpt: checksum mismatch (file corrupted)");
}

TEST_CASE("wrong magic and unsupported versions are named", "[io][checkpoint]") {
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes("hello, world: this is not it", "a.txt"),
                      "a.txt: not a bagnold checkpoint (bad magic)");
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes("x", "a.txt"), "a.txt: not a bagnold checkpoint (bad magic)");
  std::string v2 = state_bytes<3>();
  v2[18] = 2;
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(v2, "v2.ckpt"),
                      "v2.ckpt: unsupported checkpoint version 2 (this build reads 1)");
  ScratchDir dir;
  REQUIRE_THROWS_WITH(CheckpointReader::read(dir / "none.ckpt"), Catch::Contains((dir / "none.ckpt").string()));
}

TEST_CASE("a state of the other dimension is refused", "[io][checkpoint]") {
  const auto in3 = CheckpointReader::from_bytes(state_bytes<3>(), "s3.ckpt");
  ParticleSet<2> p2;
  REQUIRE_THROWS_WITH(load_particles(in3, p2), "s3.ckpt: checkpoint holds a 3D state, this run is 2D");
  REQUIRE_THROWS_WITH(load_box<2>(in3), "s3.ckpt: checkpoint holds a 3D state, this run is 2D");
  const auto in2 = CheckpointReader::from_bytes(state_bytes<2>(), "s2.ckpt");
  ParticleSet<3> p3;
  REQUIRE_THROWS_WITH(load_particles(in2, p3), "s2.ckpt: checkpoint holds a 2D state, this run is 3D");
  REQUIRE_THROWS_WITH(load_box<3>(in2), "s2.ckpt: checkpoint holds a 2D state, this run is 3D");
}

TEST_CASE("inconsistent particle arrays are refused and leave the set untouched", "[io][checkpoint]") {
  const Box<3> box = test_box<3>();
  const ParticleSet<3> p = test_particles<3>(box, 4);
  CheckpointWriter out;
  out.put_u64("particles.dimension", 3);
  out.put_u64("particles.count", 5); // says 5, arrays hold 4
  out.put_f64s("particles.position", std::vector<double>(12, 0.0));
  const auto in = CheckpointReader::from_bytes(out.bytes(), "bad.ckpt");
  ParticleSet<3> target = p;
  REQUIRE_THROWS_WITH(load_particles(in, target),
                      "bad.ckpt: section particles.position has length 12 values, expected 5 particles x 3");
  require_bit_identical(target, p);

  CheckpointWriter huge; // a count so large that count * 3 would overflow
  huge.put_u64("particles.dimension", 3);
  huge.put_u64("particles.count", 0x6000000000000000ull);
  huge.put_f64s("particles.position", std::vector<double>(0));
  REQUIRE_THROWS_AS(load_particles(CheckpointReader::from_bytes(huge.bytes(), "huge"), target), InputError);

  CheckpointWriter partial;
  partial.put_u64("particles.dimension", 3);
  REQUIRE_THROWS_WITH(load_particles(CheckpointReader::from_bytes(partial.bytes(), "p.ckpt"), target),
                      "p.ckpt: missing section particles.count");

  CheckpointWriter bad_box;
  bad_box.put_u64("box.dimension", 3);
  bad_box.put_f64s("box.lengths", std::vector<double>{1.0, -2.0, 1.0});
  bad_box.put_f64("box.shear_rate", 0.0);
  bad_box.put_f64("box.offset", 0.0);
  REQUIRE_THROWS_WITH(load_box<3>(CheckpointReader::from_bytes(bad_box.bytes(), "b.ckpt")),
                      Catch::StartsWith("b.ckpt: box.Ly = -2"));
}

TEST_CASE("hostile section layouts behind a valid checksum are refused cleanly", "[io][checkpoint]") {
  CheckpointWriter out;
  out.put_f64s("x", std::vector<double>{1.0, 2.0});
  const std::string good = out.bytes();
  // Layout: header 30 bytes; name length at 30, name at 34, tag at 35, payload length at 36.
  auto tampered = [&](std::size_t at, std::uint64_t value, int n) {
    std::string s = good;
    put_le(s, at, value, n);
    reseal(s);
    return s;
  };
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(tampered(36, 0xffffffffffffff00ull, 8), "h"),
                      Catch::Contains("malformed section at byte 30"));
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(tampered(30, 0xffffffffu, 4), "h"), Catch::Contains("name length"));
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(tampered(30, 0, 4), "h"), Catch::Contains("name length 0"));
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(tampered(35, 99, 1), "h"), "h: section x has unknown type tag 99");
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(tampered(36, 24, 8), "h"), Catch::Contains("malformed section"));
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(tampered(35, 2, 1), "h"), "h: section x has length 16, expected 8");
  std::string short_length = good; // declared shorter than any checkpoint (reseal would undo this)
  put_le(short_length, 22, 10, 8);
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(short_length, "h"), Catch::Contains("declared length 10"));
  std::string odd = good; // an array whose length is not a whole number of values
  odd.insert(odd.size() - 8, "abc");
  put_le(odd, 36, 19, 8);
  reseal(odd);
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(odd, "h"), "h: section x has length 19, expected a multiple of 8");
  CheckpointWriter dup;
  dup.put_u64("a", 1);
  std::string twice = dup.bytes();
  const std::string section = twice.substr(30, twice.size() - 38);
  twice.insert(twice.size() - 8, section);
  reseal(twice);
  REQUIRE_THROWS_WITH(CheckpointReader::from_bytes(twice, "h"), "h: duplicate section a");
}

TEST_CASE("random corruption behind a valid checksum never crashes the reader", "[io][checkpoint]") {
  const std::string good = state_bytes<3>(3);
  std::mt19937_64 rng(77);
  int parsed = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string s = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = 30 + rng() % (s.size() - 38); // inside the sections
      switch (rng() % 3) {
      case 0:
        s[at] = static_cast<char>(rng());
        break;
      case 1:
        s.erase(at, 1 + rng() % 16);
        break;
      default:
        s.insert(at, std::string(1 + rng() % 16, static_cast<char>(rng())));
        break;
      }
      if (s.size() < 38) s.resize(38, '\0');
    }
    reseal(s);
    try {
      const auto in = CheckpointReader::from_bytes(s, "fuzz");
      ++parsed;
      ParticleSet<3> p;
      load_particles(in, p);
      (void)load_box<3>(in);
    } catch (const InputError&) {
      // refused with a message: the only acceptable failure
    }
  }
  REQUIRE(parsed > 0); // some mutations only touch payloads and must still parse
}

TEST_CASE("the generator's state survives a checkpoint and the sequence continues identically", "[checkpoint]") {
  Random rng(99, 3);
  for (int k = 0; k < 17; ++k) rng.uniform();
  rng.normal(); // leaves the second value of the pair cached
  CheckpointWriter out;
  save_random(out, rng);
  const auto in = CheckpointReader::from_bytes(out.bytes(), "test");
  Random restored(1);
  load_random(in, restored);
  CHECK(restored.state() == rng.state());
  for (int k = 0; k < 100; ++k) CHECK(restored.normal() == rng.normal());

  CheckpointWriter zero;
  const std::uint64_t words[4] = {0, 0, 0, 0};
  zero.put_u64s("random.state", words);
  zero.put_u64("random.has_cached_normal", 0);
  zero.put_f64("random.cached_normal", 0.0);
  REQUIRE_THROWS_AS(load_random(CheckpointReader::from_bytes(zero.bytes(), "test"), restored), InputError);
}
