#pragma once
/// \file
/// \brief DistributedSystem's layout (the list builds: wrap, migration with the histories,
/// ghosts, pairs and each grain's pairs in its partners' order), its checkpoint reading, its
/// checks and the force of one pair.
///
/// Member definitions, included at the end of bedload/mpi/distributed_system.hpp (and including
/// it, so that this header compiles alone).

#include <bedload/mpi/distributed_system.hpp>

namespace bedload::mpi {

template <ContactLaw Law>
void DistributedSystem<Law>::check_format(const std::filesystem::path& path) {
  const std::optional<std::uint32_t> version = io::checkpoint_format(path);
  if (version && *version != checkpoint_version) {
    throw Error("bedload: checkpoint '" + path.string() + "' has format version " +
                std::to_string(*version) + ", not a decomposed run's (" +
                std::to_string(checkpoint_version) +
                "): a single-process checkpoint cannot restart a decomposed run");
  }
}

template <ContactLaw Law>
typename DistributedSystem<Law>::Saved DistributedSystem<Law>::read_part(
    io::BinaryReader& r) const {
  double lx = 0.0, ly = 0.0, dt = 0.0, skin = 0.0, max_radius = 0.0, time = 0.0, damping = 0.0;
  std::uint64_t steps = 0, builds = 0, history_bytes = 0;
  std::uint8_t valid = 0;
  r.get(lx);
  r.get(ly);
  r.get(dt);
  r.get(skin);
  r.get(max_radius);
  r.get(time);
  r.get(steps);
  r.get(builds);
  r.get(valid);
  r.get(damping);
  r.get(history_bytes);
  const auto differs = [&](const char* what, double saved, double now) {
    if (saved != now) {
      throw Error("bedload: " + r.name() + " was written for another " + what + " (" +
                  bedload::detail::format_value(saved) + ", this run " +
                  bedload::detail::format_value(now) + ")");
    }
  };
  differs("length_x", lx, m_domain.length_x());
  differs("length_y", ly, m_domain.length_y());
  differs("time_step", dt, m_dt);
  if (m_parameters.skin > 0.0) differs("skin", skin, m_parameters.skin);
  if (history_bytes != sizeof(History)) {
    throw Error("bedload: " + r.name() + " was written for another contact law (histories of " +
                std::to_string(history_bytes) + " bytes, this law's " +
                std::to_string(sizeof(History)) + ")");
  }
  Saved saved;
  r.get(saved.grains);
  r.get_raw(saved.histories);
  saved.head = {skin,
                time,
                static_cast<double>(steps),
                static_cast<double>(builds),
                static_cast<double>(valid),
                damping,
                max_radius};
  return saved;
}

template <ContactLaw Law>
void DistributedSystem<Law>::restore(Saved saved) {
  std::vector<double>& head = saved.head;
  head.resize(7, 0.0);
  m_comm.broadcast(head);
  m_skin = head[0];
  m_time = head[1];
  m_steps = static_cast<std::size_t>(head[2]);
  m_builds = static_cast<std::size_t>(head[3]);
  m_forces_valid = head[4] != 0.0;
  m_parameters.local_damping = head[5];
  m_max_radius = head[6];
  m_total = static_cast<std::size_t>(m_comm.sum(static_cast<std::int64_t>(saved.grains.size())));
  if constexpr (acts_across_gaps_v<Law>) {
    m_reach = m_law.interaction_gap(m_max_radius, m_max_radius);
  }
  m_ghost_range = 2.0 * m_max_radius + m_reach + 3.0 * m_skin;
  make_cuts();
  // Rank 0 keeps them all for now; the restore build sends each to its slab's rank with the
  // histories of its contacts.
  take_owned(saved.grains);
  m_restored_histories = std::move(saved.histories);
  balance_by(column_histogram(std::vector<double>(m_owned, 1.0)));
  rebuild(Build::restore);
}

template <ContactLaw Law>
void DistributedSystem<Law>::check_unique_ids() const {
  // Each id goes to rank id mod P, which looks for repeats among those it gets.
  const auto ranks = static_cast<std::size_t>(m_comm.size());
  std::vector<std::vector<std::int64_t>> out(ranks);
  for (std::size_t i = 0; i < m_owned; ++i) {
    const std::int64_t id = m_p.id[i];
    out[static_cast<std::size_t>(
            ((id % static_cast<std::int64_t>(ranks)) + static_cast<std::int64_t>(ranks)) %
            static_cast<std::int64_t>(ranks))]
        .push_back(id);
  }
  std::vector<std::int64_t> ids;
  for (const auto& v : m_comm.all_to_all(out))
    ids.insert(ids.end(), v.begin(), v.end());
  std::sort(ids.begin(), ids.end());
  const auto repeated = std::adjacent_find(ids.begin(), ids.end());
  const double found = repeated != ids.end() ? static_cast<double>(*repeated) : -1.0;
  const double any = m_comm.max(found);
  if (any >= 0.0) throw_parameter_error("id", any, "unique per grain over all ranks");
}

template <ContactLaw Law>
void DistributedSystem<Law>::check_time_step() const {
  const double pair = lightest_pair_mass(m_comm, m_p, m_owned);
  if (!std::isfinite(pair)) return;  // no mobile grain
  const double stable = m_law.max_stable_time_step(pair);
  if (m_dt > stable) {
    throw_parameter_error(
        "time_step", m_dt,
        "(0, " + bedload::detail::format_value(stable) + "] s (the contacts' stability limit)");
  }
}

template <ContactLaw Law>
void DistributedSystem<Law>::rebuild(Build kind) {
  const auto start = std::chrono::steady_clock::now();
  if (kind != Build::restore) {
    int bad = 0;
    for (std::size_t i = 0; i < m_owned; ++i)
      bad |= m_p.position[i].allFinite() ? 0 : 1;
    if (m_comm.any(bad != 0)) {
      throw StateError("bedload: a grain has a non-finite position at the neighbor-list build" +
                       std::string(bad != 0 ? " (on this rank)" : " (on another rank)"));
    }
  }
  // 1. The histories to carry over, with the grains' ids.
  std::vector<HistoryRecord<History>> carried = touching_histories();
  if (kind == Build::restore) carried.swap(m_restored_histories);
  // 2. Wrap, re-balance when due, and send each grain that left its slab to its new rank,
  // with the histories of its contacts.
  if (kind != Build::restore) wrap_owned();
  if (kind == Build::step && m_parameters.rebalance_interval > 0 &&
      m_builds % m_parameters.rebalance_interval == 0 && m_comm.size() > 1) {
    rebalance();
  }
  migrate(carried);
  if (kind != Build::restore) {
    for (std::size_t i = 0; i < m_owned; ++i)
      m_reference[i] = m_p.position[i];
  }
  // 3. Ghosts, pairs, and each grain's pairs in its partners' order.
  make_ghosts();
  list_pairs(kind == Build::restore ? 2.0 * m_skin : m_skin, carried);
  m_forces_valid = kind == Build::restore && m_forces_valid;
  ++m_builds;
  m_timings.layout +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

template <ContactLaw Law>
void DistributedSystem<Law>::migrate(std::vector<HistoryRecord<History>>& carried) {
  const auto ranks = static_cast<std::size_t>(m_comm.size());
  const int me = m_comm.rank();
  std::vector<std::vector<GrainRecord>> out(ranks);
  std::vector<std::vector<HistoryRecord<History>>> out_histories(ranks);
  std::vector<int> destination(m_owned);
  std::vector<std::int64_t> leaving;  // ids that leave, with their rank, for the histories
  std::vector<int> leaving_rank;
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < m_owned; ++i) {
    destination[i] = owner_of(m_p.position.x[i], m_p.position.y[i]);
    if (destination[i] == me) {
      keep.push_back(i);
    } else {
      out[static_cast<std::size_t>(destination[i])].push_back(record_of(i));
      leaving.push_back(m_p.id[i]);
      leaving_rank.push_back(destination[i]);
    }
  }
  if (!leaving.empty()) {
    std::vector<std::size_t> order(leaving.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return leaving[a] < leaving[b]; });
    auto rank_of = [&](std::int64_t id) -> int {
      const auto at =
          std::lower_bound(order.begin(), order.end(), id,
                           [&](std::size_t k, std::int64_t v) { return leaving[k] < v; });
      return at != order.end() && leaving[*at] == id ? leaving_rank[*at] : -1;
    };
    for (const auto& h : carried) {
      const int r1 = rank_of(h.first);
      const int r2 = rank_of(h.second);
      if (r1 >= 0) out_histories[static_cast<std::size_t>(r1)].push_back(h);
      if (r2 >= 0 && r2 != r1) out_histories[static_cast<std::size_t>(r2)].push_back(h);
    }
  }
  const std::vector<std::vector<GrainRecord>> in = m_comm.all_to_all(out);
  const std::vector<std::vector<HistoryRecord<History>>> in_histories =
      m_comm.all_to_all(out_histories);
  // The kept grains, then the arrivals in rank order.
  std::vector<GrainRecord> grains;
  grains.reserve(keep.size());
  for (std::size_t i : keep)
    grains.push_back(record_of(i));
  for (const auto& v : in)
    grains.insert(grains.end(), v.begin(), v.end());
  take_owned(grains);
  for (const auto& v : in_histories)
    carried.insert(carried.end(), v.begin(), v.end());
  std::sort(carried.begin(), carried.end());
  // A pair computed on two ranks arrives with the same bits from both: keep one.
  carried.erase(std::unique(carried.begin(), carried.end(),
                            [](const auto& a, const auto& b) {
                              return a.first == b.first && a.second == b.second;
                            }),
                carried.end());
}

