#include "common/io/snapshot.hpp"

#include <array>
#include <cmath>
#include <iterator>

#include <fmt/format.h>

#include "common/io/atomic_file.hpp"

namespace bagnold {

namespace {

using Triple = std::array<double, 3>;

template <int D>
Triple as_triple(const Vec<D>& v) {
  if constexpr (D == 2) return {v.x(), v.y(), 0.0};
  else return {v.x(), v.y(), v.z()};
}

// A 2D spin is the z-component of a 3D angular velocity.
inline Triple angular_triple(double w) { return {0.0, 0.0, w}; }
inline Triple angular_triple(const Eigen::Vector3d& w) { return {w.x(), w.y(), w.z()}; }

// Box lengths as seen by 3D viewers: a 2D box is one unit thick.
template <int D>
Triple box_triple(const Box<D>& box) {
  if constexpr (D == 2) return {box.length(0), box.length(1), 1.0};
  else return {box.length(0), box.length(1), box.length(2)};
}

// Shortest round-trip text; NaN always as "nan" (fmt would write "-nan" for a negative one).
void put(std::string& out, double x) {
  if (std::isnan(x)) out += "nan";
  else fmt::format_to(std::back_inserter(out), "{}", x);
}

void put(std::string& out, const Triple& t, char sep = ' ') {
  put(out, t[0]);
  out += sep;
  put(out, t[1]);
  out += sep;
  put(out, t[2]);
}

template <int D>
void put_extxyz_comment(std::string& out, const Box<D>& box, double time) {
  const Triple L = box_triple(box);
  out += "Lattice=\"";
  put(out, L[0]);
  out += " 0 0 0 ";
  put(out, L[1]);
  out += " 0 0 0 ";
  put(out, L[2]);
  out += "\" Origin=\"";
  put(out, Triple{-0.5 * L[0], -0.5 * L[1], -0.5 * L[2]});
  out += "\" Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3 Time=";
  put(out, time);
  out += D == 2 ? " pbc=\"T T F\"" : " pbc=\"T T T\"";
  out += " LE_offset=";
  put(out, box.offset());
  out += " shear_rate=";
  put(out, box.shear_rate());
  out += '\n';
}

void put_vtk_field_data(std::string& out, double time, double offset, double shear_rate) {
  out += "FIELD FieldData 3\n";
  const std::array<std::pair<const char*, double>, 3> fields{
      {{"TIME", time}, {"LE_offset", offset}, {"shear_rate", shear_rate}}};
  for (const auto& [name, value] : fields) {
    fmt::format_to(std::back_inserter(out), "{} 1 1 double\n", name);
    put(out, value);
    out += '\n';
  }
}

void put_vtk_scalars(std::string& out, const char* name, const std::vector<double>& values) {
  fmt::format_to(std::back_inserter(out), "SCALARS {} double 1\nLOOKUP_TABLE default\n", name);
  for (double x : values) {
    put(out, x);
    out += '\n';
  }
}

template <typename Get>
void put_vtk_vectors(std::string& out, const char* name, std::size_t n, Get triple_of) {
  fmt::format_to(std::back_inserter(out), "VECTORS {} double\n", name);
  for (std::size_t i = 0; i < n; ++i) {
    put(out, triple_of(i));
    out += '\n';
  }
}

} // namespace

template <int D>
std::string extxyz_frame(const ParticleSet<D>& p, const Box<D>& box, double time) {
  std::string out;
  out.reserve(64 * (p.size() + 4));
  fmt::format_to(std::back_inserter(out), "{}\n", p.size());
  put_extxyz_comment(out, box, time);
  for (std::size_t i = 0; i < p.size(); ++i) {
    out += "P ";
    put(out, as_triple<D>(p.position[i]));
    out += ' ';
    put(out, p.radius[i]);
    out += ' ';
    put(out, as_triple<D>(p.velocity[i]));
    out += ' ';
    put(out, angular_triple(p.spin[i]));
    out += '\n';
  }
  return out;
}

void append_extxyz(const std::filesystem::path& path, std::string_view frame) { append_to_file(path, frame); }

template <int D>
void write_extxyz(const std::filesystem::path& path, const ParticleSet<D>& p, const Box<D>& box, double time) {
  write_file_atomically(path, extxyz_frame(p, box, time));
}

template <int D>
std::string vtk_polydata(const ParticleSet<D>& p, const Box<D>& box, double time) {
  const std::size_t n = p.size();
  std::string out;
  out.reserve(96 * (n + 8));
  out += "# vtk DataFile Version 3.0\n";
  // The title line is free text (at most 256 characters).
  fmt::format_to(std::back_inserter(out), "bagnold {}D particles N={} time=", D, n);
  put(out, time);
  out += "\nASCII\nDATASET POLYDATA\n";
  put_vtk_field_data(out, time, box.offset(), box.shear_rate());
  fmt::format_to(std::back_inserter(out), "POINTS {} double\n", n);
  for (std::size_t i = 0; i < n; ++i) {
    put(out, as_triple<D>(p.position[i]));
    out += '\n';
  }
  // One single-point cell per particle so that ParaView draws (and glyphs) every point.
  fmt::format_to(std::back_inserter(out), "VERTICES {} {}\n", n, 2 * n);
  for (std::size_t i = 0; i < n; ++i) fmt::format_to(std::back_inserter(out), "1 {}\n", i);
  fmt::format_to(std::back_inserter(out), "POINT_DATA {}\n", n);
  put_vtk_scalars(out, "radius", p.radius);
  put_vtk_scalars(out, "mass", p.mass);
  put_vtk_vectors(out, "velocity", n, [&](std::size_t i) { return as_triple<D>(p.velocity[i]); });
  put_vtk_vectors(out, "omega", n, [&](std::size_t i) { return angular_triple(p.spin[i]); });
  return out;
}

template <int D>
void write_vtk(const std::filesystem::path& path, const ParticleSet<D>& p, const Box<D>& box, double time) {
  write_file_atomically(path, vtk_polydata(p, box, time));
}

template std::string extxyz_frame<2>(const ParticleSet<2>&, const Box<2>&, double);
template std::string extxyz_frame<3>(const ParticleSet<3>&, const Box<3>&, double);
template void write_extxyz<2>(const std::filesystem::path&, const ParticleSet<2>&, const Box<2>&, double);
template void write_extxyz<3>(const std::filesystem::path&, const ParticleSet<3>&, const Box<3>&, double);
template std::string vtk_polydata<2>(const ParticleSet<2>&, const Box<2>&, double);
template std::string vtk_polydata<3>(const ParticleSet<3>&, const Box<3>&, double);
template void write_vtk<2>(const std::filesystem::path&, const ParticleSet<2>&, const Box<2>&, double);
template void write_vtk<3>(const std::filesystem::path&, const ParticleSet<3>&, const Box<3>&, double);

} // namespace bagnold
