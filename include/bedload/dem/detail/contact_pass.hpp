#pragma once
/// \file
/// \brief The kernel of dem::ContactPass: the list walk, the SIMD batches of touching pairs and
/// the law, for one block of rows.
///
/// Member definitions, included at the end of bedload/dem/contact_pass.hpp (and including it, so
/// that this header compiles alone).

#include <bedload/dem/contact_pass.hpp>
#include <bit>
#include <cstring>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::dem {

template <ContactLaw Law>
template <class P, class Visitor>
std::size_t ContactPass<Law>::block_lanes(const Scene& s, std::size_t first_row,
                                          std::size_t last_row, bool cleared, Visitor& visit,
                                          Prefetch ask, PartnerContributions* cross,
                                          int team) noexcept {
  ParticleStore& p = s.particles;
  const NeighborList<History>& list = s.list;
  const double* x = p.position.x.data();
  const double* y = p.position.y.data();
  const double* z = p.position.z.data();
  const double* vx = p.velocity.x.data();
  const double* vy = p.velocity.y.data();
  const double* vz = p.velocity.z.data();
  const double* wx = p.angular_velocity.x.data();
  const double* wy = p.angular_velocity.y.data();
  const double* wz = p.angular_velocity.z.data();
  const double* r = p.radius.data();
  const double* im = p.inverse_mass.data();
  double* fx = p.force.x.data();
  double* fy = p.force.y.data();
  double* fz = p.force.z.data();
  double* tx = p.torque.x.data();
  double* ty = p.torque.y.data();
  double* tz = p.torque.z.data();
  const std::int32_t* offsets = list.offsets().data();
  const std::int32_t* neighbors = list.neighbors().data();
  const std::int8_t* image_x = list.image_x().data();
  const std::int8_t* image_y = list.image_y().data();
  const std::uint8_t* row_first = list.row_first().data();
  History* history = s.list.history().data();
  std::uint8_t* was_touching = m_was_touching.data();
  const double lx = s.domain.length_x();
  const double ly = s.domain.length_y();
  // Software prefetch (SystemParameters::prefetch): what the pair of entry e will read and
  // write is asked for while the entry `ahead` places before it is looked at: with
  // Prefetch::always the partner's data and force (a partner's own row came before, but up to
  // a row of cell columns before, or, across the periodic seam in y, a whole pass before) and
  // the entry's history; with Prefetch::histories the histories alone, a cache line at a time.
  // The histories are read only for the touching entries, a sparse run through an array
  // larger than the grains' data, which the hardware prefetchers follow badly.
  constexpr std::size_t ahead = 64;
  static_assert(ahead == PairBatch::chunk, "Prefetch::histories asks for the next chunk's");

  if (!cleared) {  // else the kick-and-drift pass left them at 0
    for (std::size_t i = first_row; i < last_row; ++i) {
      fx[i] = fy[i] = fz[i] = 0.0;
      tx[i] = ty[i] = tz[i] = 0.0;
    }
  }
  // The entries of the rows, a chunk at a time; the touching ones are appended to a batch,
  // evaluated in whole packs of P's width when the next chunk might not fit (the partial
  // pack left over waits for the next chunk's pairs) and in full at the end.
  constexpr std::size_t w = simd::width_of<P>;
  PairBatch b;
  std::size_t contacts = 0;
  const std::int32_t* rows = list.rows().data();
  const auto entries_end = static_cast<std::size_t>(offsets[last_row]);
  for (auto e0 = static_cast<std::size_t>(offsets[first_row]); e0 < entries_end;
       e0 += PairBatch::chunk) {
    const std::size_t e1 = std::min(entries_end, e0 + PairBatch::chunk);
    // 1. Distances of every entry, one at a time (see BEDLOAD_SCALAR_LOOP).
    const std::size_t m = e1 - e0;
    if (ask == Prefetch::always) {
      // Written out here, not in a lambda: GCC takes a function made of prefetches alone
      // for one without effects and drops the calls to it.
      for (std::size_t e = e0 + ahead; e < std::min(e1 + ahead, entries_end); ++e) {
        const auto j = static_cast<std::size_t>(neighbors[e]);
        simd::prefetch(x + j);
        simd::prefetch(y + j);
        simd::prefetch(z + j);
        simd::prefetch(vx + j);
        simd::prefetch(vy + j);
        simd::prefetch(vz + j);
        simd::prefetch(wx + j);
        simd::prefetch(wy + j);
        simd::prefetch(wz + j);
        simd::prefetch(r + j);
        simd::prefetch(im + j);
        simd::prefetch<true, P>(fx + j);
        simd::prefetch<true, P>(fy + j);
        simd::prefetch<true, P>(fz + j);
        simd::prefetch<true, P>(tx + j);
        simd::prefetch<true, P>(ty + j);
        simd::prefetch<true, P>(tz + j);
        simd::prefetch<true, P>(history + e);
      }
    } else if (ask == Prefetch::histories && e1 < entries_end) {
      // The next chunk's histories, one request per cache line (the chunks follow each
      // other, so a line cut by the chunk's end is asked for with the next chunk's).
      const auto* line = reinterpret_cast<const char*>(history + e1);
      const auto* stop = reinterpret_cast<const char*>(history + std::min(e1 + ahead, entries_end));
      for (; line < stop; line += 64)
        simd::prefetch<true, P>(line);
    }
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t e = e0 + q;
      const std::int32_t i = rows[e];
      const std::int32_t j = neighbors[e];
      const double dx = x[j] + image_x[e] * lx - x[i];
      const double dy = y[j] + image_y[e] * ly - y[i];
      const double dz = z[j] - z[i];
      // A law that acts across gaps (lubrication) sees the pairs within its reach: the kept
      // test uses it, the geometry the touching distance (step 3).
      double reach = r[i] + r[j];
      if constexpr (acts_across_gaps_v<Law>) reach += s.law.interaction_gap(r[i], r[j]);
      b.chunk_dx[q] = dx;
      b.chunk_dy[q] = dy;
      b.chunk_dz[q] = dz;
      b.chunk_d2[q] = dx * dx + dy * dy + dz * dz;
      b.chunk_reach[q] = reach;
      BEDLOAD_SCALAR_LOOP();  // faster than emulated gathers
    }
    // 2. Keep the touching ones, four entries at a time: their touching bits index a table
    // of where each kept entry goes, and all four slots are written (those past the kept
    // ones are overwritten next), so no branch depends on which entries touch. An entry
    // that stopped touching has its history cleared (rare).
    std::size_t count = 0;
    std::size_t q = 0;
    for (; q + 4 <= m; q += 4) {
      const std::size_t e = e0 + q;
      unsigned bits = 0;
      std::uint32_t touching = 0;  // one byte per entry, as was_touching holds them
      for (unsigned l = 0; l < 4; ++l) {
        const double reach = b.chunk_reach[q + l];
        const unsigned t = b.chunk_d2[q + l] < reach * reach ? 1u : 0u;
        bits |= t << l;
        touching |= static_cast<std::uint32_t>(t) << (8 * l);
      }
      for (unsigned l = 0; l < 4; ++l)  // count ≤ q, so the four slots lie inside local
        b.local[count + l] = static_cast<std::int32_t>(q) + detail::kept_lanes[bits][l];
      count += static_cast<std::size_t>(std::popcount(bits));
      std::uint32_t was = 0;
      std::memcpy(&was, was_touching + e, sizeof was);
      std::memcpy(was_touching + e, &touching, sizeof touching);
      const std::uint32_t ended = was & ~touching;  // a set low bit per entry that ended
      if (ended != 0u) {                            // rare
        for (unsigned l = 0; l < 4; ++l) {
          if ((ended >> (8 * l) & 1u) != 0u) end_contact(e + l, history);
        }
      }
    }
    for (; q < m; ++q) {  // the chunk's last entries, one at a time
      const std::size_t e = e0 + q;
      const unsigned touching = b.chunk_d2[q] < b.chunk_reach[q] * b.chunk_reach[q] ? 1u : 0u;
      b.local[count] = static_cast<std::int32_t>(q);
      count += touching;
      // Arithmetic, not &&: a branch on `touching` itself would be mispredicted often.
      const unsigned ended = was_touching[e] & (touching ^ 1u);
      was_touching[e] = static_cast<std::uint8_t>(touching);
      if (ended != 0u) end_contact(e, history);  // rare
    }
    // 3. The geometry's inputs for the touching pairs, after those already in the batch.
    for (std::size_t n = 0; n < count; ++n) {
      const std::size_t k = b.count + n;
      const auto q = static_cast<std::size_t>(b.local[n]);
      const std::size_t e = e0 + q;
      const auto i = static_cast<std::size_t>(rows[e]);
      const auto j = static_cast<std::size_t>(neighbors[e]);
      b.geometry.entry[k] = static_cast<std::int32_t>(e);
      b.row[k] = static_cast<std::int32_t>(i);
      b.partner[k] = static_cast<std::int32_t>(j);
      b.sign[k] = static_cast<double>(2 * static_cast<int>(row_first[e]) - 1);
      b.dx[k] = b.chunk_dx[q];
      b.dy[k] = b.chunk_dy[q];
      b.dz[k] = b.chunk_dz[q];
      b.d2[k] = b.chunk_d2[q];
      if constexpr (acts_across_gaps_v<Law>) {
        b.reach[k] = r[i] + r[j];
      } else {
        b.reach[k] = b.chunk_reach[q];
      }
      b.dvx[k] = vx[i] - vx[j];
      b.dvy[k] = vy[i] - vy[j];
      b.dvz[k] = vz[i] - vz[j];
      b.arm_x[k] = wx[i] * r[i] + wx[j] * r[j];
      b.arm_y[k] = wy[i] * r[i] + wy[j] * r[j];
      b.arm_z[k] = wz[i] * r[i] + wz[j] * r[j];
      b.inverse_mass_sum[k] = im[i] + im[j];
      b.geometry.radius_i[k] = r[i];
      b.geometry.radius_j[k] = r[j];
      BEDLOAD_SCALAR_LOOP();
    }
    b.count += count;
    if (b.count + PairBatch::chunk > PairBatch::capacity) {
      const std::size_t total = b.count;
      b.count = total - total % w;  // whole packs now, the rest with the next chunk's pairs
      contacts += evaluate_pair_batch<P>(s, b, history, cross, team, first_row, visit);
      b.count = total;
      b.keep_tail(total - total % w);
    }
  }
  if (b.count > 0) {
    contacts += evaluate_pair_batch<P>(s, b, history, cross, team, first_row, visit);
  }
  return contacts;
}

