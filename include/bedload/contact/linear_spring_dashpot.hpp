#pragma once
/// \file
/// \brief The paper's contact law (§2.1): linear spring-dashpot normal force with a constant
/// restitution coefficient, tangential spring with a Coulomb limit.

#include <bedload/contact/contact_geometry.hpp>
#include <bedload/contact/restitution.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <cmath>
#include <cstdint>

namespace bedload::contact {

/// \brief Parameters of LinearSpringDashpot, SI units.
struct LinearSpringDashpotParameters {
  /// \brief Normal spring stiffness k_n, N/m (> 0). See rigid_grain_stiffness() for the paper's
  /// rule.
  double normal_stiffness = 1e5;
  /// \brief k_t / k_n (> 0). 0.5 in the published runs.
  double tangential_stiffness_ratio = 0.5;
  /// \brief Normal restitution coefficient e_n ∈ (0, 1], delivered exactly by a binary collision.
  double restitution = 0.5;
  /// \brief Coulomb friction coefficient μ ≥ 0: |F_t| ≤ μ F_n.
  double friction = 0.4;
  /// \brief Tangential damping ratio ζ_t ≥ 0, c_t = 2 ζ_t √(m_eff k_t); 0 (off) by default.
  double tangential_damping_ratio = 0.0;
};

/// \brief The paper's stiffness rule for rigid grains: k_n = ratio × P_max × d, where P_max is
/// the largest static granular pressure in the bed (at the bottom of the mobile layers).
/// ratio ≥ 10⁴ keeps the overlaps below about 10⁻⁴ d there.
inline double rigid_grain_stiffness(double max_pressure, double diameter, double ratio = 1e4) {
  require_positive("max_pressure", max_pressure);
  require_positive("diameter", diameter);
  require_positive("stiffness_ratio", ratio);
  return ratio * max_pressure * diameter;
}

/// \brief Linear spring-dashpot with Coulomb friction; a ContactLaw.
///
/// Normal: F_n = max(0, k_n δ + c_n δ̇), c_n = 2 ζ_n √(m_eff k_n), with ζ_n chosen by
/// damping_ratio_for_restitution() so that the cut-off force delivers e_n exactly.
/// Tangential: a spring ξ (the history) that is first rotated into the current tangent plane
/// (keeping its length, so a rolling pair does not lose or gain stored force), then
/// incremented by v_t dt; F_t = −k_t ξ − c_t v_t, capped at μ F_n, in which case ξ is truncated
/// to the spring length that gives the capped force. Torques are r n × F_t on both grains.
class LinearSpringDashpot {
 public:
  /// \brief The per-contact memory: the tangential spring elongation ξ, m.
  struct history_type {
    /// \brief Tangential spring elongation, m.
    Vec3 spring = Vec3::Zero();
    /// \brief Approach speed δ̇ at the previous step (half-step velocities), m/s.
    double previous_approach = 0.0;
    /// \brief Whether the pair already touched at the previous step (0 or 1). A byte, not a
    /// bool: histories are checkpointed bit for bit, and every byte read back from a damaged
    /// file must still be a valid value (the checkpoint fuzzer found a bool holding 254).
    std::uint8_t touching = 0;
  };

  /// \brief Validate \p parameters and precompute the damping ratios.
  explicit LinearSpringDashpot(const LinearSpringDashpotParameters& parameters = {})
      : m_p(parameters) {
    require_positive("normal_stiffness", m_p.normal_stiffness);
    require_positive("tangential_stiffness_ratio", m_p.tangential_stiffness_ratio);
    require_in_range("restitution", m_p.restitution, 0.0, 1.0, Bounds::left_open);
    require_non_negative("friction", m_p.friction);
    require_non_negative("tangential_damping_ratio", m_p.tangential_damping_ratio);
    m_kt = m_p.normal_stiffness * m_p.tangential_stiffness_ratio;
    m_zeta_n = damping_ratio_for_restitution(m_p.restitution);
    m_two_sqrt_kn = 2.0 * std::sqrt(m_p.normal_stiffness);
    m_two_zeta_t_sqrt_kt = 2.0 * m_p.tangential_damping_ratio * std::sqrt(m_kt);
    if (m_zeta_n > 0.0) m_zeta_dt2 = calibrate_time_step_correction();
  }

  /// \brief The parameters this law was built from.
  [[nodiscard]] const LinearSpringDashpotParameters& parameters() const noexcept { return m_p; }
  /// \brief Normal damping ratio ζ_n that delivers the requested restitution.
  [[nodiscard]] double normal_damping_ratio() const noexcept { return m_zeta_n; }
  /// \brief Tangential stiffness k_t, N/m.
  [[nodiscard]] double tangential_stiffness() const noexcept { return m_kt; }

