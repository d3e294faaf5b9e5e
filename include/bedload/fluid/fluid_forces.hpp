#pragma once
/// \file
/// \brief The forces the fluid puts on the grains (paper §2.3): drag (Eqs. 6-7), buoyancy and
/// an optional lift; and the bookkeeping that hands the drag back to the fluid column.

#include <algorithm>
#include <bedload/averaging/sphere_slab.hpp>
#include <bedload/core/concepts.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/drag/drag_formulas.hpp>
#include <bedload/fluid/fluid_properties.hpp>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace bedload::fluid {

/// \brief A fluid at rest or in uniform motion along x, of uniform solid fraction, up to a
/// free surface (infinitely high by default): the background of a settling test.
struct UniformFluid {
  /// \brief Streamwise fluid velocity, m/s.
  double velocity = 0.0;
  /// \brief Solid fraction seen by the hindrance term, in [0, 1).
  double phi = 0.0;
  /// \brief Free-surface height, m.
  double surface = std::numeric_limits<double>::infinity();

  /// \brief u(z), m/s.
  [[nodiscard]] double velocity_at(double) const noexcept { return velocity; }
  /// \brief φ(z).
  [[nodiscard]] double solid_fraction_at(double) const noexcept { return phi; }
  /// \brief Free-surface height, m.
  [[nodiscard]] double height() const noexcept { return surface; }
};

/// \brief Switches and constants of FluidForces.
struct FluidForceParameters {
  /// \brief The clear fluid.
  FluidProperties fluid{};
  /// \brief Buoyancy: false (default) applies −ρ_f V g along the bed normal only, the paper's
  /// choice (in a steady uniform open-channel flow the pressure has no streamwise gradient);
  /// true applies the full vector −ρ_f V g.
  bool full_buoyancy = false;
  /// \brief Lift coefficient C_L (≥ 0; 0, the default, switches lift off). The lift is
  /// F_L = ½ ρ_f C_L (π d²/4)(w_top² − w_bottom²) along +z, with w the streamwise fluid
  /// velocity relative to the grain at its top (z + r) and bottom (z − r) (Wiberg & Smith
  /// 1985, who used C_L = 0.2).
  double lift_coefficient = 0.0;
};

/// \brief Drag, buoyancy and lift on every grain whose centre is below the free surface.
///
/// The fluid velocity at a grain is the field's u(z) at the grain's centre — for a Column,
/// linear between the wall node, the cell centres and the surface node, so a grain feels a
/// velocity that varies continuously with its height (the published runs used the value of
/// the cell holding the centre) — with zero spanwise and normal components. The drag uses the
/// full 3D relative velocity w = u_f − v_p and the solid fraction of the field at the grain's
/// centre. Fixed grains receive the forces too (they do not move, but the drag on them is
/// momentum the fluid gives to the bed).
template <DragClosure Drag>
class FluidForces {
 public:
  /// \brief Validate the closure and the parameters.
  FluidForces(const Drag& drag, const FluidForceParameters& p) : m_drag(drag), m_p(p) {
    drag.validate();
    p.fluid.validate();
    require_non_negative("lift_coefficient", p.lift_coefficient);
  }

  /// \brief The drag closure.
  [[nodiscard]] const Drag& drag() const noexcept { return m_drag; }
  /// \brief The parameters.
  [[nodiscard]] const FluidForceParameters& parameters() const noexcept { return m_p; }