template <ContactLaw Law>
template <class T>
void ContactPass<Law>::geometry_lanes(PairBatch& b, std::size_t k) noexcept {
  using simd::select;
  const T sign = simd::load<T>(b.sign + k);
  const auto forward = simd::greater(sign, 0.0);  // a is the row's grain
  const T d2 = simd::load<T>(b.d2 + k);
  const T reach = simd::load<T>(b.reach + k);
  const T inverse_distance = 1.0 / simd::sqrt(d2);
  const auto apart = simd::greater(d2, 0.0);  // coincident centres: push along z
  const T dx = simd::load<T>(b.dx + k) * sign;
  const T dy = simd::load<T>(b.dy + k) * sign;
  const T dz = simd::load<T>(b.dz + k) * sign;
  simd::store(b.dx + k, dx);
  simd::store(b.dy + k, dy);
  simd::store(b.dz + k, dz);
  const T nx = select(apart, dx * inverse_distance, 0.0);
  const T ny = select(apart, dy * inverse_distance, 0.0);
  const T nz = select(apart, dz * inverse_distance, 1.0);
  const T ax = simd::load<T>(b.arm_x + k);
  const T ay = simd::load<T>(b.arm_y + k);
  const T az = simd::load<T>(b.arm_z + k);
  contact::ContactGeometryBatch& g = b.geometry;
  const T ri = simd::load<T>(g.radius_i + k);  // of the row's grain and the partner, so far
  const T rj = simd::load<T>(g.radius_j + k);
  simd::store(g.radius_i + k, select(forward, ri, rj));
  simd::store(g.radius_j + k, select(forward, rj, ri));
  simd::store(g.normal_x + k, nx);
  simd::store(g.normal_y + k, ny);
  simd::store(g.normal_z + k, nz);
  simd::store(g.overlap + k, select(apart, reach - d2 * inverse_distance, reach));
  // (v_a − v_b) + (ω_a r_a + ω_b r_b) × n
  simd::store(g.velocity_x + k, simd::load<T>(b.dvx + k) * sign + (ay * nz - az * ny));
  simd::store(g.velocity_y + k, simd::load<T>(b.dvy + k) * sign + (az * nx - ax * nz));
  simd::store(g.velocity_z + k, simd::load<T>(b.dvz + k) * sign + (ax * ny - ay * nx));
  simd::store(g.effective_mass + k, 1.0 / simd::load<T>(b.inverse_mass_sum + k));
}

