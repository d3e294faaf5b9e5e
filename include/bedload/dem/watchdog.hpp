#pragma once
/// \file
/// \brief The grains' part of the watchdog (core/watchdog.hpp): every grain finite, inside its
/// bounds and slower than a speed limit.

#include <bedload/core/error.hpp>
#include <bedload/core/watchdog.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

namespace bedload::dem {

/// \brief Where the grains of a healthy state lie and how fast they may move.
struct GrainBounds {
  /// \brief Lowest and highest centre height allowed, m (a Simulation: its averaging grid).
  double z_min;
  /// \brief See z_min.
  double z_max;
  /// \brief Periodic lengths, m: a centre may lie up to one length outside [0, l].
  double length_x;
  /// \brief See length_x.
  double length_y;
  /// \brief Speed limit, m/s, and how it was chosen, for the message.
  double speed_limit;
  /// \brief See speed_limit ("10 sqrt(2 g H)").
  std::string speed_rule;
  /// \brief What the z bounds are, for the message ("the averaging grid").
  std::string z_rule;
};

/// \brief Throw WatchdogError, from \p d (its time and step filled in by the caller) with what,
/// which grain and where, for the first grain whose position, velocity, angular velocity, force
/// or torque is not finite, whose centre lies outside \p bounds or which moves faster than
/// bounds.speed_limit. O(N).
inline void check_grains(const ParticleStore& p, const GrainBounds& bounds, Diagnostic d) {
  auto grain = [&](std::size_t i, const char* what, const char* quantity, double value,
                   std::string allowed) {
    d.what = what;
    d.quantity = quantity;
    d.value = value;
    d.limit = std::move(allowed);
    d.grain_index = static_cast<std::int64_t>(i);
    d.grain_id = p.id[i];
    d.x = p.position.x[i], d.y = p.position.y[i], d.z = p.position.z[i];
    throw WatchdogError(d);
  };
  static constexpr const char* names[5][3] = {
      {"position.x", "position.y", "position.z"},
      {"velocity.x", "velocity.y", "velocity.z"},
      {"angular_velocity.x", "angular_velocity.y", "angular_velocity.z"},
      {"force.x", "force.y", "force.z"},
      {"torque.x", "torque.y", "torque.z"}};
  const Vec3Array* arrays[5] = {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque};
  const double lx = bounds.length_x, ly = bounds.length_y;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int a = 0; a < 5; ++a) {
      const double v[3] = {arrays[a]->x[i], arrays[a]->y[i], arrays[a]->z[i]};
      for (int c = 0; c < 3; ++c) {
        if (!std::isfinite(v[c])) grain(i, "non-finite grain state", names[a][c], v[c], "finite");
      }
    }
    const double x = p.position.x[i], y = p.position.y[i], z = p.position.z[i];
    if (z < bounds.z_min || z > bounds.z_max) {
      grain(i, "grain outside the domain", "position.z", z,
            "[" + detail::format_value(bounds.z_min) + ", " + detail::format_value(bounds.z_max) +
                "] m (" + bounds.z_rule + ")");
    }
    if (x < -lx || x > 2.0 * lx) {
      grain(i, "grain outside the domain", "position.x", x,
            "[" + detail::format_value(-lx) + ", " + detail::format_value(2.0 * lx) + "] m");
    }
    if (y < -ly || y > 2.0 * ly) {
      grain(i, "grain outside the domain", "position.y", y,
            "[" + detail::format_value(-ly) + ", " + detail::format_value(2.0 * ly) + "] m");
    }
    const double speed =
        std::sqrt(p.velocity.x[i] * p.velocity.x[i] + p.velocity.y[i] * p.velocity.y[i] +
                  p.velocity.z[i] * p.velocity.z[i]);
    if (speed > bounds.speed_limit) {
      grain(i, "grain faster than the speed limit", "|velocity|", speed,
            "<= " + detail::format_value(bounds.speed_limit) + " m/s (" + bounds.speed_rule + ")");
    }
  }
}

}  // namespace bedload::dem
