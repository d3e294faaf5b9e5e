#pragma once
/// \file
/// \brief The concepts of the contact-law slot: ContactLaw and BatchedContactLaw.
/// docs/policies.md lists each as a table of valid expressions.

#include <bedload/contact/contact_geometry.hpp>
#include <concepts>
#include <cstddef>

namespace bedload {

/// \brief A contact law: the force and torques of one touching pair.
///
/// Required, for a `const L law`, a `ContactGeometry g`, an `L::history_type& h`, a time step
/// `dt` (s) and an effective mass `m` (kg):
/// - `typename L::history_type`, default-constructible: the per-contact memory (e.g. the
///   tangential spring); value-initialised when a contact starts, reset when it ends;
/// - `law.force(g, h, dt)`, `noexcept`, returning `contact::ContactForce`;
/// - `law.contact_time(m)`: duration of a binary collision of effective mass m, s;
/// - `law.max_stable_time_step(m)`: the largest stable step for that pair, s.
template <class L>
concept ContactLaw = std::copy_constructible<L> && requires {
  typename L::history_type;
} && std::default_initializable<typename L::history_type> &&
    requires(const L& law, const contact::ContactGeometry& g, typename L::history_type& h,
             double dt, double m) {
  { law.force(g, h, dt) }
  noexcept->std::same_as<contact::ContactForce>;
  { law.contact_time(m) } -> std::convertible_to<double>;
  { law.max_stable_time_step(m) } -> std::convertible_to<double>;
};

/// \brief A contact law that can also evaluate a batch of pairs at once (in SIMD lanes).
///
/// Optional: System uses `force_batch` when the law has it and calls `force` pair by pair
/// otherwise. Required in addition to ContactLaw, for a `ContactGeometryBatch g` holding
/// `count` pairs, the law's history array `h` (indexed by `g.entry[k]`), a time step `dt` and
/// a `ContactForceBatch out`:
/// - `law.force_batch(g, count, h, dt, out)`, `noexcept`: for every slot k < count, exactly
///   what `law.force(g[k], h[g.entry[k]], dt)` returns and does to the history, written to
///   slot k of `out`. System's tests check this bit for bit.
template <class L>
concept BatchedContactLaw = ContactLaw<L> &&
    requires(const L& law, const contact::ContactGeometryBatch& g, std::size_t count,
             typename L::history_type* h, double dt, contact::ContactForceBatch& out) {
  { law.force_batch(g, count, h, dt, out) }
  noexcept;
};

/// \brief Whether the contact law \p L acts on pairs that do not touch (a law with a
/// lubrication part, whose `L::acts_across_gaps` is true): then `law.interaction_gap(r_i, r_j)`
/// gives the largest gap at which it acts, and the contact pass, the neighbor list and the
/// walls hand it every pair within that gap. False for a law without the member.
template <class L>
inline constexpr bool acts_across_gaps_v = [] {
  if constexpr (requires { L::acts_across_gaps; }) {
    return static_cast<bool>(L::acts_across_gaps);
  } else {
    return false;
  }
}();

}  // namespace bedload
