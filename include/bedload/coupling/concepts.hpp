#pragma once
/// \file
/// \brief The concept of the velocity-fluctuation slot (VelocityFluctuations) and what a
/// fluctuation model reads of the flow (FlowState). docs/policies.md lists the concept as a table
/// of valid expressions.

#include <bedload/dem/particle_store.hpp>
#include <concepts>
#include <cstdint>
#include <span>

namespace bedload::coupling {

/// \brief Which model of the turbulent velocity fluctuations the grains feel
/// (SimulationConfig::fluctuations).
enum class Fluctuations : std::uint64_t {
  /// \brief None: each grain feels the mean fluid velocity u(z) (the paper's runs).
  none = 0,
  /// \brief A discrete random walk: each grain above the bed holds a random fluctuation with the
  /// local Reynolds stress for an eddy lifetime (coupling::DiscreteRandomWalk).
  discrete_random_walk = 1
};

/// \brief The state of the fluid column at the start of a coupling period, as a fluctuation
/// model reads it: the mean flow the fluctuations ride on.
struct FlowState {
  /// \brief Time, s.
  double time = 0.0;
  /// \brief Times closer than this are one instant, s: the periods of a run are whole DEM
  /// steps, so a Simulation gives half its step.
  double time_tolerance = 0.0;
  /// \brief Cell size dz of the column, m; cell c spans [c dz, (c + 1) dz].
  double cell_size = 0.0;
  /// \brief Free-surface height, m.
  double height = 0.0;
  /// \brief Fluid density ρ_f, kg/m³.
  double fluid_density = 0.0;
  /// \brief Mean velocity u at the n cell centres, m/s.
  std::span<const double> velocity;
  /// \brief Solid fraction φ of the n cells.
  std::span<const double> solid_fraction;
  /// \brief Reynolds shear stress R_xz at the n + 1 faces z_f = f dz, Pa.
  std::span<const double> reynolds_stress;
};

/// \brief A model of the turbulent velocity fluctuations the grains feel: a fluctuation u′ per
/// grain, added to the mean fluid velocity in the drag (and the lift).
///
/// Required, for an `F f`, a `const F cf`, a FlowState `s` and the grains `g`:
/// - `cf.active()`, `noexcept`: false when the model adds nothing (the fluid forces then skip it
///   and give the bits of a run without it);
/// - `f.update(s, g)`: called at the start of each coupling period, before the DEM steps of the
///   period; draws what is due;
/// - `cf.by_id()`, `noexcept`: the fluctuations, m/s, as a dem::Vec3Array indexed by the grains'
///   ParticleStore::id (so that a reordering of the store changes nothing);
/// - `cf.validate()`: throws ParameterError for bad parameters.
/// A Simulation's slot also saves and loads the model's state in checkpoints: `cf.save(w)` and
/// `f.load(r)` with an io::BinaryWriter and an io::BinaryReader.
template <class F>
concept VelocityFluctuations = std::copy_constructible<F> &&
    requires(F& f, const F& cf, const FlowState& s, const dem::ParticleStore& g) {
  { cf.active() }
  noexcept->std::convertible_to<bool>;
  f.update(s, g);
  { cf.by_id() }
  noexcept->std::convertible_to<const dem::Vec3Array&>;
  cf.validate();
};

}  // namespace bedload::coupling
