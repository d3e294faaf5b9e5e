#pragma once
/// \file
/// \brief The force evaluation of a dem::System step: the contact pass, the gather, the external
/// force, the damping and the closing kick, in one parallel region when it can.
///
/// Member definitions, included at the end of bedload/dem/system.hpp (and including it, so that
/// this header compiles alone).

#include <bedload/dem/system.hpp>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::dem {

template <ContactLaw Law>
template <bool Drift, class External, class Visitor>
typename System<Law>::Evaluation System<Law>::evaluate_forces(External& external, Visitor& visit,
                                                              bool then_kick) {
  ParticleStore& p = m_particles;
  const std::size_t n = p.size();
  std::size_t contacts = 0;
  const std::size_t width = simd::dispatch_width();
  using Plain = std::remove_cvref_t<External>;
  constexpr bool none = std::is_same_v<Plain, NoExternalForce>;
  constexpr bool blockwise = BlockExternalForce<Plain>;
  using Block = std::conditional_t<blockwise, Plain, NoExternalForce>;
  const typename ContactPass<Law>::Scene scene{p, m_list, m_domain, m_law, m_dt, m_partition};
  const std::int32_t* offsets = m_list.offsets().data();
  Block* block_force = nullptr;
  if constexpr (blockwise) {
    block_force = &external;
    if constexpr (!Drift) external.prepare(p);
  }
  if constexpr (std::is_same_v<std::remove_cvref_t<Visitor>, NoContactVisitor>) {
    const auto rows = static_cast<std::ptrdiff_t>(n);
    parallel::LoadBalancer& balance =
        m_partition.prepare_contact_balance(parallel::threads_for(n), offsets, n);
    // Each thread keeps its contributions for partners before its block, one list per thread that
    // takes them in the gather.
    const auto slots = static_cast<std::size_t>(std::max(1, parallel::thread_count()));
    m_pass.prepare(slots);
    const Prefetch ask = m_pass.next_prefetch();
    m_partition.prepare_grain_balance(n);
    const bool finish = none || blockwise;
    const bool pending = m_kick_pending;
    m_moved.assign(slots, 0);
    int* moved = m_moved.data();
    bool rebuild = false;
    std::exception_ptr failure;
    std::chrono::steady_clock::time_point pass_start;
    double pass_seconds = 0.0;
    // The kicks, the drift and the list check (with Drift), then after a barrier the contact
    // pass, then after another the gather with what comes after it (gather_contributions()),
    // in one parallel region: a barrier costs less than a fork and join of the team. The
    // barriers are m_barrier's, which spin where an `omp barrier` of libgomp also makes a
    // futex wake-up system call, even in a team of one (measured: docs/performance.md).
    BEDLOAD_OMP(parallel reduction(+ : contacts) if (rows >= parallel::min_parallel_items)) {
      const int t = parallel::thread_index();
      const int team_size = parallel::team_size();
      bool listed = true;
      if constexpr (Drift) {
        moved[t] = kick_drift_block(t, team_size, pending, true) ? 1 : 0;
        m_barrier.wait(team_size);
        for (int k = 0; k < team_size; ++k)
          listed = listed && moved[k] == 0;  // the same answer on every thread
        if (t == 0) rebuild = !listed;
      }
      if (listed) {
        // Thread 0's time includes prepare(), which it runs before its rows: the balancer
        // then hands it fewer rows for it.
        const auto start = std::chrono::steady_clock::now();
        if (t == 0) {
          pass_start = start;
          m_pass.set_team(team_size);  // read by the gather, after the barrier
          if constexpr (Drift && blockwise) {
            try {
              external.prepare(p);
            } catch (...) {
              failure = std::current_exception();
            }
          }
        }
        const std::pair<std::size_t, std::size_t> block = contact_block(t, team_size);
        contacts += m_pass.block(scene, width, block.first, block.second, m_forces_cleared, visit,
                                 ask, t, team_size);
        balance.record(t, team_size, parallel::seconds_since(start));
        m_barrier.wait(team_size);
        if (t == 0) pass_seconds = parallel::seconds_since(pass_start);
        if (!failure) gather_contributions_block(t, team_size, finish, then_kick, block_force);
      }
    }
    if constexpr (Drift) {
      m_kick_pending = false;  // given in the region
      m_forces_valid = false;
      m_forces_cleared = true;
      if (rebuild) return {};
    }
    m_forces_cleared = false;  // the pass has added to them
    if (failure) std::rethrow_exception(failure);
    m_pass.record_time(pass_seconds);
  } else {
    static_assert(!Drift, "a visitor makes the contact pass serial: no shared region");
    m_pass.set_team(1);
    contacts = m_pass.block(
        scene, width, 0, n, m_forces_cleared, visit,
        m_pass.prefetch() == Prefetch::automatic
            ? Prefetch::never  // a visitor's pass is not timed: automatic asks for nothing
            : m_pass.prefetch(),
        0, 1);  // one block: no partner lies before it
    gather_contributions<Block>(none || blockwise, then_kick, block_force);
    m_forces_cleared = false;  // the pass has added to them
  }
  m_contacts = contacts;
  if constexpr (!none && !blockwise) {
    external(p);
    if (m_parameters.local_damping > 0.0) apply_local_damping();
  }
  m_forces_valid = true;
  return {.evaluated = true, .kicked = then_kick && (none || blockwise)};
}

template <ContactLaw Law>
template <class Block>
void System<Law>::gather_contributions(bool finish, bool then_kick, Block* external) noexcept {
  const auto n = static_cast<std::ptrdiff_t>(m_particles.size());
  m_partition.prepare_grain_balance(m_particles.size());
  BEDLOAD_OMP(parallel if (n >= parallel::min_parallel_items)) {
    gather_contributions_block(parallel::thread_index(), parallel::team_size(), finish, then_kick,
                               external);
  }
}

template <ContactLaw Law>
template <class Block>
void System<Law>::gather_contributions_block(int t, int team, bool finish, bool then_kick,
                                             Block* external) noexcept {
  const auto start = std::chrono::steady_clock::now();
  const auto [begin, end] = grain_block(t, team);
  m_pass.gather(m_particles, t);
  dem::add_weight_rows(m_particles, m_domain.gravity(), begin, end);
  if (m_walls) m_walls->apply(m_particles, m_law, m_dt, begin, end);
  if (finish) {
    if constexpr (!std::is_same_v<Block, NoExternalForce>) {
      external->apply_block(m_particles, begin, end);
    }
    if (m_parameters.local_damping > 0.0)
      dem::damp_rows(m_particles, m_parameters.local_damping, begin, end);
    if (then_kick) dem::kick_rows(m_particles, m_dt, begin, end);
  }
  m_partition.record_grain_time(t, parallel::seconds_since(start));
}

}  // namespace bedload::dem
BEDLOAD_SIMD_KERNELS_END
