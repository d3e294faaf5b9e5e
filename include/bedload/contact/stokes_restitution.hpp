#pragma once
/// \file
/// \brief StokesRestitutionDamping: a damping part of contact::Law whose restitution depends
/// on each collision's Stokes number, e = e_dry f(St), the effect of the fluid film without
/// resolving it.

#include <algorithm>
#include <array>
#include <bedload/contact/damping.hpp>
#include <bedload/contact/law.hpp>
#include <bedload/contact/lubrication.hpp>
#include <bedload/contact/normal.hpp>
#include <bedload/contact/tangential.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/core/types.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::contact {

/// \brief The f of e = e_dry f(St) (StokesRestitutionDamping).
enum class StokesCorrelation : std::uint64_t {
  /// \brief Lubrication theory for a film of fixed reach and roughness: f = 1 − St_c/St
  /// (NormalLubrication's result, and Davis, Serayssol & Hinch 1986 for elastic spheres).
  lubrication_theory = 0,
  /// \brief The fit of Legendre et al. (2006) to the experiments: f = exp(−β/St), β = 35.
  exponential = 1
};

/// \brief A normal dashpot c_n = 2 ζ √(k m_eff) whose ζ is chosen anew at each contact's first
/// step, for the restitution e = e_dry f(St*) of that collision, with St* = m_eff v/(6πη R*²)
/// from its approach speed v (ρ_p v d/(9η) for a sphere meeting a wall).
///
/// - f is lubrication theory's 1 − St_c/St or the experiments' exp(−β/St) (StokesCorrelation).
/// - ζ(e) and the time-step correction ζ₂(e) of RestitutionDamping are tabulated once, at 48
///   restitutions evenly spread in ln e from `floor` to e_dry, and interpolated.
/// - A collision whose e falls below `floor` (0.05) does not rebound: its dashpot is critical
///   (ζ = 1) on the half-step approach speed, whose discrete motion does not oscillate, and it
///   may pull, so the grains stay together, their overlap relaxing to zero, as the film would
///   hold them (the pull is not counted in the Coulomb limit). With e_dry = 0.9 and the
///   lubrication-theory f that is every collision below 1.06 St_c; with the exponential one, below
///   St = 12.1.
/// - The contact time, hence the time step, is that of the most damped collision that
///   rebounds (e = 0.05), about half the dry one's, so that it too is resolved.
///
/// Each contact keeps its ζ and ζ₂ (ImpactHistory, 48 bytes). The stable step accounts for the
/// largest ζ a contact may take (largest_damping_ratio()).
class StokesRestitutionDamping {
 public:
  /// \brief Each contact's ζ and ζ₂ live in its history.
  static constexpr bool per_contact = true;
  /// \brief What a configuration for this part names (SimulationConfig::lubrication).
  static constexpr LubricationModel lubrication_model = LubricationModel::stokes_restitution;
  /// \brief Restitutions below this one are taken as no rebound (the dashpot delivers no
  /// smaller one accurately: RestitutionDamping).
  static constexpr double floor = 0.05;
  /// \brief Restitutions tabulated.
  static constexpr std::size_t nodes = 48;

  /// \brief The per-call (constant stiffness) or per-lane terms: k dt².
  template <class K>
  struct Terms {
    /// \brief k dt², N s²/m.
    K dt2;
  };

  /// \brief The part for the dry restitution \p restitution ∈ (0, 1], the fluid's dynamic
  /// viscosity \p viscosity (Pa s), the correlation \p correlation and its constant \p constant
  /// (St_c for lubrication_theory, β for exponential).
  StokesRestitutionDamping(double restitution, double viscosity,
                           StokesCorrelation correlation = StokesCorrelation::exponential,
                           double constant = 35.0) noexcept
      : m_restitution(restitution),
        m_viscosity(viscosity),
        m_correlation(correlation),
        m_constant(constant) {}

