#pragma once
/// \file
/// \brief Li & Sawamoto's mixing length (paper, Eq. 5).

#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <cstddef>
#include <span>

namespace bedload::fluid {

/// \brief l_m(z) = κ ∫₀^z (φ_max − φ(ζ))/φ_max dζ (Eq. 5); a MixingLength.
///
/// φ is piecewise constant per cell, so the integral is exact: a sum over the cells below z.
/// Where φ exceeds φ_max (a locally denser packing) the integrand is taken as 0, not negative,
/// so l_m never decreases with height and never turns negative; where φ never reaches φ_max the
/// integral simply starts growing from the bottom. Only the cells of the column are read.
struct LiSawamoto {
  /// \brief Von Kármán constant κ (> 0).
  double kappa = constants::von_karman;
  /// \brief Maximum solid fraction φ_max ∈ (0, 1); 0.61 for the paper's beds (Yade used 0.64).
  double phi_max = 0.61;

  /// \brief Throw ParameterError for κ ≤ 0 or φ_max outside (0, 1).
  void validate() const {
    require_positive("kappa", kappa);
    require_in_range("phi_max", phi_max, 0.0, 1.0, Bounds::open);
  }

  /// \brief Mixing length at the n + 1 faces z_f = f dz of a column of n cells of solid
  /// fraction \p phi.
  void lengths(double dz, double /*height*/, std::span<const double> phi,
               std::span<double> faces) const noexcept {
    double integral = 0.0;
    faces[0] = 0.0;
    for (std::size_t c = 0; c < phi.size(); ++c) {
      const double deficit = (phi_max - phi[c]) / phi_max;
      integral += deficit > 0.0 ? deficit * dz : 0.0;
      faces[c + 1] = kappa * integral;
    }
  }
};

}  // namespace bedload::fluid
