#pragma once
/// \file
/// \brief Cell list plus Verlet half list with a skin, periodic in x and y, with contact
/// history kept per list entry and carried across rebuilds.

#include <algorithm>
#include <bedload/core/buffers.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/load_balancer.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/particle_store.hpp>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace bedload::dem {

/// \brief Grains per row of cells of a strip of the spatial sort, by default (see
/// NeighborList::strip_count()).
inline constexpr std::size_t default_sort_strip_grains = 1000;

/// \brief Verlet half list: each pair of grains that may touch before the next rebuild is
/// stored once, in the row of the grain with the larger index i, naming the partner j < i, with
/// the periodic image of j it refers to and the contact law's history for that pair; a
/// transpose, built when first asked for, lists for each grain the entries in which it is the
/// partner.
///
/// A contact is evaluated from the grain with the smaller id to the other (row_first() says
/// which of the two that is), so the history keeps its meaning when a spatial sort changes the
/// indices. Every row naming a grain comes after the grain's own row: a force pass that takes
/// the rows in order finishes a grain's own row before it adds the partners' shares to it, and
/// a block of rows owns every sum it adds to (see System).
///
/// Pairs of two fixed grains are never listed: they never interact. A build wraps every
/// grain back into the box, bins the grains into cells at least one interaction range wide
/// (2 r_max + reach + skin) and keeps the pairs closer than r_i + r_j + reach + skin, where
/// `reach` is the farthest gap at which the contact law acts (0 for a law of touching pairs;
/// the film's h_c for a lubricated one, set_reach()). Between builds no grain is
/// re-wrapped, so the image shift stored with each pair stays valid and the force loop needs no
/// minimum-image arithmetic. A build is due when some grain has moved more than half the skin
/// since the last one (then no pair can have come into contact unseen). Build time and memory
/// are O(N).
template <class History>
class NeighborList {
 public:
  /// \brief A list with skin \p skin (m, > 0) that sorts the grains by cell every
  /// \p sort_interval builds (0: never; see build()), the columns of cells in strips of about
  /// \p strip_grains grains per row of cells (0: whole rows; see strip_count()).
  explicit NeighborList(double skin, std::size_t sort_interval = 0,
                        std::size_t strip_grains = default_sort_strip_grains)
      : m_skin(skin), m_sort_interval(sort_interval), m_strip_grains(strip_grains) {
    require_positive("skin", skin);
  }

  /// \brief Into how many strips the spatial sort cuts \p columns columns of cells along its
  /// fast axis, with \p grains_per_column grains in a column on average: strips of about
  /// \p strip_grains grains per row of cells, of equal widths, one strip (whole rows) when a
  /// row holds fewer than 1.5 times that (and for \p strip_grains 0). A row's partners lie a
  /// row of cells behind it in memory; in a strip that is about \p strip_grains grains, whose
  /// data and list entries (a few hundred kilobytes) are still in the L2 cache when the pass
  /// reaches the row, where a whole row of a wide bed is not (docs/performance.md).
  [[nodiscard]] static int strip_count(int columns, double grains_per_column,
                                       std::size_t strip_grains) noexcept {
    if (strip_grains == 0 || columns < 2 || !(grains_per_column > 0.0)) return 1;
    const double width = std::max(1.0, std::round(static_cast<double>(strip_grains) /
                                                  grains_per_column));  // columns per strip
    const double strips = std::round(static_cast<double>(columns) / width);
    return static_cast<int>(std::clamp(strips, 1.0, static_cast<double>(columns)));
  }
  /// \brief Grains per row of cells of a sort strip (0: whole rows).
  [[nodiscard]] std::size_t strip_grains() const noexcept { return m_strip_grains; }
  /// \brief The strips of the last spatial sort (1 before any).
  [[nodiscard]] int strips() const noexcept { return m_strips; }

