#pragma once
/// \file
/// \brief The watchdog's verdict: what went wrong in a simulation state, where and when.
///
/// A long run must never go on producing garbage. Simulation checks its state after every
/// coupling period (and after a deposition or a checkpoint load) and throws WatchdogError on
/// the first of: a non-finite position, velocity, angular velocity or force of a grain; a grain
/// outside the domain (below or above the averaging grid, or far outside the periodic cell); a
/// grain faster than the speed limit; a non-finite or diverging fluid velocity. The exception
/// carries a Diagnostic that a program writes to a file before it stops; since a checkpoint is
/// only written after a period has passed the check, the last checkpoint on disk is good.

#include <bedload/core/error.hpp>
#include <cstdint>
#include <limits>
#include <string>

namespace bedload {

/// \brief What the watchdog found, where and when.
struct Diagnostic {
  /// \brief The failed check: "non-finite grain state", "grain outside the domain", "grain
  /// faster than the speed limit", "non-finite fluid velocity" or "fluid velocity diverging".
  std::string what;
  /// \brief The offending quantity ("velocity.x", "position.z", "fluid velocity", …).
  std::string quantity;
  /// \brief Its value (may be NaN or infinite).
  double value = std::numeric_limits<double>::quiet_NaN();
  /// \brief The limit it broke, as text ("finite", "[zmin, zmax] m", "|v| <= 17 m/s").
  std::string limit;
  /// \brief Index of the grain in the store, or −1 for the fluid.
  std::int64_t grain_index = -1;
  /// \brief Id of the grain (stable across reorderings), or −1 for the fluid.
  std::int64_t grain_id = -1;
  /// \brief Fluid cell, or −1 for a grain.
  std::int64_t fluid_cell = -1;
  /// \brief Where: x of the grain's centre (0 for the fluid), m.
  double x = 0.0;
  /// \brief Where: y of the grain's centre (0 for the fluid), m.
  double y = 0.0;
  /// \brief Where: z of the grain's centre, or of the fluid cell's centre, m.
  double z = 0.0;
  /// \brief When: simulated time, s.
  double time = 0.0;
  /// \brief When: DEM steps done.
  std::uint64_t step = 0;

  /// \brief One line for a log.
  [[nodiscard]] std::string message() const {
    std::string where = grain_index >= 0 ? "grain " + std::to_string(grain_id) + " (index " +
                                               std::to_string(grain_index) + ")"
                                         : "fluid cell " + std::to_string(fluid_cell);
    return "bedload watchdog: " + what + ": " + quantity + " = " + detail::format_value(value) +
           " (allowed: " + limit + ") at " + where + ", x = " + detail::format_value(x) +
           ", y = " + detail::format_value(y) + ", z = " + detail::format_value(z) +
           " m, t = " + detail::format_value(time) + " s, step " + std::to_string(step);
  }
};

/// \brief Thrown when the watchdog stops a run.
class WatchdogError : public StateError {
 public:
  /// \brief Wrap \p d.
  explicit WatchdogError(Diagnostic d) : StateError(d.message()), m_diagnostic(std::move(d)) {}
  /// \brief What, where and when.
  [[nodiscard]] const Diagnostic& diagnostic() const noexcept { return m_diagnostic; }

 private:
  Diagnostic m_diagnostic;
};

}  // namespace bedload
