#pragma once
/// \file
/// \brief Plane walls met by the grains through the contact law: a flat floor under the bed
/// (z = height) and the two side walls of a flume (y = 0 and y = width).

#include <algorithm>
#include <bedload/contact/concepts.hpp>
#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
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

/// \brief How the side walls of a Domain with Spanwise::walls meet the grains
/// (SystemParameters::side_walls).
struct SideWallParameters {
  /// \brief The effective mass of a grain–wall contact as a fraction of the grain's mass, in
  /// (0, 1], as FloorParameters::mass_factor: 1 for a wall of infinite mass, the physical value;
  /// 0.5 for Yade's convention (a massless body given the grain's own mass).
  double mass_factor = 1.0;

  /// \brief Throw ParameterError for a mass factor outside (0, 1].
  void validate() const {
    require_in_range("wall_mass_factor", mass_factor, 0.0, 1.0, Bounds::left_open);
  }
};

/// \brief One plane wall: the plane x_axis = position, with the grains on one side of it.
struct Plane {
  /// \brief The axis normal to the plane: 1 for y (a side wall), 2 for z (a floor).
  int axis;
  /// \brief Where the plane is along the axis, m.
  double position;
  /// \brief +1 if the grains lie below the plane (x_axis < position), −1 if above: the
  /// direction of the contact normal, from the grain to the plane, along the axis.
  double side;
  /// \brief The effective mass of a contact, as a fraction of the grain's mass, in (0, 1].
  double mass_factor;

  /// \brief How far a grain of radius \p r with its centre at \p x along the axis reaches across
  /// the plane, m (positive: it touches).
  [[nodiscard]] double overlap(double x, double r) const noexcept {
    return side < 0.0 ? position - (x - r) : (x + r) - position;
  }
};

/// \brief The planes of a System in \p domain: the floor of \p floor, if it has one, then the
/// side walls y = 0 and y = l_y of a domain with Spanwise::walls, with \p side_walls' mass
/// factor (none for a periodic y).
inline std::vector<Plane> system_planes(const FloorParameters& floor,
                                        const SideWallParameters& side_walls,
                                        const Domain& domain) {
  std::vector<Plane> planes;
  if (floor.enabled) planes.push_back({2, floor.height, -1.0, floor.mass_factor});
  if (!domain.periodic_y()) {
    planes.push_back({1, 0.0, -1.0, side_walls.mass_factor});
    planes.push_back({1, domain.length_y(), 1.0, side_walls.mass_factor});
  }
  return planes;
}

/// \brief Throw ParameterError unless every mobile grain of \p p lies on the grains' side of
/// every plane (its centre: `position.y` for a side wall) and overlaps none by more than
/// \p max_overlap diameters (`initial_overlap`).
inline void check_between_planes(const ParticleStore& p, const std::vector<Plane>& planes,
                                 double max_overlap) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    const double coordinate[3] = {p.position.x[i], p.position.y[i], p.position.z[i]};
    const double r = p.radius[i];
    for (const Plane& plane : planes) {
      const double x = coordinate[plane.axis];
      const bool wall = plane.axis == 1;
      if (wall && !(plane.side < 0.0 ? x >= plane.position : x <= plane.position)) {
        throw ParameterError(
            "position.y", detail::format_value(x) + " m (grain " + std::to_string(p.id[i]) + ")",
            std::string(plane.side < 0.0 ? ">= " : "<= ") + detail::format_value(plane.position) +
                " m (between the side walls)");
      }
      const double overlap = plane.overlap(x, r);
      if (overlap > max_overlap * 2.0 * r) {
        throw ParameterError(
            "initial_overlap",
            detail::format_value(overlap / (2.0 * r)) + " diameters (grain " +
                std::to_string(p.id[i]) + " and the " + (wall ? "side wall" : "floor") + ")",
            "<= max_initial_overlap = " + detail::format_value(max_overlap) + " diameters");
      }
    }
  }
}

/// \brief A lower bound of m_eff/R*² over the pairs a law acting across gaps may meet among
/// the mobile grains of \p p and with the planes \p planes, kg/m²: for grains of one density
/// it is at least min m/r² over the mobile grains (equal grains 2 m/r², a grain and a fixed one
/// 4 m/r², a very small grain and a large one m/r²); a grain and a plane have mass_factor m/r².
inline double least_mass_over_radius2(const ParticleStore& p, const std::vector<Plane>& planes) {
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p.fixed[i]) least = std::min(least, p.mass[i] / (p.radius[i] * p.radius[i]));
  }
  double factor = 1.0;
  for (const Plane& plane : planes)
    factor = std::min(factor, plane.mass_factor);
  return least * factor;
}

