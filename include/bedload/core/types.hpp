#pragma once
/// \file
/// \brief Small value types shared by every module.

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>

/// \brief Asks the compiler to inline a small hot kernel (a contact law's force) into the loop
/// that calls it, where it would otherwise be called out of line.
#if defined(__GNUC__) || defined(__clang__)
#define BEDLOAD_INLINE [[gnu::always_inline]] inline
#else
#define BEDLOAD_INLINE inline
#endif

namespace bedload {

/// \brief A 3-vector in SI units; x streamwise, y spanwise, z bed-normal (up).
using Vec3 = Eigen::Vector3d;

/// \brief Index of a particle in a ParticleStore (its position in the arrays, which may change
/// when the store is sorted; see ParticleStore::id for the stable identity).
using Index = std::int32_t;

}  // namespace bedload
