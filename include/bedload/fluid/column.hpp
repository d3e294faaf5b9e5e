#pragma once
/// \file
/// \brief The 1D volume-averaged fluid column (paper, Eqs. 2-5), solved implicitly.

#include <algorithm>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/fluid_properties.hpp>
#include <bedload/fluid/concepts.hpp>
#include <bedload/fluid/side_wall_friction.hpp>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace bedload::fluid {

/// \brief Geometry, fluid and numerics of a Column.
struct ColumnParameters {
  /// \brief Free-surface height h above z = 0, m (> 0). z = 0 is the no-slip wall, inside the
  /// rough bed (the mean height of the fixed grains' centres).
  double height = 0.165;
  /// \brief Cell size dz, m (> 0; the paper uses d/30). The height is rounded to whole cells.
  double cell_size = 0.0002;
  /// \brief The clear fluid.
  FluidProperties fluid{};
  /// \brief Slope α, rad.
  double slope = 0.1;
  /// \brief Gravity magnitude, m/s².
  double gravity = constants::standard_gravity;
  /// \brief Diameter of the grains the column is coupled to, m; 0 when there are none. The
  /// cells must resolve the grains: dz ≤ d (the paper uses d/30).
  double grain_diameter = 0.0;
  /// \brief Extra iterations per time step that re-evaluate ν_t (or the linearised Reynolds
  /// stress) from the newest iterate (0: one solve per step).
  int picard_iterations = 0;
  /// \brief How the Reynolds stress R = ρ ε l² |u′| u′ enters the implicit solve.
  enum class Linearisation {
    /// \brief Newton: R(g) ≈ R(g*) + 2 ρ ε l² |g*| (g − g*) about the previous iterate g*.
    /// Converges to steady state at any fluid time step.
    newton,
    /// \brief Lagged eddy viscosity ν_t = l²|g*| (the classic form, as in Yade's solver): a
    /// steady state is reached only with time steps below the eddy-diffusion time, else the
    /// iteration oscillates.
    lagged
  };
  /// \brief The linearisation; Newton by default.
  Linearisation linearisation = Linearisation::newton;
  /// \brief The friction of a flume's side walls (none by default: a periodic bed).
  SideWallFriction side_walls{};
};

/// \brief What one Column::advance() put into and took out of the fluid, per unit bed area.
struct MomentumBudget {
  /// \brief Change of ρ_f Σ ε u dz, N s/m².
  double momentum_change = 0.0;
  /// \brief Gravity along the slope, ρ_f g sin α Σ ε dz × duration, N s/m².
  double gravity_impulse = 0.0;
  /// \brief Momentum lost to the wall at z = 0 (its shear stress × time), N s/m².
  double wall_impulse = 0.0;
  /// \brief Momentum given to the grains through the sink (drag), N s/m².
  double drag_impulse = 0.0;
  /// \brief Momentum lost to the side walls (ColumnParameters::side_walls), N s/m².
  double side_wall_impulse = 0.0;
};

/// \brief Shields number θ = τ_b / ((ρ_p − ρ_f) g cos α d): the fluid bed shear stress over the
/// buoyant weight of a grain per unit area normal to the bed. cos α enters, as in the paper's
/// Table 1 and everywhere in this library (transport rate, stiffness rule).
inline double shields_number(double bed_shear_stress, double particle_density, double fluid_density,
                             double gravity, double slope, double diameter) {
  require_positive("particle_density - fluid_density", particle_density - fluid_density);
  require_positive("diameter", diameter);
  require_positive("gravity", gravity);
  return bed_shear_stress /
         ((particle_density - fluid_density) * gravity * std::cos(slope) * diameter);
}