  /// \brief Duration of the normal force in a binary collision of effective mass \p m_eff, s.
  [[nodiscard]] double contact_time(double m_eff) const noexcept {
    return dimensionless_contact_time(m_zeta_n) * std::sqrt(m_eff / m_p.normal_stiffness);
  }

  /// \brief Largest stable velocity-Verlet step for a pair of effective mass \p m_eff, s.
  ///
  /// The fastest mode is the normal spring (ω² = k_n/m_eff) or the tangential one, whose
  /// effective stiffness includes rotation: for solid spheres 1/m_t = (1 + r²m/I)/m_eff
  /// = 3.5/m_eff. Verlet with a dashpot of ratio ζ is stable for ω dt < 2(√(1 + ζ²) − ζ).
  [[nodiscard]] double max_stable_time_step(double m_eff) const noexcept {
    const double omega_n = std::sqrt(m_p.normal_stiffness / m_eff);
    const double omega_t = std::sqrt(3.5 * m_kt / m_eff);
    const double limit_n = 2.0 * (std::sqrt(1.0 + m_zeta_n * m_zeta_n) - m_zeta_n) / omega_n;
    const double zt = m_p.tangential_damping_ratio;
    const double limit_t = 2.0 * (std::sqrt(1.0 + zt * zt) - zt) / omega_t;
    return limit_n < limit_t ? limit_n : limit_t;
  }

  /// \brief Force and torques of one touching pair; updates the tangential spring \p h.
  [[nodiscard]] BEDLOAD_INLINE ContactForce force(const ContactGeometry& g, history_type& h,
                                                  double dt) const noexcept {
    const Vec3& n = g.normal;
    const double sqrt_m = std::sqrt(g.effective_mass);
    const double approach = g.relative_velocity.dot(n);
    const double kn = m_p.normal_stiffness;
    // ζ = ζ_n + ζ₂ (ω₀ dt)², with (ω₀ dt)² = k_n dt²/m_eff: see calibrate_time_step_correction().
    const double cn =
        m_two_sqrt_kn * sqrt_m * (m_zeta_n + m_zeta_dt2 * kn * dt * dt / g.effective_mass);
    const Vec3 vt = g.relative_velocity - approach * n;
    Vec3& xi = h.spring;
    double fn;
    if (!h.touching && approach > 0.0 && g.overlap < approach * dt) {
      // First step of an impact: the grains touched t_in = δ/δ̇ ago, inside the last step.
      // The dashpot force jumps from 0 to c_n δ̇ at the touch; its impulse up to t + dt/2 is
      // exactly c_n u, with u = δ + δ̇ dt/2 the overlap then. Using that impulse instead of
      // c_n δ̇ dt removes the first-order error that the phase of the touch within the step
      // would otherwise put into the delivered restitution. (The spring force starts from 0
      // continuously and needs no such care.)
      const double u = g.overlap + 0.5 * dt * approach;
      fn = kn * g.overlap + cn * u / dt;
      xi = vt * (g.overlap / approach);
    } else {
      // The relative velocity handed over is the half-step one, dt/2 behind the positions;
      // extrapolating the approach speed linearly to the current instant makes the dashpot
      // second order in dt, so the delivered restitution converges as (dt/t_c)².
      const double approach_now = 1.5 * approach - 0.5 * h.previous_approach;
      fn = kn * g.overlap + cn * approach_now;
      // Rotate the spring into the current tangent plane, keeping its length: project, then
      // rescale by f = (1 − c)^(−1/2), c = (ξ·n)²/|ξ|². The normal turns little in one step
      // (c ~ 1e-6), where the series 1 + c/2 + 3c²/8 + 5c³/16 is exact to round-off (the next
      // term, 35c⁴/128, is below 3e-17 for c < 1e-4) and saves a square root.
      const double xi_len2 = xi.squaredNorm();
      const double xi_n = xi.dot(n);
      if (xi_len2 > 0.0) {
        xi -= xi_n * n;
        const double c = xi_n * xi_n / xi_len2;
        const double f = c < 1e-4  ? 1.0 + c * (0.5 + c * (0.375 + c * 0.3125))
                         : c < 1.0 ? 1.0 / std::sqrt(1.0 - c)
                                   : 0.0;  // ξ along n: nothing left in the plane
        xi *= f;
      }
      xi += vt * dt;
    }
    h.touching = 1;
    h.previous_approach = approach;
    fn = fn > 0.0 ? fn : 0.0;  // a contact never pulls (see restitution.hpp)

    const double ct = m_two_zeta_t_sqrt_kt * sqrt_m;
    Vec3 ft = -m_kt * xi - ct * vt;
    const double ft_max = m_p.friction * fn;
    const double ft_len2 = ft.squaredNorm();
    if (ft_len2 > ft_max * ft_max) {
      ft *= ft_max / std::sqrt(ft_len2);
      xi = -(ft + ct * vt) / m_kt;  // truncate the spring at the Coulomb limit
    }
    const Vec3 n_cross_ft = n.cross(ft);
    return ContactForce{-fn * n + ft, g.radius_i * n_cross_ft, g.radius_j * n_cross_ft, fn};
  }

