#pragma once
/// \file
/// \brief Cell list plus Verlet half list with a skin, periodic in x and y, with contact
/// history kept per list entry and carried across rebuilds.

#include <algorithm>
#include <bedload/core/error.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bedload::dem {

/// \brief Verlet half list: each pair (i, j) with i < j that may touch before the next
/// rebuild is stored once, in row i, with the periodic image of j it refers to and the
/// contact law's history for that pair.
///
/// Pairs of two fixed grains are never listed: they never interact. A build wraps every
/// grain back into the box, bins the grains into cells at least one interaction range wide
/// (2 r_max + skin) and keeps the pairs closer than r_i + r_j + skin. Between builds no grain is
/// re-wrapped, so the image shift stored with each pair stays valid and the force loop needs no
/// minimum-image arithmetic. A build is due when some grain has moved more than half the skin
/// since the last one (then no pair can have come into contact unseen). Build time and memory
/// are O(N).
template <class History>
class NeighborList {
 public:
  /// \brief A list with skin \p skin (m, > 0).
  explicit NeighborList(double skin) : m_skin(skin) { require_positive("skin", skin); }

  /// \brief The skin, m.
  [[nodiscard]] double skin() const noexcept { return m_skin; }
  /// \brief How many times the list has been built.
  [[nodiscard]] std::size_t build_count() const noexcept { return m_builds; }
  /// \brief Number of listed pairs.
  [[nodiscard]] std::size_t pair_count() const noexcept { return m_neighbors.size(); }

  /// \brief Row offsets: the pairs of grain i are entries [offsets()[i], offsets()[i+1]).
  [[nodiscard]] const std::vector<std::int32_t>& offsets() const noexcept { return m_offsets; }
  /// \brief Partner j of each entry.
  [[nodiscard]] const std::vector<std::int32_t>& neighbors() const noexcept { return m_neighbors; }
  /// \brief Periodic image of j in x for each entry (−1, 0 or +1 box lengths).
  [[nodiscard]] const std::vector<std::int8_t>& image_x() const noexcept { return m_image_x; }
  /// \brief Periodic image of j in y for each entry.
  [[nodiscard]] const std::vector<std::int8_t>& image_y() const noexcept { return m_image_y; }
  /// \brief Contact history of each entry.
  [[nodiscard]] std::vector<History>& history() noexcept { return m_history; }
  /// \brief Contact history of each entry.
  [[nodiscard]] const std::vector<History>& history() const noexcept { return m_history; }

