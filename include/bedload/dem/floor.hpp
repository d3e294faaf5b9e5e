#pragma once
/// \file
/// \brief A flat frictional floor under the grains: the plane z = height, met through the
/// contact law as a fixed body.

#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bedload::dem {

/// \brief Where a System's floor is and how it meets the grains (SystemParameters::floor).
struct FloorParameters {
  /// \brief Whether there is a floor.
  bool enabled = false;
  /// \brief Height of the plane, m.
  double height = 0.0;
  /// \brief The effective mass of a grain–floor contact, as a fraction of the grain's mass, in
  /// (0, 1]: 1 for a body of infinite mass (the physical value); Yade's ViscElMat gives a
  /// massless body the grain's own mass, so 0.5 there. It sets the contact law's damping, and
  /// so the restitution of a grain on the floor (e_n with 1; higher with 0.5).
  double mass_factor = 1.0;

  /// \brief Throw ParameterError for a non-finite height or a mass factor outside (0, 1].
  void validate() const {
    if (!enabled) return;
    if (!std::isfinite(height)) throw_parameter_error("floor_height", height, "a finite height");
    require_in_range("floor_mass_factor", mass_factor, 0.0, 1.0, Bounds::left_open);
  }
};

/// \brief The floor of a System: each mobile grain whose bottom lies below the plane touches it,
/// with the normal −z (from the grain to the plane), the overlap height − (z − r), the relative
/// velocity of its lowest point v + ω × (−r ẑ) and the effective mass mass_factor × m; the
/// contact law's force and torque on the grain are added to it. The tangential spring of each
/// grain's floor contact is kept here, one history per grain, cleared when the grain leaves the
/// floor, reordered with the grains and saved with the System.
template <class Law>
class Floor {
 public:
  /// \brief The law's per-contact memory.
  using History = typename Law::history_type;

  /// \brief A floor of \p p for \p grains grains.
  Floor(const FloorParameters& p, std::size_t grains) : m_p(p), m_history(grains) { p.validate(); }

  /// \brief The parameters.
  [[nodiscard]] const FloorParameters& parameters() const noexcept { return m_p; }

  /// \brief Add the floor's force and torque to the mobile grains [begin, end) of \p g, with
  /// \p law over a step of \p dt. Grain by grain, so any blocks give the same bits.
  void apply(ParticleStore& g, const Law& law, double dt, std::size_t begin,
             std::size_t end) noexcept {
    const double h = m_p.height;
    for (std::size_t i = begin; i < end; ++i) {
      const double r = g.radius[i];
      const double overlap = h - (g.position.z[i] - r);
      History& history = m_history[i];
      if (!(overlap > 0.0) || g.fixed[i]) {
        history = History{};
        continue;
      }
      const Vec3 normal(0.0, 0.0, -1.0);
      const Vec3 spin = g.angular_velocity[i];
      const Vec3 velocity = g.velocity[i] + spin.cross(r * normal);
      const contact::ContactGeometry geometry{
          normal, overlap, velocity, m_p.mass_factor * g.mass[i], r, r};
      const contact::ContactForce f = law.force(geometry, history, dt);
      g.force.x[i] += f.force.x();
      g.force.y[i] += f.force.y();
      g.force.z[i] += f.force.z();
      g.torque.x[i] += f.torque_i.x();
      g.torque.y[i] += f.torque_i.y();
      g.torque.z[i] += f.torque_i.z();
    }
  }

  /// \brief Reorder the histories as the grains were: new index k holds old index order[k].
  void permute(const std::vector<std::int32_t>& order) { dem::permute(m_history, order); }

  /// \brief The grains touching the floor now (their history says so).
  [[nodiscard]] std::size_t touching() const noexcept {
    std::size_t n = 0;
    for (const History& h : m_history)
      n += h.touching() ? 1 : 0;
    return n;
  }

  /// \brief Write the histories (as the neighbor list writes its own).
  template <class Writer>
  void save(Writer& w) const {
    w.put_raw(m_history);
  }

  /// \brief Read what save() wrote, for as many grains as now.
  template <class Reader>
  void load(Reader& r) {
    const std::size_t grains = m_history.size();
    r.get_raw(m_history);
    if (m_history.size() != grains) {
      throw Error("bedload: checkpoint is malformed (floor histories for " +
                  std::to_string(m_history.size()) + " grains, this run " + std::to_string(grains) +
                  ")");
    }
  }

 private:
  FloorParameters m_p;
  std::vector<History> m_history;
};

}  // namespace bedload::dem