  /// \brief The skin, m.
  [[nodiscard]] double skin() const noexcept { return m_skin; }
  /// \brief The farthest gap at which the contact law acts, m (0: touching pairs alone).
  [[nodiscard]] double reach() const noexcept { return m_reach; }
  /// \brief Set it (\p reach ≥ 0, m), before the first build: the pairs closer than
  /// r_i + r_j + reach + skin are listed, and a build is still due after half a skin of motion.
  void set_reach(double reach) {
    require_non_negative("reach", reach);
    m_reach = reach;
  }
  /// \brief Builds between two spatial sorts of the grains (0: never sorted).
  [[nodiscard]] std::size_t sort_interval() const noexcept { return m_sort_interval; }
  /// \brief How many times the list has been built.
  [[nodiscard]] std::size_t build_count() const noexcept { return m_builds; }
  /// \brief How many builds have reordered the grains.
  [[nodiscard]] std::size_t sort_count() const noexcept { return m_sorts; }
  /// \brief If the last build reordered the grains: the old index of each grain's new place
  /// (new i held old permutation()[i]); empty otherwise.
  [[nodiscard]] const std::vector<std::int32_t>& permutation() const noexcept {
    return m_permutation;
  }
  /// \brief Number of listed pairs.
  [[nodiscard]] std::size_t pair_count() const noexcept { return m_neighbors.size(); }

  /// \brief Row offsets: the pairs of grain i are entries [offsets()[i], offsets()[i+1]).
  [[nodiscard]] const std::vector<std::int32_t>& offsets() const noexcept { return m_offsets; }
  /// \brief Partner j of each entry.
  [[nodiscard]] const std::vector<std::int32_t>& neighbors() const noexcept { return m_neighbors; }
  /// \brief Row i of each entry (the inverse of offsets()), so that a loop can run over the
  /// entries alone.
  [[nodiscard]] const std::vector<std::int32_t>& rows() const noexcept { return m_rows; }
  /// \brief Periodic image of j in x for each entry (−1, 0 or +1 box lengths).
  [[nodiscard]] const std::vector<std::int8_t>& image_x() const noexcept { return m_image_x; }
  /// \brief Periodic image of j in y for each entry.
  [[nodiscard]] const std::vector<std::int8_t>& image_y() const noexcept { return m_image_y; }
  /// \brief For each entry, 1 if the row's grain i has the smaller id (the pair is evaluated
  /// from i to the image of j), 0 if the partner j has (from j to the image of i).
  [[nodiscard]] const std::vector<std::uint8_t>& row_first() const noexcept { return m_row_first; }
  /// \brief Contact history of each entry.
  [[nodiscard]] std::vector<History>& history() noexcept { return m_history; }
  /// \brief Contact history of each entry.
  [[nodiscard]] const std::vector<History>& history() const noexcept { return m_history; }
  /// \brief The transpose: the entries in which grain j is the partner are
  /// partner_entries()[partner_offsets()[j] … partner_offsets()[j+1]), in increasing order.
  /// The force pass does not need it, so it is built only when asked for, at the first call
  /// after a build or a restore (a counting sort of the entries, O(N + pairs)); not to be
  /// called from two threads at once.
  [[nodiscard]] const std::vector<std::int32_t>& partner_offsets() const {
    build_transpose();
    return m_partner_offsets;
  }
  /// \brief See partner_offsets().
  [[nodiscard]] const std::vector<std::int32_t>& partner_entries() const {
    build_transpose();
    return m_partner_entries;
  }

  /// \brief Whether some grain moved more than half the skin since the last build (or the list
  /// was never built for this many grains). A NaN position also asks for a build, which then
  /// reports it.
  [[nodiscard]] bool needs_rebuild(const ParticleStore& p) const noexcept {
    const std::size_t n = p.size();
    if (!built_for(n)) return true;
    const auto count = static_cast<std::ptrdiff_t>(n);
    int moved = 0;
    BEDLOAD_OMP(parallel reduction(| : moved) if (count >= parallel::min_parallel_items)) {
      const int t = parallel::thread_index();
      const int team = parallel::team_size();
      moved |= moved_beyond_skin(p, parallel::block_begin(n, t, team),
                                 parallel::block_begin(n, t + 1, team))
                   ? 1
                   : 0;
    }
    return moved != 0;
  }

