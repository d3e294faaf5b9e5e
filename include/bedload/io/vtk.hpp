#pragma once
/// \file
/// \brief Particle snapshots as legacy VTK files for ParaView.

#include <bedload/core/error.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace bedload::io {

/// \brief Write the grains as a legacy-format VTK POLYDATA file (points with radius, velocity,
/// angular velocity, fixed flag and id), atomically: to a temporary file renamed into place.
/// The header records the simulated time and the seed of the run.
inline void write_vtk(const std::filesystem::path& path, const dem::ParticleStore& p, double time,
                      std::uint64_t seed) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw Error("bedload: cannot write '" + tmp.string() + "'");
    out.precision(10);
    out << "# vtk DataFile Version 3.0\nbedload grains t=" << time << " s seed=" << seed
        << "\nASCII\nDATASET POLYDATA\nPOINTS " << p.size() << " double\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      out << p.position.x[i] << ' ' << p.position.y[i] << ' ' << p.position.z[i] << '\n';
    }
    out << "VERTICES " << p.size() << ' ' << 2 * p.size() << '\n';
    for (std::size_t i = 0; i < p.size(); ++i)
      out << "1 " << i << '\n';
    out << "POINT_DATA " << p.size() << "\nSCALARS radius double 1\nLOOKUP_TABLE default\n";
    for (double r : p.radius)
      out << r << '\n';
    out << "SCALARS fixed int 1\nLOOKUP_TABLE default\n";
    for (auto f : p.fixed)
      out << static_cast<int>(f) << '\n';
    out << "SCALARS id long 1\nLOOKUP_TABLE default\n";
    for (auto id : p.id)
      out << id << '\n';
    out << "VECTORS velocity double\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      out << p.velocity.x[i] << ' ' << p.velocity.y[i] << ' ' << p.velocity.z[i] << '\n';
    }
    out << "VECTORS angular_velocity double\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      out << p.angular_velocity.x[i] << ' ' << p.angular_velocity.y[i] << ' '
          << p.angular_velocity.z[i] << '\n';
    }
    if (!out) throw Error("bedload: writing '" + tmp.string() + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw Error("bedload: cannot rename '" + tmp.string() + "' to '" + path.string() +
                "': " + ec.message());
}

}  // namespace bedload::io
