#pragma once
/// \file
/// \brief Formula kernels relating the normal damping ratio of a linear spring-dashpot contact
/// to the restitution coefficient it delivers and to its contact time.
///
/// The normal force of a linear spring-dashpot is F_n = k_n δ + c_n δ̇ with
/// c_n = 2 ζ √(m_eff k_n). During unloading this sum turns negative (attractive) before the
/// overlap δ returns to zero. The library never lets a contact pull: the force is cut to zero
/// at that instant t*, and the grains leave with the relative speed they have then. Solving the
/// damped oscillator up to t* gives, with ω₀ = √(k_n/m_eff) and τ* = ω₀ t*:
///
/// - ζ < 1:  τ* = (π − 2 asin ζ)/√(1 − ζ²),  e = exp(−ζ τ*)
/// - ζ = 1:  τ* = 2,                          e = exp(−2)
/// - ζ > 1:  with s = √(ζ² − 1), ρ± = −ζ ± s,
///           τ* = ln[(2ζ(ζ + s) − 1)(ζ + s)²]/(2s),
///           e = −(ρ₊ e^{ρ₊τ*} − ρ₋ e^{ρ₋τ*})/(2s)
///
/// The textbook relation ζ = −ln e/√(π² + ln² e) ignores the cut and delivers a larger
/// restitution than requested (0.58 instead of 0.5); damping_ratio_for_restitution() inverts
/// the exact relation instead, so the collision really gives the e requested.

#include <cmath>
#include <numbers>

namespace bedload::contact {

/// \brief Dimensionless force-contact duration τ* = ω₀ t* for the damping ratio \p zeta ≥ 0.
inline double dimensionless_contact_time(double zeta) noexcept {
  constexpr double pi = std::numbers::pi;
  if (zeta < 1.0) {
    if (zeta > 1.0 - 1e-9) return 2.0;
    return (pi - 2.0 * std::asin(zeta)) / std::sqrt(1.0 - zeta * zeta);
  }
  if (zeta < 1.0 + 1e-9) return 2.0;
  const double s = std::sqrt(zeta * zeta - 1.0);
  return std::log((2.0 * zeta * (zeta + s) - 1.0) * (zeta + s) * (zeta + s)) / (2.0 * s);
}

/// \brief Restitution coefficient delivered by damping ratio \p zeta ≥ 0 when the force is cut
/// off where it would turn attractive.
inline double delivered_restitution(double zeta) noexcept {
  const double tau = dimensionless_contact_time(zeta);
  if (zeta <= 1.0 + 1e-9) return std::exp(-zeta * tau);
  const double s = std::sqrt(zeta * zeta - 1.0);
  const double rp = -zeta + s;
  const double rm = -zeta - s;
  return -(rp * std::exp(rp * tau) - rm * std::exp(rm * tau)) / (2.0 * s);
}

/// \brief The damping ratio ζ whose delivered restitution is \p restitution ∈ (0, 1].
/// delivered_restitution() decreases monotonically from 1 (ζ = 0) towards 0, so a bisection
/// converges to round-off; it runs once per contact law, never per contact.
inline double damping_ratio_for_restitution(double restitution) noexcept {
  if (restitution >= 1.0) return 0.0;
  double lo = 0.0;
  double hi = 1.0;
  while (delivered_restitution(hi) > restitution)
    hi *= 2.0;
  for (int iteration = 0; iteration < 200 && hi - lo > 1e-15 * hi; ++iteration) {
    const double mid = 0.5 * (lo + hi);
    (delivered_restitution(mid) > restitution ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace bedload::contact