  /// \brief Whether the list was built for \p n grains (and built at all).
  [[nodiscard]] bool built_for(std::size_t n) const noexcept {
    return m_builds > 0 && m_reference_x.size() == n;
  }

  /// \brief Whether any of the grains [\p begin, \p end) moved more than half the skin since
  /// the last build (a NaN position counts as moved). The list must be built_for() the grains:
  /// needs_rebuild() split into blocks, for a caller that already runs one block per thread.
  [[nodiscard]] bool moved_beyond_skin(const ParticleStore& p, std::size_t begin,
                                       std::size_t end) const noexcept {
    const double limit = 0.25 * m_skin * m_skin;
    const double* x = p.position.x.data();
    const double* y = p.position.y.data();
    const double* z = p.position.z.data();
    const double* rx = m_reference_x.data();
    const double* ry = m_reference_y.data();
    const double* rz = m_reference_z.data();
    int moved = 0;
    BEDLOAD_OMP(simd reduction(| : moved))
    for (std::size_t i = begin; i < end; ++i) {
      const double dx = x[i] - rx[i];
      const double dy = y[i] - ry[i];
      const double dz = z[i] - rz[i];
      // Written so that a NaN also counts as moved.
      moved |= !(dx * dx + dy * dy + dz * dz <= limit) ? 1 : 0;
    }
    return moved != 0;
  }

  /// \brief Rebuild: wrap the grains into the box, bin them, list the candidate pairs and carry
  /// each surviving pair's history over. Every sort_interval() builds (the first included)
  /// the grains are first reordered by cell, so that grains close in space are close in memory
  /// (see permutation()). Throws StateError for a non-finite position.
  ///
  /// A pair is listed in the row of the grain with the larger index and evaluated from the grain
  /// with the smaller id, so its history keeps its meaning whatever order the grains are in.
  /// The rows are built in parallel; their content does not depend on the thread count.
  void build(ParticleStore& p, const Domain& domain);

  /// \brief Write the list, its history and its reference positions to a checkpoint.
  template <class Writer>
  void save(Writer& w) const;
  /// \brief Restore what save() wrote, for the grains \p p (whose ids orient the pairs). A list
  /// whose entries do not each name a partner of smaller index than their row is refused.
  template <class Reader>
  void load(Reader& r, const ParticleStore& p);

  /// \brief Number of grains the list was built for (its reference positions).
  [[nodiscard]] std::size_t reference_count() const noexcept { return m_reference_x.size(); }

  /// \brief Bytes held by the list, the cells and the reference positions.
  [[nodiscard]] std::size_t bytes() const noexcept {
    std::size_t chunk_bytes = 0;
    for (const Chunk& c : m_chunks) {
      chunk_bytes += c.neighbors.capacity() * sizeof(std::int32_t) + c.image_x.capacity() +
                     c.image_y.capacity() + c.history.capacity() * sizeof(History) +
                     c.rows.capacity() * sizeof(std::int32_t) + c.row_first.capacity() +
                     c.found.capacity() * sizeof(std::int32_t) + c.found_run.capacity();
    }
    return (m_offsets.capacity() + m_old_offsets.capacity() + m_neighbors.capacity() +
            m_old_neighbors.capacity() + m_cell_of.capacity() + m_cell_start.capacity() +
            m_cell_members.capacity() + m_fill.capacity() + m_counts.capacity() +
            m_partner_offsets.capacity() + m_partner_entries.capacity() +
            m_transpose_counts.capacity() + m_rows.capacity() + m_permutation.capacity()) *
               sizeof(std::int32_t) +
           m_image_x.capacity() + m_image_y.capacity() + m_row_first.capacity() +
           (m_history.capacity() + m_old_history.capacity()) * sizeof(History) +
           (m_reference_x.capacity() + m_reference_y.capacity() + m_reference_z.capacity()) *
               sizeof(double) +
           chunk_bytes;
  }

