#pragma once
// Particle snapshots for visualisation: extended XYZ (OVITO, ASE) and legacy ASCII VTK (ParaView).
//
// Both carry full precision (shortest round-trip decimal of every double), so a snapshot can also
// be read back for analysis. Positions are as stored: in the box centred on the origin,
// [-L/2, L/2) in every direction. 2D states are written as 3D with z = 0 (z components of
// positions and velocities 0, angular velocity (0, 0, omega)).
#include <filesystem>
#include <string>
#include <string_view>

#include "common/box.hpp"
#include "common/particles.hpp"

namespace bagnold {

// One extended-XYZ frame:
//   line 1: N
//   line 2: Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="-Lx/2 -Ly/2 -Lz/2"
//           Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3 Time=t pbc="T T T"
//           LE_offset=offset shear_rate=g
//   N lines: P x y z radius vx vy vz wx wy wz
// In 2D, Lz is written as 1 and pbc="T T F". Every particle has species "P" (one material).
template <int D>
[[nodiscard]] std::string extxyz_frame(const ParticleSet<D>& particles, const Box<D>& box, double time);

// Appends a frame to a trajectory file (creating it). Appending, not atomic rewriting, because a
// trajectory grows by one frame at a time and rewriting it whole would cost O(frames^2); a crash
// can at worst leave the last frame incomplete, which OVITO reports and skips.
void append_extxyz(const std::filesystem::path& path, std::string_view frame);

// Writes a file holding this single frame, atomically.
template <int D>
void write_extxyz(const std::filesystem::path& path, const ParticleSet<D>& particles, const Box<D>& box, double time);

// Legacy ASCII VTK polydata: POINTS (x, y, z), one VERTICES cell per particle, and POINT_DATA with
// SCALARS radius, SCALARS mass, VECTORS velocity, VECTORS omega. Time, Lees-Edwards offset and
// shear rate travel as whole-dataset FIELD arrays TIME, LE_offset, shear_rate.
template <int D>
[[nodiscard]] std::string vtk_polydata(const ParticleSet<D>& particles, const Box<D>& box, double time);

// Writes vtk_polydata atomically (one file per snapshot).
template <int D>
void write_vtk(const std::filesystem::path& path, const ParticleSet<D>& particles, const Box<D>& box, double time);

} // namespace bagnold
