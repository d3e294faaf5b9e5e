#pragma once
// The small coupled bed of the simulation tests: 6 d x 6 d, three mobile layers under 5 d of
// water, fluid cells and slabs of d/10.

#include <bedload/simulation_config.hpp>

namespace bedload_test {

inline bedload::SimulationConfig small_config() {
  bedload::SimulationConfig c;
  const double d = c.diameter;
  c.length_x = c.length_y = 6 * d;
  c.layers = 3;
  c.water_depth = 5;
  c.dz = d / 10;
  return c;
}

}  // namespace bedload_test