template <ContactLaw Law>
void DistributedSystem<Law>::make_ghosts() {
  const int py = m_parameters.ranks_y;
  const int px = m_comm.size() / py;
  const int ix = m_comm.rank() / py;
  const int iy = m_comm.rank() % py;
  const double g = m_ghost_range;
  m_shift_x.assign(m_owned, 0);
  m_shift_y.assign(m_owned, 0);
  m_origin.resize(m_owned);
  std::iota(m_origin.begin(), m_origin.end(), std::int32_t{0});
  // x: direction 0 goes left (to the slab below), 1 right, within the row of y.
  m_neighbour[0] = rank_at((ix - 1 + px) % px, iy);
  m_neighbour[1] = rank_at((ix + 1) % px, iy);
  const double lo = m_decomposition.begin(ix);
  const double hi = m_decomposition.end(ix);
  m_send[0].clear();
  m_send[1].clear();
  for (std::size_t i = 0; i < m_owned; ++i) {
    const double x = m_p.position.x[i];
    if (x < lo + g) m_send[0].push_back(static_cast<std::int32_t>(i));
    if (x >= hi - g) m_send[1].push_back(static_cast<std::int32_t>(i));
  }
  for (int d = 0; d < 2; ++d) {
    std::vector<GrainRecord> out;
    out.reserve(m_send[d].size());
    for (std::int32_t i : m_send[d])
      out.push_back(to_record(m_p, static_cast<std::size_t>(i), Vec3::Zero()));
    // What goes left here comes from the right neighbour, which sends left too.
    const int to = m_neighbour[d];
    const int from = m_neighbour[1 - d];
    const std::vector<GrainRecord> in = m_comm.send_receive(out, to, from, 100 + d);
    m_ghost_begin[d] = m_p.size();
    const bool self = px == 1;  // the copies are this rank's own grains
    for (std::size_t k = 0; k < in.size(); ++k) {
      add_ghost(in[k], shift_from(from / py, px, d), 0, self ? m_send[d][k] : -1);
    }
    m_ghost_end[d] = m_p.size();
  }
  // y: the grains and x ghosts near the slab's y edges.
  const std::size_t before = m_p.size();
  m_copy_source.clear();
  m_send_y[0].clear();
  m_send_y[1].clear();
  if (py == 1) {  // copies through the image on the other side
    const double ly = m_domain.length_y();
    for (std::size_t e = 0; e < before; ++e) {
      const double y = m_p.position.y[e];
      for (int sy : {1, -1}) {
        if (sy == 1 ? !(y < g) : !(y >= ly - g)) continue;
        const GrainRecord r = to_record(m_p, e, Vec3::Zero());
        add_ghost(r, m_shift_x[e], sy, m_origin[e]);
        m_copy_source.push_back(static_cast<std::int32_t>(e));
      }
    }
    return;
  }
  // Sent down (0) and up (1) the column, with the x image each entry is seen through.
  m_neighbour_y[0] = rank_at(ix, (iy - 1 + py) % py);
  m_neighbour_y[1] = rank_at(ix, (iy + 1) % py);
  const double lo_y = m_cut_y.begin(iy);
  const double hi_y = m_cut_y.end(iy);
  for (std::size_t e = 0; e < before; ++e) {
    const double y = m_p.position.y[e];
    if (y < lo_y + g) m_send_y[0].push_back(static_cast<std::int32_t>(e));
    if (y >= hi_y - g) m_send_y[1].push_back(static_cast<std::int32_t>(e));
  }
  for (int d = 0; d < 2; ++d) {
    std::vector<GrainRecord> out;
    out.reserve(m_send_y[d].size());
    for (std::int32_t e : m_send_y[d]) {
      GrainRecord r = to_record(m_p, static_cast<std::size_t>(e), Vec3::Zero());
      r.shift[0] = m_shift_x[static_cast<std::size_t>(e)];
      out.push_back(r);
    }
    const int from = m_neighbour_y[1 - d];
    const std::vector<GrainRecord> in = m_comm.send_receive(out, m_neighbour_y[d], from, 110 + d);
    m_ghost_y_begin[d] = m_p.size();
    // Another rank's grains: with two slabs or more in y, never this rank's own.
    for (const GrainRecord& r : in)
      add_ghost(r, r.shift[0], shift_from(from % py, py, d), -1);
    m_ghost_y_end[d] = m_p.size();
  }
}

