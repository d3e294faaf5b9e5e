#pragma once
/// \file
/// \brief ThreadPartition: how a dem::System step splits its loops among threads: the blocks of
/// rows of the contact pass and the blocks of grains of the per-grain loops, cut by two load
/// balancers, and which thread owns a grain.

#include <algorithm>
#include <bedload/core/load_balancer.hpp>
#include <bedload/core/parallel.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace bedload::dem {

/// \brief The blocks each thread of a step takes, and the balancers that move them.
///
/// Two sets of blocks. The contact pass cuts the neighbor list's rows so that the threads' times
/// in that pass are even (its weights are the rows' entries). The per-grain loops (the kicks and
/// the drift, the gather with the external force, the damping) have cuts of their own, timed on
/// those loops: the contact pass's cuts give a thread whose rows store contributions for an
/// earlier block fewer rows, and the threads of the earlier blocks then also add those
/// contributions, so its blocks would leave the per-grain loops uneven. The two sets lie close
/// together, so few grains change cores between the loops. Any blocks give the same bits (see
/// partner_contributions.hpp), so the cuts move freely, once a step.
class ThreadPartition {
 public:
  /// \brief The rows [first, second) of thread \p t of a region of \p team threads in the
  /// contact pass over \p n rows with row offsets \p offsets.
  [[nodiscard]] std::pair<std::size_t, std::size_t> contact_block(int t, int team,
                                                                  const std::int32_t* offsets,
                                                                  std::size_t n) const noexcept {
    if (team <= 1) return {0, n};
    if (static_cast<std::size_t>(team) + 1 == m_contact_cuts.size()) {
      return {m_contact_cuts[static_cast<std::size_t>(t)],
              m_contact_cuts[static_cast<std::size_t>(t) + 1]};
    }
    return m_contact_balance.rows(offsets, n, t, team);
  }

  /// \brief The grains [first, second) of thread \p t of a region of \p team threads in the
  /// per-grain loops over \p n grains (equal blocks for a team the cuts were not made for).
  [[nodiscard]] std::pair<std::size_t, std::size_t> grain_block(int t, int team,
                                                                std::size_t n) const noexcept {
    if (team <= 1) return {0, n};
    if (static_cast<std::size_t>(team) + 1 == m_grain_cuts.size()) {
      return {m_grain_cuts[static_cast<std::size_t>(t)],
              m_grain_cuts[static_cast<std::size_t>(t) + 1]};
    }
    return {parallel::block_begin(n, t, team), parallel::block_begin(n, t + 1, team)};
  }

  /// \brief The thread of a team of \p team threads whose grain_block() holds grain \p j of
  /// \p n.
  [[nodiscard]] int grain_owner(std::size_t j, int team, std::size_t n) const noexcept {
    if (team <= 1) return 0;
    if (static_cast<std::size_t>(team) + 1 == m_grain_cuts.size()) {
      // The first cut above j ends its block (a block may be empty).
      const auto above = std::upper_bound(m_grain_cuts.begin() + 1, m_grain_cuts.end() - 1, j);
      return static_cast<int>(above - m_grain_cuts.begin()) - 1;
    }
    auto t = static_cast<int>(j * static_cast<std::size_t>(team) / n);
    while (t + 1 < team && parallel::block_begin(n, t + 1, team) <= j)
      ++t;
    while (t > 0 && parallel::block_begin(n, t, team) > j)
      --t;
    return t;
  }

  /// \brief The per-grain blocks, as System::grain_blocks() hands them out.
  [[nodiscard]] std::span<const std::size_t> grain_cuts() const noexcept { return m_grain_cuts; }

  /// \brief Both sets of blocks for the balancers' current shares and the rows \p offsets of
  /// \p n grains: after every list build and every move of the shares.
  void refresh(const std::int32_t* offsets, std::size_t n) {
    refresh_contact_cuts(offsets, n);
    refresh_grain_cuts(n);
  }

  /// \brief Ready the contact balancer for a pass of \p team threads over the rows \p offsets
  /// of \p n grains; returns it, for the threads' record() and the step's end.
  parallel::LoadBalancer& prepare_contact_balance(int team, const std::int32_t* offsets,
                                                  std::size_t n) {
    if (m_contact_balance.team() != team) {
      m_contact_balance.prepare(team);
      refresh_contact_cuts(offsets, n);
    }
    return m_contact_balance;
  }

  /// \brief Ready the per-grain balancer for the team of a per-grain loop over \p n grains.
  void prepare_grain_balance(std::size_t n) {
    const int team = parallel::threads_for(n);
    if (m_grain_balance.team() != team) {
      m_grain_balance.prepare(team);
      refresh_grain_cuts(n);
    } else if (m_grain_cuts.empty() || m_grain_cuts.back() != n) {
      refresh_grain_cuts(n);  // the grain count changed since the cuts were made
    }
    m_grain_seconds.resize(static_cast<std::size_t>(team), 0.0);
  }

  /// \brief Thread \p t spent \p seconds in a per-grain loop of this step (after
  /// prepare_grain_balance(); a thread beyond the prepared team is not counted).
  void record_grain_time(int t, double seconds) noexcept {
    if (static_cast<std::size_t>(t) < m_grain_seconds.size())
      m_grain_seconds[static_cast<std::size_t>(t)] += seconds;
  }

  /// \brief The end of a step: both balancers move their shares from this step's times and the
  /// blocks follow, for the rows \p offsets of \p n grains.
  void end_step(const std::int32_t* offsets, std::size_t n) {
    m_contact_balance.update();
    const int team = m_grain_balance.team();
    if (team >= 2 && m_grain_seconds.size() == static_cast<std::size_t>(team)) {
      for (int t = 0; t < team; ++t)
        m_grain_balance.record(t, team, m_grain_seconds[static_cast<std::size_t>(t)]);
      m_grain_balance.update();
      std::fill(m_grain_seconds.begin(), m_grain_seconds.end(), 0.0);
    }
    refresh(offsets, n);
  }

 private:
  void refresh_contact_cuts(const std::int32_t* offsets, std::size_t n) {
    // Before the first force pass the balancer has no team yet: one block, all the grains.
    const int team = std::max(1, m_contact_balance.team());
    m_contact_cuts.resize(static_cast<std::size_t>(team) + 1);
    for (int t = 0; t <= team; ++t)
      m_contact_cuts[static_cast<std::size_t>(t)] = m_contact_balance.begin(offsets, n, t);
  }

  void refresh_grain_cuts(std::size_t n) {
    const int team = std::max(1, m_grain_balance.team());
    m_grain_cuts.resize(static_cast<std::size_t>(team) + 1);
    for (int t = 0; t <= team; ++t) {
      const double share = m_grain_balance.cut(t);  // 0 for the first, 1 past the last
      m_grain_cuts[static_cast<std::size_t>(t)] =
          std::min(n, static_cast<std::size_t>(std::llround(share * static_cast<double>(n))));
    }
  }

  parallel::LoadBalancer m_contact_balance;  // the threads' shares of the contact pass
  std::vector<std::size_t> m_contact_cuts;   // and their blocks of rows
  parallel::LoadBalancer m_grain_balance;    // the threads' shares of the per-grain loops
  std::vector<std::size_t> m_grain_cuts;     // and their blocks of grains
  std::vector<double> m_grain_seconds;       // per thread, its time in them this step
};

}  // namespace bedload::dem
