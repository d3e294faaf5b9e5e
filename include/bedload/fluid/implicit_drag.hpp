#pragma once
/// \file
/// \brief The drag sink of the fluid column in Yade HydroForceEngine's implicit form.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace bedload::fluid {

/// \brief A column sink linear in the fluid velocity, explicit + implicit · u per cell (the two
/// arguments of Column::advance), N/m³.
struct LinearSink {
  /// \brief The part independent of u, N/m³.
  std::vector<double> explicit_part;
  /// \brief The coefficient of u, kg/(m³ s), ≥ 0.
  std::vector<double> implicit_coefficient;
};

/// \brief Yade's implicit drag sink ρ_f τ (u − v_p) per cell.
///
/// \p drag is the drag per volume the grains of each cell received (N/m³), \p fluid_velocity
/// the fluid velocity they saw, \p grain_velocity the cell's grain velocity v_p (m/s). The
/// relaxation rate τ = drag / (ρ_f max(|u − v_p|, 10⁻⁵ m/s)) is kept within [0, 1/(10 dt_f)]
/// (\p fluid_time_step dt_f) and is 0 in the bottom cell, as HydroForceEngine does. At the
/// velocity the grains saw the sink is their drag wherever τ is not clipped; as the fluid
/// moves it relaxes towards the grains' velocity, which keeps the coupling stable for any
/// coupling period.
[[nodiscard]] inline LinearSink yade_drag_sink(std::span<const double> drag,
                                               std::span<const double> fluid_velocity,
                                               std::span<const double> grain_velocity,
                                               double fluid_density, double fluid_time_step) {
  const std::size_t n = drag.size();
  LinearSink s{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  const double cap = 1.0 / (10.0 * fluid_time_step);
  for (std::size_t c = 1; c < n; ++c) {
    const double relative = std::max(std::abs(fluid_velocity[c] - grain_velocity[c]), 1e-5);
    const double tau = std::clamp(drag[c] / (fluid_density * relative), 0.0, cap);
    s.implicit_coefficient[c] = fluid_density * tau;
    s.explicit_part[c] = -s.implicit_coefficient[c] * grain_velocity[c];
  }
  return s;
}

}  // namespace bedload::fluid
