#pragma once
/// \file
/// \brief The C++20 concepts every policy slot of a Simulation is checked against.
/// docs/policies.md lists each as a table of valid expressions.

#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/simd.hpp>
#include <concepts>
#include <cstddef>
#include <span>

namespace bedload {

/// \brief A contact law: the force and torques of one touching pair.
///
/// Required, for a `const L law`, a `ContactGeometry g`, an `L::history_type& h`, a time step
/// `dt` (s) and an effective mass `m` (kg):
/// - `typename L::history_type`, default-constructible: the per-contact memory (e.g. the
///   tangential spring); value-initialised when a contact starts, reset when it ends;
/// - `law.force(g, h, dt)`, `noexcept`, returning `contact::ContactForce`;
/// - `law.contact_time(m)`: duration of a binary collision of effective mass m, s;
/// - `law.max_stable_time_step(m)`: the largest stable step for that pair, s.
template <class L>
concept ContactLaw = std::copy_constructible<L> && requires {
  typename L::history_type;
} && std::default_initializable<typename L::history_type> &&
    requires(const L& law, const contact::ContactGeometry& g, typename L::history_type& h,
             double dt, double m) {
  { law.force(g, h, dt) }
  noexcept->std::same_as<contact::ContactForce>;
  { law.contact_time(m) } -> std::convertible_to<double>;
  { law.max_stable_time_step(m) } -> std::convertible_to<double>;
};

/// \brief A contact law that can also evaluate a batch of pairs at once (in SIMD lanes).
///
/// Optional: System uses `force_batch` when the law has it and calls `force` pair by pair
/// otherwise. Required in addition to ContactLaw, for a `ContactGeometryBatch g` holding
/// `count` pairs, the law's history array `h` (indexed by `g.entry[k]`), a time step `dt` and
/// a `ContactForceBatch out`:
/// - `law.force_batch(g, count, h, dt, out)`, `noexcept`: for every slot k < count, exactly
///   what `law.force(g[k], h[g.entry[k]], dt)` returns and does to the history, written to
///   slot k of `out`. System's tests check this bit for bit.
template <class L>
concept BatchedContactLaw = ContactLaw<L> &&
    requires(const L& law, const contact::ContactGeometryBatch& g, std::size_t count,
             typename L::history_type* h, double dt, contact::ContactForceBatch& out) {
  { law.force_batch(g, count, h, dt, out) }
  noexcept;
};

/// \brief A drag closure: the drag coefficient C_D of Eq. 6, from which the library forms the
/// force F = ½ ρ_f (π d²/4) C_D |w| w and the momentum-exchange coefficient β = F/w
/// (drag/drag_formulas.hpp).
///
/// Required, for a `const D drag`, a Reynolds number `re` > 0 and a solid fraction `phi`:
/// - `drag.drag_coefficient(re, phi)`, `noexcept`, returning C_D (dimensionless);
/// - `drag.validate()`: throws ParameterError for bad parameters.
template <class D>
concept DragClosure = std::copy_constructible<D> && requires(const D& drag, double re, double phi) {
  { drag.drag_coefficient(re, phi) }
  noexcept->std::convertible_to<double>;
  drag.validate();
};

/// \brief A drag closure whose solid-fraction dependence is a factor of its own,
/// C_D(Re, φ) = C_D,0(Re) h(φ), as the Richardson-Zaki closures.
///
/// Optional: FluidForces then evaluates h once per fluid cell, not once per grain, when the
/// field is cell-wise (CellwiseField). Required in addition to DragClosure, for a `const D
/// drag`, a Reynolds number `re` > 0, a solid fraction `phi` and a hindrance `h`:
/// - `drag.hindrance(phi)`, `noexcept`, returning h(φ);
/// - `drag.drag_coefficient_hindered(re, h)`, `noexcept`, returning C_D from a precomputed h;
/// - and `drag.drag_coefficient(re, phi)` is, bit for bit,
///   `drag.drag_coefficient_hindered(re, drag.hindrance(phi))` (the library's closures define
///   it that way; the tests check it).
template <class D>
concept SeparableDragClosure = DragClosure<D> &&
    requires(const D& drag, double re, double phi, double h) {
  { drag.hindrance(phi) }
  noexcept->std::convertible_to<double>;
  { drag.drag_coefficient_hindered(re, h) }
  noexcept->std::convertible_to<double>;
};

/// \brief A SeparableDragClosure whose C_D for a known hindrance can also be evaluated for a
/// pack of grains at once, in SIMD lanes.
///
/// Optional: FluidForces then forms the drag of several grains per instruction (on a
/// CellwiseField). Required in addition to SeparableDragClosure: `drag_coefficient_hindered`
/// is a template on the value type, callable with two `simd::Pack`s (the widest pack of the
/// compile-time target; a kernel dispatched wider calls it on each piece) and returning a
/// `simd::Pack`, whose every lane is, bit for bit, what the `double` form returns for that
/// lane's values. Write it with the operators alone (+, −, ×, ÷ are correctly rounded lane by
/// lane); a closure that needs a branch or a power function of Re (drag::SchillerNaumann) is
/// left scalar.
template <class D>
concept PackedDragClosure = SeparableDragClosure<D> &&
    requires(const D& drag, simd::Pack re, simd::Pack h) {
  { drag.drag_coefficient_hindered(re, h) }
  noexcept->std::same_as<simd::Pack>;
};

/// \brief A fluid field whose solid fraction is uniform over each of its cells, as
/// fluid::Column: `field.cells()`, `field.cell_of(z)` (the index < cells() of the cell whose
/// value `field.solid_fraction_at(z)` returns) and `field.solid_fraction()` (the cells' values,
/// a span of cells() doubles).
template <class F>
concept CellwiseField = requires(const F& field, double z) {
  { field.cells() } -> std::convertible_to<std::size_t>;
  { field.cell_of(z) } -> std::convertible_to<std::size_t>;
  { field.solid_fraction() } -> std::convertible_to<std::span<const double>>;
};

/// \brief A mixing-length model: the turbulent length l_m at the faces of the fluid column.
///
/// Required, for a `const M model`, the cell size `dz` and column height `h` (m), the solid
/// fraction of each of the n cells `phi` and the n + 1 face values to write `faces`:
/// - `model.lengths(dz, h, phi, faces)`, `noexcept`, writing l_m (m) at z_f = f dz;
/// - `model.validate()`: throws ParameterError for bad parameters.
template <class M>
concept MixingLength = std::copy_constructible<M> &&
    requires(const M& model, double dz, double h, std::span<const double> phi,
             std::span<double> faces) {
  { model.lengths(dz, h, phi, faces) }
  noexcept;
  model.validate();
};

/// \brief An averaging kernel: how much of a grain, and of a contact's branch vector, counts in
/// a slab of the averaging grid.
///
/// Required, for a `const K kernel`, a grain centre height `z` and radius `r` (m) and a slab
/// [`lo`, `hi`):
/// - `kernel.reach(r)`: half-height of the region a grain can count in, m;
/// - `kernel.volume(z, r, lo, hi)`, `noexcept`: the grain volume counted in the slab, m³; the
///   weights of a grain over slabs covering its reach sum to its volume;
/// - `kernel.segment(za, zb, lo, hi, r)`, `noexcept`: the fraction of a branch vector from
///   height za to zb counted in the slab; the fractions over the slabs sum to 1;
/// - `kernel.validate()`: throws ParameterError for bad parameters.
template <class K>
concept AveragingKernel = std::copy_constructible<K> &&
    requires(const K& kernel, double z, double r, double lo, double hi) {
  { kernel.reach(r) }
  noexcept->std::convertible_to<double>;
  { kernel.volume(z, r, lo, hi) }
  noexcept->std::convertible_to<double>;
  { kernel.segment(z, z, lo, hi, r) }
  noexcept->std::convertible_to<double>;
  kernel.validate();
};

}  // namespace bedload