 private:
  // One thread's share of a build.
  // Each on cache lines of its own: a thread's listing writes its Chunk at every row (`used`,
  // and once its vectors' end pointers were written at every pair), and a Chunk that shared a
  // line with the next thread's (144 bytes each, packed in m_chunks) made the two cores take
  // the line from each other all through the listing.
  struct alignas(64) Chunk {
    // The block's entries are the first `used` of each array; the arrays may be longer (what
    // an earlier build left there), and are lengthened only when the block lists more.
    std::vector<std::int32_t> neighbors;
    std::vector<std::int8_t> image_x;
    std::vector<std::int8_t> image_y;
    std::vector<History> history;
    std::vector<std::int32_t> rows;       // the row of each entry
    std::vector<std::uint8_t> row_first;  // whether the row's grain has the smaller id
    std::size_t used = 0;
    // Scratch of list_rows(): one grain's candidates that passed, and the run each came from.
    std::vector<std::int32_t> found;
    std::vector<std::uint8_t> found_run;
    // Make the arrays at least used + \p more long, by an eighth more than that when they must
    // grow (value-initialising only the new tail). The six may start at different lengths
    // (thread 0's are the list's own arrays: the partners' and histories' those of the list
    // before last, the others those of the last list).
    void make_room(std::size_t more) {
      const std::size_t need = used + more;
      const std::size_t have = std::min({neighbors.size(), image_x.size(), image_y.size(),
                                         history.size(), rows.size(), row_first.size()});
      if (have >= need) return;
      const std::size_t length = std::max(need, have + have / 8);
      grow(neighbors, length);
      grow(image_x, length);
      grow(image_y, length);
      grow(history, length);
      grow(rows, length);
      grow(row_first, length);
      // Only what is shorter than `length` is lengthened (a resize() never shortens here).
      if (neighbors.size() < length) neighbors.resize(length);
      if (image_x.size() < length) image_x.resize(length);
      if (image_y.size() < length) image_y.resize(length);
      if (history.size() < length) history.resize(length);
      if (rows.size() < length) rows.resize(length);
      if (row_first.size() < length) row_first.resize(length);
    }
    // Room for \p pairs; a buffer that must grow gets an eighth more, so that a list whose
    // length wanders by a little from build to build does not reallocate at every other
    // build (a new buffer is new pages, and each first touch of a page is a page fault, a
    // trap into the kernel).
    void reserve(std::size_t pairs) {
      grow(neighbors, pairs);
      grow(image_x, pairs);
      grow(image_y, pairs);
      grow(history, pairs);
      grow(rows, pairs);
      grow(row_first, pairs);
    }
    template <class T>
    static void grow(std::vector<T>& v, std::size_t pairs) {
      if (v.capacity() < pairs) v.reserve(pairs + pairs / 8);
    }
    // Exchange the buffers with the list's own arrays (thread 0 lists into those).
    void swap(std::vector<std::int32_t>& n, std::vector<std::int8_t>& ix,
              std::vector<std::int8_t>& iy, std::vector<History>& h, std::vector<std::int32_t>& rw,
              std::vector<std::uint8_t>& rf) noexcept {
      neighbors.swap(n);
      image_x.swap(ix);
      image_y.swap(iy);
      history.swap(h);
      rows.swap(rw);
      row_first.swap(rf);
    }
    // Give back what the buffers hold beyond what they held this build, if much more.
    void trim() {
      NeighborList::trim(neighbors, used);
      NeighborList::trim(image_x, used);
      NeighborList::trim(image_y, used);
      NeighborList::trim(history, used);
      NeighborList::trim(rows, used);
      NeighborList::trim(row_first, used);
    }
  };

