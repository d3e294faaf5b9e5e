#pragma once
/// \file
/// \brief The rheology of the transported layer from time-averaged depth profiles: shear rate,
/// inertial number I, friction coefficient μ, the mixture momentum balance (paper Eqs. 11-12)
/// and the split into a grain-dominated and a fluid-dominated part at the shear-rate peak.
///
/// Everything here works on plain vectors, one entry per slab, so that it applies equally to
/// the profiles of a running Simulation and to a profiles.csv read back from disk.

#include <algorithm>
#include <bedload/core/error.hpp>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace bedload::analysis {

/// \brief Time-averaged depth profiles, one entry per slab of a uniform grid.
///
/// The standard-error vectors may be left empty when no error estimate exists; the derived
/// errors are then zero and the fits are unweighted.
struct MeanProfiles {
  std::vector<double> z;                      ///< \brief Slab centres, m, increasing, uniform.
  std::vector<double> phi;                    ///< \brief Solid volume fraction φ.
  std::vector<double> velocity;               ///< \brief Streamwise grain velocity ⟨v_x⟩, m/s.
  std::vector<double> particle_shear_stress;  ///< \brief τ^p_xz, Pa.
  std::vector<double> particle_pressure;      ///< \brief P^p = −σ^p_zz, Pa.
  std::vector<double> fluid_viscous_stress;  ///< \brief ⟨τ^f_xz⟩ (Eq. 3), Pa; 0 outside the fluid.
  std::vector<double> reynolds_stress;       ///< \brief R^f_xz (Eq. 4), Pa; 0 outside the fluid.
  std::vector<double> phi_se;                ///< \brief Standard error of φ (optional).
  std::vector<double> velocity_se;           ///< \brief Standard error of ⟨v_x⟩ (optional).
  std::vector<double> shear_stress_se;       ///< \brief Standard error of τ^p_xz (optional).
  std::vector<double> pressure_se;           ///< \brief Standard error of P^p (optional).

  /// \brief Number of slabs.
  [[nodiscard]] std::size_t size() const noexcept { return z.size(); }

  /// \brief Throws ParameterError unless every required vector has size() entries, the
  /// optional ones have size() or none, and z is increasing with a uniform spacing.
  void validate() const {
    const std::size_t n = z.size();
    if (n < 3) throw_parameter_error("profiles.slabs", static_cast<double>(n), ">= 3");
    auto same = [n](const char* name, const std::vector<double>& v, bool optional) {
      if (v.size() == n || (optional && v.empty())) return;
      throw_parameter_error(std::string("profiles.") + name + ".size",
                            static_cast<double>(v.size()),
                            std::to_string(n) + (optional ? " (or 0: no error estimate)" : ""));
    };
    same("phi", phi, false);
    same("velocity", velocity, false);
    same("particle_shear_stress", particle_shear_stress, false);
    same("particle_pressure", particle_pressure, false);
    same("fluid_viscous_stress", fluid_viscous_stress, false);
    same("reynolds_stress", reynolds_stress, false);
    same("phi_se", phi_se, true);
    same("velocity_se", velocity_se, true);
    same("shear_stress_se", shear_stress_se, true);
    same("pressure_se", pressure_se, true);
    const double dz = z[1] - z[0];
    require_positive("profiles.dz", dz);
    for (std::size_t k = 1; k < n; ++k) {
      if (!(std::abs(z[k] - z[k - 1] - dz) <= 1e-6 * dz)) {
        throw_parameter_error(
            "profiles.z[" + std::to_string(k) + "] - z[" + std::to_string(k - 1) + "]",
            z[k] - z[k - 1], "the uniform spacing " + detail::format_value(dz));
      }
    }
  }
};

/// \brief What the analysis needs to know about the run, and the choices it makes.
struct RheologySettings {
  double diameter = 6e-3;            ///< \brief Grain diameter d, m (> 0).
  double particle_density = 2500.0;  ///< \brief ρ_p, kg/m³ (> 0).
  double fluid_density = 1000.0;     ///< \brief ρ_f, kg/m³ (≥ 0).
  double gravity = 9.81;             ///< \brief g, m/s² (> 0).
  double slope = 0.1;                ///< \brief Slope angle α, rad, in [0, π/2).
  double fluid_bottom = 0.0;         ///< \brief z of the no-slip wall: no fluid below, m.
  double surface_height = 0.0;       ///< \brief z of the free surface h, m (> fluid_bottom).
  /// \brief Half-width of the window of the local linear regression that gives γ̇ = d⟨v_x⟩/dz,
  /// m. The window holds max(1, round(w / dz)) slabs on each side, truncated at the ends; with
  /// one slab on each side the regression is the central difference. 0: central differences.
  double derivative_half_width = 0.0;
  /// \brief Slabs with less solid than this are left out of both parts (too few grains for a
  /// stress or a shear rate to mean anything).
  double min_solid_fraction = 1e-3;
  /// \brief A slab joins the grain-dominated part only if its shear rate is at least this many
  /// standard errors above zero (when errors are known): a creeping bed whose velocity is within
  /// its noise has no measurable I.
  double min_significance = 2.0;
  /// \brief The momentum-balance residual is judged above fluid_bottom + this height, m; below,
  /// the fixed grains take an unmeasured reaction. Negative: one diameter.
  double balance_bottom_offset = -1.0;

