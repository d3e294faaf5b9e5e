#pragma once
/// \file
/// \brief The friction of a flume's two smooth side walls on the 1D fluid: a momentum sink
/// ρ_f ε (2/W) (f/8) |u| u per unit volume, with the Darcy friction factor f of a smooth wall.

#include <algorithm>
#include <bedload/core/error.hpp>
#include <cmath>
#include <cstdint>
#include <limits>

namespace bedload::fluid {

/// \brief Darcy friction factor of a smooth wall at Reynolds number \p re = U D_h / ν (D_h the
/// hydraulic diameter): the larger of the laminar law of a slot between two plane walls,
/// f = 96 / Re, and the smooth-wall limit of Colebrook–White (the Prandtl–von Kármán law),
/// 1/√f = −2 log10(2.51 / (Re √f)). The two cross near Re = 1.9e3, so f is continuous; below
/// Re = 1e3 the laminar law is the larger by far and the turbulent one is not evaluated (its
/// fixed point leaves the domain of the logarithm there). The turbulent law is solved for
/// x = 1/√f by Newton's method from x = 8, to a relative change below 1e−14.
[[nodiscard]] inline double smooth_wall_friction_factor(double re) noexcept {
  if (!(re > 0.0)) return std::numeric_limits<double>::infinity();
  const double laminar = 96.0 / re;
  if (re < 1e3) return laminar;
  // g(x) = x + 2 log10(2.51 x / Re) = 0; g'(x) = 1 + 2 / (x ln 10).
  const double ln10 = std::log(10.0);
  double x = 8.0;
  for (int k = 0; k < 50; ++k) {
    const double g = x + 2.0 * std::log10(2.51 * x / re);
    const double step = g / (1.0 + 2.0 / (x * ln10));
    x -= step;
    if (std::abs(step) <= 1e-14 * x) break;
  }
  return std::max(laminar, 1.0 / (x * x));
}

/// \brief The friction factor of Yade 2023.02a's HydroForceEngine at \p re = |u| W / ν: the root
/// of 1/√f = 2 ln(Re √f) + 0.32. Graf & Altinakar's smooth-wall law, which its comments name, has
/// log10 there (with Re on the hydraulic radius, the Prandtl–von Kármán law with the constant
/// refitted); the natural logarithm makes f 4.6 times smaller at Re = 3e3. Solved for x = 1/√f by
/// Newton's method on x + 2 ln x − 2 ln Re − 0.32, increasing in x, so the root exists at every
/// Re > 0.
[[nodiscard]] inline double yade_wall_friction_factor(double re) noexcept {
  if (!(re > 0.0)) return 0.0;
  const double c = 2.0 * std::log(re) + 0.32;
  double x = std::max(1.0, c);
  for (int k = 0; k < 60; ++k) {
    const double step = (x + 2.0 * std::log(x) - c) / (1.0 + 2.0 / x);
    x -= step;
    if (x <= 0.0) x = 1e-3;  // the root is positive; restart from near 0
    if (std::abs(step) <= 1e-14 * x) break;
  }
  return 1.0 / (x * x);
}

/// \brief The side-wall friction of a Column (ColumnParameters::side_walls).
///
/// Each layer of the column is taken as the flow between two smooth walls W apart, of hydraulic
/// diameter D_h = 2W (a slot, the limit of a rectangular section much deeper than wide, as the
/// quasi-two-dimensional flumes of Frey 2014 are, W = 6.5 mm against 50 mm of water). The walls'
/// shear stress τ_w = ρ_f (f/8) u² on the two walls of a layer, 2 dz per length, over its volume
/// W dz, gives the sink (2/W) τ_w per unit volume, weighted by the fluid fraction ε as the
/// other terms of the momentum balance: ρ_f ε (2/W) (f/8) |u| u, with f =
/// smooth_wall_friction_factor(|u| D_h / ν) at the layer's own velocity u. In the laminar slot
/// law this is ρ_f ε 12 ν u / W², plane Poiseuille flow's wall stress.
///
/// The Colebrook–White smooth law is the one measured for hydraulically smooth pipes and
/// ducts over the whole turbulent range, with the hydraulic diameter carrying it to other
/// sections; Graf & Altinakar's open-channel form, used by Maurin et al. (2015), is the same
/// law with the constants refitted to open channels, and gives friction factors a few per cent
/// apart in the flumes' range (Re from 1e3 to 1e4).
///
/// `law = yade` reproduces instead the steady sink of Yade 2023.02a's HydroForceEngine, the code
/// of the published flume runs: f = yade_wall_friction_factor(|u| W / ν), no laminar floor, and
/// the sink (2/W)(f/8)(u² + u³)/2 with u in m/s (its half-implicit form multiplies u_n² by the
/// new u, a term of other units, which the steady state makes u³). At 0.2, 0.5 and 1 m/s in
/// W = 6.5 mm it is 13%, 16% and 21% of the smooth-wall sink.
struct SideWallFriction {
  /// \brief The friction law.
  enum class Law : std::uint64_t {
    /// \brief The smooth-wall law above (Colebrook–White, D_h = 2W).
    smooth = 0,
    /// \brief HydroForceEngine's (yade_wall_friction_factor, its steady sink).
    yade = 1
  };
  /// \brief Width W between the side walls, m; 0 (the default) for none (a periodic bed).
  double width = 0.0;
  /// \brief The friction law (smooth by default).
  Law law = Law::smooth;

  /// \brief Whether the column has side walls.
  [[nodiscard]] bool enabled() const noexcept { return width > 0.0; }

  /// \brief Throw ParameterError for a negative or non-finite width or an unknown law.
  void validate() const {
    if (!(std::isfinite(width) && width >= 0.0)) {
      throw_parameter_error("channel_width", width, ">= 0 m (0: no side walls)");
    }
    if (law != Law::smooth && law != Law::yade) {
      throw_parameter_error("side_wall_friction", static_cast<double>(law) + 1.0,
                            "0 (off), 1 (smooth) or 2 (yade)");
    }
  }

  /// \brief The sink's coefficient β (1/s) at velocity \p u in fluid of kinematic viscosity
  /// \p nu: the sink is ρ_f ε β u, β = (2/W) (f/8) |u|, ≥ 12 ν / W² (the laminar slot law, also
  /// its value at u = 0).
  [[nodiscard]] double coefficient(double u, double nu) const noexcept {
    if (law == Law::yade) {
      const double speed = std::abs(u);
      const double f = yade_wall_friction_factor(speed * width / nu);
      return 2.0 / width * f / 8.0 * 0.5 * (speed + speed * speed);
    }
    const double laminar = 12.0 * nu / (width * width);
    const double speed = std::abs(u);
    const double re = speed * 2.0 * width / nu;
    if (!(re >= 1e3)) return laminar;
    return std::max(laminar, 2.0 / width * smooth_wall_friction_factor(re) / 8.0 * speed);
  }
};

}  // namespace bedload::fluid
