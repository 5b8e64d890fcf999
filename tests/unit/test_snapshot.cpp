#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <fmt/format.h>

#include "common/box.hpp"
#include "common/errors.hpp"
#include "common/io/atomic_file.hpp"
#include "common/io/snapshot.hpp"
#include "common/particles.hpp"
#include "tests/support/scratch_dir.hpp"
#include "tests/support/test_random.hpp"

using namespace bagnold;
namespace fs = std::filesystem;

namespace {

using test::ScratchDir;

template <int D>
Vec<D> test_lengths() {
  Vec<D> L;
  L[0] = 7.3;
  L[1] = 5.1;
  if constexpr (D == 3) L[2] = 6.2;
  return L;
}

template <int D>
Box<D> test_box() {
  Box<D> box(test_lengths<D>(), 1.3);
  box.advance_offset(0.77); // a non-trivial Lees-Edwards offset
  return box;
}

template <int D>
ParticleSet<D> test_particles(const Box<D>& box, int n) {
  test::TestRandom rng(21);
  ParticleSet<D> p;
  for (int i = 0; i < n; ++i) {
    p.add(rng.in_box<D>(box.lengths()), rng.in_box<D>(box.lengths()), rng.uniform(0.4, 0.6), 1.0);
    if constexpr (D == 2) p.spin[i] = rng.uniform(-2, 2);
    else p.spin[i] = Eigen::Vector3d(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
  }
  return p;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

double to_double(const std::string& s) {
  double x = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
  REQUIRE(ec == std::errc());
  REQUIRE(end == s.data() + s.size());
  return x;
}

std::vector<double> to_doubles(const std::string& s) {
  std::vector<double> out;
  for (const auto& w : split_words(s)) out.push_back(to_double(w));
  return out;
}

// key=value and key="quoted value" pairs of an extended-XYZ comment line.
std::map<std::string, std::string> parse_comment_line(const std::string& line) {
  std::map<std::string, std::string> kv;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && line[i] == ' ') ++i;
    if (i >= line.size()) break;
    const std::size_t eq = line.find('=', i);
    REQUIRE(eq != std::string::npos);
    const std::string key = line.substr(i, eq - i);
    std::string value;
    i = eq + 1;
    if (i < line.size() && line[i] == '"') {
      const std::size_t close = line.find('"', i + 1);
      REQUIRE(close != std::string::npos);
      value = line.substr(i + 1, close - i - 1);
      i = close + 1;
    } else {
      const std::size_t end = std::min(line.find(' ', i), line.size());
      value = line.substr(i, end - i);
      i = end;
    }
    REQUIRE(kv.emplace(key, value).second);
  }
  return kv;
}

template <int D>
std::vector<double> padded(const Vec<D>& v) {
  if constexpr (D == 2) return {v.x(), v.y(), 0.0};
  else return {v.x(), v.y(), v.z()};
}

inline std::vector<double> padded_spin(double w) { return {0.0, 0.0, w}; }
inline std::vector<double> padded_spin(const Eigen::Vector3d& w) { return {w.x(), w.y(), w.z()}; }

} // namespace

TEMPLATE_TEST_CASE_SIG("the extxyz header line describes box, columns, time and Lees-Edwards state", "[io][snapshot]",
                       ((int D), D), 2, 3) {
  const Box<D> box = test_box<D>();
  const ParticleSet<D> p = test_particles<D>(box, 17);
  const double time = 12.375;
  const auto lines = split_lines(extxyz_frame(p, box, time));
  REQUIRE(lines.size() == p.size() + 2);
  REQUIRE(lines[0] == "17");
  const auto kv = parse_comment_line(lines[1]);
  const double Lz = D == 3 ? box.length(2) : 1.0;
  REQUIRE(to_doubles(kv.at("Lattice")) == std::vector<double>{box.length(0), 0, 0, 0, box.length(1), 0, 0, 0, Lz});
  REQUIRE(to_doubles(kv.at("Origin")) == std::vector<double>{-0.5 * box.length(0), -0.5 * box.length(1), -0.5 * Lz});
  REQUIRE(kv.at("Properties") == "species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3");
  REQUIRE(to_double(kv.at("Time")) == time);
  REQUIRE(kv.at("pbc") == (D == 3 ? "T T T" : "T T F"));
  REQUIRE(to_double(kv.at("LE_offset")) == box.offset());
  REQUIRE(to_double(kv.at("shear_rate")) == box.shear_rate());
}

