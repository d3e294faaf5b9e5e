#pragma once
/// \file
/// \brief The normal dashpot of constant restitution, the damping part of contact::Law.

#include <bedload/core/error.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/core/types.hpp>
#include <cmath>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::contact {

/// \brief A normal dashpot c_n = 2 ζ √(k m_eff) on the normal part's tangent stiffness k, with
/// ζ chosen so that a head-on collision delivers the restitution e_n requested, at any impact
/// speed (for a Hertz spring c_n ∝ δ^¼, Tsuji's form, whose restitution does not depend on the
/// speed either).
///
/// The dashpot integrated by velocity Verlet dissipates a little more than the continuous
/// one: the delivered restitution falls short of e_n by a relative amount C(e_n) (ω dt)²
/// (second order, since the Law treats the first step and the half-step lag). Raising the
/// damping ratio to ζ + ζ₂ k dt²/m_eff cancels that term for every pair and time step. ζ₂ is
/// found once, by bisection on a phase-averaged discrete collision of the unit pair at 10 steps
/// per contact; what remains is fourth order plus a spread of a few tenths of a percent with the
/// phase of the touch (tests/contact and docs/contact.md).
class RestitutionDamping {
 public:
  /// \brief The per-call (constant stiffness) or per-lane terms: ζ₂ k dt².
  template <class K>
  struct Terms {
    /// \brief ζ₂ k dt², N s²/m.
    K dt2;
  };

  /// \brief The dashpot for normal restitution \p restitution ∈ (0, 1].
  explicit RestitutionDamping(double restitution = 0.5) noexcept : m_restitution(restitution) {}

  /// \brief The same, with ζ₂ found at the unit pair's step \p calibration_step (ω₀ dt for a
  /// linear spring) instead of a tenth of this restitution's own contact time: for a damping
  /// that borrows this one's ratios for collisions of other restitutions at one time step
  /// (StokesRestitutionDamping).
  RestitutionDamping(double restitution, double calibration_step) noexcept
      : m_restitution(restitution), m_calibration_step(calibration_step) {}

  /// \brief e_n from the configuration's `restitution`.
  template <class Config>
  [[nodiscard]] static RestitutionDamping from_config(const Config& c) {
    return RestitutionDamping(c.restitution);
  }

  /// \brief Throws ParameterError unless e_n ∈ (0, 1].
  void validate() const {
    require_in_range("restitution", m_restitution, 0.0, 1.0, Bounds::left_open);
  }

  /// \brief The restitution requested.
  [[nodiscard]] double restitution() const noexcept { return m_restitution; }
  /// \brief Damping ratio ζ of the continuous collision that delivers the restitution.
  [[nodiscard]] double damping_ratio() const noexcept { return m_zeta; }
  /// \brief The coefficient ζ₂ of the time-step correction.
  [[nodiscard]] double time_step_correction() const noexcept { return m_zeta_dt2; }

  /// \brief ζ for \p law's normal part, and ζ₂ by bisection on \p law's discrete collision.
  template <class Law>
  void calibrate(Law& law) {
    m_zeta = law.normal().damping_ratio_for_restitution(m_restitution);
    m_zeta_dt2 = 0.0;
    if (!(m_zeta > 0.0)) return;
    const double unit_dt = m_calibration_step > 0.0
                               ? m_calibration_step
                               : law.normal().unit().contact_time(1.0, m_zeta) / 10.0;
    const double x2 = unit_dt * unit_dt;
    Law trial = law;
    auto delivered = [&](double zeta2) {
      trial.damping_for_calibration().m_zeta_dt2 = zeta2;
      return trial.discrete_restitution(unit_dt);
    };
    // Bracket: ζ₂ = −ζ/x² means no damping at the reference step (e ≈ 1); raise ζ₂ from 0 in
    // small increments until the collision is dissipative enough. (Far larger damping would
    // leave the explicit scheme's accurate range, where e rises again.)
    double lo = -m_zeta / x2;
    double hi = 0.0;
    for (int k = 0; k < 100 && delivered(hi) > m_restitution; ++k) {
      lo = hi;
      hi += 0.05 * m_zeta / x2;
    }
    for (int iteration = 0; iteration < 60; ++iteration) {
      const double mid = 0.5 * (lo + hi);
      (delivered(mid) > m_restitution ? lo : hi) = mid;
    }
    m_zeta_dt2 = 0.5 * (lo + hi);
    // Below e ≈ 0.03 (ζ ≈ 2.7) no correction makes the discrete collision at ten steps per
    // contact that dissipative: the bisection then ends where the scheme is no longer
    // accurate, and such a restitution is refused rather than delivered wrong.
    if (!(std::abs(delivered(m_zeta_dt2) - m_restitution) <= 1e-3 * m_restitution)) {
      throw_parameter_error("restitution", m_restitution,
                            "a restitution the dashpot delivers at ten steps per contact (above "
                            "about 0.03)");
    }
  }

  /// \brief ζ₂ k dt² for the stiffness \p k (a double or a pack), into \p out.
  template <class K>
  BEDLOAD_INLINE void terms(const K& k, double dt, Terms<K>& out) const noexcept {
    out.dt2 = m_zeta_dt2 * k * dt * dt;
  }

  /// \brief c_n = 2 √k √m_eff (ζ + ζ₂ k dt²/m_eff) into \p out, from the normal part's
  /// \p normal terms. (Packs are written to references, never returned: see simd.hpp.)
  template <class R, class K, class T>
  BEDLOAD_INLINE void coefficient(const R& normal, const Terms<K>& t, const T& sqrt_m,
                                  const T& mass, T& out) const noexcept {
    out = normal.two_sqrt_stiffness * sqrt_m * (m_zeta + t.dt2 / mass);
  }

 private:
  double m_restitution;
  double m_calibration_step = 0.0;
  double m_zeta = 0.0;
  double m_zeta_dt2 = 0.0;
};

}  // namespace bedload::contact
BEDLOAD_SIMD_KERNELS_END
