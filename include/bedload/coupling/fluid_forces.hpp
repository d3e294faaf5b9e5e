#pragma once
/// \file
/// \brief The forces the fluid puts on the grains (paper §2.3): drag (Eqs. 6-7), buoyancy and
/// an optional lift; and the bookkeeping that hands the drag back to the fluid column.

#include <algorithm>
#include <bedload/averaging/sphere_slab.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/fluid_properties.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/drag/concepts.hpp>
#include <bedload/drag/drag_formulas.hpp>
#include <bedload/fluid/concepts.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

BEDLOAD_SIMD_KERNELS_BEGIN

namespace bedload::coupling {

using fluid::FluidProperties;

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
  /// \brief The fluid velocity at a grain: false (default) u(z) at its centre, linear between
  /// the field's nodes; true the value of the cell holding the centre, as Yade's
  /// HydroForceEngine takes it (for a field with cells, one with cell_velocity_at(z); others
  /// have only u(z)).
  bool cell_velocity = false;
};

/// \brief Drag, buoyancy and lift on every grain whose centre is below the free surface.
///
/// The fluid velocity at a grain is the field's u(z) at the grain's centre — for a Column,
/// linear between the wall node, the cell centres and the surface node, so a grain feels a
/// velocity that varies continuously with its height; FluidForceParameters::cell_velocity
/// takes the value of the cell holding the centre instead, as the published runs did — with
/// zero spanwise and normal components; Blocks adds each grain's turbulent fluctuation u′ when
/// given one (a VelocityFluctuations' by_id()). The drag uses the full 3D relative velocity
/// w = u_f + u′ − v_p and the solid fraction of the field at the grain's centre. Fixed grains
/// receive the forces too (they do not move, but the drag on them is momentum the fluid gives to
/// the bed).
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
  /// tenth of the power functions on the paper's bed. With a PackedDragClosure as well, the
  /// forces of simd::dispatch_width() grains are formed per instruction: the same bits again,
  /// at every width.
  template <class Field>
  void apply(dem::ParticleStore& grains, const dem::Domain& domain, const Field& field,
             std::vector<double>* drag_x = nullptr,
             std::span<const std::size_t> blocks = {}) const {
    const std::size_t n = grains.size();
    if (drag_x) drag_x->resize(n);  // every element is written below
    const Pass pass = make_pass(grains, domain, field, drag_x);
    [[maybe_unused]] const auto count = static_cast<std::ptrdiff_t>(n);  // without OpenMP
    std::vector<double> hindrance;
    if constexpr (SeparableDragClosure<Drag> && CellwiseField<Field>) {
      hindrance.resize(field.solid_fraction().size());
    }
    BEDLOAD_OMP(parallel if (count >= parallel::min_parallel_items)) {
      if constexpr (SeparableDragClosure<Drag> && CellwiseField<Field>) {
        const std::span<const double> phi = field.solid_fraction();
        const auto cells = static_cast<std::ptrdiff_t>(phi.size());
        BEDLOAD_OMP(for schedule(static))
        for (std::ptrdiff_t c = 0; c < cells; ++c)
          hindrance[static_cast<std::size_t>(c)] =
              m_drag.hindrance(phi[static_cast<std::size_t>(c)]);
      }
      // Plain variables, not a structured binding: clang 14 cannot capture a binding.
      const std::pair<std::size_t, std::size_t> range =
          parallel::block_of(blocks, n, parallel::thread_index(), parallel::team_size());
      apply_range(pass, field, hindrance.data(), range.first, range.second);
    }
  }

 private:
  // What every grain's forces need besides its own state.
  struct Pass {
    dem::ParticleStore* grains;
    double* drag_x;      // null: not asked for
    double surface;      // the field's free surface, m
    double buoyancy[3];  // the direction of the buoyancy (−g or its bed-normal part)
    // Each grain's velocity fluctuation by id (null: none) and the grains' ids.
    const double* fluctuation[3];
    const std::int64_t* id;
  };

 public:
  /// \brief The forces of apply() on \p field as a dem::BlockExternalForce: dem::System::step()
  /// calls prepare() once per force evaluation and apply_block() for each thread's grains, in
  /// the region that also gathers the contact forces and kicks, instead of a parallel region of
  /// its own. Each grain gets the bits that apply() gives it. The hindrance of each cell is
  /// evaluated again only when the field's solid fraction has changed (once per coupling period
  /// in a Simulation, instead of at every step). Holds references to the forces, the domain, the
  /// field and \p drag_x, which must outlive it.
  template <class Field>
  class Blocks {
   public:
    /// \brief The forces of \p forces from \p field in \p domain; \p drag_x (null: not asked
    /// for) receives each grain's streamwise drag, as in apply().
    /// \p fluctuation (null: none) holds each grain's turbulent velocity fluctuation by
    /// ParticleStore::id (a VelocityFluctuations' by_id()), added to the fluid velocity it feels.
    Blocks(const FluidForces& forces, const dem::Domain& domain, const Field& field,
           std::vector<double>* drag_x = nullptr,
           const dem::Vec3Array* fluctuation = nullptr) noexcept
        : m_forces(&forces),
          m_domain(&domain),
          m_field(&field),
          m_drag_x(drag_x),
          m_fluctuation(fluctuation) {}

    /// \brief Size the drag buffer for \p grains, read the field's surface and the buoyancy
    /// direction, and evaluate the cells' hindrance if the solid fraction changed.
    void prepare(dem::ParticleStore& grains) {
      if (m_drag_x) m_drag_x->resize(grains.size());
      m_pass = m_forces->make_pass(grains, *m_domain, *m_field, m_drag_x, m_fluctuation);
      if constexpr (SeparableDragClosure<Drag> && CellwiseField<Field>) {
        const std::span<const double> phi = m_field->solid_fraction();
        if (!std::equal(phi.begin(), phi.end(), m_phi.begin(), m_phi.end())) {
          m_phi.assign(phi.begin(), phi.end());
          m_hindrance.resize(phi.size());
          for (std::size_t c = 0; c < phi.size(); ++c)
            m_hindrance[c] = m_forces->m_drag.hindrance(phi[c]);
        }
      }
    }

    /// \brief Add the forces to grains [\p begin, \p end) of \p grains (those prepare() saw).
    void apply_block(dem::ParticleStore& grains, std::size_t begin,
                     std::size_t end) const noexcept {
      Pass pass = m_pass;
      pass.grains = &grains;
      m_forces->apply_range(pass, *m_field, m_hindrance.data(), begin, end);
    }

   private:
    const FluidForces* m_forces;
    const dem::Domain* m_domain;
    const Field* m_field;
    std::vector<double>* m_drag_x;
    const dem::Vec3Array* m_fluctuation;
    Pass m_pass{};
    std::vector<double> m_phi;        // the solid fraction the hindrance was evaluated for
    std::vector<double> m_hindrance;  // per cell
  };

 private:
  template <class Field>
  Pass make_pass(dem::ParticleStore& grains, const dem::Domain& domain, const Field& field,
                 std::vector<double>* drag_x,
                 const dem::Vec3Array* fluctuation = nullptr) const noexcept {
    const Vec3 g = domain.gravity();
    const Vec3 buoyancy_direction = m_p.full_buoyancy ? Vec3(-g) : Vec3(0.0, 0.0, -g.z());
    return Pass{
        .grains = &grains,
        .drag_x = drag_x ? drag_x->data() : nullptr,
        .surface = field.height(),
        .buoyancy = {buoyancy_direction.x(), buoyancy_direction.y(), buoyancy_direction.z()},
        .fluctuation = {fluctuation ? fluctuation->x.data() : nullptr,
                        fluctuation ? fluctuation->y.data() : nullptr,
                        fluctuation ? fluctuation->z.data() : nullptr},
        .id = grains.id.data()};
  }

  // The forces on grains [begin, end): with a SeparableDragClosure on a CellwiseField, from
  // the cells' \p hindrance (and in SIMD lanes for a PackedDragClosure); otherwise from the
  // solid fraction at each grain (\p hindrance unused).
  template <class Field>
  void apply_range(const Pass& pass, const Field& field, const double* hindrance, std::size_t begin,
                   std::size_t end) const noexcept {
    if constexpr (SeparableDragClosure<Drag> && CellwiseField<Field>) {
      // Per grain, the hindrance of its cell; the closure's C_D for a known hindrance.
      auto hindrance_at = [&](double z, double cells) noexcept {
        if constexpr (divides_in_lanes<Field>) {
          return hindrance[field.cell_of_cells(cells)];
        } else {
          (void)cells;
          return hindrance[field.cell_of(z)];
        }
      };
      auto coefficient = [this](const auto& re, const auto& hz) noexcept {
        return m_drag.drag_coefficient_hindered(re, hz);
      };
      if constexpr (PackedDragClosure<Drag>) {
        simd::dispatch(simd::dispatch_width(), [&]<class T>() noexcept {
          block<T>(pass, field, hindrance_at, coefficient, begin, end);
        });
      } else {
        block<double>(pass, field, hindrance_at, coefficient, begin, end);
      }
    } else {
      (void)hindrance;
      // Per grain, the solid fraction at its centre; the closure's C_D of (Re, φ).
      auto phi_at = [&](double z, double) noexcept { return field.solid_fraction_at(z); };
      auto coefficient = [this](double re, double phi) noexcept {
        return m_drag.drag_coefficient(re, phi);
      };
      block<double>(pass, field, phi_at, coefficient, begin, end);
    }
  }

  // Grains per chunk of block(): the field is read for a chunk, then its forces are formed.
  static constexpr std::size_t chunk = 64;

  // A field that locates a height from z / cell_size() handed to it (fluid::Column): block()
  // then divides a chunk's heights several per instruction instead of twice per grain, with
  // the same bits (the division rounds each lane as it rounds one double).
  template <class F>
  static constexpr bool divides_in_lanes = requires(const F& f, double z) {
    { f.cell_size() } -> std::convertible_to<double>;
    { f.velocity_at(z, z) } -> std::convertible_to<double>;
    { f.cell_of_cells(z) } -> std::convertible_to<std::size_t>;
  };

  // The forces on grains [begin, end), a chunk at a time. First, grain by grain, what the field
  // gives at each centre below the surface: the fluid velocity u (with the grain's fluctuation,
  // if any), the value s that \p local returns (the hindrance of the grain's cell, or the solid
  // fraction) and the lift. Then the
  // drag, buoyancy and lift are formed from them width_of<T> grains at a time (the remainder
  // one by one), by the same kernel and so with the same bits.
  template <class T, class Field, class Local, class Coefficient>
  void block(const Pass& pass, const Field& field, const Local& local, const Coefficient& cd,
             std::size_t begin, std::size_t end) const noexcept {
    constexpr std::size_t w = simd::width_of<T>;
    const double* z = pass.grains->position.z.data();
    const double* radius = pass.grains->radius.data();
    const double* vx = pass.grains->velocity.x.data();
    const bool lift = m_p.lift_coefficient > 0.0;
    const double rho = m_p.fluid.density;
    alignas(64) double u[chunk], s[chunk], lift_z[chunk], cells[chunk];
    alignas(64) double fluct_y[chunk], fluct_z[chunk];  // the fluctuation across and normal
    const bool fluctuates = pass.fluctuation[0] != nullptr;
    for (std::size_t first = begin; first < end; first += chunk) {
      const std::size_t m = std::min(chunk, end - first);
      if constexpr (divides_in_lanes<Field>) {
        const double h = field.cell_size();
        std::size_t k = 0;
        for (; k + w <= m; k += w)
          simd::store(cells + k, simd::load<T>(z + first + k) / h);
        for (; k < m; ++k)
          cells[k] = z[first + k] / h;
      }
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t i = first + k;
        const double zi = z[i];
        if (!(zi <= pass.surface)) {  // no fluid force above the free surface
          u[k] = s[k] = lift_z[k] = fluct_y[k] = fluct_z[k] = 0.0;
          continue;
        }
        if constexpr (divides_in_lanes<Field>) {
          u[k] = field.velocity_at(zi, cells[k]);
          s[k] = local(zi, cells[k]);
        } else {
          u[k] = field.velocity_at(zi);
          s[k] = local(zi, 0.0);
        }
        if constexpr (requires { field.cell_velocity_at(zi); }) {
          if (m_p.cell_velocity) u[k] = field.cell_velocity_at(zi);
        }
        double fluct_x = 0.0;
        if (fluctuates) {
          const auto j = static_cast<std::size_t>(pass.id[i]);
          fluct_x = pass.fluctuation[0][j];
          u[k] += fluct_x;
          fluct_y[k] = pass.fluctuation[1][j];
          fluct_z[k] = pass.fluctuation[2][j];
        }
        if (lift) {
          // F_L = ½ ρ_f C_L (π d²/4)(w_top² − w_bottom²), w the streamwise relative velocity.
          const double r = radius[i];
          const double d = 2.0 * r;
          const double w_top = field.velocity_at(zi + r) + fluct_x - vx[i];
          const double w_bottom = field.velocity_at(zi - r) + fluct_x - vx[i];
          lift_z[k] = 0.125 * constants::pi * rho * m_p.lift_coefficient * d * d *
                      (w_top * w_top - w_bottom * w_bottom);
        }
      }
      std::size_t k = 0;
      for (; k + w <= m; k += w)
        forces<T>(pass, first + k, u + k, s + k, lift ? lift_z + k : nullptr,
                  fluctuates ? fluct_y + k : nullptr, fluctuates ? fluct_z + k : nullptr, cd);
      for (; k < m; ++k)
        forces<double>(pass, first + k, u + k, s + k, lift ? lift_z + k : nullptr,
                       fluctuates ? fluct_y + k : nullptr, fluctuates ? fluct_z + k : nullptr, cd);
    }
  }

  // out = cd(a, b) for packs of any width: in one call for a double or a simd::Pack, else on
  // each simd::Pack of the lanes, so that a closure is only ever handed the packs of the
  // compile-time target (a wider pack through a function of that target changes its ABI).
  template <class T, class Coefficient>
  [[gnu::always_inline]] static void native_pieces(const Coefficient& cd, const T& a, const T& b,
                                                   T& out) noexcept {
    if constexpr (simd::width_of<T> <= simd::width_of<simd::Pack>) {
      out = cd(a, b);
    } else {
      // The pieces are taken out of the registers and put back with shuffles, not through
      // memory: a wide store read back as narrow loads (and the converse) stalls the
      // store-to-load forwarding, on the chain of dependent operations that forms the drag.
      constexpr std::size_t pieces = simd::width_of<T> / simd::width_of<simd::Pack>;
      constexpr simd::as<simd::Pack> narrow{};
      simd::Pack part[pieces];
      part[0] = cd(simd::piece<0>(a, narrow), simd::piece<0>(b, narrow));
      part[1] = cd(simd::piece<1>(a, narrow), simd::piece<1>(b, narrow));
      if constexpr (pieces == 4) {
        part[2] = cd(simd::piece<2>(a, narrow), simd::piece<2>(b, narrow));
        part[3] = cd(simd::piece<3>(a, narrow), simd::piece<3>(b, narrow));
      }
      static_assert(pieces == 2 || pieces == 4);
      simd::join(part, out);
    }
  }

  // The drag β w (Eq. 6), buoyancy and lift on grains [i, i + width_of<T>) (T = double: grain
  // i), from their fluid velocity u, closure value s, lift (null: none) and the fluid's
  // fluctuation across and normal to the flow (null: none); a grain above the free surface
  // keeps its force and has drag 0.
  template <class T, class Coefficient>
  [[gnu::always_inline]] void forces(const Pass& pass, std::size_t i, const double* u,
                                     const double* s, const double* lift, const double* across,
                                     const double* normal, const Coefficient& cd) const noexcept {
    using simd::load;
    dem::ParticleStore& g = *pass.grains;
    const T z = load<T>(g.position.z.data() + i);
    const auto wet = simd::less_equal(z, pass.surface);
    const T r = load<T>(g.radius.data() + i);
    const T d = 2.0 * r;
    const T wx = load<T>(u) - load<T>(g.velocity.x.data() + i);
    const T wy = across ? load<T>(across) - load<T>(g.velocity.y.data() + i)
                        : -load<T>(g.velocity.y.data() + i);
    const T wz = normal ? load<T>(normal) - load<T>(g.velocity.z.data() + i)
                        : -load<T>(g.velocity.z.data() + i);
    const T speed = simd::sqrt(wx * wx + wy * wy + wz * wz);
    const T sk = load<T>(s);
    T beta;
    drag::detail::momentum_exchange_of(
        [&](const T& re, T& coefficient) noexcept { native_pieces(cd, re, sk, coefficient); },
        speed, d, m_p.fluid, beta);
    T fx = beta * wx;
    T fy = beta * wy;
    T fz = beta * wz;
    if (pass.drag_x) simd::store(pass.drag_x + i, simd::select(wet, fx, 0.0));
    // Buoyancy −ρ_f V g (or its bed-normal part), V = 4/3 π r³.
    const T weight = m_p.fluid.density * (4.0 / 3.0 * constants::pi * r * r * r);
    fx = fx + weight * pass.buoyancy[0];
    fy = fy + weight * pass.buoyancy[1];
    fz = fz + weight * pass.buoyancy[2];
    if (lift) fz = fz + load<T>(lift);
    double* force[3] = {g.force.x.data() + i, g.force.y.data() + i, g.force.z.data() + i};
    const T f[3] = {fx, fy, fz};
    for (int c = 0; c < 3; ++c) {
      const T old = load<T>(force[c]);
      simd::store(force[c], simd::select(wet, old + f[c], old));
    }
  }

  Drag m_drag;
  FluidForceParameters m_p;
};

}  // namespace bedload::coupling
BEDLOAD_SIMD_KERNELS_END
