#pragma once
/// \file
/// \brief NeighborList::build(): the spatial sort when due, the cell list, the half list of pairs
/// with their images, and the histories carried over, in blocks of rows on the threads.
///
/// Member definitions, included at the end of bedload/dem/neighbor_list.hpp (and including it, so
/// that this header compiles alone).

#include <bedload/dem/neighbor_list.hpp>

namespace bedload::dem {

template <class History>
void NeighborList<History>::build(ParticleStore& p, const Domain& domain) {
  const std::size_t n = p.size();
  const double lx = domain.length_x();
  const double ly = domain.length_y();
  const bool periodic_y = domain.periodic_y();
  double* x = p.position.x.data();
  double* y = p.position.y.data();
  double* z = p.position.z.data();
  // Wrap into the box and find the height range, in parallel; the first non-finite grain
  // (by index) is reported.
  const int threads = parallel::threads_for(n);
  const auto count = static_cast<std::ptrdiff_t>(n);
  double zmin = std::numeric_limits<double>::infinity();
  double zmax = -zmin;
  std::ptrdiff_t bad = count;
  BEDLOAD_OMP(parallel for schedule(static) num_threads(threads) reduction(min : zmin, bad) reduction(max : zmax))
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    if (!(std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i]))) {
      bad = i < bad ? i : bad;
      continue;
    }
    x[i] = Domain::wrap_coordinate(x[i], lx);
    if (periodic_y) y[i] = Domain::wrap_coordinate(y[i], ly);
    zmin = z[i] < zmin ? z[i] : zmin;
    zmax = z[i] > zmax ? z[i] : zmax;
  }
  if (bad < count) {
    throw StateError("bedload: grain " + std::to_string(p.id[static_cast<std::size_t>(bad)]) +
                     " has a non-finite position at the neighbor-list build");
  }
  if (n == 0) zmin = zmax = 0.0;

  // Cells at least one interaction range wide in every direction.
  const double range = 2.0 * p.max_radius() + m_skin + m_reach;
  const int ncx = std::max(1, static_cast<int>(lx / range));
  const int ncy = std::max(1, static_cast<int>(ly / range));
  const double cell_x = lx / ncx;
  const double cell_y = ly / ncy;
  // A grain far above the bed (or far below) must not blow up the cell count: keep it below
  // about two cells per grain.
  const double height = zmax - zmin;
  const double max_layers = std::max(1.0, 2.0 * static_cast<double>(n) / (ncx * ncy));
  double cell_z = std::max(range, height / max_layers);
  const int ncz = std::max(1, static_cast<int>(height / cell_z) + 1);
  const std::size_t ncells = static_cast<std::size_t>(ncx) * ncy * ncz;

  m_cell_of.resize(n);
  std::int32_t* cell_of = m_cell_of.data();
  BEDLOAD_OMP(parallel for schedule(static) num_threads(threads))
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    // Clamped before the conversion: a coordinate far outside the box (which the watchdog
    // refuses, but only after the step) must not overflow the int.
    const int cx = static_cast<int>(std::clamp(x[i] / cell_x, 0.0, ncx - 1.0));
    const int cy = static_cast<int>(std::clamp(y[i] / cell_y, 0.0, ncy - 1.0));
    const int cz = static_cast<int>(std::clamp((z[i] - zmin) / cell_z, 0.0, ncz - 1.0));
    cell_of[i] = static_cast<std::int32_t>((static_cast<std::size_t>(cz) * ncy + cy) * ncx + cx);
  }
  detail::counting_sort(
      n, ncells, [cell_of](std::size_t i) { return cell_of[i]; }, threads, m_cell_start,
      m_cell_members, m_counts);

  // Keep the old list to carry the history over.
  m_old_offsets.swap(m_offsets);
  m_old_neighbors.swap(m_neighbors);
  m_old_history.swap(m_history);
  const bool have_old = m_old_offsets.size() == n + 1;

  // Spatial sort: the columns of cells row by row, along the horizontal axis with fewer
  // cells, each column bottom to top. A bed is a slab, a few cells deep: a grain's neighbors
  // beside it sit within one row of columns of it in memory, and those above and below it
  // within its column. (A Morton order of the columns keeps most neighbors closer but sends
  // some far, and the far ones' cache misses undo what the near ones save.) On a
  // wide bed the rows are cut into strips along the fast axis (strip_count()), each laid out
  // row by row in turn: a row's partners then lie a strip's row behind it, not a whole row,
  // and are still in the L2 cache when the pass reaches the row (measured:
  // docs/performance.md).
  m_permutation.clear();
  if (m_sort_interval > 0 && m_builds % m_sort_interval == 0 && n > 1) {
    std::vector<std::int32_t> cell_order;
    cell_order.reserve(ncells);
    const bool x_fastest = ncx <= ncy;
    const int n_fast = x_fastest ? ncx : ncy;
    const int n_slow = x_fastest ? ncy : ncx;
    const int strips = strip_count(
        n_fast, static_cast<double>(n) / (static_cast<double>(n_fast) * n_slow), m_strip_grains);
    for (int strip = 0; strip < strips; ++strip) {
      const int first = static_cast<int>(static_cast<long long>(n_fast) * strip / strips);
      const int last = static_cast<int>(static_cast<long long>(n_fast) * (strip + 1) / strips);
      for (int slow = 0; slow < n_slow; ++slow) {
        for (int fast = first; fast < last; ++fast) {
          const int cx = x_fastest ? fast : slow;
          const int cy = x_fastest ? slow : fast;
          for (int cz = 0; cz < ncz; ++cz) {
            cell_order.push_back(
                static_cast<std::int32_t>((static_cast<std::size_t>(cz) * ncy + cy) * ncx + cx));
          }
        }
      }
    }
    m_strips = strips;
    m_permutation.reserve(n);  // new → old, also for the history carry-over below
    for (std::int32_t c : cell_order) {
      for (std::int32_t m = m_cell_start[c]; m < m_cell_start[c + 1]; ++m)
        m_permutation.push_back(m_cell_members[m]);
    }
    p.permute(m_permutation);  // new arrays: the pointers below must be taken again
    x = p.position.x.data();
    y = p.position.y.data();
    z = p.position.z.data();
    permute(m_cell_of, m_permutation);
    m_fill.resize(n);  // old → new
    for (std::size_t k = 0; k < n; ++k)
      m_fill[m_permutation[k]] = static_cast<std::int32_t>(k);
    for (std::size_t m = 0; m < n; ++m)
      m_cell_members[m] = m_fill[m_cell_members[m]];
    ++m_sorts;
  }
  const bool sorted = !m_permutation.empty();
  m_reference_x.resize(n);
  m_reference_y.resize(n);
  m_reference_z.resize(n);
  {
    double* rx = m_reference_x.data();
    double* ry = m_reference_y.data();
    double* rz = m_reference_z.data();
    BEDLOAD_OMP(parallel for simd schedule(static) num_threads(threads))
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      rx[i] = x[i];
      ry[i] = y[i];
      rz[i] = z[i];
    }
  }

  // Rows in parallel: each thread lists a contiguous block of rows, thread 0 straight into
  // the list's arrays (the buffers of the list before last, kept with their capacity and
  // their length) and each other thread into a buffer of its own, kept from build to build,
  // which is then copied in after thread 0's rows. No buffer is given back between builds:
  // the first touch of each page of fresh memory is a page fault, a trap into the kernel,
  // and a build into fresh buffers would take one for every page of the list (measured:
  // docs/performance.md). Nor is a buffer emptied: a block overwrites the entries it
  // holds and only lengthens it where it lists more (Chunk::used), so that laying the blocks
  // together does not first fill the arrays' tail with default values, which a vector's
  // resize() does on one thread while the others wait.
  if (m_chunks.size() < static_cast<std::size_t>(threads)) m_chunks.resize(threads);
  m_chunks[0].swap(m_neighbors, m_image_x, m_image_y, m_history, m_rows, m_row_first);
  m_offsets.resize(n + 1);
  m_offsets[0] = 0;
  int team_used = 1;
  // The blocks of rows follow the threads' times in the builds before (the cost of a row
  // varies across a flow, and so does the speed of a core on a shared host).
  m_row_balance.prepare(threads);
  BEDLOAD_OMP(parallel num_threads(threads)) {
    const auto start = std::chrono::steady_clock::now();
    const int t = parallel::thread_index();
    const int team = parallel::team_size();
    if (t == 0) team_used = team;
    Chunk& out = m_chunks[t];
    out.used = 0;
    const std::size_t begin = row_block_begin(n, t, team);
    const std::size_t end = row_block_begin(n, t + 1, team);
    // Room for this block's share of the last list (thread 0: the whole list, which its
    // buffers become) and a margin, so the buffers rarely grow by doubling (which would
    // leave up to twice the memory the list needs).
    if (have_old && n > 0) {
      const std::size_t last = m_old_neighbors.size();
      const std::size_t share = t == 0 ? last : last * (end - begin) / n;
      out.reserve(share + share / 16 + 64);
    }
    list_rows(p, Grid{ncx, ncy, ncz, lx, ly, periodic_y}, begin, end, have_old, sorted, out);
    m_row_balance.record(t, team, parallel::seconds_since(start));
  }
  m_chunks[0].swap(m_neighbors, m_image_x, m_image_y, m_history, m_rows, m_row_first);
  // Lay the other blocks after thread 0's; a block's row offsets are shifted by what comes
  // before it.
  const int blocks = team_used;
  std::vector<std::size_t> base(static_cast<std::size_t>(blocks) + 1, 0);
  base[1] = m_chunks[0].used;
  for (int t = 1; t < blocks; ++t)
    base[t + 1] = base[t] + m_chunks[t].used;
  const std::size_t total = base[blocks];
  if (total > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    throw StateError("bedload: the neighbor list holds " + std::to_string(total) +
                     " pairs, more than the 32-bit entry index allows");
  }
  // Thread 0's block is in place; beyond it the arrays hold what the list before last left
  // there, overwritten below, and a tail that is filled only where the list grew past them.
  detail::resize_with_room(m_neighbors, total);
  detail::resize_with_room(m_image_x, total);
  detail::resize_with_room(m_image_y, total);
  detail::resize_with_room(m_history, total);
  detail::resize_with_room(m_rows, total);
  detail::resize_with_room(m_row_first, total);
  if (blocks > 1) {
    // Block t is copied by thread t (static schedule, one block each), which listed it:
    // it reads its own buffer from its own cache, where another core would first have to
    // fetch every line of it from the core that wrote it.
    BEDLOAD_OMP(parallel for num_threads(blocks) schedule(static, 1))
    for (int t = 0; t < blocks; ++t) {
      if (t == 0) continue;  // thread 0 listed into the arrays themselves
      Chunk& c = m_chunks[t];
      const auto shift = static_cast<std::int32_t>(base[t]);
      const std::size_t last_row = row_block_begin(n, t + 1, blocks);
      for (std::size_t i = row_block_begin(n, t, blocks); i < last_row; ++i)
        m_offsets[i + 1] += shift;
      const std::size_t at = base[t];
      const auto used = static_cast<std::ptrdiff_t>(c.used);
      std::copy_n(c.neighbors.begin(), used, m_neighbors.begin() + at);
      std::copy_n(c.image_x.begin(), used, m_image_x.begin() + at);
      std::copy_n(c.image_y.begin(), used, m_image_y.begin() + at);
      std::copy_n(c.history.begin(), used, m_history.begin() + at);
      std::copy_n(c.rows.begin(), used, m_rows.begin() + at);
      std::copy_n(c.row_first.begin(), used, m_row_first.begin() + at);
      c.trim();
    }
  }
  // The shares move only now, after the blocks were laid out by the cuts they were listed by.
  m_row_balance.update();
  for (std::size_t t = static_cast<std::size_t>(blocks); t < m_chunks.size(); ++t)
    m_chunks[t].trim();  // a thread no longer used
  // The list and the previous list's buffers (the next build's) are trimmed only when they
  // hold much more than the list needs, so that two lists' worth of memory (and, with
  // threads, the other threads' shares of a third) stays allocated between builds.
  trim(m_neighbors, total);
  trim(m_image_x, total);
  trim(m_image_y, total);
  trim(m_history, total);
  trim(m_rows, total);
  trim(m_row_first, total);
  trim(m_old_neighbors, total);
  trim(m_old_history, total);
  m_transpose_built = false;
  ++m_builds;
}

}  // namespace bedload::dem