  /// \brief The coefficient ζ₂ of the time-step correction of the damping ratio.
  [[nodiscard]] double damping_time_step_correction() const noexcept { return m_zeta_dt2; }

  /// \brief Restitution that this law's discrete velocity-Verlet collision delivers for a
  /// head-on impact with ω₀ dt = \p omega_dt, averaged over \p phases evenly spread instants
  /// of first touch within a step. Used for the calibration and by the tests.
  [[nodiscard]] double discrete_restitution(double omega_dt, int phases = 16) const noexcept {
    // Dimensionless pair: k_n = 1, m_eff = 1, approach speed 1; the damping ratio and its
    // correction are the same in any units.
    LinearSpringDashpot unit = *this;
    unit.m_p.normal_stiffness = 1.0;
    unit.m_two_sqrt_kn = 2.0;
    double sum = 0.0;
    for (int k = 0; k < phases; ++k) {
      const double dt = omega_dt;
      double overlap = -(k + 0.5) / phases * dt;
      double approach = 1.0;
      double fn = 0.0;
      bool touched = false;
      history_type h;
      for (int step = 0; step < 1000000; ++step) {
        const double half = approach - 0.5 * dt * fn;
        overlap += dt * half;
        if (overlap > 0.0) {
          const ContactGeometry g{Vec3::UnitX(), overlap, Vec3(half, 0.0, 0.0), 1.0, 1.0, 1.0};
          fn = unit.force(g, h, dt).normal_force;
          touched = true;
        } else {
          fn = 0.0;
          h = history_type{};
          if (touched) {
            approach = half;
            break;
          }
        }
        approach = half - 0.5 * dt * fn;
      }
      sum += -approach;
    }
    return sum / phases;
  }

 private:
  /// The dashpot integrated by velocity Verlet dissipates a little more than the continuous
  /// one: the delivered restitution falls short of e_n by a relative amount C(e_n) (ω₀ dt)²
  /// (second order, since the first step and the half-step lag are treated above). Raising
  /// the damping ratio to ζ_n + ζ₂ (ω₀ dt)² cancels that term for every pair and time step.
  /// ζ₂ is found once, by bisection on a phase-averaged discrete collision at 10 steps per
  /// contact; what remains is fourth order plus a spread of a few tenths of a percent with the
  /// phase of the touch (see tests/contact and docs/contact.md).
  double calibrate_time_step_correction() const noexcept {
    const double omega_dt = dimensionless_contact_time(m_zeta_n) / 10.0;
    const double x2 = omega_dt * omega_dt;
    LinearSpringDashpot trial = *this;
    auto delivered = [&](double zeta2) {
      trial.m_zeta_dt2 = zeta2;
      return trial.discrete_restitution(omega_dt);
    };
    // Bracket: ζ₂ = −ζ_n/x² means no damping at the reference step (e ≈ 1); raise ζ₂ from 0
    // in small increments until the collision is dissipative enough. (Far larger damping
    // would leave the explicit scheme's accurate range, where e rises again.)
    double lo = -m_zeta_n / x2;
    double hi = 0.0;
    for (int k = 0; k < 100 && delivered(hi) > m_p.restitution; ++k) {
      lo = hi;
      hi += 0.05 * m_zeta_n / x2;
    }
    for (int iteration = 0; iteration < 60; ++iteration) {
      const double mid = 0.5 * (lo + hi);
      (delivered(mid) > m_p.restitution ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

  LinearSpringDashpotParameters m_p;
  double m_kt = 0.0;
  double m_zeta_n = 0.0;
  double m_zeta_dt2 = 0.0;
  double m_two_sqrt_kn = 0.0;
  double m_two_zeta_t_sqrt_kt = 0.0;
};

}  // namespace bedload::contact
