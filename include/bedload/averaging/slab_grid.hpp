#pragma once
/// \file
/// \brief The slabs the averages are taken over: thickness dz, spanning the periodic area.

#include <bedload/core/error.hpp>
#include <cmath>
#include <cstddef>

namespace bedload::averaging {

/// \brief n slabs [z₀ + k dz, z₀ + (k+1) dz), k = 0…n−1, each spanning the whole periodic area.
class SlabGrid {
 public:
  /// \brief Slabs from \p bottom (m) of thickness \p dz (m, > 0), \p count of them (≥ 1).
  SlabGrid(double bottom, double dz, std::size_t count) : m_z0(bottom), m_dz(dz), m_n(count) {
    require_finite("bottom", bottom);
    require_positive("dz", dz);
    if (count == 0) throw_parameter_error("slab_count", 0, ">= 1");
  }
  /// \brief Slabs of thickness about \p dz covering [bottom, top]: round((top − bottom)/dz)
  /// slabs, at least one, of thickness exactly (top − bottom)/n.
  static SlabGrid covering(double bottom, double top, double dz) {
    require_positive("dz", dz);
    if (!(top > bottom))
      throw_parameter_error("top", top, "> bottom = " + detail::format_value(bottom));
    const auto n = static_cast<std::size_t>(std::max(1.0, std::round((top - bottom) / dz)));
    return SlabGrid(bottom, (top - bottom) / static_cast<double>(n), n);
  }

  /// \brief Number of slabs.
  [[nodiscard]] std::size_t size() const noexcept { return m_n; }
  /// \brief Slab thickness, m.
  [[nodiscard]] double dz() const noexcept { return m_dz; }
  /// \brief Bottom of the grid, m.
  [[nodiscard]] double bottom() const noexcept { return m_z0; }
  /// \brief Top of the grid, m.
  [[nodiscard]] double top() const noexcept { return m_z0 + m_dz * static_cast<double>(m_n); }
  /// \brief Lower edge of slab \p k, m.
  [[nodiscard]] double lower(std::size_t k) const noexcept {
    return m_z0 + m_dz * static_cast<double>(k);
  }
  /// \brief Centre of slab \p k, m.
  [[nodiscard]] double centre(std::size_t k) const noexcept { return lower(k) + 0.5 * m_dz; }
  /// \brief Index of the slab holding \p z, clamped to the grid.
  [[nodiscard]] std::size_t index(double z) const noexcept {
    const double s = std::floor((z - m_z0) / m_dz);
    if (!(s > 0.0)) return 0;
    return s >= static_cast<double>(m_n) ? m_n - 1 : static_cast<std::size_t>(s);
  }

 private:
  double m_z0;
  double m_dz;
  std::size_t m_n;
};

}  // namespace bedload::averaging