  // The cell grid of a build: cells per axis, the box's lengths and whether y is periodic
  // (else side walls bound it, and no pair is seen through a y image).
  struct Grid {
    int nx;
    int ny;
    int nz;
    double lx;
    double ly;
    bool periodic_y;
  };

  // List rows [begin, end) into \p out and write their ends into m_offsets (relative to the
  // start of \p out): for each grain, the members of the 27 cells around its own (seen through
  // the periodic images) that have a smaller index, are not both fixed and lie within r_i + r_j
  // + skin, in cell-list order. Everything the loop reads is held in local pointers: through the
  // captured references of a lambda, the compiler must reload each of them after every append
  // (a push_back might change them), and this loop does most of the work of a list build.
  void list_rows(const ParticleStore& p, const Grid& grid, std::size_t begin, std::size_t end,
                 bool have_old, bool sorted, Chunk& out) {
    const double* const x = p.position.x.data();
    const double* const y = p.position.y.data();
    const double* const z = p.position.z.data();
    const double* const r = p.radius.data();
    const std::uint8_t* const fixed = p.fixed.data();
    const std::int64_t* const id = p.id.data();
    const std::int32_t* const cell_of = m_cell_of.data();
    const std::int32_t* const cell_start = m_cell_start.data();
    const std::int32_t* const members = m_cell_members.data();
    const std::int32_t* const old_index = sorted ? m_permutation.data() : nullptr;
    std::int32_t* const offsets = m_offsets.data();
    const double skin = m_skin + m_reach;
    const int ncx = grid.nx;
    const int ncy = grid.ny;
    const int ncz = grid.nz;
    // A run of the cell list, the members of one cell or of consecutive cells, and the image
    // it is seen through.
    struct Run {
      std::int32_t first;
      std::int32_t last;
      int shift_x;
      int shift_y;
    };
    Run runs[27];
    for (std::size_t i = begin; i < end; ++i) {
      const int c = cell_of[i];
      const int cx = c % ncx;
      const int cy = (c / ncx) % ncy;
      const int cz = c / (ncx * ncy);
      // Away from the x edges the three cells cx − 1, cx, cx + 1 of a row are consecutive
      // cells, so their members are one run of the cell list (the candidates come in the same
      // order either way, so the list is the same).
      const bool inner_x = cx >= 1 && cx + 1 < ncx;
      int count = 0;
      for (int oz = -1; oz <= 1; ++oz) {
        const int kz = cz + oz;
        if (kz < 0 || kz >= ncz) continue;
        for (int oy = -1; oy <= 1; ++oy) {
          int ky = cy + oy;
          int shift_y = 0;
          if (ky < 0 || ky >= ncy) {
            if (!grid.periodic_y) continue;
            shift_y = ky < 0 ? -1 : 1;
            ky -= shift_y * ncy;
          }
          const std::size_t row = (static_cast<std::size_t>(kz) * ncy + ky) * ncx;
          if (inner_x) {
            runs[count++] = Run{cell_start[row + cx - 1], cell_start[row + cx + 2], 0, shift_y};
            continue;
          }
          for (int ox = -1; ox <= 1; ++ox) {
            int kx = cx + ox;
            int shift_x = 0;
            if (kx < 0) kx += ncx, shift_x = -1;
            if (kx >= ncx) kx -= ncx, shift_x = 1;
            const std::size_t k = row + kx;
            runs[count++] = Run{cell_start[k], cell_start[k + 1], shift_x, shift_y};
          }
        }
      }
      const double xi = x[i];
      const double yi = y[i];
      const double zi = z[i];
      const double ri = r[i];
      const bool fixed_i = fixed[i] != 0;
      std::size_t candidates = 0;
      for (int k = 0; k < count; ++k)
        candidates += static_cast<std::size_t>(runs[k].last - runs[k].first);
      if (out.found.size() < candidates) {
        out.found.resize(candidates);
        out.found_run.resize(candidates);
      }
      std::int32_t* const found = out.found.data();
      std::uint8_t* const found_run = out.found_run.data();
      // Every candidate is tested and written to the next free slot, which is kept only if it
      // passes (no branch: the index test fails for half the candidates, in a pattern a branch
      // predictor does not learn).
      std::size_t hits = 0;
      for (int k = 0; k < count; ++k) {
        const Run run = runs[k];
        const double offset_x = run.shift_x * grid.lx;
        const double offset_y = run.shift_y * grid.ly;
        for (std::int32_t m = run.first; m < run.last; ++m) {
          const std::int32_t j = members[m];
          const double dx = x[j] + offset_x - xi;
          const double dy = y[j] + offset_y - yi;
          const double dz = z[j] - zi;
          const double reach = ri + r[j] + skin;
          const bool keep = (static_cast<std::size_t>(j) < i) & !(fixed_i & (fixed[j] != 0)) &
                            !(dx * dx + dy * dy + dz * dz >= reach * reach);
          found[hits] = j;
          found_run[hits] = static_cast<std::uint8_t>(k);
          hits += keep ? 1 : 0;
        }
      }
      out.make_room(hits);
      std::int32_t* const neighbors = out.neighbors.data() + out.used;
      std::int8_t* const image_x = out.image_x.data() + out.used;
      std::int8_t* const image_y = out.image_y.data() + out.used;
      History* const history = out.history.data() + out.used;
      std::int32_t* const rows = out.rows.data() + out.used;
      std::uint8_t* const row_first = out.row_first.data() + out.used;
      const std::int64_t id_i = id[i];
      for (std::size_t q = 0; q < hits; ++q) {
        const std::int32_t j = found[q];
        const Run& run = runs[found_run[q]];
        neighbors[q] = j;
        image_x[q] = static_cast<std::int8_t>(run.shift_x);
        image_y[q] = static_cast<std::int8_t>(run.shift_y);
        rows[q] = static_cast<std::int32_t>(i);
        row_first[q] = id_i < id[j] ? 1 : 0;
        History h{};
        if (have_old) {
          h = old_index ? carried_history(old_index[i], old_index[j])
                        : carried_history(static_cast<std::int32_t>(i), j);
        }
        history[q] = h;
      }
      out.used += hits;
      offsets[i + 1] = static_cast<std::int32_t>(out.used);
    }
  }

