#pragma once
/// \file
/// \brief The Richardson-Zaki hindrance (1 − φ)^−n shared by the library's drag closures.

#include <cmath>

namespace bedload::drag {

/// \brief The Richardson-Zaki hindrance (1 − φ)^−n of a suspension of solid fraction \p phi
/// ∈ [0, 1) for the exponent \p exponent (≥ 0); exactly 1 at φ = 0.
[[nodiscard]] inline double richardson_zaki_hindrance(double phi, double exponent) noexcept {
  return std::pow(1.0 - phi, -exponent);
}

}  // namespace bedload::drag