/// \brief The mean streamwise fluid velocity u(z) of a column from the no-slip wall z = 0 to
/// the free surface z = h, solving the unsteady form of Eq. 2,
/// ρ_f ε ∂u/∂t = ∂/∂z[ρ_f ε (ν + ν_t) ∂u/∂z] + ε ρ_f g sin α − s(u) − ρ_f ε β(u) u,
/// with ε = 1 − φ, ν_t = l_m² |∂u/∂z| (so the Reynolds stress is ρ_f ε l_m² |u′| u′, Eq. 4), a
/// momentum sink per unit volume s = S + B u that carries the drag on the grains and, in a flume,
/// the side walls' friction β(u) = (2/W) (f/8) |u| (SideWallFriction; β = 0 without walls).
///
/// Grid (staggered, uniform): n cells of size dz, faces at z_f = f dz, f = 0…n, the free surface
/// being the last face. The velocity, φ, ε and the sink live at the cell centres
/// z_c = (c + ½) dz (the cells are the averaging slabs); l_m, ν_t and the stresses live at the
/// faces, with ε at a face the mean of its two cells. Boundary nodes: u = 0 at the wall face
/// (its gradient is u₀/(dz/2)) and zero stress at the surface face.
///
/// Time: backward Euler, implicit in u. The Reynolds stress is linearised about the previous
/// iterate, by Newton by default (or with a lagged ν_t), optionally re-linearised by extra
/// iterations; the sink's B u is implicit, and so is the side walls' β(u*) u with β at the
/// previous iterate u* (exact at a steady state); each solve is one tridiagonal (Thomas) solve,
/// O(n). The scheme is conservative: the momentum change of an advance equals the gravity impulse
/// minus the wall, side-wall and drag impulses to round-off (MomentumBudget).
template <MixingLength Model>
class Column {
 public:
  /// \brief A column at rest in clear fluid (φ = 0). Throws ParameterError for bad input,
  /// among them a cell larger than the column.
  explicit Column(const ColumnParameters& p, const Model& model = {}) : m_p(p), m_model(model) {
    p.fluid.validate();
    require_positive("height", p.height);
    require_positive("dz", p.cell_size);
    require_in_range("slope", p.slope, -constants::pi / 2, constants::pi / 2, Bounds::open);
    require_non_negative("gravity", p.gravity);
    require_in_range("picard_iterations", p.picard_iterations, 0, 1000);
    p.side_walls.validate();
    if (p.cell_size > p.height) {
      throw_parameter_error("dz", p.cell_size,
                            "<= height = " + detail::format_value(p.height) + " m");
    }
    require_non_negative("grain_diameter", p.grain_diameter);
    if (p.grain_diameter > 0.0 && p.cell_size > p.grain_diameter) {
      throw_parameter_error("dz", p.cell_size,
                            "<= grain diameter = " + detail::format_value(p.grain_diameter) + " m");
    }
    model.validate();
    m_n = static_cast<std::size_t>(std::llround(p.height / p.cell_size));
    m_dz = p.height / static_cast<double>(m_n);
    m_u.assign(m_n, 0.0);
    m_phi.assign(m_n, 0.0);
    m_eps.assign(m_n, 1.0);
    m_lm.assign(m_n + 1, 0.0);
    m_nut.assign(m_n + 1, 0.0);
    m_gradient_iterate.assign(m_n + 1, 0.0);
    m_lower.resize(m_n);
    m_diag.resize(m_n);
    m_upper.resize(m_n);
    m_rhs.resize(m_n);
    m_old.resize(m_n);
    if (p.side_walls.enabled()) m_side_wall.assign(m_n, 0.0);
    update_mixing_length();
  }

  /// \brief Number of cells n.
  [[nodiscard]] std::size_t cells() const noexcept { return m_n; }
  /// \brief Cell size dz = h/n, m.
  [[nodiscard]] double cell_size() const noexcept { return m_dz; }
  /// \brief Free-surface height h, m.
  [[nodiscard]] double height() const noexcept { return m_p.height; }
  /// \brief Height of the centre of cell \p c, m.
  [[nodiscard]] double cell_centre(std::size_t c) const noexcept { return (c + 0.5) * m_dz; }
  /// \brief The parameters.
  [[nodiscard]] const ColumnParameters& parameters() const noexcept { return m_p; }
  /// \brief The mixing-length model.
  [[nodiscard]] const Model& mixing_length_model() const noexcept { return m_model; }