  // First row of block \p block of the rows listed by a team of \p team threads: the
  // balancer's share of the grains when it is kept for this team, equal blocks otherwise.
  [[nodiscard]] std::size_t row_block_begin(std::size_t n, int block, int team) const noexcept {
    if (team != m_row_balance.team() || team <= 1) return parallel::block_begin(n, block, team);
    if (block <= 0) return 0;
    if (block >= team) return n;
    const auto row = static_cast<std::size_t>(m_row_balance.cut(block) * static_cast<double>(n));
    return std::min(row, n);
  }

  // The history of the pair of the grains whose indices in the last list were \p i and \p j: the
  // pair was in the row of the larger (a sort may have swapped them), and its history is kept
  // from the grain with the smaller id, so it is carried as it is.
  History carried_history(std::int32_t i, std::int32_t j) const {
    const std::int32_t row = std::max(i, j);
    const std::int32_t partner = std::min(i, j);
    for (std::int32_t e = m_old_offsets[row]; e < m_old_offsets[row + 1]; ++e) {
      if (m_old_neighbors[e] == partner) return m_old_history[e];
    }
    return History{};
  }

  // Give back what a kept buffer holds beyond \p used elements when that is more than a
  // quarter of them (the list shrank, or a first build grew the buffer by doubling). A build
  // reserves 1/16 more than the last list, so a list of steady length is never trimmed.
  template <class T>
  static void trim(std::vector<T>& v, std::size_t used) {
    if (v.capacity() > used + used / 4 + 1024) {
      if (v.size() > used) v.resize(used);
      v.shrink_to_fit();
    }
  }

