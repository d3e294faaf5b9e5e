#pragma once
/// \file
/// \brief What a dem::System is built with (SystemParameters) and what its step takes: the
/// external-force and contact-visitor callables.

#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/fastest_of.hpp>
#include <bedload/core/types.hpp>
#include <bedload/dem/neighbor_list.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/walls.hpp>
#include <cstddef>
#include <cstdint>

namespace bedload::dem {

/// \brief Numerical parameters of a System.
struct SystemParameters {
  /// \brief Time step, s. 0 (the default) chooses contact_time / steps_per_contact.
  double time_step = 0.0;
  /// \brief Steps per binary contact of the lightest pair when time_step is 0 (≥ 1).
  double steps_per_contact = 10.0;
  /// \brief Verlet skin, m. 0 (the default) chooses 0.1 × the largest diameter.
  double skin = 0.0;
  /// \brief Cundall's non-viscous numerical damping λ ∈ [0, 1): each force component is
  /// reduced by λ |F| in the direction of the velocity. For deposition only; 0 for physics.
  double local_damping = 0.0;
  /// \brief Largest initial overlap allowed between two grains, as a fraction of the smaller
  /// diameter; pairs of fixed grains are not checked (they never interact).
  double max_initial_overlap = 0.01;
  /// \brief Reorder the grains by neighbor cell every this many list builds (0, the default:
  /// never), so that grains close in space are close in memory. Grains then change index;
  /// ParticleStore::id stays with each grain. Worth it for large or mixing systems.
  std::size_t sort_interval = 0;
  /// \brief With the spatial sort, lay a wide bed out in strips of about this many grains per
  /// row of cells, each strip row by row (0: whole rows; see NeighborList::strip_count()). The
  /// default leaves a row of up to 1.5 times that whole (the paper bed, 25 columns a row, and
  /// the settled beds of 1e4 and 1e5 grains); the 1.1e6-grain bed of the benchmarks, about 270
  /// columns of 15 grains a row, is cut in four, so that a row's partners are still in the L2
  /// cache when the pass reaches the row (measured: docs/performance.md).
  std::size_t sort_strip_grains = default_sort_strip_grains;
  /// \brief Software prefetch in the contact pass. `histories`: each chunk of 64 list entries
  /// asks for the contact histories of the next chunk, one request per cache line; `always`:
  /// each entry also asks for the partner data of the entry 64 places ahead; `never`: no
  /// request. A gain where the grains' data does not fit in the caches, a loss where it does;
  /// which mode gains most depends on the size of the bed and on the CPU's caches, so no fixed
  /// mode suits every run (measured: docs/performance.md).
  /// `automatic` (the default) times the pass all three ways every 2000 steps and keeps the
  /// fastest (parallel::FastestOf). The results are the same bits in every mode.
  enum class Prefetch : std::uint8_t { automatic, always, never, histories };
  /// \brief See Prefetch.
  Prefetch prefetch = Prefetch::automatic;
  /// \brief A flat frictional floor under the grains (none by default; see Walls).
  FloorParameters floor{};
  /// \brief How the side walls meet the grains, in a Domain with Spanwise::walls (see Walls).
  SideWallParameters side_walls{};
};

/// \brief Adds no force: the default external-force callable of System::step().
struct NoExternalForce {
  /// \brief Does nothing.
  void operator()(ParticleStore&) const noexcept {}
};

/// \brief An external force that System::step() applies one block of grains at a time, inside
/// the parallel region that also gathers the contact forces and gives the closing half kick
/// (one region for the three instead of three over the same grains; without a contact visitor,
/// the contact pass runs in that region too): `prepare(particles)` once per force evaluation,
/// on one thread, before the contact pass (the forces are not yet formed; the positions and
/// velocities are those the forces are evaluated at; in a step whose neighbor list stands it
/// runs inside the step's parallel region, and an exception from it is thrown from the step
/// after the region), then `apply_block(particles, begin, end)`
/// by each thread for its grains [begin, end), after their contact forces and weight and before
/// the damping and the kick. The blocks are disjoint, so apply_block() must write only the data of
/// its own grains; what a grain receives must not depend on the blocks (then the step's bits do not
/// either), and it must not throw (it runs inside an OpenMP region). coupling::FluidForces::Blocks
/// is one. Any other callable is called once as `external(particles)`, between the gather and
/// the kick.
template <class F>
concept BlockExternalForce = requires(F& f, ParticleStore& p, std::size_t first, std::size_t end) {
  f.prepare(p);
  f.apply_block(p, first, end);
};

/// \brief Sees no contact: the default contact visitor of System::step().
struct NoContactVisitor {
  /// \brief Does nothing.
  void operator()(std::size_t, std::size_t, const Vec3&,
                  const contact::ContactForce&) const noexcept {}
};

}  // namespace bedload::dem