template <ContactLaw Law>
void DistributedSystem<Law>::exchange_ghost_state() {
  const auto pass = [this](const std::vector<std::int32_t>* send, const int* neighbour,
                           const std::size_t* begin, const std::size_t* end, int tag) {
    for (int d = 0; d < 2; ++d) {
      std::vector<GhostState> out(send[d].size());
      for (std::size_t k = 0; k < out.size(); ++k)
        out[k] = ghost_state(static_cast<std::size_t>(send[d][k]));
      const std::vector<GhostState> in =
          m_comm.send_receive(out, neighbour[d], neighbour[1 - d], tag + d);
      if (in.size() != end[d] - begin[d]) {
        throw CommunicationError("bedload: a neighbour sent " + std::to_string(in.size()) +
                                 " ghosts, " + std::to_string(end[d] - begin[d]) + " were listed");
      }
      for (std::size_t k = 0; k < in.size(); ++k)
        set_ghost_state(begin[d] + k, in[k]);
    }
  };
  pass(m_send, m_neighbour, m_ghost_begin, m_ghost_end, 200);
  if (m_parameters.ranks_y > 1) {
    pass(m_send_y, m_neighbour_y, m_ghost_y_begin, m_ghost_y_end, 210);
    return;
  }
  const std::size_t first_copy = m_ghost_end[1];
  for (std::size_t k = 0; k < m_copy_source.size(); ++k)
    set_ghost_state(first_copy + k, ghost_state(static_cast<std::size_t>(m_copy_source[k])));
}