  /// \brief Velocity at the cell centres, m/s.
  [[nodiscard]] std::span<const double> velocity() const noexcept { return m_u; }
  /// \brief Solid fraction of the cells.
  [[nodiscard]] std::span<const double> solid_fraction() const noexcept { return m_phi; }
  /// \brief Mixing length at the faces, m.
  [[nodiscard]] std::span<const double> mixing_length() const noexcept { return m_lm; }
  /// \brief Eddy viscosity ν_t = l_m²|u′| at the faces, from the current velocity, m²/s.
  [[nodiscard]] std::span<const double> eddy_viscosity() noexcept {
    update_eddy_viscosity();
    return m_nut;
  }

  /// \brief Overwrite the velocity at the cell centres (n values, finite).
  void set_velocity(std::span<const double> u) {
    require_size("velocity", u.size());
    for (std::size_t c = 0; c < m_n; ++c)
      require_finite("velocity", u[c]);
    std::copy(u.begin(), u.end(), m_u.begin());
  }

  /// \brief Set the solid fraction of the cells (n values in [0, 1)) and update l_m.
  void set_solid_fraction(std::span<const double> phi) {
    require_size("phi", phi.size());
    for (std::size_t c = 0; c < m_n; ++c) {
      if (!(phi[c] >= 0.0 && phi[c] < 1.0)) {
        throw ParameterError(
            "phi", detail::format_value(phi[c]) + " (cell " + std::to_string(c) + ")", "[0, 1)");
      }
    }
    std::copy(phi.begin(), phi.end(), m_phi.begin());
    for (std::size_t c = 0; c < m_n; ++c)
      m_eps[c] = 1.0 - m_phi[c];
    update_mixing_length();
  }

  /// \brief Advance by \p duration (s) in equal backward-Euler steps no longer than \p dt (s),
  /// with the sink s = S + B u per unit volume: \p explicit_sink S (N/m³) and
  /// \p implicit_coefficient B (kg/(m³ s), ≥ 0), each n values or empty for zero.
  MomentumBudget advance(double duration, double dt, std::span<const double> explicit_sink = {},
                         std::span<const double> implicit_coefficient = {}) {
    require_positive("duration", duration);
    require_positive("fluid_dt", dt);
    if (!explicit_sink.empty()) require_size("explicit_sink", explicit_sink.size());
    if (!implicit_coefficient.empty()) {
      require_size("implicit_coefficient", implicit_coefficient.size());
      for (double b : implicit_coefficient)
        require_non_negative("implicit_coefficient", b);
    }
    const auto steps = static_cast<std::size_t>(std::max(1.0, std::ceil(duration / dt - 1e-9)));
    const double h = duration / static_cast<double>(steps);
    const double rho = m_p.fluid.density;
    MomentumBudget budget;
    const double before = momentum();
    for (std::size_t s = 0; s < steps; ++s) {
      std::copy(m_u.begin(), m_u.end(), m_old.begin());
      for (int iteration = 0; iteration <= m_p.picard_iterations; ++iteration) {
        update_eddy_viscosity();
        solve_step(h, explicit_sink, implicit_coefficient);
      }
      // The wall flux exactly as the last solve used it.
      budget.wall_impulse += h * rho * face_flux(0);
      for (std::size_t c = 0; c < m_n; ++c) {
        const double sink = (explicit_sink.empty() ? 0.0 : explicit_sink[c]) +
                            (implicit_coefficient.empty() ? 0.0 : implicit_coefficient[c] * m_u[c]);
        budget.drag_impulse += h * sink * m_dz;
      }
      if (!m_side_wall.empty()) {  // as the last solve used it
        for (std::size_t c = 0; c < m_n; ++c)
          budget.side_wall_impulse += h * rho * m_eps[c] * m_side_wall[c] * m_u[c] * m_dz;
      }
    }
    update_eddy_viscosity();
    double column_eps = 0.0;
    for (double e : m_eps)
      column_eps += e * m_dz;
    budget.gravity_impulse = duration * rho * gravity_along_slope() * column_eps;
    budget.momentum_change = momentum() - before;
    return budget;
  }