  /// \brief Add the fluid forces of \p field (anything with velocity_at(z),
  /// solid_fraction_at(z) and height()) to \p grains in \p domain. If \p drag_x is not null it
  /// receives each grain's streamwise drag (N, 0 for grains above the surface). The grains are
  /// shared among the threads, so the field's const members must be safe to call concurrently;
  /// thread t takes the grains of block t of \p blocks (see parallel::block_of(); the DEM step
  /// passes its System::grain_blocks()), or an equal block when \p blocks does not fit. The
  /// blocks change no bit.
  ///
  /// With a SeparableDragClosure and a CellwiseField (the paper's closure on a Column) the
  /// hindrance h(φ) is evaluated once per cell rather than once per grain: the same bits, at a
  /// tenth of the power functions on the paper's bed.
  template <class Field>
  void apply(dem::ParticleStore& grains, const dem::Domain& domain, const Field& field,
             std::vector<double>* drag_x = nullptr,
             std::span<const std::size_t> blocks = {}) const {
    const std::size_t n = grains.size();
    if (drag_x) drag_x->resize(n);  // every element is written below
    const Vec3 g = domain.gravity();
    const Vec3 buoyancy_direction = m_p.full_buoyancy ? Vec3(-g) : Vec3(0.0, 0.0, -g.z());
    const double rho = m_p.fluid.density;
    const double surface = field.height();
    const auto count = static_cast<std::ptrdiff_t>(n);
    // The forces on grain i, whose β the caller forms from (z, |w|, d).
    auto grain = [&](std::size_t i, const auto& beta) {
      const double z = grains.position.z[i];
      if (!(z <= surface)) {  // no fluid force above the free surface
        if (drag_x) (*drag_x)[i] = 0.0;
        return;
      }
      const double r = grains.radius[i];
      const double d = 2.0 * r;
      const Vec3 v = grains.velocity[i];
      const double u = field.velocity_at(z);
      const Vec3 w(u - v.x(), -v.y(), -v.z());
      Vec3 f = beta(z, w.norm(), d) * w;
      if (drag_x) (*drag_x)[i] = f.x();
      f += rho * constants::sphere_volume(r) * buoyancy_direction;
      if (m_p.lift_coefficient > 0.0) {
        const double w_top = field.velocity_at(z + r) - v.x();
        const double w_bottom = field.velocity_at(z - r) - v.x();
        f.z() += 0.125 * constants::pi * rho * m_p.lift_coefficient * d * d *
                 (w_top * w_top - w_bottom * w_bottom);
      }
      grains.force.add(i, f);
    };
    if constexpr (SeparableDragClosure<Drag> && CellwiseField<Field>) {
      const std::span<const double> phi = field.solid_fraction();
      const auto cells = static_cast<std::ptrdiff_t>(phi.size());
      std::vector<double> hindrance(phi.size());
      double* h = hindrance.data();
      auto beta = [&](double z, double speed, double d) {
        return drag::momentum_exchange_hindered(m_drag, speed, d, h[field.cell_of(z)], m_p.fluid);
      };
      BEDLOAD_OMP(parallel if (count >= parallel::min_parallel_items)) {
        BEDLOAD_OMP(for schedule(static))
        for (std::ptrdiff_t c = 0; c < cells; ++c)
          h[c] = m_drag.hindrance(phi[static_cast<std::size_t>(c)]);
        const auto [begin, end] =
            parallel::block_of(blocks, n, parallel::thread_index(), parallel::team_size());
        for (std::size_t k = begin; k < end; ++k)
          grain(k, beta);
      }
    } else {
      auto beta = [&](double z, double speed, double d) {
        return drag::momentum_exchange(m_drag, speed, d, field.solid_fraction_at(z), m_p.fluid);
      };
      BEDLOAD_OMP(parallel if (count >= parallel::min_parallel_items)) {
        const auto [begin, end] =
            parallel::block_of(blocks, n, parallel::thread_index(), parallel::team_size());
        for (std::size_t k = begin; k < end; ++k)
          grain(k, beta);
      }
    }
  }

 private:
  Drag m_drag;
  FluidForceParameters m_p;
};

/// \brief Collects the streamwise drag impulse the grains receive during a coupling period,
/// per fluid cell, so that the column loses exactly that momentum (n⟨f_x⟩ˢ of Eq. 2).
///
/// Each grain's impulse is shared among the cells in proportion to the volume of the grain
/// inside each (the exact sphere–slab volume, as the Jackson step kernel); the part of a grain
/// below z = 0 is counted in the bottom cell and the part above the surface in the top cell, so
/// every newton-second the grains receive is handed to the fluid, the bottom cell included.
class DragAccumulator {
 public:
  /// \brief For \p cells cells of size \p dz (m) over a bed of area \p area (m²).
  DragAccumulator(std::size_t cells, double dz, double area)
      : m_dz(dz), m_area(area), m_impulse(cells, 0.0) {
    require_positive("dz", dz);
    require_positive("area", area);
    if (cells == 0) throw_parameter_error("cells", 0, ">= 1");
  }

  /// \brief Add the impulse \p force × \p dt (N s) of a grain of radius \p r centred at \p z.
  void add(double z, double r, double force, double dt) noexcept { add_impulse(z, r, force * dt); }

  /// \brief Add the impulse \p impulse (N s) of a grain of radius \p r centred at \p z. The
  /// cap volume below each cell top is evaluated once and differenced, so the shares telescope
  /// to the whole impulse.
  void add_impulse(double z, double r, double impulse) noexcept {
    add_impulse_to(m_impulse.data(), z, r, impulse);
  }