template <ContactLaw Law>
void DistributedSystem<Law>::list_pairs(double margin,
                                        const std::vector<HistoryRecord<History>>& carried) {
  const std::size_t n = m_p.size();
  const double lx = m_domain.length_x();
  const double ly = m_domain.length_y();
  const double cut = 2.0 * m_max_radius + m_reach + margin;
  std::vector<double> sx(n), sy(n);
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin, zmin = xmin, zmax = -xmin;
  for (std::size_t e = 0; e < n; ++e) {
    sx[e] = m_p.position.x[e] + m_shift_x[e] * lx;
    sy[e] = m_p.position.y[e] + m_shift_y[e] * ly;
    xmin = std::min(xmin, sx[e]);
    xmax = std::max(xmax, sx[e]);
    ymin = std::min(ymin, sy[e]);
    ymax = std::max(ymax, sy[e]);
    zmin = std::min(zmin, m_p.position.z[e]);
    zmax = std::max(zmax, m_p.position.z[e]);
  }
  m_pairs.clear();
  if (n > 0) {
    const auto cells_along = [cut](double length) {
      return static_cast<std::size_t>(std::max(1.0, std::floor(length / cut)));
    };
    const std::size_t nx = cells_along(xmax - xmin), ny = cells_along(ymax - ymin);
    const std::size_t nz = std::min<std::size_t>(cells_along(zmax - zmin), 4 * n / (nx * ny) + 1);
    const double cx = std::max(cut, (xmax - xmin) / static_cast<double>(nx));
    const double cy = std::max(cut, (ymax - ymin) / static_cast<double>(ny));
    const double cz = std::max(cut, (zmax - zmin) / static_cast<double>(nz));
    auto cell = [&](double v, double v0, double size, std::size_t count) {
      return std::min(count - 1, static_cast<std::size_t>(std::max(0.0, (v - v0) / size)));
    };
    std::vector<std::size_t> cell_of(n), start(nx * ny * nz + 1, 0), members(n);
    for (std::size_t e = 0; e < n; ++e) {
      cell_of[e] = (cell(m_p.position.z[e], zmin, cz, nz) * ny + cell(sy[e], ymin, cy, ny)) * nx +
                   cell(sx[e], xmin, cx, nx);
      ++start[cell_of[e] + 1];
    }
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t e = 0; e < n; ++e)
      members[fill[cell_of[e]]++] = e;
    for (std::size_t e = 0; e < m_owned; ++e) {  // every pair has an owned grain
      const std::size_t c = cell_of[e];
      const auto ix = static_cast<long>(c % nx), iy = static_cast<long>((c / nx) % ny),
                 iz = static_cast<long>(c / (nx * ny));
      for (long oz = -1; oz <= 1; ++oz) {
        for (long oy = -1; oy <= 1; ++oy) {
          for (long ox = -1; ox <= 1; ++ox) {
            const long kx = ix + ox, ky = iy + oy, kz = iz + oz;
            if (kx < 0 || ky < 0 || kz < 0 || kx >= static_cast<long>(nx) ||
                ky >= static_cast<long>(ny) || kz >= static_cast<long>(nz))
              continue;
            const auto k = (static_cast<std::size_t>(kz) * ny + static_cast<std::size_t>(ky)) * nx +
                           static_cast<std::size_t>(kx);
            for (std::size_t m = start[k]; m < start[k + 1]; ++m) {
              const std::size_t f = members[m];
              // Two owned grains: once, from the lower entry.
              if (f < m_owned && f <= e) continue;
              if (f == e) continue;
              if ((m_p.fixed[e] & m_p.fixed[f]) != 0) continue;
              if (!computes(e, f)) continue;
              const double dx = sx[f] - sx[e], dy = sy[f] - sy[e];
              const double dz = m_p.position.z[f] - m_p.position.z[e];
              const double reach = m_p.radius[e] + m_p.radius[f] + m_reach + margin;
              if (!(dx * dx + dy * dy + dz * dz < reach * reach)) continue;
              const bool e_first = m_p.id[e] < m_p.id[f];
              const std::size_t a = e_first ? e : f, b = e_first ? f : e;
              m_pairs.push_back(Pair{static_cast<std::int32_t>(a), static_cast<std::int32_t>(b),
                                     static_cast<std::int8_t>(m_shift_x[b] - m_shift_x[a]),
                                     static_cast<std::int8_t>(m_shift_y[b] - m_shift_y[a])});
            }
          }
        }
      }
    }
  }
  // Histories carried over by the pair's ids.
  m_history.assign(m_pairs.size(), History{});
  m_touching.assign(m_pairs.size(), 0);
  m_forces.resize(m_pairs.size());
  for (std::size_t k = 0; k < m_pairs.size(); ++k) {
    const auto key =
        HistoryRecord<History>::make(m_p.id[m_pairs[k].a], m_p.id[m_pairs[k].b], History{});
    const auto at = std::lower_bound(carried.begin(), carried.end(), key);
    if (at != carried.end() && at->first == key.first && at->second == key.second) {
      m_history[k] = at->history();
      m_touching[k] = 1;  // until the next evaluation says otherwise
    }
  }
  index_pairs();
}