  /// \brief Advance in steps of \p dt (s) until no velocity changes by more than \p tolerance
  /// times the largest velocity in a step; returns the number of steps. Throws StateError if
  /// that takes more than \p max_steps.
  std::size_t advance_to_steady_state(double dt, double tolerance = 1e-10,
                                      std::size_t max_steps = 1000000) {
    require_positive("fluid_dt", dt);
    require_positive("tolerance", tolerance);
    std::vector<double> before(m_n);
    for (std::size_t step = 1; step <= max_steps; ++step) {
      std::copy(m_u.begin(), m_u.end(), before.begin());
      advance(dt, dt);
      double change = 0.0;
      double scale = 0.0;
      for (std::size_t c = 0; c < m_n; ++c) {
        change = std::max(change, std::abs(m_u[c] - before[c]));
        scale = std::max(scale, std::abs(m_u[c]));
      }
      if (change <= tolerance * scale) return step;
    }
    throw StateError("bedload: the fluid column did not reach a steady state in " +
                     std::to_string(max_steps) + " steps of " + detail::format_value(dt) + " s");
  }

  /// \brief Write the velocity and solid fraction to a checkpoint.
  template <class Writer>
  void save(Writer& w) const {
    w.put(m_u);
    w.put(m_phi);
  }
  /// \brief Restore what save() wrote (the same number of cells).
  template <class Reader>
  void load(Reader& r) {
    std::vector<double> u;
    std::vector<double> phi;
    r.get(u);
    r.get(phi);
    set_velocity(u);
    set_solid_fraction(phi);
  }

  /// \brief Fluid momentum per unit bed area, ρ_f Σ ε u dz, N s/m².
  [[nodiscard]] double momentum() const noexcept {
    double sum = 0.0;
    for (std::size_t c = 0; c < m_n; ++c)
      sum += m_eps[c] * m_u[c];
    return m_p.fluid.density * sum * m_dz;
  }

  /// \brief Velocity at height \p z: 0 below the wall, linear between the wall node (u = 0),
  /// the cell centres and the surface node, the surface value above it, m/s.
  [[nodiscard]] double velocity_at(double z) const noexcept { return velocity_at(z, z / m_dz); }

  /// \brief velocity_at(\p z) given \p cells = z / cell_size() (the same bits): a caller that
  /// locates many heights divides them several per instruction.
  [[nodiscard]] double velocity_at(double z, double cells) const noexcept {
    if (z <= 0.0) return 0.0;
    const double s = cells - 0.5;  // position in units of cells, from the first centre
    if (s < 0.0) return m_u[0] * (z / (0.5 * m_dz));
    const auto c = static_cast<std::size_t>(s);
    if (c + 1 >= m_n) {
      const double top = surface_velocity();
      const double t = std::min(1.0, (z - cell_centre(m_n - 1)) / (0.5 * m_dz));
      return m_u[m_n - 1] + t * (top - m_u[m_n - 1]);
    }
    const double t = s - static_cast<double>(c);
    return m_u[c] + t * (m_u[c + 1] - m_u[c]);
  }

  /// \brief Velocity of the cell holding height \p z: 0 below the wall, the top cell's above
  /// the surface, m/s (no interpolation, as Yade's HydroForceEngine reads it).
  [[nodiscard]] double cell_velocity_at(double z) const noexcept {
    return z <= 0.0 ? 0.0 : m_u[cell_of(z)];
  }

  /// \brief Solid fraction of the cell holding height \p z (the bottom cell below z = 0, the
  /// top cell above the surface).
  [[nodiscard]] double solid_fraction_at(double z) const noexcept { return m_phi[cell_of(z)]; }

  /// \brief Index of the cell holding height \p z: the bottom cell below z = 0, the top cell
  /// above the surface.
  [[nodiscard]] std::size_t cell_of(double z) const noexcept { return cell_of_cells(z / m_dz); }

