#pragma once
/// \file
/// \brief The C++20 concepts every policy slot of a Simulation is checked against.
/// docs/policies.md lists each as a table of valid expressions.

#include <bedload/contact/contact_geometry.hpp>
#include <concepts>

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

}  // namespace bedload
