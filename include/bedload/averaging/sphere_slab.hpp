#pragma once
/// \file
/// \brief Exact volume of a sphere inside a horizontal slab, the weight of the Jackson step
/// kernel.

#include <algorithm>
#include <bedload/core/constants.hpp>

namespace bedload::averaging {

/// \brief Volume of the part of a sphere (centre height \p zc, radius \p r) below the plane
/// z = \p z: the spherical cap of height h = clamp(z − (zc − r), 0, 2r), π h² (3r − h)/3.
constexpr double sphere_volume_below(double zc, double r, double z) noexcept {
  const double h = std::clamp(z - (zc - r), 0.0, 2.0 * r);
  // π/3 folds to one constant: a multiplication where a division would cost 3-5 times as
  // much (the drag spreading evaluates one cap per cell a grain spans, 31 on the paper's grid).
  constexpr double pi_third = constants::pi / 3.0;
  return pi_third * h * h * (3.0 * r - h);
}

/// \brief Volume of the part of a sphere (centre height \p zc, radius \p r) between the planes
/// z = \p z_lo and z = \p z_hi (z_lo ≤ z_hi).
constexpr double sphere_slab_volume(double zc, double r, double z_lo, double z_hi) noexcept {
  return sphere_volume_below(zc, r, z_hi) - sphere_volume_below(zc, r, z_lo);
}

}  // namespace bedload::averaging
