#pragma once
/// \file
/// \brief Physical and mathematical constants.

#include <numbers>

namespace bedload::constants {

/// \brief π.
inline constexpr double pi = std::numbers::pi;
/// \brief Standard gravity, m/s².
inline constexpr double standard_gravity = 9.81;
/// \brief Von Kármán constant used by the mixing-length models (paper, Eq. 5).
inline constexpr double von_karman = 0.41;

/// \brief Volume of a sphere of radius \p r.
constexpr double sphere_volume(double r) noexcept {
  return 4.0 / 3.0 * pi * r * r * r;
}

}  // namespace bedload::constants