  /// \brief cell_of(z) given \p cells = z / cell_size() (the same bits).
  [[nodiscard]] std::size_t cell_of_cells(double cells) const noexcept {
    // std::clamp's result, written as a min of a max so that it compiles without branches.
    const double s = std::min(std::max(std::floor(cells), 0.0), static_cast<double>(m_n - 1));
    return static_cast<std::size_t>(s);
  }

  /// \brief Velocity at the free surface: the quadratic through the last two centres with zero
  /// slope at the surface, u_{n−1} + (u_{n−1} − u_{n−2})/8, m/s.
  [[nodiscard]] double surface_velocity() const noexcept {
    if (m_n < 2) return m_u[0];
    return m_u[m_n - 1] + (m_u[m_n - 1] - m_u[m_n - 2]) / 8.0;
  }

  /// \brief Velocity gradient at face \p f, 1/s.
  [[nodiscard]] double gradient(std::size_t f) const noexcept {
    if (f == 0) return m_u[0] / (0.5 * m_dz);
    if (f >= m_n) return 0.0;
    return (m_u[f] - m_u[f - 1]) / m_dz;
  }
  /// \brief Solid volume fraction ε at face \p f.
  [[nodiscard]] double face_porosity(std::size_t f) const noexcept {
    if (f == 0) return m_eps[0];
    if (f >= m_n) return m_eps[m_n - 1];
    return 0.5 * (m_eps[f - 1] + m_eps[f]);
  }
  /// \brief Viscous shear stress ρ_f ε ν u′ at face \p f, Pa.
  [[nodiscard]] double viscous_stress(std::size_t f) const noexcept {
    return m_p.fluid.density * face_porosity(f) * m_p.fluid.kinematic_viscosity * gradient(f);
  }
  /// \brief Reynolds shear stress ρ_f ε l_m² |u′| u′ at face \p f, Pa.
  [[nodiscard]] double reynolds_stress(std::size_t f) const noexcept {
    const double g = gradient(f);
    return m_p.fluid.density * face_porosity(f) * m_lm[f] * m_lm[f] * std::abs(g) * g;
  }
  /// \brief Total fluid shear stress at the wall, Pa.
  [[nodiscard]] double wall_shear_stress() const noexcept {
    return viscous_stress(0) + reynolds_stress(0);
  }
  /// \brief Fluid bed shear stress τ_b: the largest total fluid shear stress (viscous plus
  /// Reynolds) over the faces, Pa. In clear water it is the wall stress ρ_f g sin α h; over a
  /// mobile bed the fluid stress peaks near the bed surface and falls inside the bed, where the
  /// grains carry the load.
  [[nodiscard]] double bed_shear_stress() const noexcept {
    double tau = 0.0;
    for (std::size_t f = 0; f <= m_n; ++f)
      tau = std::max(tau, viscous_stress(f) + reynolds_stress(f));
    return tau;
  }

  /// \brief g sin α, m/s².
  [[nodiscard]] double gravity_along_slope() const noexcept {
    return m_p.gravity * std::sin(m_p.slope);
  }

 private:
  void require_size(const char* name, std::size_t size) const {
    if (size != m_n) {
      throw ParameterError(std::string(name) + ".size", std::to_string(size),
                           "= number of cells " + std::to_string(m_n));
    }
  }

  void update_mixing_length() { m_model.lengths(m_dz, m_p.height, m_phi, m_lm); }

  void update_eddy_viscosity() noexcept {
    for (std::size_t f = 0; f <= m_n; ++f) {
      m_gradient_iterate[f] = gradient(f);
      m_nut[f] = m_lm[f] * m_lm[f] * std::abs(m_gradient_iterate[f]);
    }
  }

  // 2 for Newton, 1 for the lagged eddy viscosity.
  [[nodiscard]] double newton_factor() const noexcept {
    return m_p.linearisation == ColumnParameters::Linearisation::newton ? 2.0 : 1.0;
  }

