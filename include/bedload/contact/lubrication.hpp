#pragma once
/// \file
/// \brief The lubrication part of contact::Law: none (NoLubrication), or the normal force of
/// the thin fluid film between two surfaces about to touch or just parted (NormalLubrication).

#include <bedload/core/error.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/core/types.hpp>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::contact {

/// \brief Which lubrication a configuration asks for (SimulationConfig::lubrication): a Law
/// refuses a configuration that names another than its own.
enum class LubricationModel : std::uint64_t {
  /// \brief None: the grains interact only when they touch (NoLubrication).
  none = 0,
  /// \brief The normal film force of NormalLubrication.
  film = 1,
  /// \brief No film, but each collision's restitution from its Stokes number
  /// (StokesRestitutionDamping).
  stokes_restitution = 2
};

/// \brief Throws ParameterError when the configuration \p c names (in a `lubrication` field)
/// another lubrication than \p model, the contact law's.
template <class Config>
void require_lubrication(const Config& c, LubricationModel model) {
  if constexpr (requires { c.lubrication; }) {
    if (c.lubrication != model) {
      throw_parameter_error("lubrication", static_cast<double>(c.lubrication),
                            std::to_string(static_cast<int>(model)) +
                                " for this contact law (none 0, film 1, stokes_restitution 2)");
    }
  }
}

/// \brief No lubrication: the Law acts on touching pairs alone (the paper's model).
struct NoLubrication {
  /// \brief The Law skips every lubrication term at compile time.
  static constexpr bool enabled = false;
  /// \brief What a configuration for this part names.
  static constexpr LubricationModel model = LubricationModel::none;
};

/// \brief The normal lubrication force of the film between two spheres (or a sphere and a
/// plane) that are not touching: F = 6πη R*² δ̇ / (h + ε_r), along the line of centres,
/// opposing their normal relative motion (it resists approach and, as the film refills,
/// separation).
///
/// - h = −δ ≥ 0 is the gap between the surfaces, δ̇ the approach speed, R* = r_i r_j/(r_i + r_j)
///   (R* = r against a plane), η the fluid's dynamic viscosity.
/// - ε_r, the roughness, regularises the 1/h singularity: the asperities meet before the
///   mean surfaces do, so the film never carries the infinite force that would keep smooth
///   spheres from touching. At h = 0 the solid contact takes over, through the Law's normal,
///   damping and tangential parts, and the film no longer acts.
/// - The force acts within the gap h_c = range × R*, where the lubrication approximation
///   (h ≪ R*) holds; farther apart the grains' drag is the fluid's only force on them.
///
/// Over an approach from h_c to contact the film takes the normal relative speed
/// Δv = 6πη R*²/m_eff · ln((h_c + ε_r)/ε_r) from the pair, whatever the speed, and the same
/// again on the way out. With St = m_eff v/(6πη R*²) (ρ_p v d/(9η) for a sphere meeting a
/// wall) and L = ln((h_c + ε_r)/ε_r), a collision of dry restitution e_dry then rebounds with
/// e = e_dry (1 − L/St) − L/St, and not at all below St_c = L (1 + e_dry)/e_dry
/// (docs/contact.md, "Immersed collisions").
///
/// The tangential lubrication force is left out: it grows only as (8/15) 6πη R* ln(R*/h), so
/// at the closest film and equal speeds it is (8/15) (ε_r/R*) ln(R*/ε_r) of the normal one
/// (1.2% for ε_r = 10⁻³ d between equal grains, less for smoother ones), and once the grains
/// touch, Coulomb friction governs the tangential motion.
struct NormalLubrication {
  /// \brief Dynamic viscosity η of the fluid, Pa s (> 0).
  double viscosity = 1e-3;
  /// \brief Roughness ε_r, m (> 0).
  double roughness = 6e-6;
  /// \brief The film's reach h_c/R* (in (0, 1]).
  double range = 0.1;

  /// \brief The Law evaluates the pairs within h_c, touching or not.
  static constexpr bool enabled = true;
  /// \brief What a configuration for this part names.
  static constexpr LubricationModel model = LubricationModel::film;

  /// \brief η from the configuration's fluid (`fluid.density` × `fluid.kinematic_viscosity`),
  /// ε_r from `lubrication_roughness` (0: 10⁻³ `diameter`) and h_c/R* from
  /// `lubrication_range`. A configuration without a fluid is refused: the film needs one.
  template <class Config>
  [[nodiscard]] static NormalLubrication from_config(const Config& c) {
    NormalLubrication l;
    if constexpr (requires {
                    c.fluid.density;
                    c.fluid.kinematic_viscosity;
                  }) {
      l.viscosity = c.fluid.density * c.fluid.kinematic_viscosity;
    } else {
      throw ParameterError("lubrication", "a configuration without a fluid",
                           "a lubricated contact law needs the fluid's viscosity");
    }
    if constexpr (requires { c.resolved_lubrication_roughness(); }) {
      l.roughness = c.resolved_lubrication_roughness();
    } else {
      l.roughness = c.lubrication_roughness > 0.0 ? c.lubrication_roughness : 1e-3 * c.diameter;
    }
    l.range = c.lubrication_range;
    return l;
  }

  /// \brief Throws ParameterError unless η > 0, ε_r > 0 and h_c/R* ∈ (0, 1].
  void validate() const {
    require_positive("viscosity", viscosity);
    require_positive("lubrication_roughness", roughness);
    require_in_range("lubrication_range", range, 0.0, 1.0, Bounds::left_open);
  }

  /// \brief 6πη, N s/m².
  [[nodiscard]] double coefficient() const noexcept { return 6.0 * std::numbers::pi * viscosity; }

  /// \brief The gap h_c within which the film acts on a pair of radii \p ri and \p rj, m.
  [[nodiscard]] double reach(double ri, double rj) const noexcept {
    return range * (ri * rj / (ri + rj));
  }

  /// \brief L = ln((h_c + ε_r)/ε_r) for the reduced radius \p reduced_radius (m): the speed an
  /// approach through the whole film loses is L/St of the impact speed.
  [[nodiscard]] double log_gap_ratio(double reduced_radius) const noexcept {
    return std::log((range * reduced_radius + roughness) / roughness);
  }

  /// \brief The largest time step that keeps the film's dashpot explicit-stable with margin,
  /// for pairs whose m_eff/R*² is at least \p mass_over_radius2 (kg/m²): c dt ≤ m_eff with
  /// c = 6πη R*²/ε_r, its largest value, reached at touch. (Velocity Verlet relaxes the
  /// approach speed by the factor 1 − c dt/m_eff per step: stable up to 2, monotone up to 1.)
  [[nodiscard]] double max_stable_time_step(double mass_over_radius2) const noexcept {
    return mass_over_radius2 * roughness / coefficient();
  }

  /// \brief The film force of the lanes, positive when it pushes the grains apart, into
  /// \p out: gap \p gap ≥ 0, approach speed \p approach, radii \p ri and \p rj.
  template <class T>
  BEDLOAD_INLINE void force(const T& gap, const T& approach, const T& ri, const T& rj,
                            T& out) const noexcept {
    const T reduced = ri * rj / (ri + rj);
    out = coefficient() * (reduced * reduced) * approach / (gap + roughness);
  }
};

}  // namespace bedload::contact
BEDLOAD_SIMD_KERNELS_END
