#pragma once
/// \file
/// \brief What the library hands a contact law for one pair, and what the law hands back.

#include <bedload/core/types.hpp>
#include <cstddef>
#include <cstdint>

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

/// \brief Up to `capacity` touching pairs laid out as structure of arrays, so that a contact law
/// can evaluate several pairs per instruction (SIMD lanes); what ContactGeometry is for one pair.
///
/// The library fills the first `count` slots of each array, and `entry` with each pair's index
/// in the history array handed to the law alongside (see BatchedContactLaw).
struct ContactGeometryBatch {
  /// \brief Slots per batch: about twenty kilobytes with the results, so a batch stays in
  /// the L1 or L2 cache.
  static constexpr std::size_t capacity = 128;
  /// \brief Unit normal from i to j, x component (see ContactGeometry::normal).
  alignas(64) double normal_x[capacity];
  /// \brief Unit normal, y component.
  alignas(64) double normal_y[capacity];
  /// \brief Unit normal, z component.
  alignas(64) double normal_z[capacity];
  /// \brief Overlap δ > 0, m.
  alignas(64) double overlap[capacity];
  /// \brief Relative velocity at the contact point, x component, m/s.
  alignas(64) double velocity_x[capacity];
  /// \brief Relative velocity, y component, m/s.
  alignas(64) double velocity_y[capacity];
  /// \brief Relative velocity, z component, m/s.
  alignas(64) double velocity_z[capacity];
  /// \brief Effective mass, kg.
  alignas(64) double effective_mass[capacity];
  /// \brief Radius of i, m.
  alignas(64) double radius_i[capacity];
  /// \brief Radius of j, m.
  alignas(64) double radius_j[capacity];
  /// \brief Index of each pair's history in the law's history array.
  alignas(64) std::int32_t entry[capacity];

  /// \brief Slot \p k as a ContactGeometry.
  [[nodiscard]] ContactGeometry operator[](std::size_t k) const noexcept {
    return ContactGeometry{Vec3(normal_x[k], normal_y[k], normal_z[k]),
                           overlap[k],
                           Vec3(velocity_x[k], velocity_y[k], velocity_z[k]),
                           effective_mass[k],
                           radius_i[k],
                           radius_j[k]};
  }
};

/// \brief The results of a contact law for a ContactGeometryBatch, slot for slot.
struct ContactForceBatch {
  /// \brief Force on i, x component, N.
  alignas(64) double force_x[ContactGeometryBatch::capacity];
  /// \brief Force on i, y component, N.
  alignas(64) double force_y[ContactGeometryBatch::capacity];
  /// \brief Force on i, z component, N.
  alignas(64) double force_z[ContactGeometryBatch::capacity];
  /// \brief Torque on i, x component, N m.
  alignas(64) double torque_i_x[ContactGeometryBatch::capacity];
  /// \brief Torque on i, y component, N m.
  alignas(64) double torque_i_y[ContactGeometryBatch::capacity];
  /// \brief Torque on i, z component, N m.
  alignas(64) double torque_i_z[ContactGeometryBatch::capacity];
  /// \brief Torque on j, x component, N m.
  alignas(64) double torque_j_x[ContactGeometryBatch::capacity];
  /// \brief Torque on j, y component, N m.
  alignas(64) double torque_j_y[ContactGeometryBatch::capacity];
  /// \brief Torque on j, z component, N m.
  alignas(64) double torque_j_z[ContactGeometryBatch::capacity];
  /// \brief Magnitude of the normal force, N.
  alignas(64) double normal_force[ContactGeometryBatch::capacity];

  /// \brief Store \p c in slot \p k.
  void set(std::size_t k, const ContactForce& c) noexcept {
    force_x[k] = c.force.x();
    force_y[k] = c.force.y();
    force_z[k] = c.force.z();
    torque_i_x[k] = c.torque_i.x();
    torque_i_y[k] = c.torque_i.y();
    torque_i_z[k] = c.torque_i.z();
    torque_j_x[k] = c.torque_j.x();
    torque_j_y[k] = c.torque_j.y();
    torque_j_z[k] = c.torque_j.z();
    normal_force[k] = c.normal_force;
  }
  /// \brief Slot \p k as a ContactForce.
  [[nodiscard]] ContactForce operator[](std::size_t k) const noexcept {
    return ContactForce{Vec3(force_x[k], force_y[k], force_z[k]),
                        Vec3(torque_i_x[k], torque_i_y[k], torque_i_z[k]),
                        Vec3(torque_j_x[k], torque_j_y[k], torque_j_z[k]), normal_force[k]};
  }
};

}  // namespace bedload::contact