  // The rows of the entries, and which grain of each pair has the smaller id (\p id: the
  // grains' ids), from the offsets and the partners (a build lists them with the rows; a
  // restore has only the offsets and the partners).
  void build_row_index(std::size_t n, const std::int64_t* id) {
    const std::size_t pairs = m_neighbors.size();
    const int threads = parallel::threads_for(n + pairs);
    detail::resize_with_room(m_rows, pairs);
    detail::resize_with_room(m_row_first, pairs);
    std::int32_t* rows = m_rows.data();
    std::uint8_t* row_first = m_row_first.data();
    const std::int32_t* offsets = m_offsets.data();
    const std::int32_t* neighbors = m_neighbors.data();
    const auto count = static_cast<std::ptrdiff_t>(n);
    BEDLOAD_OMP(parallel for schedule(static) num_threads(threads))
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      for (std::int32_t e = offsets[i]; e < offsets[i + 1]; ++e) {
        rows[e] = static_cast<std::int32_t>(i);
        row_first[e] = id[i] < id[neighbors[e]] ? 1 : 0;
      }
    }
  }

  // The transpose of partner_offsets(), unless it is already built for this list: a counting
  // sort of the entries by partner.
  void build_transpose() const {
    if (m_transpose_built) return;
    const std::size_t n = m_offsets.empty() ? 0 : m_offsets.size() - 1;
    const std::size_t pairs = m_neighbors.size();
    const std::int32_t* neighbors = m_neighbors.data();
    detail::counting_sort(
        pairs, n, [neighbors](std::size_t e) { return neighbors[e]; },
        parallel::threads_for(n + pairs), m_partner_offsets, m_partner_entries, m_transpose_counts);
    m_transpose_built = true;
  }

  double m_skin;
  double m_reach = 0.0;
  std::size_t m_sort_interval = 0;
  std::size_t m_strip_grains = default_sort_strip_grains;
  int m_strips = 1;  // strips of the last spatial sort
  std::size_t m_builds = 0;
  std::size_t m_sorts = 0;
  std::vector<std::int32_t> m_offsets;
  std::vector<std::int32_t> m_neighbors;
  std::vector<std::int32_t> m_rows;
  std::vector<std::int8_t> m_image_x;
  std::vector<std::int8_t> m_image_y;
  std::vector<std::uint8_t> m_row_first;
  std::vector<History> m_history;
  // The transpose, built when first asked for after a build (build_transpose()).
  mutable std::vector<std::int32_t> m_partner_offsets;
  mutable std::vector<std::int32_t> m_partner_entries;
  mutable std::vector<std::int32_t> m_transpose_counts;
  mutable bool m_transpose_built = false;
  std::vector<std::int32_t> m_old_offsets;
  std::vector<std::int32_t> m_old_neighbors;
  std::vector<History> m_old_history;
  std::vector<std::int32_t> m_cell_of;
  std::vector<std::int32_t> m_cell_start;
  std::vector<std::int32_t> m_cell_members;
  std::vector<std::int32_t> m_fill;
  std::vector<std::int32_t> m_counts;  // the cells' counting sort's per-thread counts
  std::vector<std::int32_t> m_permutation;
  std::vector<double> m_reference_x;
  std::vector<double> m_reference_y;
  std::vector<double> m_reference_z;
  std::vector<Chunk> m_chunks;
  parallel::LoadBalancer m_row_balance;  // the threads' shares of the rows of a build
};

}  // namespace bedload::dem

#include <bedload/dem/detail/neighbor_list_build.hpp>
#include <bedload/dem/detail/neighbor_list_checkpoint.hpp>
