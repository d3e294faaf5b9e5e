#pragma once
/// \file
/// \brief No turbulence: l_m = 0.

#include <algorithm>
#include <span>

namespace bedload::fluid {

/// \brief l_m = 0: a laminar column, only the viscous stress; a MixingLength.
struct Laminar {
  /// \brief No Reynolds stress (fluid::turbulent_v).
  static constexpr bool turbulent = false;

  /// \brief No mixing length has no parameter: the configuration is not read.
  template <class Config>
  [[nodiscard]] static Laminar from_config(const Config&) noexcept {
    return {};
  }

  /// \brief Nothing to check.
  void validate() const noexcept {}

  /// \brief Zero at every face.
  void lengths(double, double, std::span<const double>, std::span<double> faces) const noexcept {
    std::fill(faces.begin(), faces.end(), 0.0);
  }
};

}  // namespace bedload::fluid