  // Kinematic momentum flux ε[(ν + c ν_t) u′ − (c − 1) ν_t u′*] through face f with the current
  // velocity, as the last solve linearised it.
  [[nodiscard]] double face_flux(std::size_t f) const noexcept {
    if (f >= m_n) return 0.0;
    const double c = newton_factor();
    return face_porosity(f) * ((m_p.fluid.kinematic_viscosity + c * m_nut[f]) * gradient(f) -
                               (c - 1.0) * m_nut[f] * m_gradient_iterate[f]);
  }

  // One backward-Euler step of length h from m_old, with the current ν_t.
  void solve_step(double h, std::span<const double> s, std::span<const double> b) noexcept {
    const double nu = m_p.fluid.kinematic_viscosity;
    const double rho = m_p.fluid.density;
    const double g = gravity_along_slope();
    const double r = h / (m_dz * m_dz);
    const double newton = newton_factor();
    for (std::size_t c = 0; c < m_n; ++c) {
      // Diffusivity ε(ν + c ν_t) of the face below and above cell c; the wall face is dz/2
      // from the first centre (factor 2), the surface face carries no stress. The explicit
      // part of the linearised Reynolds stress, −(c − 1) ε ν_t u′*, goes to the right side.
      const double k_below = face_porosity(c) * (nu + newton * m_nut[c]) * (c == 0 ? 2.0 : 1.0);
      const bool top = c + 1 >= m_n;
      const double k_above = top ? 0.0 : face_porosity(c + 1) * (nu + newton * m_nut[c + 1]);
      const double explicit_below =
          (newton - 1.0) * face_porosity(c) * m_nut[c] * m_gradient_iterate[c];
      const double explicit_above =
          top ? 0.0
              : (newton - 1.0) * face_porosity(c + 1) * m_nut[c + 1] * m_gradient_iterate[c + 1];
      m_lower[c] = c == 0 ? 0.0 : -r * k_below;
      m_upper[c] = -r * k_above;
      m_diag[c] = m_eps[c] + r * (k_below + k_above) + (b.empty() ? 0.0 : h * b[c] / rho);
      m_rhs[c] = m_eps[c] * m_old[c] + h * m_eps[c] * g - (s.empty() ? 0.0 : h * s[c] / rho) -
                 h / m_dz * (explicit_above - explicit_below);
    }
    if (!m_side_wall.empty()) {
      // The side walls' β at the iterate the solve starts from, implicit in the new velocity.
      const SideWallFriction& walls = m_p.side_walls;
      for (std::size_t c = 0; c < m_n; ++c) {
        m_side_wall[c] = walls.coefficient(m_u[c], nu);
        m_diag[c] += h * m_eps[c] * m_side_wall[c];
      }
    }
    // Thomas algorithm; the matrix is diagonally dominant (ε > 0), so no pivoting is needed.
    for (std::size_t c = 1; c < m_n; ++c) {
      const double w = m_lower[c] / m_diag[c - 1];
      m_diag[c] -= w * m_upper[c - 1];
      m_rhs[c] -= w * m_rhs[c - 1];
    }
    m_u[m_n - 1] = m_rhs[m_n - 1] / m_diag[m_n - 1];
    for (std::size_t c = m_n - 1; c-- > 0;)
      m_u[c] = (m_rhs[c] - m_upper[c] * m_u[c + 1]) / m_diag[c];
  }

  ColumnParameters m_p;
  Model m_model;
  std::size_t m_n = 0;
  double m_dz = 0.0;
  std::vector<double> m_u;
  std::vector<double> m_phi;
  std::vector<double> m_eps;
  std::vector<double> m_lm;
  std::vector<double> m_nut;
  std::vector<double> m_gradient_iterate;
  std::vector<double> m_lower;
  std::vector<double> m_diag;
  std::vector<double> m_upper;
  std::vector<double> m_rhs;
  std::vector<double> m_old;
  std::vector<double> m_side_wall;  // β of the side walls per cell, as the last solve used it
};

}  // namespace bedload::fluid