  /// \brief Throws ParameterError naming the first bad setting.
  void validate() const {
    require_positive("diameter", diameter);
    require_positive("particle_density", particle_density);
    require_non_negative("fluid_density", fluid_density);
    require_positive("gravity", gravity);
    require_in_range("slope", slope, 0.0, 1.5707963267948966, Bounds::right_open);
    require_finite("fluid_bottom", fluid_bottom);
    if (!(surface_height > fluid_bottom)) {
      throw_parameter_error("surface_height", surface_height,
                            "> fluid_bottom = " + detail::format_value(fluid_bottom));
    }
    require_non_negative("derivative_half_width", derivative_half_width);
    require_in_range("min_solid_fraction", min_solid_fraction, 0.0, 1.0, Bounds::right_open);
    require_non_negative("min_significance", min_significance);
    require_finite("balance_bottom_offset", balance_bottom_offset);
  }
};

/// \brief Which part of the flow a slab belongs to (paper §3, Fig. 2).
enum class FlowPart : int {
  excluded = 0,  ///< outside both parts (no grains, no pressure, or no measurable shear)
  grain = 1,     ///< grain-dominated: at or below the shear-rate peak (• in the paper)
  fluid = 2,     ///< fluid-dominated: above the shear-rate peak (+ in the paper)
};

/// \brief The derived profiles, one entry per slab, and the balance summary.
struct RheologyProfiles {
  std::vector<double> shear_rate;          ///< \brief γ̇ = d⟨v_x⟩/dz, 1/s.
  std::vector<double> shear_rate_se;       ///< \brief Its standard error (0 if unknown).
  std::vector<double> inertial_number;     ///< \brief I = |γ̇| d / √(P/ρ_p); 0 where P ≤ 0.
  std::vector<double> inertial_number_se;  ///< \brief Its standard error, first order.
  std::vector<double> friction;            ///< \brief μ = τ^p_xz / P^p; 0 where P ≤ 0.
  std::vector<double> friction_se;         ///< \brief Its standard error, first order.
  /// \brief Weight term of Eq. 12: g sin α ∫_z^h (ρ_p φ + ρ_f ε) dz', Pa, with ε = 1 − φ
  /// inside the fluid (fluid_bottom ≤ z ≤ h) and 0 outside.
  std::vector<double> weight;
  /// \brief Eq. 12 residual: weight − τ^f_xz − R^f_xz − τ^p_xz, Pa.
  std::vector<double> residual;
  std::vector<FlowPart> part;  ///< \brief Grain- or fluid-dominated, or excluded.
  /// \brief Index of the shear-rate peak (size() of the input if none was found).
  std::size_t peak = 0;
  double peak_height = std::numeric_limits<double>::quiet_NaN();  ///< \brief z of the peak, m.
  double bed_shear_stress = 0.0;  ///< \brief τ_b = max over z of τ^f_xz + R^f_xz, Pa.
  double max_residual = 0.0;      ///< \brief max |residual| over the judged range, Pa.
  /// \brief max_residual / τ_b (0 if τ_b = 0).
  double max_relative_residual = 0.0;
  /// \brief Shields number θ = τ_b / ((ρ_p − ρ_f) g cos α d).
  double shields = 0.0;
};

/// \brief The shear rate d\p v/dz of a uniform profile by a local linear regression over
/// 2m + 1 slabs (fewer at the ends), and its standard error from \p v_se (slabs treated as
/// independent, which understates it where neighbouring slabs are correlated).
inline void shear_rate_profile(const std::vector<double>& z, const std::vector<double>& v,
                               const std::vector<double>& v_se, std::size_t m,
                               std::vector<double>& rate, std::vector<double>& rate_se) {
  const std::size_t n = z.size();
  m = std::max<std::size_t>(1, m);
  rate.assign(n, 0.0);
  rate_se.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k >= m ? k - m : 0;
    const std::size_t hi = std::min(n - 1, k + m);
    double zm = 0.0, vm = 0.0;
    for (std::size_t j = lo; j <= hi; ++j)
      zm += z[j], vm += v[j];
    const double count = static_cast<double>(hi - lo + 1);
    zm /= count;
    vm /= count;
    double szz = 0.0, szv = 0.0;
    for (std::size_t j = lo; j <= hi; ++j) {
      szz += (z[j] - zm) * (z[j] - zm);
      szv += (z[j] - zm) * (v[j] - vm);
    }
    rate[k] = szv / szz;
    if (!v_se.empty()) {
      double var = 0.0;
      for (std::size_t j = lo; j <= hi; ++j) {
        const double c = (z[j] - zm) / szz;
        var += c * c * v_se[j] * v_se[j];
      }
      rate_se[k] = std::sqrt(var);
    }
  }
}

