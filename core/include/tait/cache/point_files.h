// Particle files for and from other tools: binary PLY, legacy VTK polydata and XYZ text.
// Export writes every cache attribute; import accepts what other solvers write (positions at
// least, velocity, density, pressure and id when present).
#pragma once

#include <string>

#include "tait/cache/frame.h"

namespace tait::cache {

/// Writes binary little-endian PLY: x y z (float), vx vy vz, rho, p (float), id (int).
void write_ply(const std::string& path, const ParticleFrame& frame);
/// Writes legacy VTK (version 3.0, BINARY, POLYDATA with one VERTICES cell per point) with
/// point data v, rho, p and id.
void write_vtk(const std::string& path, const ParticleFrame& frame);
/// Writes by extension (.ply or .vtk); throws InputError for another extension.
void write_point_file(const std::string& path, const ParticleFrame& frame);

/// Reads a PLY (ascii or binary, either endianness), legacy VTK (ascii or binary POLYDATA or
/// UNSTRUCTURED_GRID) or XYZ (one "x y z" per line, '#' comments) point file. Attributes the
/// file lacks are left empty (velocity, density, pressure) or numbered 0..n-1 (id).
/// Writers throw RunError when the file cannot be written.
/// Metadata is zero except what the file carries. Throws InputError naming the file and the
/// line, element or property at fault.
ParticleFrame read_point_file(const std::string& path);

} // namespace tait::cache