template <ContactLaw Law>
template <class T>
void ContactPass<Law>::row_results_lanes(PairBatch& b, std::size_t k) noexcept {
  using simd::select;
  const contact::ContactForceBatch& c = b.result;
  const T sign = simd::load<T>(b.sign + k);
  const auto forward = simd::greater(sign, 0.0);
  simd::store(b.force_row_x + k, simd::load<T>(c.force_x + k) * sign);
  simd::store(b.force_row_y + k, simd::load<T>(c.force_y + k) * sign);
  simd::store(b.force_row_z + k, simd::load<T>(c.force_z + k) * sign);
  const T tix = simd::load<T>(c.torque_i_x + k);
  const T tiy = simd::load<T>(c.torque_i_y + k);
  const T tiz = simd::load<T>(c.torque_i_z + k);
  const T tjx = simd::load<T>(c.torque_j_x + k);
  const T tjy = simd::load<T>(c.torque_j_y + k);
  const T tjz = simd::load<T>(c.torque_j_z + k);
  simd::store(b.torque_row_x + k, select(forward, tix, tjx));
  simd::store(b.torque_row_y + k, select(forward, tiy, tjy));
  simd::store(b.torque_row_z + k, select(forward, tiz, tjz));
  simd::store(b.torque_partner_x + k, select(forward, tjx, tix));
  simd::store(b.torque_partner_y + k, select(forward, tjy, tiy));
  simd::store(b.torque_partner_z + k, select(forward, tjz, tiz));
}

