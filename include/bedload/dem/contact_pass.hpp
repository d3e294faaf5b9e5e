#pragma once
/// \file
/// \brief ContactPass: the contact forces of a dem::System step: the walk over the neighbor
/// list, the SIMD batches of touching pairs through the contact law, the contributions stored for
/// partners in other threads' blocks and their gather, and the software prefetch's choice.

#include <bedload/contact/concepts.hpp>
#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/buffers.hpp>
#include <bedload/core/fastest_of.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/dem/detail/pair_batch.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/neighbor_list.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/partner_contributions.hpp>
#include <bedload/dem/system_parameters.hpp>
#include <bedload/dem/thread_partition.hpp>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::dem {

/// \brief The contact pass of a System with contact law \p Law, and what it keeps between
/// steps: the touching flag of every list entry (an entry that stops touching has its history
/// cleared once), the contributions each block stores for partners in earlier blocks, and the
/// software prefetch's timing trials.
///
/// Each thread runs block() on its rows of the list: every pair's force and torques are added,
/// in entry order, to its row's grain and to its partner when the partner lies in the block (a
/// partner has a smaller index than its row, so it is there unless it lies before the block's
/// first row); the contribution for a partner in an earlier block is stored. After a barrier
/// each thread gather()s what the later blocks stored for its grains. Every grain's force is
/// then the sum of the same terms in the same order for any team (partner_contributions.hpp).
template <ContactLaw Law>
class ContactPass {
 public:
  /// \brief The law's per-contact memory.
  using History = typename Law::history_type;
  /// \brief The software prefetch modes (SystemParameters::Prefetch).
  using Prefetch = SystemParameters::Prefetch;

  /// \brief What a pass reads and writes.
  struct Scene {
    /// \brief The grains: their forces and torques are written.
    ParticleStore& particles;
    /// \brief The neighbor list: its histories are written.
    NeighborList<History>& list;
    /// \brief The box (its periodic lengths).
    const Domain& domain;
    /// \brief The contact law.
    const Law& law;
    /// \brief The time step, s.
    double dt;
    /// \brief The threads' blocks (the owner of a partner in another block).
    const ThreadPartition& partition;
  };

  /// \brief A pass with the software prefetch \p prefetch (SystemParameters::prefetch).
  explicit ContactPass(Prefetch prefetch = Prefetch::automatic) : m_prefetch(prefetch) {}

  /// \brief After a list build or a restore: every entry counts as touching at the last step,
  /// so that the next pass clears the history of each entry not touching then (clearing twice
  /// changes nothing, so a restored run continues bit for bit). Each thread fills the entries
  /// of its own rows of \p partition's contact blocks.
  void reset(const NeighborList<History>& list, const ThreadPartition& partition, std::size_t n) {
    detail::resize_with_room(m_was_touching, list.pair_count());
    const std::int32_t* offsets = list.offsets().data();
    std::uint8_t* was_touching = m_was_touching.data();
    BEDLOAD_OMP(parallel if (static_cast<std::ptrdiff_t>(n) >= parallel::min_parallel_items)) {
      const auto [begin, end] =
          partition.contact_block(parallel::thread_index(), parallel::team_size(), offsets, n);
      for (auto e = static_cast<std::size_t>(offsets[begin]);
           e < static_cast<std::size_t>(offsets[end]); ++e)
        was_touching[e] = 1;
    }
  }

  /// \brief Room for the contributions of a team of up to \p slots threads; before the region
  /// whose threads run block().
  void prepare(std::size_t slots) {
    if (m_cross.size() < slots * slots) m_cross.resize(slots * slots);
    m_stride = slots;
  }

  /// \brief The contacts of rows [first_row, last_row), by thread \p t of a team of \p team
  /// (one block of all the rows for a serial pass, \p team 1), with the widest pack this CPU
  /// runs (through simd::dispatch: with run-time dispatch the wider kernels are whole copies of
  /// the pass compiled for AVX or AVX-512F, entered only on a CPU that has it). The forces and
  /// torques of the rows' grains are set to 0 first unless \p cleared says they are, then the
  /// pairs' are added as the class explains; \p visit(i, j, branch, force) sees each touching pair
  /// (not thread-safe in general: a serial pass). With \p team > 1, thread 0 calls set_team() in
  /// the same region and the gather waits for every block. Returns the contacts (pairs with a
  /// positive normal force). \p width: the pack width (simd::dispatch_width()), \p ask what the
  /// pass asks for ahead of its use (a fixed mode, next_prefetch() for a timed pass).
  template <class Visitor>
  std::size_t block(const Scene& s, std::size_t width, std::size_t first_row, std::size_t last_row,
                    bool cleared, Visitor& visit, Prefetch ask, int t, int team) noexcept {
    PartnerContributions* cross = nullptr;
    if (team > 1) {
      cross = m_cross.data() + static_cast<std::size_t>(t) * m_stride;
      for (int d = 0; d < team; ++d)
        cross[d].count = 0;
    }
    std::size_t contacts = 0;
    simd::dispatch(width, [&]<class P>() noexcept {
      contacts = block_lanes<P>(s, first_row, last_row, cleared, visit, ask, cross, team);
    });
    return contacts;
  }

  /// \brief The team the blocks of this pass were run by (1 for a serial pass), for gather().
  void set_team(int team) noexcept { m_team = team; }

