#pragma once
/// \file
/// \brief The concepts of the mixing-length slot (MixingLength) and of a cell-wise fluid field.
/// docs/policies.md lists each as a table of valid expressions.

#include <concepts>
#include <cstddef>
#include <span>

namespace bedload {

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

namespace fluid {

/// \brief Whether the mixing-length model \p M gives a Reynolds stress: true unless it declares
/// `static constexpr bool turbulent = false` (as Laminar). Velocity fluctuations that follow the
/// Reynolds stress need one.
template <class M>
inline constexpr bool turbulent_v = true;
/// \brief A model that says.
template <class M>
requires requires {
  M::turbulent;
}
inline constexpr bool turbulent_v<M> = static_cast<bool>(M::turbulent);

}  // namespace fluid
}  // namespace bedload
