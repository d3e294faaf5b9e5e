#pragma once
/// \file
/// \brief The choices a SimulationConfig names that belong to the simulation itself: the
/// stiffness rule, the floor, the side walls, the drag coupling, and the policies the Selectable
/// ones choose at run time.

#include <cstdint>

namespace bedload {

/// \brief How the rigid-grain rule gives the contact stiffness (SimulationConfig::stiffness_rule).
enum class StiffnessRule : std::uint64_t {
  /// \brief A pair's k_n is 10⁴ P_max d.
  pair = 0,
  /// \brief Each grain's k_n is 10⁴ P_max d and a pair's the two in series, half of it.
  grains_in_series = 1
};

/// \brief A flat floor under the rough bed (SimulationConfig::floor).
enum class BedFloor : std::uint64_t {
  /// \brief None: a mobile grain may sink into any pocket between the fixed grains.
  none = 0,
  /// \brief The plane z = 0 (the mean height of the fixed grains' centres), a frictional wall
  /// of infinite mass met through the contact law (dem::Walls, mass factor 1).
  wall = 1,
  /// \brief The same plane with Yade's damping: its ViscElMat gives the massless box the
  /// grain's own mass, so the effective mass is m/2 (mass factor 0.5).
  wall_half_mass = 2
};

/// \brief What bounds the bed across the flow (SimulationConfig::side_walls).
enum class SideWalls : std::uint64_t {
  /// \brief Nothing: y is periodic, the bed laterally infinite (the paper's runs).
  none = 0,
  /// \brief Two frictional walls of infinite mass, the planes y = 0 and y = length_y, met
  /// through the contact law (dem::Walls, mass factor 1): a flume of width length_y.
  walls = 1,
  /// \brief The same walls with Yade's damping (effective mass m/2, as BedFloor::wall_half_mass).
  walls_half_mass = 2
};

/// \brief The drag closure of a drag::SelectableDrag (SimulationConfig::drag_choice).
enum class DragChoice : std::uint64_t {
  /// \brief drag::DallavalleRichardsonZaki, the paper's Eq. 7.
  dallavalle_richardson_zaki = 0,
  /// \brief drag::DiFelice.
  di_felice = 1,
  /// \brief drag::SchillerNaumann.
  schiller_naumann = 2,
  /// \brief drag::Stokes.
  stokes = 3
};

/// \brief The mixing length of a fluid::SelectableMixingLength
/// (SimulationConfig::mixing_length_choice).
enum class MixingLengthChoice : std::uint64_t {
  /// \brief fluid::LiSawamoto, the paper's Eq. 5.
  li_sawamoto = 0,
  /// \brief fluid::Prandtl, κ z.
  prandtl = 1,
  /// \brief fluid::Laminar: no turbulence.
  laminar = 2
};

/// \brief The averaging kernel of an averaging::SelectableKernel (SimulationConfig::kernel_choice).
enum class KernelChoice : std::uint64_t {
  /// \brief averaging::Slab, Jackson's step kernel.
  slab = 0,
  /// \brief averaging::Gaussian, of width `kernel_width`.
  gaussian = 1
};

/// \brief How the fluid takes the drag the grains received (SimulationConfig::drag_coupling).
enum class DragCoupling : std::uint64_t {
  /// \brief Exactly: each cell's sink is the drag impulse its grains received over the
  /// period, so the fluid loses every newton-second the grains gain (to round-off). Explicit in
  /// the coupling: stable while the drag relaxes the fluid slower than the period, B T < 2 ρ_f ε
  /// with B the cell's drag coefficient per volume (docs/validation.md).
  exact = 0,
  /// \brief As Yade's HydroForceEngine: the sink ρ_f τ (u − v_p), implicit in u, with v_p the
  /// cell's grain velocity at the period's end and τ their drag per volume at that instant over
  /// ρ_f max(|u − v_p|, 1e-5 m/s), u the velocity the grains saw, kept within
  /// [0, 1/(10 dt_f)]; none in the bottom cell.
  /// Stable for any period; the fluid then loses the grains' drag only while its velocity
  /// relative to the grains stays what they saw, and nothing where the drag is negative.
  yade = 1
};

}  // namespace bedload
