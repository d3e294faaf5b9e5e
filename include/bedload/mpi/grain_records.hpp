#pragma once
/// \file
/// \brief What travels between ranks: a grain's whole state (migration, gathers, checkpoints),
/// a ghost's state of one step, and a contact's history with the two grains it belongs to.

#include <bedload/dem/particle_store.hpp>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace bedload::mpi {

/// \brief One grain, as a flat record: everything dem::ParticleStore holds for it, its position
/// at the last neighbor-list build (the skin test's reference), and the image shift (in box
/// lengths) a ghost copy is seen through.
struct GrainRecord {
  /// \brief Position, velocity, angular velocity, force, torque (x, y, z each).
  double state[15];
  /// \brief Position at the last list build, m.
  double reference[3];
  /// \brief Radius, mass, 1/mass, moment of inertia, 1/inertia.
  double properties[5];
  /// \brief Values that travel with the grain for its user (DistributedSystem::carried()).
  double carried[2];
  /// \brief The grain's id.
  std::int64_t id;
  /// \brief 1 for a fixed grain.
  std::uint8_t fixed;
  /// \brief Image shift of a ghost copy in x and y (box lengths); 0 for a grain itself.
  std::int8_t shift[2];
};
static_assert(std::is_trivially_copyable_v<GrainRecord>);

/// \brief Grain \p i of \p p as a record, with reference position \p reference.
inline GrainRecord to_record(const dem::ParticleStore& p, std::size_t i, const Vec3& reference) {
  GrainRecord g{};
  const dem::Vec3Array* arrays[5] = {&p.position, &p.velocity, &p.angular_velocity, &p.force,
                                     &p.torque};
  for (int a = 0; a < 5; ++a) {
    g.state[3 * a] = arrays[a]->x[i];
    g.state[3 * a + 1] = arrays[a]->y[i];
    g.state[3 * a + 2] = arrays[a]->z[i];
  }
  for (int k = 0; k < 3; ++k)
    g.reference[k] = reference[k];
  g.properties[0] = p.radius[i];
  g.properties[1] = p.mass[i];
  g.properties[2] = p.inverse_mass[i];
  g.properties[3] = p.inertia[i];
  g.properties[4] = p.inverse_inertia[i];
  g.id = p.id[i];
  g.fixed = p.fixed[i];
  return g;
}

/// \brief Append \p g to \p p (its reference position is the caller's).
inline void append_record(dem::ParticleStore& p, const GrainRecord& g) {
  dem::Vec3Array* arrays[5] = {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque};
  for (int a = 0; a < 5; ++a)
    arrays[a]->push_back(Vec3(g.state[3 * a], g.state[3 * a + 1], g.state[3 * a + 2]));
  p.radius.push_back(g.properties[0]);
  p.mass.push_back(g.properties[1]);
  p.inverse_mass.push_back(g.properties[2]);
  p.inertia.push_back(g.properties[3]);
  p.inverse_inertia.push_back(g.properties[4]);
  p.id.push_back(g.id);
  p.fixed.push_back(g.fixed);
}

/// \brief A ghost's state that changes every step: position, velocity, angular velocity.
struct GhostState {
  /// \brief x, y, z, v_x, v_y, v_z, ω_x, ω_y, ω_z.
  double value[9];
};
static_assert(std::is_trivially_copyable_v<GhostState>);

/// \brief A touching contact's history, with the ids of its two grains (smaller first), as
/// bytes: contact histories hold Eigen vectors, bitwise copyable but not trivially copyable in
/// the language's sense.
template <class History>
struct HistoryRecord {
  /// \brief The grain with the smaller id.
  std::int64_t first;
  /// \brief The other.
  std::int64_t second;
  /// \brief The history's bytes.
  unsigned char bytes[sizeof(History)];

  /// \brief The record of \p h for the pair (\p first, \p second).
  static HistoryRecord make(std::int64_t first, std::int64_t second, const History& h) noexcept {
    HistoryRecord r{};
    r.first = first;
    r.second = second;
    std::memcpy(r.bytes, static_cast<const void*>(&h), sizeof(History));
    return r;
  }
  /// \brief The history.
  [[nodiscard]] History history() const noexcept {
    History h{};
    std::memcpy(static_cast<void*>(&h), bytes, sizeof(History));
    return h;
  }
  /// \brief Order by the pair.
  [[nodiscard]] bool operator<(const HistoryRecord& o) const noexcept {
    return first != o.first ? first < o.first : second < o.second;
  }
};

}  // namespace bedload::mpi