  /// \brief e_dry from `restitution`, η from the fluid, the correlation from
  /// `stokes_correlation` and its constant from `critical_stokes` or `stokes_decay`. A
  /// configuration without a fluid is refused.
  template <class Config>
  [[nodiscard]] static StokesRestitutionDamping from_config(const Config& c) {
    if constexpr (requires {
                    c.fluid.density;
                    c.fluid.kinematic_viscosity;
                  }) {
      const bool theory = c.stokes_correlation == StokesCorrelation::lubrication_theory;
      return StokesRestitutionDamping(c.restitution, c.fluid.density * c.fluid.kinematic_viscosity,
                                      c.stokes_correlation,
                                      theory ? c.critical_stokes : c.stokes_decay);
    } else {
      throw ParameterError("lubrication", "a configuration without a fluid",
                           "a Stokes-number restitution needs the fluid's viscosity");
    }
  }

  /// \brief Throws ParameterError unless e_dry ∈ (floor, 1], η > 0, the correlation is one of
  /// StokesCorrelation's and its constant is > 0.
  void validate() const {
    require_in_range("restitution", m_restitution, floor, 1.0, Bounds::left_open);
    require_positive("viscosity", m_viscosity);
    if (m_correlation != StokesCorrelation::lubrication_theory &&
        m_correlation != StokesCorrelation::exponential) {
      throw_parameter_error("stokes_correlation", static_cast<double>(m_correlation),
                            "lubrication_theory (0) or exponential (1)");
    }
    require_positive(
        m_correlation == StokesCorrelation::lubrication_theory ? "critical_stokes" : "stokes_decay",
        m_constant);
  }

  /// \brief e_dry.
  [[nodiscard]] double restitution() const noexcept { return m_restitution; }
  /// \brief η, Pa s.
  [[nodiscard]] double viscosity() const noexcept { return m_viscosity; }
  /// \brief The correlation.
  [[nodiscard]] StokesCorrelation correlation() const noexcept { return m_correlation; }
  /// \brief Its constant (St_c or β).
  [[nodiscard]] double constant() const noexcept { return m_constant; }
  /// \brief ζ of the most damped collision that rebounds, e = floor, the shortest: the contact
  /// time, hence the time step, is that collision's, so that it is resolved as well.
  [[nodiscard]] double damping_ratio() const noexcept { return m_zeta[0]; }
  /// \brief The largest ζ a contact takes (for the stable step): the same, or 1, a pair that
  /// does not part.
  [[nodiscard]] double largest_damping_ratio() const noexcept { return std::max(1.0, m_zeta[0]); }
  /// \brief ζ of the dry collision.
  [[nodiscard]] double dry_damping_ratio() const noexcept { return m_zeta[nodes - 1]; }

  /// \brief f(St) of the correlation, in [0, 1].
  [[nodiscard]] double factor(double stokes) const noexcept {
    if (!(stokes > 0.0)) return 0.0;
    if (m_correlation == StokesCorrelation::lubrication_theory) {
      return std::max(0.0, 1.0 - m_constant / stokes);
    }
    return std::exp(-m_constant / stokes);
  }

  /// \brief The restitution this part gives a collision of Stokes number \p stokes: e_dry f,
  /// or 0 below `floor`.
  [[nodiscard]] double restitution_at(double stokes) const noexcept {
    const double f = factor(stokes);
    return m_restitution * f < floor ? 0.0 : m_restitution * f;
  }

  /// \brief Tabulate ζ(e) and ζ₂(e) of RestitutionDamping for \p law's normal and tangential
  /// parts.
  template <class Law>
  void calibrate(Law& law) {
    using Dry =
        contact::Law<typename Law::normal_type, RestitutionDamping, typename Law::tangential_type>;
    const double lo = std::log(floor);
    const double hi = std::log(m_restitution);
    // The time step resolves the shortest contact, the most damped (contact_time() uses its
    // ζ): every ζ₂ is calibrated at that step, a tenth of its contact time.
    const double zeta_floor = law.normal().damping_ratio_for_restitution(floor);
    const double step = law.normal().unit().contact_time(1.0, zeta_floor) / 10.0;
    for (std::size_t k = 0; k < nodes; ++k) {
      const double e =
          k + 1 == nodes
              ? m_restitution
              : std::exp(lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(nodes - 1));
      const Dry dry(law.normal(), RestitutionDamping(e, step), law.tangential());
      m_zeta[k] = dry.damping().damping_ratio();
      m_zeta_dt2[k] = dry.damping().time_step_correction();
    }
    m_log_lo = lo;
    m_log_step = (hi - lo) / static_cast<double>(nodes - 1);
  }