/// \brief Derive γ̇, I, μ, the Eq. 12 balance and the two flow parts from \p p.
[[nodiscard]] inline RheologyProfiles analyse(const MeanProfiles& p, const RheologySettings& s) {
  p.validate();
  s.validate();
  const std::size_t n = p.size();
  const double dz = p.z[1] - p.z[0];
  const double d = s.diameter;
  auto se = [](const std::vector<double>& v, std::size_t k) { return v.empty() ? 0.0 : v[k]; };
  RheologyProfiles r;
  const auto m = static_cast<std::size_t>(std::llround(s.derivative_half_width / dz));
  shear_rate_profile(p.z, p.velocity, p.velocity_se, m, r.shear_rate, r.shear_rate_se);
  r.inertial_number.assign(n, 0.0);
  r.inertial_number_se.assign(n, 0.0);
  r.friction.assign(n, 0.0);
  r.friction_se.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double pressure = p.particle_pressure[k];
    if (!(pressure > 0.0)) continue;
    const double scale = d * std::sqrt(s.particle_density / pressure);
    const double rate = std::abs(r.shear_rate[k]);
    const double rate_se = r.shear_rate_se[k];
    const double p_se = se(p.pressure_se, k);
    r.inertial_number[k] = rate * scale;
    r.inertial_number_se[k] = scale * std::hypot(rate_se, 0.5 * rate * p_se / pressure);
    r.friction[k] = p.particle_shear_stress[k] / pressure;
    r.friction_se[k] = std::hypot(se(p.shear_stress_se, k), r.friction[k] * p_se) / pressure;
  }

  // Eq. 12: the weight of the mixture above z, by the midpoint rule from the top down.
  const double g_sin = s.gravity * std::sin(s.slope);
  r.weight.assign(n, 0.0);
  r.residual.assign(n, 0.0);
  double above = 0.0;
  for (std::size_t k = n; k-- > 0;) {
    const double z = p.z[k];
    const double fluid_fraction =
        (z >= s.fluid_bottom && z <= s.surface_height) ? 1.0 - p.phi[k] : 0.0;
    const double density = s.particle_density * p.phi[k] + s.fluid_density * fluid_fraction;
    r.weight[k] = g_sin * (above + 0.5 * density * dz);
    above += density * dz;
  }
  for (std::size_t k = 0; k < n; ++k) {
    r.bed_shear_stress =
        std::max(r.bed_shear_stress, p.fluid_viscous_stress[k] + p.reynolds_stress[k]);
  }
  const double judged_from =
      s.fluid_bottom + (s.balance_bottom_offset < 0.0 ? d : s.balance_bottom_offset);
  for (std::size_t k = 0; k < n; ++k) {
    r.residual[k] =
        r.weight[k] - p.fluid_viscous_stress[k] - p.reynolds_stress[k] - p.particle_shear_stress[k];
    if (p.z[k] >= judged_from && p.z[k] <= s.surface_height)
      r.max_residual = std::max(r.max_residual, std::abs(r.residual[k]));
  }
  r.max_relative_residual = r.bed_shear_stress > 0.0 ? r.max_residual / r.bed_shear_stress : 0.0;
  const double buoyant = (s.particle_density - s.fluid_density) * s.gravity * std::cos(s.slope) * d;
  r.shields = buoyant > 0.0 ? r.bed_shear_stress / buoyant : 0.0;

  // The split: the shear-rate peak among the slabs that hold grains under pressure.
  auto usable = [&](std::size_t k) {
    return p.phi[k] >= s.min_solid_fraction && p.particle_pressure[k] > 0.0 &&
           p.z[k] >= s.fluid_bottom && p.z[k] <= s.surface_height;
  };
  r.peak = n;
  for (std::size_t k = 0; k < n; ++k) {
    if (usable(k) && (r.peak == n || r.shear_rate[k] > r.shear_rate[r.peak])) r.peak = k;
  }
  r.part.assign(n, FlowPart::excluded);
  if (r.peak == n || !(r.shear_rate[r.peak] > 0.0)) {
    r.peak = n;
    return r;
  }
  r.peak_height = p.z[r.peak];
  for (std::size_t k = 0; k < n; ++k) {
    if (!usable(k)) continue;
    if (k > r.peak) {
      r.part[k] = FlowPart::fluid;
    } else if (r.shear_rate[k] > 0.0 &&
               r.shear_rate[k] >= s.min_significance * r.shear_rate_se[k]) {
      r.part[k] = FlowPart::grain;
    }
  }
  return r;
}

}  // namespace bedload::analysis
