#pragma once
/// \file
/// \brief What a Simulation builds from its configuration: the bed, the DEM's and the fluid
/// column's parameters.

#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/system_parameters.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/simulation_config.hpp>
#include <cstddef>

namespace bedload::detail {

/// \brief The bed of \p c, shifted so that z = 0 is exactly the mean height of the fixed grains'
/// centres.
inline dem::ParticleStore make_bed(const SimulationConfig& c) {
  dem::ParticleStore p = dem::build_bed(c.bed_parameters());
  double mean = 0.0;
  std::size_t fixed = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) mean += p.position.z[i], ++fixed;
  }
  mean /= static_cast<double>(fixed);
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

}  // namespace bedload::detail