  /// \brief Thread \p t adds to its grains of \p p the contributions that the rows of later
  /// blocks stored for them: block after block, each in stored (row) order. The rows of a
  /// grain's own block added theirs in the pass, after the grain's own row, so the sum has the
  /// same terms in the same order as one thread's.
  void gather(ParticleStore& p, int t) const noexcept {
    if (m_team <= 1) return;  // block 0 has no block before it
    double* fx = p.force.x.data();
    double* fy = p.force.y.data();
    double* fz = p.force.z.data();
    double* tx = p.torque.x.data();
    double* ty = p.torque.y.data();
    double* tz = p.torque.z.data();
    for (int u = 1; u < m_team; ++u) {
      const PartnerContributions& cross =
          m_cross[static_cast<std::size_t>(u) * m_stride + static_cast<std::size_t>(t)];
      const PartnerContribution* stored = cross.entries.data();
      const std::size_t count = cross.count;
      for (std::size_t k = 0; k < count; ++k) {
        const auto j = static_cast<std::size_t>(stored[k].partner);
        const Contribution& c = stored[k].contribution;
        fx[j] += c.force[0];
        fy[j] += c.force[1];
        fz[j] += c.force[2];
        tx[j] += c.torque[0];
        ty[j] += c.torque[1];
        tz[j] += c.torque[2];
      }
    }
  }

  /// \brief The software prefetch asked for (SystemParameters::prefetch).
  [[nodiscard]] Prefetch prefetch() const noexcept { return m_prefetch; }

  /// \brief Change it between two passes; switching to `automatic` starts a new trial of the
  /// three ways. The forces are the same bits in every mode.
  void set_prefetch(Prefetch mode) noexcept {
    if (mode == Prefetch::automatic && m_prefetch != Prefetch::automatic) m_choice = {};
    m_prefetch = mode;
  }

  /// \brief The fixed mode (never, histories or always) the next timed pass runs: prefetch()
  /// itself, or under `automatic` the mode its last timing trial kept (during a trial, the mode
  /// it tries next). A pass with a visitor is not timed and, under `automatic`, asks for
  /// nothing (Prefetch::never).
  [[nodiscard]] Prefetch next_prefetch() const noexcept {
    return m_prefetch == Prefetch::automatic ? ways[m_choice.way()] : m_prefetch;
  }

  /// \brief A timed pass, run with next_prefetch(), took \p seconds (under `automatic`, the
  /// trial's measure).
  void record_time(double seconds) noexcept {
    if (m_prefetch == Prefetch::automatic) m_choice.record(seconds);
  }

  /// \brief Bytes held by the touching flags and the stored contributions.
  [[nodiscard]] std::size_t bytes() const noexcept {
    std::size_t held =
        m_was_touching.capacity() + m_cross.capacity() * sizeof(PartnerContributions);
    for (const PartnerContributions& c : m_cross)
      held += c.entries.capacity() * sizeof(PartnerContribution);
    return held;
  }

 private:
  using PairBatch = detail::PairBatch;

  // The fixed modes `automatic` times, as the ways of m_choice.
  static constexpr Prefetch ways[3] = {Prefetch::never, Prefetch::histories, Prefetch::always};

  // List entry \p e stopped touching: its history is cleared, once.
  static void end_contact(std::size_t e, History* history) noexcept { history[e] = History{}; }

  // block() in lanes of the pack \p P (double: one pair at a time; every width gives the same
  // bits): the entries of the rows a chunk at a time, the touching ones collected into a batch
  // and evaluated together (the geometry and, for a BatchedContactLaw, the law in SIMD lanes);
  // the sums do not depend on where a batch ends, so neither do the forces. \p cross: this
  // block's stored contributions, one list per thread that gathers them (null for one block).
  template <class P, class Visitor>
  std::size_t block_lanes(const Scene& s, std::size_t first_row, std::size_t last_row, bool cleared,
                          Visitor& visit, Prefetch ask, PartnerContributions* cross,
                          int team) noexcept;

  // Normal, overlap, relative velocity at the contact point and effective mass of slots
  // [k, k + width of T) of \p b: one pair (T = double) or a pack (T = simd::Pack), same bits.
  // Each pair is turned from its row's grain i to the grain of smaller id, a (a sign, so no
  // branch on the orientation, which follows no pattern); the branch vector of b is then from
  // a to the image of b.
  template <class T>
  BEDLOAD_INLINE static void geometry_lanes(PairBatch& b, std::size_t k) noexcept;

  // The law's results for slots [k, k + width of T) of \p b, on a and b, as the force and torque
  // on the row's grain and the torque on its partner.
  template <class T>
  BEDLOAD_INLINE static void row_results_lanes(PairBatch& b, std::size_t k) noexcept;

  // The geometry of each pair of \p b (in SIMD lanes), the law, then the sums into the rows'
  // grains and the partners, in batch order (which is entry order). A partner in the block
  // that starts at \p first_row gets its contribution at once (its index is below its row's, so
  // only first_row tells); a partner in an earlier block has it appended to \p cross, for the
  // gather. Returns the contacts.
  template <class P, class Visitor>
  BEDLOAD_INLINE std::size_t evaluate_pair_batch(const Scene& s, PairBatch& b, History* history,
                                                 PartnerContributions* cross, int team,
                                                 std::size_t first_row, Visitor& visit) noexcept;

  std::vector<std::uint8_t> m_was_touching;   // per list entry: touching at the last pass
  std::vector<PartnerContributions> m_cross;  // [u × m_stride + t]: block u's for thread t
  std::size_t m_stride = 1;
  int m_team = 1;  // the team of the last pass
  Prefetch m_prefetch;
  parallel::FastestOf<3> m_choice;  // its way indexes `ways` (automatic)
};

}  // namespace bedload::dem
BEDLOAD_SIMD_KERNELS_END

#include <bedload/dem/detail/contact_pass.hpp>
