#pragma once
/// \file
/// \brief What a Simulation builds from its configuration: the bed, the DEM's and the fluid
/// column's parameters.

#include <bedload/analysis/rheology.hpp>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/system_parameters.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/simulation_config.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace bedload::detail {

/// \brief A bed filter that passes \p keep's choice on and sums the fixed grains' heights, in the
/// bed's order, over the whole bed.
template <class Keep>
struct FixedHeights {
  /// \brief The filter whose choice is passed on.
  Keep& keep;
  /// \brief Σ z of the fixed grains seen so far, m.
  double sum = 0.0;
  /// \brief Their number.
  std::size_t count = 0;
  /// \brief Whether every grain is kept.
  static constexpr bool every_grain = std::is_same_v<std::decay_t<Keep>, dem::KeepEveryGrain>;
  /// \brief Sum grain \p index's height if fixed, and keep it if \p keep does.
  bool operator()(std::int64_t index, const Vec3& centre, bool fixed) {
    if (fixed) sum += centre.z(), ++count;
    return keep(index, centre, fixed);
  }
};

/// \brief The bed of \p c, shifted so that z = 0 is exactly the mean height of the fixed grains'
/// centres.
/// \p keep(index, centre, fixed) chooses the grains kept (dem::build_bed()'s filter): every
/// grain is seen, so the mean height of the fixed grains is the whole bed's.
template <class Keep = dem::KeepEveryGrain>
dem::ParticleStore make_bed(const SimulationConfig& c, Keep&& keep = {}) {
  FixedHeights<Keep> heights{keep};
  dem::ParticleStore p = dem::build_bed(c.bed_parameters(), heights);
  const double mean = heights.sum / static_cast<double>(heights.count);
  for (double& z : p.position.z)
    z -= mean;
  return p;
}

/// \brief The DEM's parameters of \p c: its time step, sort, skin, floor and side walls.
inline dem::SystemParameters dem_parameters(const SimulationConfig& c) {
  dem::SystemParameters sp;
  sp.time_step = c.time_step;
  sp.steps_per_contact = c.steps_per_contact;
  sp.sort_interval = c.sort_interval;
  sp.skin = c.resolved_skin();
  if (c.floor != BedFloor::none) {
    sp.floor = {.enabled = true,
                .height = 0.0,
                .mass_factor = c.floor == BedFloor::wall_half_mass ? 0.5 : 1.0};
  }
  sp.side_walls.mass_factor = c.side_walls == SideWalls::walls_half_mass ? 0.5 : 1.0;
  return sp;
}

/// \brief The fluid column's parameters of \p c, its side walls' friction included.
inline fluid::ColumnParameters column_parameters(const SimulationConfig& c) {
  fluid::ColumnParameters cp;
  cp.height = c.surface_height();
  cp.cell_size = c.dz;
  cp.fluid = c.fluid;
  cp.slope = c.slope;
  cp.gravity = c.gravity;
  cp.grain_diameter = c.diameter;
  if (c.side_walls != SideWalls::none && c.side_wall_friction != 0) {
    cp.side_walls.width = c.length_y;
    cp.side_walls.law = c.side_wall_friction == 2 ? fluid::SideWallFriction::Law::yade
                                                  : fluid::SideWallFriction::Law::smooth;
  }
  return cp;
}

/// \brief The averaging grid of \p c: slabs aligned with the fluid cells, from below the
/// deepest fixed grain's reach (for \p kernel) to well above the free surface (saltating
/// grains may leave the water; ten largest diameters).
template <class Kernel>
averaging::SlabGrid make_grid(const SimulationConfig& c, const Kernel& kernel) {
  const fluid::Column<fluid::Laminar> probe(column_parameters(c));
  const double dz = probe.cell_size();
  const double d_max = c.largest_diameter();
  const double reach = kernel.reach(0.5 * d_max);
  const double below = (c.roughness + 0.5) * c.diameter + reach + c.diameter;
  const auto cells_below = static_cast<std::size_t>(std::ceil(below / dz));
  const auto cells_above = static_cast<std::size_t>(std::ceil((10.0 * d_max + reach) / dz));
  return averaging::SlabGrid(-static_cast<double>(cells_below) * dz, dz,
                             cells_below + probe.cells() + cells_above);
}

/// \brief Throws ParameterError unless the DEM time step \p dt resolves the lightest pair's
/// \p contact_time with SimulationConfig::min_steps_per_contact steps (a time step given by
/// \p c; a chosen one always does) and fits a coupling period. For a mixture the error names
/// the smallest grains, whose pairs set the contact time.
inline void check_time_step(const SimulationConfig& c, double contact_time, double dt) {
  const double steps = contact_time / dt;
  const double least = SimulationConfig::min_steps_per_contact;
  if (c.time_step > 0.0 && steps < least) {
    throw_parameter_error(
        "time_step", c.time_step,
        "<= contact time / " + format_value(least) + " = " + format_value(contact_time / least) +
            " s (this step gives " + format_value(steps) + " steps per contact of " +
            format_value(contact_time) + " s" +
            (c.polydisperse() ? std::string(", the lightest pair's: the mixture's smallest grains")
                              : std::string()) +
            "; the least is " + format_value(least) + ")");
  }
  if (dt > c.coupling_period) {
    throw_parameter_error("coupling_period", c.coupling_period,
                          ">= the DEM time step " + format_value(dt) + " s");
  }
}

/// \brief The fluid \p column on the averaging \p grid (its bottom cell is slab
/// \p first_fluid_slab): three blocks of grid.size() values, per slab the fluid velocity at its
/// centre, then the viscous and the Reynolds stress (each the mean of the slab's two faces), all
/// 0 outside the fluid.
template <class Column>
std::vector<double> fluid_on_grid(const Column& column, const averaging::SlabGrid& grid,
                                  std::size_t first_fluid_slab) {
  const std::size_t n = grid.size();
  std::vector<double> f(3 * n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double z = grid.centre(k);
    if (z < 0.0 || z > column.height()) continue;
    const std::size_t cell = k - first_fluid_slab;
    f[k] = column.velocity_at(z);
    f[n + k] = 0.5 * (column.viscous_stress(cell) + column.viscous_stress(cell + 1));
    f[2 * n + k] = 0.5 * (column.reynolds_stress(cell) + column.reynolds_stress(cell + 1));
  }
  return f;
}

/// \brief What analysis::analyse needs to know of a run of \p c whose grains have the diameter
/// \p diameter: the densities, g, the slope, the wall at z = 0 and the free surface.
inline analysis::RheologySettings rheology_settings(const SimulationConfig& c, double diameter) {
  analysis::RheologySettings s;
  s.diameter = diameter;
  s.particle_density = c.particle_density;
  s.fluid_density = c.fluid.density;
  s.gravity = c.gravity;
  s.slope = c.slope;
  s.fluid_bottom = 0.0;
  s.surface_height = c.surface_height();
  return s;
}

}  // namespace bedload::detail