template <ContactLaw Law>
template <class P, class Visitor>
std::size_t ContactPass<Law>::evaluate_pair_batch(const Scene& s, PairBatch& b, History* history,
                                                  PartnerContributions* cross, int team,
                                                  std::size_t first_row, Visitor& visit) noexcept {
  ParticleStore& p = s.particles;
  const Law& law = s.law;
  const double dt = s.dt;
  const std::size_t n = p.size();
  double* fx = p.force.x.data();
  double* fy = p.force.y.data();
  double* fz = p.force.z.data();
  double* tx = p.torque.x.data();
  double* ty = p.torque.y.data();
  double* tz = p.torque.z.data();
  contact::ContactGeometryBatch& g = b.geometry;
  const std::size_t count = b.count;
  constexpr std::size_t w = simd::width_of<P>;
  const std::size_t packed = count - count % w;
  for (std::size_t k = 0; k < packed; k += w)
    geometry_lanes<P>(b, k);
  for (std::size_t k = packed; k < count; ++k)
    geometry_lanes<double>(b, k);
  contact::ContactForceBatch& c = b.result;
  if constexpr (requires { law.template force_batch<P>(g, count, history, dt, c); }) {
    law.template force_batch<P>(g, count, history, dt, c);  // lanes of P
  } else if constexpr (BatchedContactLaw<Law>) {
    law.force_batch(g, count, history, dt, c);  // the law's own choice of lanes
  } else {
    for (std::size_t k = 0; k < count; ++k)
      c.set(k, law.force(g[k], history[g.entry[k]], dt));
  }
  for (std::size_t k = 0; k < packed; k += w)
    row_results_lanes<P>(b, k);
  for (std::size_t k = packed; k < count; ++k)
    row_results_lanes<double>(b, k);
  std::size_t contacts = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const auto i = static_cast<std::size_t>(b.row[k]);
    fx[i] += b.force_row_x[k];
    fy[i] += b.force_row_y[k];
    fz[i] += b.force_row_z[k];
    tx[i] += b.torque_row_x[k];
    ty[i] += b.torque_row_y[k];
    tz[i] += b.torque_row_z[k];
    const auto j = static_cast<std::size_t>(b.partner[k]);
    // The partner's contribution goes to its force when it lies in this block, else to the batch's
    // discard slots (and, below, to the stored contributions). The addresses are selected without
    // a branch: behind a branch on the block, which the CPU predicts "in the block", the
    // loads of a partner in another block's force would run ahead speculatively and take its
    // cache lines from the core that owns them, which would then have to take them back to
    // add to them (such partners are the grains at the bottom of the index, named across the
    // periodic wrap by the other block's last rows).
    const bool inside = j >= first_row;
    const std::uintptr_t own = std::uintptr_t{0} - static_cast<std::uintptr_t>(inside);
    auto target = [own](double* force, double* discard) noexcept {
      return reinterpret_cast<double*>((reinterpret_cast<std::uintptr_t>(force) & own) |
                                       (reinterpret_cast<std::uintptr_t>(discard) & ~own));
    };
    *target(fx + j, &b.discard[0][k]) -= b.force_row_x[k];
    *target(fy + j, &b.discard[1][k]) -= b.force_row_y[k];
    *target(fz + j, &b.discard[2][k]) -= b.force_row_z[k];
    *target(tx + j, &b.discard[3][k]) += b.torque_partner_x[k];
    *target(ty + j, &b.discard[4][k]) += b.torque_partner_y[k];
    *target(tz + j, &b.discard[5][k]) += b.torque_partner_z[k];
    if (!inside) {
      cross[s.partition.grain_owner(j, team, n)].append(
          static_cast<std::int32_t>(j),
          Contribution{{-b.force_row_x[k], -b.force_row_y[k], -b.force_row_z[k]},
                       {b.torque_partner_x[k], b.torque_partner_y[k], b.torque_partner_z[k]}});
    }
    if constexpr (acts_across_gaps_v<Law>) {  // the touching pairs, not those across a film
      contacts += c.normal_force[k] > 0.0 && g.overlap[k] > 0.0 ? 1 : 0;
    } else {
      contacts += c.normal_force[k] > 0.0 ? 1 : 0;
    }
    if constexpr (!std::is_same_v<std::remove_cvref_t<Visitor>, NoContactVisitor>) {
      // As the law saw the pair: from a to the image of b, the force on a.
      const bool forward = b.sign[k] > 0.0;
      visit(forward ? i : j, forward ? j : i, Vec3(b.dx[k], b.dy[k], b.dz[k]), c[k]);
    }
  }
  return contacts;
}

}  // namespace bedload::dem
BEDLOAD_SIMD_KERNELS_END
