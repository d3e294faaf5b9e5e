#pragma once
/// \file
/// \brief What the library hands a contact law for one pair, and what the law hands back.

#include <bedload/core/types.hpp>

namespace bedload::contact {

/// \brief Geometry and kinematics of one touching pair (i, j), computed by the library.
struct ContactGeometry {
  /// \brief Unit normal from the centre of i to the centre of j.
  Vec3 normal;
  /// \brief Overlap δ = r_i + r_j − |x_j − x_i| > 0, m.
  double overlap;
  /// \brief Velocity of i relative to j at the contact point,
  /// (v_i − v_j) + ω_i × (r_i n) + ω_j × (r_j n), m/s; its normal part is the approach speed δ̇.
  Vec3 relative_velocity;
  /// \brief Effective mass m_i m_j/(m_i + m_j); the mass of i when j is fixed, kg.
  double effective_mass;
  /// \brief Radius of i, m.
  double radius_i;
  /// \brief Radius of j, m.
  double radius_j;
};

/// \brief Result of a contact law for one pair.
struct ContactForce {
  /// \brief Force on i, N (the force on j is its opposite).
  Vec3 force;
  /// \brief Torque on i about its centre, N m.
  Vec3 torque_i;
  /// \brief Torque on j about its centre, N m.
  Vec3 torque_j;
  /// \brief Magnitude of the normal force, N (≥ 0; zero for a pair that has stopped pushing).
  double normal_force;
};

}  // namespace bedload::contact