TEMPLATE_TEST_CASE_SIG("extxyz particle lines have 11 columns whose values read back exactly", "[io][snapshot]",
                       ((int D), D), 2, 3) {
  const Box<D> box = test_box<D>();
  const ParticleSet<D> p = test_particles<D>(box, 25);
  const auto lines = split_lines(extxyz_frame(p, box, 0.5));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto words = split_words(lines[i + 2]);
    REQUIRE(words.size() == 11); // species + pos(3) + radius + velo(3) + omega(3)
    REQUIRE(words[0] == "P");
    std::vector<double> values;
    for (std::size_t k = 1; k < words.size(); ++k) values.push_back(to_double(words[k]));
    std::vector<double> expected = padded<D>(p.position[i]);
    expected.push_back(p.radius[i]);
    for (double v : padded<D>(p.velocity[i])) expected.push_back(v);
    for (double w : padded_spin(p.spin[i])) expected.push_back(w);
    REQUIRE(values == expected);
  }
}

TEMPLATE_TEST_CASE_SIG("extxyz frames append into a trajectory, a single frame is written atomically", "[io][snapshot]",
                       ((int D), D), 2, 3) {
  ScratchDir dir;
  const Box<D> box = test_box<D>();
  const ParticleSet<D> p = test_particles<D>(box, 5);
  const std::string a = extxyz_frame(p, box, 1.0);
  const std::string b = extxyz_frame(p, box, 2.0);
  append_extxyz(dir / "traj.xyz", a);
  append_extxyz(dir / "traj.xyz", b);
  REQUIRE(read_file(dir / "traj.xyz") == a + b);
  write_extxyz(dir / "frame.xyz", p, box, 1.0);
  REQUIRE(read_file(dir / "frame.xyz") == a);
  REQUIRE_THROWS_AS(write_extxyz(dir / "missing" / "frame.xyz", p, box, 1.0), InputError);
}

TEMPLATE_TEST_CASE_SIG("VTK polydata has the legacy header, every point and the data sections", "[io][snapshot]",
                       ((int D), D), 2, 3) {
  const Box<D> box = test_box<D>();
  const ParticleSet<D> p = test_particles<D>(box, 9);
  const std::string vtk = vtk_polydata(p, box, 3.25);
  const auto lines = split_lines(vtk);
  REQUIRE(lines[0] == "# vtk DataFile Version 3.0");
  REQUIRE(lines[2] == "ASCII");
  REQUIRE(lines[3] == "DATASET POLYDATA");
  auto find = [&](const std::string& header) {
    const auto it = std::find(lines.begin(), lines.end(), header);
    INFO(header);
    REQUIRE(it != lines.end());
    return static_cast<std::size_t>(it - lines.begin());
  };
  const std::size_t time_at = find("TIME 1 1 double");
  REQUIRE(to_double(lines[time_at + 1]) == 3.25);
  REQUIRE(to_double(lines[find("LE_offset 1 1 double") + 1]) == box.offset());
  const std::size_t points = find("POINTS 9 double");
  for (std::size_t i = 0; i < p.size(); ++i) REQUIRE(to_doubles(lines[points + 1 + i]) == padded<D>(p.position[i]));
  const std::size_t vertices = find("VERTICES 9 18");
  REQUIRE(vertices == points + 1 + p.size());
  for (std::size_t i = 0; i < p.size(); ++i) REQUIRE(lines[vertices + 1 + i] == fmt::format("1 {}", i));
  const std::size_t point_data = find("POINT_DATA 9");
  const std::size_t radius = find("SCALARS radius double 1");
  const std::size_t mass = find("SCALARS mass double 1");
  const std::size_t velocity = find("VECTORS velocity double");
  const std::size_t omega = find("VECTORS omega double");
  REQUIRE(point_data < radius);
  REQUIRE(lines[radius + 1] == "LOOKUP_TABLE default");
  REQUIRE(mass == radius + 2 + p.size());
  REQUIRE(velocity == mass + 2 + p.size());
  REQUIRE(omega == velocity + 1 + p.size());
  REQUIRE(lines.size() == omega + 1 + p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE(to_double(lines[radius + 2 + i]) == p.radius[i]);
    REQUIRE(to_double(lines[mass + 2 + i]) == p.mass[i]);
    REQUIRE(to_doubles(lines[velocity + 1 + i]) == padded<D>(p.velocity[i]));
    REQUIRE(to_doubles(lines[omega + 1 + i]) == padded_spin(p.spin[i]));
  }
  ScratchDir dir;
  write_vtk(dir / "snap.vtk", p, box, 3.25);
  REQUIRE(read_file(dir / "snap.vtk") == vtk);
}

TEST_CASE("snapshots of an empty particle set are well formed", "[io][snapshot]") {
  const Box<3> box(Vec<3>(2.0, 2.0, 2.0));
  const ParticleSet<3> empty;
  REQUIRE(split_lines(extxyz_frame(empty, box, 0.0)).size() == 2);
  const auto lines = split_lines(vtk_polydata(empty, box, 0.0));
  REQUIRE(std::find(lines.begin(), lines.end(), "POINTS 0 double") != lines.end());
  REQUIRE(std::find(lines.begin(), lines.end(), "VERTICES 0 0") != lines.end());
}
