#pragma once
/// \file
/// \brief A wanted Shields number: the range in which a bedload run can reach it, the water
/// depth that gives it by the weight of the water (Eq. 12), and the correction a measured θ
/// makes to that depth.
///
/// In a steady uniform flow the total shear stress on a plane is the weight, along the slope, of
/// the fluid and grains above it (Eq. 12). Above the bed only water stands, so the fluid stress
/// where the grains start to take it is τ_b ≈ ρ_f g sin α h_w, h_w the clear water's depth, and
/// θ = τ_b/((ρ_p − ρ_f) g cos α d) ≈ (ρ_f/(ρ_p − ρ_f)) tan α h_w/d. Moving grains take part of
/// the stress above the bed's top (their drag), so the measured θ is lower than this estimate,
/// by about a third for the paper's runs: the estimate is a start, and a coupled run corrects
/// it with the same slope dθ/dh_w, which overestimates the true slope (the transport layer
/// thickens with θ), so that each correction undershoots and the corrections converge without
/// oscillating.

#include <algorithm>
#include <bedload/core/error.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/drag/drag_formulas.hpp>
#include <cmath>
#include <string>

namespace bedload::analysis {

/// \brief The Shields numbers a bedload run of one configuration can be asked for.
struct ShieldsRange {
  /// \brief The threshold of motion (Soulsby & Whitehouse 1997): below it no grain moves.
  double threshold = 0.0;
  /// \brief Where the flow's friction velocity reaches the grains' settling speed, u* = w_s
  /// (Bagnold 1966): above it grains go into suspension, which the 1D column does not carry.
  double suspension = 0.0;
  /// \brief The dimensionless grain size D* = d ((ρ_p/ρ_f − 1) g/ν²)^(1/3).
  double grain_size_number = 0.0;
  /// \brief The settling speed w_s of one grain in clear water with the configuration's drag,
  /// m/s.
  double settling_speed = 0.0;
};

// Each function takes a configuration (a SimulationConfig, or any type with its fields:
// diameter, particle_density, fluid, gravity, slope and the drag constants).

/// \brief The range of \p c's grains: θ_c = 0.30/(1 + 1.2 D*) + 0.055 (1 − exp(−0.02 D*)),
/// and θ_s = ρ_f w_s²/((ρ_p − ρ_f) g cos α d), w_s by the paper's drag (Eq. 7, with the
/// configuration's constants), of the mixture's median diameter `diameter`.
template <class Config>
ShieldsRange shields_range(const Config& c) {
  const double d = c.diameter;
  const double s = c.particle_density / c.fluid.density - 1.0;
  require_positive("particle_density - fluid_density", s);
  ShieldsRange r;
  const double nu = c.fluid.kinematic_viscosity;
  r.grain_size_number = d * std::cbrt(s * c.gravity / (nu * nu));
  const double dstar = r.grain_size_number;
  r.threshold = 0.30 / (1.0 + 1.2 * dstar) + 0.055 * (1.0 - std::exp(-0.02 * dstar));
  r.settling_speed = drag::terminal_velocity(drag::DallavalleRichardsonZaki::from_config(c), d,
                                             c.particle_density, 0.0, c.fluid, c.gravity);
  r.suspension = r.settling_speed * r.settling_speed / (s * c.gravity * std::cos(c.slope) * d);
  return r;
}

/// \brief dθ/dh_w of clear water on \p c's slope, per grain diameter of depth:
/// tan α ρ_f/(ρ_p − ρ_f).
template <class Config>
double shields_per_depth(const Config& c) {
  return std::tan(c.slope) * c.fluid.density / (c.particle_density - c.fluid.density);
}

/// \brief The water depth (in d, as SimulationConfig::water_depth) at which clear water on
/// \p c's slope puts the Shields number \p shields on the bed: θ / shields_per_depth(c).
/// Throws ParameterError, naming `shields`, for a θ outside shields_range(c) or a slope of 0, and
/// naming `slope` where the depth that gives θ is outside the configuration's [1, 10⁶] d.
template <class Config>
double water_depth_for_shields(const Config& c, double shields) {
  const ShieldsRange r = shields_range(c);
  if (!(shields >= r.threshold && shields <= r.suspension)) {
    throw_parameter_error("shields", shields,
                          "[" + bedload::detail::format_value(r.threshold) + ", " +
                              bedload::detail::format_value(r.suspension) +
                              "]: from the threshold of motion (Soulsby & Whitehouse, D* = " +
                              bedload::detail::format_value(r.grain_size_number) +
                              ") to suspension (u* = w_s = " +
                              bedload::detail::format_value(r.settling_speed) + " m/s)");
  }
  if (!(c.slope > 0.0))
    throw_parameter_error("shields", shields, "a flow on a slope (slope > 0; it is 0)");
  const double depth = shields / shields_per_depth(c);
  if (!(depth >= 1.0 && depth <= 1e6)) {
    throw_parameter_error("slope", c.slope,
                          "a slope on which theta = " + bedload::detail::format_value(shields) +
                              " needs a water depth in [1, 1e6] d (this one needs " +
                              bedload::detail::format_value(depth) + " d)");
  }
  return depth;
}

/// \brief The depth after a measured \p measured at depth \p depth (in d), aiming at \p wanted:
/// depth + (wanted − measured)/shields_per_depth(c), kept at least 1 d.
template <class Config>
double corrected_water_depth(const Config& c, double depth, double wanted, double measured) {
  return std::max(1.0, depth + (wanted - measured) / shields_per_depth(c));
}

}  // namespace bedload::analysis