template <ContactLaw Law>
void DistributedSystem<Law>::index_pairs() {
  struct Incidence {
    std::int32_t grain;
    std::int64_t partner;
    std::int32_t shift;
    std::int32_t code;  // pair × 2 + side (0: a, 1: b)
  };
  std::vector<Incidence> all;
  all.reserve(2 * m_pairs.size());
  for (std::size_t k = 0; k < m_pairs.size(); ++k) {
    const Pair& q = m_pairs[k];
    const std::int32_t ga = m_origin[static_cast<std::size_t>(q.a)];
    const std::int32_t gb = m_origin[static_cast<std::size_t>(q.b)];
    const std::int32_t shift = q.shift_x * 4 + q.shift_y;
    if (ga >= 0) all.push_back({ga, m_p.id[q.b], shift, static_cast<std::int32_t>(2 * k)});
    if (gb >= 0) all.push_back({gb, m_p.id[q.a], -shift, static_cast<std::int32_t>(2 * k + 1)});
  }
  std::sort(all.begin(), all.end(), [](const Incidence& u, const Incidence& v) {
    if (u.grain != v.grain) return u.grain < v.grain;
    if (u.partner != v.partner) return u.partner < v.partner;
    return u.shift < v.shift;
  });
  m_incidence_offsets.assign(m_owned + 1, 0);
  m_incidence.resize(all.size());
  for (std::size_t k = 0; k < all.size(); ++k) {
    ++m_incidence_offsets[static_cast<std::size_t>(all[k].grain) + 1];
    m_incidence[k] = all[k].code;
  }
  std::partial_sum(m_incidence_offsets.begin(), m_incidence_offsets.end(),
                   m_incidence_offsets.begin());
}

