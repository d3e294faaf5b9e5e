#pragma once
/// \file
/// \brief The paper's contact law (§2.1): linear spring-dashpot normal force with a constant
/// restitution coefficient, tangential spring with a Coulomb limit.

#include <bedload/contact/damping.hpp>
#include <bedload/contact/law.hpp>
#include <bedload/contact/normal.hpp>
#include <bedload/contact/tangential.hpp>
#include <bedload/core/error.hpp>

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

/// \brief The paper's law: contact::Law of a LinearSpring, the RestitutionDamping dashpot and
/// the CoulombSpring tangential model, built from LinearSpringDashpotParameters; a ContactLaw.
///
/// Normal: F_n = max(0, k_n δ + c_n δ̇), c_n = 2 ζ_n √(m_eff k_n), with ζ_n chosen by
/// damping_ratio_for_restitution() so that the cut-off force delivers e_n exactly.
/// Tangential: a spring ξ (the history) rotated into the current tangent plane, then
/// incremented by v_t dt; F_t = −k_t ξ − c_t v_t, capped at μ F_n (contact/tangential.hpp).
class LinearSpringDashpot : public Law<LinearSpring, RestitutionDamping, CoulombSpring> {
  using Base = Law<LinearSpring, RestitutionDamping, CoulombSpring>;

 public:
  /// \brief Validate \p parameters and calibrate the damping.
  explicit LinearSpringDashpot(const LinearSpringDashpotParameters& parameters = {})
      : LinearSpringDashpot(
            LinearSpring{parameters.normal_stiffness}, RestitutionDamping(parameters.restitution),
            CoulombSpring{parameters.tangential_stiffness_ratio, parameters.friction,
                          parameters.tangential_damping_ratio}) {}

  /// \brief The law from the configuration: each part's `from_config` (k_n from
  /// `normal_stiffness` or the rigid-grain rule, `restitution`, `tangential_stiffness_ratio`,
  /// `friction`).
  template <class Config>
  [[nodiscard]] static LinearSpringDashpot from_config(const Config& c) {
    require_lubrication(c, LubricationModel::none);
    return LinearSpringDashpot(LinearSpring::from_config(c), RestitutionDamping::from_config(c),
                               CoulombSpring::from_config(c));
  }

  /// \brief The parameters of this law, read from its parts.
  [[nodiscard]] LinearSpringDashpotParameters parameters() const noexcept {
    LinearSpringDashpotParameters p;
    p.normal_stiffness = normal().stiffness;
    p.restitution = damping().restitution();
    p.tangential_stiffness_ratio = tangential().stiffness_ratio;
    p.friction = tangential().friction;
    p.tangential_damping_ratio = tangential().damping_ratio;
    return p;
  }
  /// \brief Normal damping ratio ζ_n that delivers the requested restitution.
  [[nodiscard]] double normal_damping_ratio() const noexcept { return damping().damping_ratio(); }
  /// \brief Tangential stiffness k_t, N/m.
  [[nodiscard]] double tangential_stiffness() const noexcept {
    return tangential().stiffness(normal().stiffness);
  }
  /// \brief The coefficient ζ₂ of the time-step correction of the damping ratio.
  [[nodiscard]] double damping_time_step_correction() const noexcept {
    return damping().time_step_correction();
  }

 private:
  LinearSpringDashpot(const LinearSpring& normal, const RestitutionDamping& damping,
                      const CoulombSpring& tangential)
      : Base(normal, damping, tangential) {}
};

/// \brief The paper's law with the lubrication film of NormalLubrication between grains about
/// to touch or just parted (docs/contact.md, "Immersed collisions").
using LubricatedSpringDashpot =
    Law<LinearSpring, RestitutionDamping, CoulombSpring, NormalLubrication>;

}  // namespace bedload::contact