  /// \brief k dt² for the stiffness \p k, into \p out.
  template <class K>
  BEDLOAD_INLINE void terms(const K& k, double dt, Terms<K>& out) const noexcept {
    out.dt2 = k * dt * dt;
  }

  /// \brief ζ and ζ₂ of a collision of restitution \p e (0: the pair does not part: ζ = −1,
  /// read by the Law as a critical dashpot that may pull).
  void ratios(double e, double& zeta, double& zeta2) const noexcept {
    if (!(e > 0.0)) {
      zeta = -1.0;
      zeta2 = 0.0;
      return;
    }
    const double x =
        std::clamp((std::log(e) - m_log_lo) / m_log_step, 0.0, static_cast<double>(nodes - 1));
    const auto k = std::min(static_cast<std::size_t>(x), nodes - 2);
    const double w = x - static_cast<double>(k);
    zeta = m_zeta[k] + w * (m_zeta[k + 1] - m_zeta[k]);
    zeta2 = m_zeta_dt2[k] + w * (m_zeta_dt2[k + 1] - m_zeta_dt2[k]);
  }

  /// \brief For the lanes of \p l whose contact is new (\p fresh), ζ and ζ₂ into l.zeta and
  /// l.zeta2 from the approach speed \p approach: one lane at a time (new contacts are few).
  template <class Lane, class T, class M>
  BEDLOAD_INLINE void choose(Lane& l, const M& fresh, const T& approach) const noexcept {
    constexpr std::size_t w = simd::width_of<T>;
    alignas(64) double is_new[w], v[w], m[w], ri[w], rj[w], zeta[w], zeta2[w];
    simd::store(is_new, simd::select(fresh, l.mass * 0.0 + 1.0, 0.0));
    simd::store(v, approach);
    simd::store(m, l.mass);
    simd::store(ri, l.ri);
    simd::store(rj, l.rj);
    simd::store(zeta, l.zeta);
    simd::store(zeta2, l.zeta2);
    const double coefficient = 6.0 * std::numbers::pi * m_viscosity;
    for (std::size_t k = 0; k < w; ++k) {
      if (is_new[k] == 0.0) continue;
      const double reduced = ri[k] * rj[k] / (ri[k] + rj[k]);
      const double stokes = m[k] * v[k] / (coefficient * reduced * reduced);
      ratios(restitution_at(stokes), zeta[k], zeta2[k]);
    }
    l.zeta = simd::load<T>(zeta);
    l.zeta2 = simd::load<T>(zeta2);
  }

  /// \brief c_n = 2 √k √m_eff (ζ + ζ₂ k dt²/m_eff) into \p out, with the lanes' own ζ and
  /// ζ₂ (the Law replaces the force of the lanes whose ζ < 0).
  template <class R, class K, class T>
  BEDLOAD_INLINE void coefficient(const R& normal, const Terms<K>& t, const T& sqrt_m,
                                  const T& mass, const T& zeta, const T& zeta2,
                                  T& out) const noexcept {
    out = normal.two_sqrt_stiffness * sqrt_m * (zeta + zeta2 * t.dt2 / mass);
  }

 private:
  double m_restitution;
  double m_viscosity;
  StokesCorrelation m_correlation;
  double m_constant;
  std::array<double, nodes> m_zeta{};
  std::array<double, nodes> m_zeta_dt2{};
  double m_log_lo = 0.0;
  double m_log_step = 1.0;
};

/// \brief The paper's spring and friction with the Stokes-number restitution: a contact
/// collision in a viscous fluid rebounds with e_dry f(St), and not at all at small St.
using StokesSpringDashpot = Law<LinearSpring, StokesRestitutionDamping, CoulombSpring>;

}  // namespace bedload::contact
BEDLOAD_SIMD_KERNELS_END