  /// \brief Whether some grain moved more than half the skin since the last build (or the list
  /// was never built for this many grains). A NaN position also asks for a build, which then
  /// reports it.
  [[nodiscard]] bool needs_rebuild(const ParticleStore& p) const noexcept {
    const std::size_t n = p.size();
    if (m_reference_x.size() != n || m_builds == 0) return true;
    const double limit = 0.25 * m_skin * m_skin;
    const double* x = p.position.x.data();
    const double* y = p.position.y.data();
    const double* z = p.position.z.data();
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = x[i] - m_reference_x[i];
      const double dy = y[i] - m_reference_y[i];
      const double dz = z[i] - m_reference_z[i];
      const double d2 = dx * dx + dy * dy + dz * dz;
      worst = d2 > worst ? d2 : worst;
      if (d2 != d2) return true;  // NaN
    }
    return !(worst <= limit);
  }

  /// \brief Rebuild: wrap the grains into the box, bin them, list the candidate pairs and carry
  /// each surviving pair's history over. Throws StateError for a non-finite position.
  void build(ParticleStore& p, const Domain& domain) {
    const std::size_t n = p.size();
    const double lx = domain.length_x();
    const double ly = domain.length_y();
    double* x = p.position.x.data();
    double* y = p.position.y.data();
    double* z = p.position.z.data();
    double zmin = 0.0;
    double zmax = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!(std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i]))) {
        throw StateError("bedload: grain " + std::to_string(p.id[i]) +
                         " has a non-finite position at the neighbor-list build");
      }
      x[i] = Domain::wrap_coordinate(x[i], lx);
      y[i] = Domain::wrap_coordinate(y[i], ly);
      zmin = i == 0 || z[i] < zmin ? z[i] : zmin;
      zmax = i == 0 || z[i] > zmax ? z[i] : zmax;
    }
    m_reference_x.assign(x, x + n);
    m_reference_y.assign(y, y + n);
    m_reference_z.assign(z, z + n);

    // Cells at least one interaction range wide in every direction.
    const double range = 2.0 * p.max_radius() + m_skin;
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
    m_cell_start.assign(ncells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const int cx = std::min(ncx - 1, static_cast<int>(x[i] / cell_x));
      const int cy = std::min(ncy - 1, static_cast<int>(y[i] / cell_y));
      const int cz = std::min(ncz - 1, static_cast<int>((z[i] - zmin) / cell_z));
      const std::size_t c = (static_cast<std::size_t>(cz) * ncy + cy) * ncx + cx;
      m_cell_of[i] = static_cast<std::int32_t>(c);
      ++m_cell_start[c + 1];
    }
    for (std::size_t c = 0; c < ncells; ++c)
      m_cell_start[c + 1] += m_cell_start[c];
    m_cell_members.resize(n);
    m_fill.assign(m_cell_start.begin(), m_cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      m_cell_members[m_fill[m_cell_of[i]]++] = static_cast<std::int32_t>(i);
    }

    // Keep the old list to carry the history over.
    m_old_offsets.swap(m_offsets);
    m_old_neighbors.swap(m_neighbors);
    m_old_history.swap(m_history);
    const bool have_old = m_old_offsets.size() == n + 1;
    m_offsets.assign(n + 1, 0);
    m_neighbors.clear();
    m_image_x.clear();
    m_image_y.clear();
    m_history.clear();

    const double* r = p.radius.data();
    const std::uint8_t* fixed = p.fixed.data();
    for (std::size_t i = 0; i < n; ++i) {
      const int c = m_cell_of[i];
      const int cx = c % ncx;
      const int cy = (c / ncx) % ncy;
      const int cz = c / (ncx * ncy);
      for (int oz = -1; oz <= 1; ++oz) {
        const int kz = cz + oz;
        if (kz < 0 || kz >= ncz) continue;
        for (int oy = -1; oy <= 1; ++oy) {
          int ky = cy + oy;
          int shift_y = 0;
          if (ky < 0) ky += ncy, shift_y = -1;
          if (ky >= ncy) ky -= ncy, shift_y = 1;
          for (int ox = -1; ox <= 1; ++ox) {
            int kx = cx + ox;
            int shift_x = 0;
            if (kx < 0) kx += ncx, shift_x = -1;
            if (kx >= ncx) kx -= ncx, shift_x = 1;
            const std::size_t k = (static_cast<std::size_t>(kz) * ncy + ky) * ncx + kx;
            for (std::int32_t m = m_cell_start[k]; m < m_cell_start[k + 1]; ++m) {
              const std::int32_t j = m_cell_members[m];
              if (static_cast<std::size_t>(j) <= i || (fixed[i] && fixed[j])) continue;
              const double dx = x[j] + shift_x * lx - x[i];
              const double dy = y[j] + shift_y * ly - y[i];
              const double dz = z[j] - z[i];
              const double reach = r[i] + r[j] + m_skin;
              if (dx * dx + dy * dy + dz * dz >= reach * reach) continue;
              m_neighbors.push_back(j);
              m_image_x.push_back(static_cast<std::int8_t>(shift_x));
              m_image_y.push_back(static_cast<std::int8_t>(shift_y));
              m_history.push_back(have_old ? carried_history(i, j) : History{});
            }
          }
        }
      }
      m_offsets[i + 1] = static_cast<std::int32_t>(m_neighbors.size());
    }
    ++m_builds;
  }

  /// \brief Write the list, its history and its reference positions to a checkpoint.
  template <class Writer>
  void save(Writer& w) const {
    w.put(m_skin);
    w.put(static_cast<std::uint64_t>(m_builds));
    w.put(m_offsets);
    w.put(m_neighbors);
    w.put(m_image_x);
    w.put(m_image_y);
    w.put_raw(m_history);
    w.put(m_reference_x);
    w.put(m_reference_y);
    w.put(m_reference_z);
  }
  /// \brief Restore what save() wrote.
  template <class Reader>
  void load(Reader& r) {
    double skin = 0.0;
    std::uint64_t builds = 0;
    r.get(skin);
    if (skin != m_skin)
      throw Error("bedload: checkpoint has a neighbor skin of " + detail::format_value(skin) +
                  " m, this run " + detail::format_value(m_skin) + " m");
    r.get(builds);
    m_builds = static_cast<std::size_t>(builds);
    r.get(m_offsets);
    r.get(m_neighbors);
    r.get(m_image_x);
    r.get(m_image_y);
    r.get_raw(m_history);
    r.get(m_reference_x);
    r.get(m_reference_y);
    r.get(m_reference_z);
  }

  /// \brief Bytes held by the list, the cells and the reference positions.
  [[nodiscard]] std::size_t bytes() const noexcept {
    return (m_offsets.capacity() + m_old_offsets.capacity() + m_neighbors.capacity() +
            m_old_neighbors.capacity() + m_cell_of.capacity() + m_cell_start.capacity() +
            m_cell_members.capacity() + m_fill.capacity()) *
               sizeof(std::int32_t) +
           m_image_x.capacity() + m_image_y.capacity() +
           (m_history.capacity() + m_old_history.capacity()) * sizeof(History) +
           (m_reference_x.capacity() + m_reference_y.capacity() + m_reference_z.capacity()) *
               sizeof(double);
  }

 private:
  History carried_history(std::size_t i, std::int32_t j) const {
    for (std::int32_t e = m_old_offsets[i]; e < m_old_offsets[i + 1]; ++e) {
      if (m_old_neighbors[e] == j) return m_old_history[e];
    }
    return History{};
  }

  double m_skin;
  std::size_t m_builds = 0;
  std::vector<std::int32_t> m_offsets;
  std::vector<std::int32_t> m_neighbors;
  std::vector<std::int8_t> m_image_x;
  std::vector<std::int8_t> m_image_y;
  std::vector<History> m_history;
  std::vector<std::int32_t> m_old_offsets;
  std::vector<std::int32_t> m_old_neighbors;
  std::vector<History> m_old_history;
  std::vector<std::int32_t> m_cell_of;
  std::vector<std::int32_t> m_cell_start;
  std::vector<std::int32_t> m_cell_members;
  std::vector<std::int32_t> m_fill;
  std::vector<double> m_reference_x;
  std::vector<double> m_reference_y;
  std::vector<double> m_reference_z;
};

}  // namespace bedload::dem