/// \brief The plane walls of a System: each mobile grain that reaches across a plane touches
/// it, with the normal n from the grain to the plane, the overlap r − (distance of the centre
/// to the plane), the relative velocity of the contact point v + ω × (r n) and the effective
/// mass mass_factor × m. The law sees the plane as a grain of radius plane_radius_factor × r, so
/// a law that reduces the radii (Hertz, R* = r_i r_j / (r_i + r_j)) meets a plane with R* = r to
/// 1e−12. The law's force and torque on the grain are added to it. The tangential spring of
/// each grain's contact with each plane is kept here, one history per grain and plane, cleared
/// when the grain leaves the plane, reordered with the grains and saved with the System.
template <class Law>
class Walls {
 public:
  /// \brief The law's per-contact memory.
  using History = typename Law::history_type;

  /// \brief How much larger than the grain the law takes a plane's radius to be.
  static constexpr double plane_radius_factor = 1e12;

  /// \brief Walls \p planes for \p grains grains.
  Walls(std::vector<Plane> planes, std::size_t grains)
      : m_planes(std::move(planes)), m_history(m_planes.size() * grains) {}

  /// \brief The planes.
  [[nodiscard]] const std::vector<Plane>& planes() const noexcept { return m_planes; }

  /// \brief Add the walls' forces and torques to the mobile grains [begin, end) of \p g, with
  /// \p law over a step of \p dt. Grain by grain, the planes in order, so any blocks give the
  /// same bits.
  void apply(ParticleStore& g, const Law& law, double dt, std::size_t begin,
             std::size_t end) noexcept {
    const std::size_t grains = g.size();
    const double* coordinate[3] = {g.position.x.data(), g.position.y.data(), g.position.z.data()};
    for (std::size_t k = 0; k < m_planes.size(); ++k) {
      const Plane& plane = m_planes[k];
      const double* x = coordinate[plane.axis];
      History* history = m_history.data() + k * grains;
      Vec3 normal = Vec3::Zero();
      normal[plane.axis] = plane.side;
      for (std::size_t i = begin; i < end; ++i) {
        const double r = g.radius[i];
        const double overlap = plane.overlap(x[i], r);
        // A law that acts across gaps (lubrication) meets the grains within its reach.
        double reach = 0.0;
        if constexpr (acts_across_gaps_v<Law>)
          reach = law.interaction_gap(r, plane_radius_factor * r);
        if (!(overlap > -reach) || g.fixed[i]) {
          history[i] = History{};
          continue;
        }
        const Vec3 spin = g.angular_velocity[i];
        const Vec3 velocity = g.velocity[i] + spin.cross(r * normal);
        const contact::ContactGeometry geometry{
            normal, overlap, velocity, plane.mass_factor * g.mass[i], r, plane_radius_factor * r};
        const contact::ContactForce f = law.force(geometry, history[i], dt);
        g.force.x[i] += f.force.x();
        g.force.y[i] += f.force.y();
        g.force.z[i] += f.force.z();
        g.torque.x[i] += f.torque_i.x();
        g.torque.y[i] += f.torque_i.y();
        g.torque.z[i] += f.torque_i.z();
      }
    }
  }

  /// \brief Reorder the histories as the grains were: new index k holds old index order[k].
  void permute(const std::vector<std::int32_t>& order) {
    const std::size_t grains = order.size();
    std::vector<History> plane(grains);
    for (std::size_t k = 0; k < m_planes.size(); ++k) {
      History* h = m_history.data() + k * grains;
      for (std::size_t i = 0; i < grains; ++i)
        plane[i] = h[order[i]];
      std::copy(plane.begin(), plane.end(), h);
    }
  }

  /// \brief The grains touching plane \p k now (their history says so).
  [[nodiscard]] std::size_t touching(std::size_t k) const noexcept {
    const std::size_t grains = m_planes.empty() ? 0 : m_history.size() / m_planes.size();
    std::size_t n = 0;
    for (std::size_t i = 0; i < grains; ++i)
      n += m_history[k * grains + i].touching() ? 1 : 0;
    return n;
  }

  /// \brief The grain–plane contacts now, over all the planes.
  [[nodiscard]] std::size_t touching() const noexcept {
    std::size_t n = 0;
    for (std::size_t k = 0; k < m_planes.size(); ++k)
      n += touching(k);
    return n;
  }

  /// \brief Write the histories (as the neighbor list writes its own).
  template <class Writer>
  void save(Writer& w) const {
    w.put_raw(m_history);
  }

  /// \brief Read what save() wrote, for as many grains and planes as now.
  template <class Reader>
  void load(Reader& r) {
    const std::size_t size = m_history.size();
    r.get_raw(m_history);
    if (m_history.size() != size) {
      throw Error("bedload: checkpoint is malformed (wall histories for " +
                  std::to_string(m_history.size()) + " grain contacts, this run " +
                  std::to_string(size) + ")");
    }
  }

 private:
  std::vector<Plane> m_planes;
  std::vector<History> m_history;  // [plane k × grains + grain i]
};

}  // namespace bedload::dem