  /// \brief Spread every grain's impulse \p impulse[i] (N s) from its current centre, as
  /// add_impulse() does, and set it to 0. The grains are shared among the threads: each sums
  /// its block into cells of its own, added to the collected impulse in thread order, so the
  /// bits are the same for a given thread count, and with one thread (or fewer grains than
  /// parallel::min_parallel_items) they are those of add_impulse() grain by grain.
  void spread(const dem::ParticleStore& grains, std::span<double> impulse) {
    const std::size_t n = grains.size();
    if (impulse.size() != n) {
      throw ParameterError("impulse.size", std::to_string(impulse.size()),
                           "= number of grains " + std::to_string(n));
    }
    const int threads = parallel::threads_for(n);
    auto spread_block = [&](double* cells, std::size_t begin, std::size_t end) noexcept {
      for (std::size_t i = begin; i < end; ++i) {
        if (impulse[i] != 0.0) {
          add_impulse_to(cells, grains.position.z[i], grains.radius[i], impulse[i]);
          impulse[i] = 0.0;
        }
      }
    };
    if (threads == 1) {
      spread_block(m_impulse.data(), 0, n);
      return;
    }
    const std::size_t cells = m_impulse.size();
    m_partial.assign(static_cast<std::size_t>(threads) * cells, 0.0);
    BEDLOAD_OMP(parallel num_threads(threads)) {
      const int t = parallel::thread_index();
      const int team = parallel::team_size();
      spread_block(m_partial.data() + static_cast<std::size_t>(t) * cells,
                   parallel::block_begin(n, t, team), parallel::block_begin(n, t + 1, team));
    }
    for (int t = 0; t < threads; ++t) {
      const double* part = m_partial.data() + static_cast<std::size_t>(t) * cells;
      for (std::size_t c = 0; c < cells; ++c)
        m_impulse[c] += part[c];
    }
  }

  /// \brief Add every grain's streamwise drag \p drag_x over \p dt.
  void add(const dem::ParticleStore& grains, const std::vector<double>& drag_x,
           double dt) noexcept {
    for (std::size_t i = 0; i < grains.size(); ++i) {
      if (drag_x[i] != 0.0) add(grains.position.z[i], grains.radius[i], drag_x[i], dt);
    }
  }

  /// \brief Impulse collected in each cell, N s.
  [[nodiscard]] const std::vector<double>& impulse() const noexcept { return m_impulse; }
  /// \brief Total impulse collected, N s.
  [[nodiscard]] double total() const noexcept {
    double sum = 0.0;
    for (double value : m_impulse)
      sum += value;
    return sum;
  }
  /// \brief The mean drag per unit volume over \p duration, n⟨f_x⟩ˢ per cell, N/m³: the
  /// explicit sink of Column::advance() that makes the column lose exactly the collected
  /// impulse.
  [[nodiscard]] std::vector<double> sink(double duration) const {
    require_positive("duration", duration);
    std::vector<double> s(m_impulse.size());
    for (std::size_t c = 0; c < s.size(); ++c)
      s[c] = m_impulse[c] / (duration * m_area * m_dz);
    return s;
  }
  /// \brief Forget the collected impulse.
  void reset() noexcept { std::fill(m_impulse.begin(), m_impulse.end(), 0.0); }

 private:
  void add_impulse_to(double* cells, double z, double r, double impulse) const noexcept {
    const std::size_t n = m_impulse.size();
    const double scale = impulse / constants::sphere_volume(r);
    const auto first =
        static_cast<std::size_t>(std::clamp(std::floor((z - r) / m_dz), 0.0, n - 1.0));
    const auto last =
        static_cast<std::size_t>(std::clamp(std::floor((z + r) / m_dz), 0.0, n - 1.0));
    double below = 0.0;  // the cell tops below the grain hold nothing of it
    for (std::size_t c = first; c < last; ++c) {
      const double v = averaging::sphere_volume_below(z, r, static_cast<double>(c + 1) * m_dz);
      cells[c] += scale * (v - below);
      below = v;
    }
    // The last cell takes the rest: all of the grain above its bottom, the part above the
    // surface included.
    cells[last] += scale * (constants::sphere_volume(r) - below);
  }

  double m_dz;
  double m_area;
  std::vector<double> m_impulse;
  std::vector<double> m_partial;  // the threads' cells during spread()
};

}  // namespace bedload::fluid