template <ContactLaw Law>
void DistributedSystem<Law>::evaluate_pair(std::size_t k) noexcept {
  const Pair& q = m_pairs[k];
  const auto a = static_cast<std::size_t>(q.a);
  const auto b = static_cast<std::size_t>(q.b);
  const dem::ParticleStore& p = m_p;
  const double dx = (p.position.x[b] + q.shift_x * m_domain.length_x()) - p.position.x[a];
  const double dy = (p.position.y[b] + q.shift_y * m_domain.length_y()) - p.position.y[a];
  const double dz = p.position.z[b] - p.position.z[a];
  const double d2 = dx * dx + dy * dy + dz * dz;
  const double ra = p.radius[a], rb = p.radius[b];
  double reach = ra + rb;
  if constexpr (acts_across_gaps_v<Law>) reach += m_law.interaction_gap(ra, rb);
  if (!(d2 < reach * reach)) {
    m_touching[k] = 0;
    m_history[k] = History{};
    return;
  }
  const double inverse_distance = 1.0 / std::sqrt(d2);
  const bool apart = d2 > 0.0;
  const Vec3 n = apart ? Vec3(dx * inverse_distance, dy * inverse_distance, dz * inverse_distance)
                       : Vec3(0.0, 0.0, 1.0);
  const double touch = ra + rb;
  const double arm_x = p.angular_velocity.x[a] * ra + p.angular_velocity.x[b] * rb;
  const double arm_y = p.angular_velocity.y[a] * ra + p.angular_velocity.y[b] * rb;
  const double arm_z = p.angular_velocity.z[a] * ra + p.angular_velocity.z[b] * rb;
  const Vec3 relative((p.velocity.x[a] - p.velocity.x[b]) + (arm_y * n.z() - arm_z * n.y()),
                      (p.velocity.y[a] - p.velocity.y[b]) + (arm_z * n.x() - arm_x * n.z()),
                      (p.velocity.z[a] - p.velocity.z[b]) + (arm_x * n.y() - arm_y * n.x()));
  const contact::ContactGeometry g{n,        apart ? touch - d2 * inverse_distance : touch,
                                   relative, 1.0 / (p.inverse_mass[a] + p.inverse_mass[b]),
                                   ra,       rb};
  const contact::ContactForce c = m_law.force(g, m_history[k], m_dt);
  PairForce& out = m_forces[k];
  for (int d = 0; d < 3; ++d) {
    out.force[d] = c.force[d];
    out.torque_a[d] = c.torque_i[d];
    out.torque_b[d] = c.torque_j[d];
  }
  m_touching[k] = c.normal_force > 0.0 ? 2 : 1;
}

}  // namespace bedload::mpi
