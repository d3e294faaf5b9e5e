#pragma once
/// \file
/// \brief The simulation box: periodic in x, periodic or between two side walls in y, open in
/// z, gravity tilted by the slope.

#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <cmath>
#include <cstdint>

namespace bedload::dem {

/// \brief What bounds the box across the flow, in y.
enum class Spanwise : std::uint8_t {
  /// \brief Periodic, of length l_y: a laterally infinite bed (the paper's runs).
  periodic,
  /// \brief Two side walls, the planes y = 0 and y = l_y, met by the grains through the
  /// contact law (SystemParameters::side_walls): a flume of width l_y.
  walls
};

/// \brief Periodic in x (streamwise, length l_x), periodic or walled in y (spanwise, width l_y),
/// open in z (bed normal). The slope α tilts gravity: g (sin α, 0, −cos α), so the bed stays
/// horizontal in the frame and the flow is driven along +x.
class Domain {
 public:
  /// \brief Box of lengths \p length_x, \p length_y (m), slope \p slope (rad, in
  /// (−π/2, π/2)), gravity magnitude \p gravity (m/s², ≥ 0) and, in y, \p spanwise.
  Domain(double length_x, double length_y, double slope = 0.0,
         double gravity = constants::standard_gravity, Spanwise spanwise = Spanwise::periodic)
      : m_lx(length_x), m_ly(length_y), m_slope(slope), m_g(gravity), m_spanwise(spanwise) {
    require_positive("length_x", length_x);
    require_positive("length_y", length_y);
    require_in_range("slope", slope, -constants::pi / 2, constants::pi / 2, Bounds::open);
    require_non_negative("gravity", gravity);
    if (spanwise != Spanwise::periodic && spanwise != Spanwise::walls) {
      throw_parameter_error("spanwise", static_cast<int>(spanwise), "periodic (0) or walls (1)");
    }
  }

  /// \brief Periodic length in x, m.
  [[nodiscard]] double length_x() const noexcept { return m_lx; }
  /// \brief Length in y, m: the periodic length, or the width between the side walls.
  [[nodiscard]] double length_y() const noexcept { return m_ly; }
  /// \brief What bounds the box in y.
  [[nodiscard]] Spanwise spanwise() const noexcept { return m_spanwise; }
  /// \brief Whether y is periodic (else the side walls bound it).
  [[nodiscard]] bool periodic_y() const noexcept { return m_spanwise == Spanwise::periodic; }
  /// \brief Bed area l_x l_y, m² (between the walls in a flume).
  [[nodiscard]] double area() const noexcept { return m_lx * m_ly; }
  /// \brief Slope angle α, rad.
  [[nodiscard]] double slope() const noexcept { return m_slope; }
  /// \brief Magnitude of gravity, m/s².
  [[nodiscard]] double gravity_magnitude() const noexcept { return m_g; }
  /// \brief Gravity vector g (sin α, 0, −cos α), m/s².
  [[nodiscard]] Vec3 gravity() const noexcept {
    return {m_g * std::sin(m_slope), 0.0, -m_g * std::cos(m_slope)};
  }

  /// \brief Bring \p x into [0, l_x) (and, when periodic, y into [0, l_y)); z is left as it is.
  [[nodiscard]] Vec3 wrap(const Vec3& p) const noexcept {
    return {wrap_coordinate(p.x(), m_lx), periodic_y() ? wrap_coordinate(p.y(), m_ly) : p.y(),
            p.z()};
  }
  /// \brief Shortest periodic image of a separation vector (y as it is between walls).
  [[nodiscard]] Vec3 minimum_image(const Vec3& d) const noexcept {
    return {d.x() - m_lx * std::round(d.x() / m_lx),
            periodic_y() ? d.y() - m_ly * std::round(d.y() / m_ly) : d.y(), d.z()};
  }
  /// \brief The same box with slope \p alpha (rad).
  [[nodiscard]] Domain with_slope(double alpha) const {
    return Domain(m_lx, m_ly, alpha, m_g, m_spanwise);
  }

  /// \brief Bring \p value into [0, length).
  static double wrap_coordinate(double value, double length) noexcept {
    double w = value - length * std::floor(value / length);
    return w >= length ? w - length : w;  // floor can round a tiny negative up to length
  }

 private:
  double m_lx;
  double m_ly;
  double m_slope;
  double m_g;
  Spanwise m_spanwise;
};

}  // namespace bedload::dem
