#pragma once
/// \file
/// \brief Exact volume of a sphere inside a horizontal slab, the weight of the Jackson step
/// kernel.

#include <algorithm>
#include <bedload/core/constants.hpp>
#include <bedload/core/simd.hpp>

BEDLOAD_SIMD_KERNELS_BEGIN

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

/// \brief sphere_volume_below() for planes \p z that are one double or a pack (T = simd::Pack…),
/// written to \p v: every lane has the bits of sphere_volume_below(zc, r, lane of z). The pack
/// goes by reference: a pack wider than the caller's target, passed or returned by value,
/// changes the calling convention (GCC's -Wpsabi).
template <class T>
[[gnu::always_inline]] inline void sphere_volume_below_lanes(double zc, double r, const T& z,
                                                             T& v) noexcept {
  T h = z - (zc - r);  // std::clamp(h, 0, 2r), as selects
  h = simd::select(simd::less(h, 0.0), T{} + 0.0, h);
  h = simd::select(simd::greater(h, 2.0 * r), T{} + 2.0 * r, h);
  constexpr double pi_third = constants::pi / 3.0;
  v = pi_third * h * h * (3.0 * r - h);
}

/// \brief Volume of the part of a sphere (centre height \p zc, radius \p r) between the planes
/// z = \p z_lo and z = \p z_hi (z_lo ≤ z_hi).
constexpr double sphere_slab_volume(double zc, double r, double z_lo, double z_hi) noexcept {
  return sphere_volume_below(zc, r, z_hi) - sphere_volume_below(zc, r, z_lo);
}

}  // namespace bedload::averaging

BEDLOAD_SIMD_KERNELS_END
