#pragma once
/// \file
/// \brief NoFluctuations: a velocity-fluctuation slot that never adds anything.

#include <bedload/core/error.hpp>
#include <bedload/coupling/concepts.hpp>
#include <bedload/dem/particle_store.hpp>

namespace bedload::coupling {

/// \brief No velocity fluctuations, ever: a VelocityFluctuations that is never active, for a
/// Model that must not carry a fluctuation state. A configuration that asks for fluctuations is
/// refused.
struct NoFluctuations {
  /// \brief Refuses `fluctuations` other than none.
  template <class Config>
  [[nodiscard]] static NoFluctuations from_config(const Config& c) {
    if (c.fluctuations != Fluctuations::none) {
      throw_parameter_error("fluctuations", static_cast<double>(c.fluctuations),
                            "none (0): this Model's fluctuations slot is coupling::NoFluctuations");
    }
    return {};
  }
  /// \brief Nothing to check.
  void validate() const noexcept {}
  /// \brief Never.
  [[nodiscard]] bool active() const noexcept { return false; }
  /// \brief Nothing to draw.
  void update(const FlowState&, const dem::ParticleStore&) noexcept {}
  /// \brief Empty.
  [[nodiscard]] const dem::Vec3Array& by_id() const noexcept { return m_none; }
  /// \brief No state.
  template <class Writer>
  void save(Writer&) const noexcept {}
  /// \brief No state.
  template <class Reader>
  void load(Reader&) noexcept {}

 private:
  dem::Vec3Array m_none;
};

}  // namespace bedload::coupling
