#pragma once
/// \file
/// \brief The simulation box: periodic in x and y, open in z, gravity tilted by the slope.

#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <cmath>

namespace bedload::dem {

/// \brief Periodic in x (streamwise, length l_x) and y (spanwise, l_y), open in z (bed
/// normal). The slope α tilts gravity: g (sin α, 0, −cos α), so the bed stays horizontal in
/// the frame and the flow is driven along +x.
class Domain {
 public:
  /// \brief Box of periodic lengths \p length_x, \p length_y (m), slope \p slope (rad, in
  /// (−π/2, π/2)) and gravity magnitude \p gravity (m/s², ≥ 0).
  Domain(double length_x, double length_y, double slope = 0.0,
         double gravity = constants::standard_gravity)
      : m_lx(length_x), m_ly(length_y), m_slope(slope), m_g(gravity) {
    require_positive("length_x", length_x);
    require_positive("length_y", length_y);
    require_in_range("slope", slope, -constants::pi / 2, constants::pi / 2, Bounds::open);
    require_non_negative("gravity", gravity);
  }

  /// \brief Periodic length in x, m.
  [[nodiscard]] double length_x() const noexcept { return m_lx; }
  /// \brief Periodic length in y, m.
  [[nodiscard]] double length_y() const noexcept { return m_ly; }
  /// \brief Bed area l_x l_y, m².
  [[nodiscard]] double area() const noexcept { return m_lx * m_ly; }
  /// \brief Slope angle α, rad.
  [[nodiscard]] double slope() const noexcept { return m_slope; }
  /// \brief Magnitude of gravity, m/s².
  [[nodiscard]] double gravity_magnitude() const noexcept { return m_g; }
  /// \brief Gravity vector g (sin α, 0, −cos α), m/s².
  [[nodiscard]] Vec3 gravity() const noexcept {
    return {m_g * std::sin(m_slope), 0.0, -m_g * std::cos(m_slope)};
  }

  /// \brief Bring \p x into [0, l_x) (and y into [0, l_y)); z is left as it is.
  [[nodiscard]] Vec3 wrap(const Vec3& p) const noexcept {
    return {wrap_coordinate(p.x(), m_lx), wrap_coordinate(p.y(), m_ly), p.z()};
  }
  /// \brief Shortest periodic image of a separation vector.
  [[nodiscard]] Vec3 minimum_image(const Vec3& d) const noexcept {
    return {d.x() - m_lx * std::round(d.x() / m_lx), d.y() - m_ly * std::round(d.y() / m_ly),
            d.z()};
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
};

}  // namespace bedload::dem
