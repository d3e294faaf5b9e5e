#pragma once
/// \file
/// \brief Policies chosen at run time: each holds one of the library's policies of its slot and
/// forwards every call to it, so that one compiled Simulation<SelectableModel> runs any of them
/// by what the configuration names (SimulationConfig::drag_choice, mixing_length_choice,
/// kernel_choice). The programs use it for their --drag, --mixing-length and --kernel flags.
///
/// Each call pays a branch on the choice; the policies' results are unchanged, so a run gives the
/// bits of the Model with that policy compiled in, grains and fluid (the Gaussian kernel's
/// contact stress to round-off: SelectableKernel::segment); tests/simulation/test_selectable.cpp.
/// SelectableDrag is a PackedDragClosure, so the fluid forces keep their per-cell hindrance and
/// SIMD lanes: with the paper's choices a period runs at 0.98–0.99 of Simulation<PaperModel>'s
/// speed (bench_coupled's selectable_dispatch, docs/performance.md).
/// A Model of one's own policy stays the way to add one.

#include <bedload/averaging/gaussian_kernel.hpp>
#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/coupling/discrete_random_walk.hpp>
#include <bedload/drag/concepts.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/drag/di_felice.hpp>
#include <bedload/drag/schiller_naumann.hpp>
#include <bedload/drag/stokes.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <bedload/fluid/prandtl.hpp>
#include <bedload/model.hpp>
#include <bedload/simulation_choices.hpp>
#include <cstddef>
#include <span>
#include <type_traits>
#include <variant>

BEDLOAD_SIMD_KERNELS_BEGIN

namespace bedload {

namespace drag {

/// \brief The drag closure SimulationConfig::drag_choice names (a DragClosure).
struct SelectableDrag {
  /// \brief The closure.
  std::variant<DallavalleRichardsonZaki, DiFelice, SchillerNaumann, Stokes> closure;

  /// \brief The closure \p c names, from the configuration as that closure reads it.
  template <class Config>
  [[nodiscard]] static SelectableDrag from_config(const Config& c) {
    switch (c.drag_choice) {
      case DragChoice::di_felice:
        return {DiFelice::from_config(c)};
      case DragChoice::schiller_naumann:
        return {SchillerNaumann::from_config(c)};
      case DragChoice::stokes:
        return {Stokes::from_config(c)};
      case DragChoice::dallavalle_richardson_zaki:
        break;
    }
    return {DallavalleRichardsonZaki::from_config(c)};
  }
  /// \brief The closure's own checks.
  void validate() const {
    std::visit([](const auto& d) { d.validate(); }, closure);
  }
  /// \brief The closure's C_D.
  [[nodiscard]] double drag_coefficient(double re, double phi) const noexcept {
    return std::visit([&](const auto& d) noexcept { return d.drag_coefficient(re, phi); }, closure);
  }
  /// \brief What FluidForces evaluates once per fluid cell (a SeparableDragClosure): the
  /// closure's hindrance h(φ) where it has one, else φ itself, which drag_coefficient_hindered()
  /// then hands to the closure's own C_D(Re, φ). Either way C_D has the closure's bits, and the
  /// power function of φ is taken per cell, not per grain.
  [[nodiscard]] double hindrance(double phi) const noexcept {
    return std::visit(
        [&](const auto& d) noexcept -> double {
          if constexpr (SeparableDragClosure<std::decay_t<decltype(d)>>) {
            return d.hindrance(phi);
          } else {
            return phi;
          }
        },
        closure);
  }
  /// \brief C_D at \p re for \p h = hindrance(φ): for one grain (T = double) or for a pack of
  /// grains (T = simd::Pack; a PackedDragClosure), in the closure's own lanes where it has them
  /// (the paper's, Stokes), else lane by lane; the same bits either way.
  template <class T>
  [[nodiscard, gnu::always_inline]] T drag_coefficient_hindered(T re, T h) const noexcept {
    // A switch, not std::visit's table of calls: the pack kernels must inline into the
    // dispatched function of their target.
    switch (closure.index()) {
      case 1:
        return hindered(*std::get_if<1>(&closure), re, h);
      case 2:
        return hindered(*std::get_if<2>(&closure), re, h);
      case 3:
        return hindered(*std::get_if<3>(&closure), re, h);
      default:
        return hindered(*std::get_if<0>(&closure), re, h);
    }
  }

 private:
  template <class D, class T>
  [[gnu::always_inline]] static T hindered(const D& d, T re, T h) noexcept {
    if constexpr (std::is_same_v<T, double>) {
      if constexpr (SeparableDragClosure<D>) {
        return d.drag_coefficient_hindered(re, h);
      } else {
        return d.drag_coefficient(re, h);
      }
    } else if constexpr (PackedDragClosure<D>) {
      return d.drag_coefficient_hindered(re, h);
    } else {
      T out = re;
      for (std::size_t k = 0; k < simd::width_of<T>; ++k)
        out[k] = hindered(d, double(re[k]), double(h[k]));
      return out;
    }
  }
};

}  // namespace drag

namespace fluid {

/// \brief The mixing length SimulationConfig::mixing_length_choice names (a MixingLength).
struct SelectableMixingLength {
  /// \brief The model.
  std::variant<LiSawamoto, Prandtl, Laminar> model;

  /// \brief The model \p c names. Refuses velocity fluctuations with the laminar column, which
  /// has no Reynolds stress for them to follow.
  template <class Config>
  [[nodiscard]] static SelectableMixingLength from_config(const Config& c) {
    switch (c.mixing_length_choice) {
      case MixingLengthChoice::prandtl:
        return {Prandtl::from_config(c)};
      case MixingLengthChoice::laminar:
        if (c.fluctuations != coupling::Fluctuations::none) {
          throw_parameter_error("fluctuations", static_cast<double>(c.fluctuations),
                                "none (0) with the laminar mixing length: the fluctuations follow "
                                "the Reynolds stress, and a laminar column has none");
        }
        return {Laminar::from_config(c)};
      case MixingLengthChoice::li_sawamoto:
        break;
    }
    return {LiSawamoto::from_config(c)};
  }
  /// \brief The model's own checks.
  void validate() const {
    std::visit([](const auto& m) { m.validate(); }, model);
  }
  /// \brief The model's mixing length at the faces.
  void lengths(double dz, double height, std::span<const double> phi,
               std::span<double> faces) const noexcept {
    std::visit([&](const auto& m) noexcept { m.lengths(dz, height, phi, faces); }, model);
  }
};

}  // namespace fluid

namespace averaging {

/// \brief The averaging kernel SimulationConfig::kernel_choice names (an AveragingKernel).
struct SelectableKernel {
  /// \brief The kernel.
  std::variant<Slab, Gaussian> kernel;

  /// \brief The kernel \p c names.
  template <class Config>
  [[nodiscard]] static SelectableKernel from_config(const Config& c) {
    if (c.kernel_choice == KernelChoice::gaussian) return {Gaussian::from_config(c)};
    return {Slab::from_config(c)};
  }
  /// \brief The kernel's own checks.
  void validate() const {
    std::visit([](const auto& k) { k.validate(); }, kernel);
  }
  /// \brief The kernel's reach for a grain of radius \p r, m.
  [[nodiscard]] double reach(double r) const noexcept {
    return std::visit([&](const auto& k) noexcept { return k.reach(r); }, kernel);
  }
  /// \brief The kernel's volume of the grain in [\p lo, \p hi), m³.
  [[nodiscard]] double volume(double zc, double r, double lo, double hi) const noexcept {
    return std::visit([&](const auto& k) noexcept { return k.volume(zc, r, lo, hi); }, kernel);
  }
  /// \brief The kernel's volume of the grain below the plane \p z, m³ (both kernels have one: the
  /// sampler's cumulative path, the same bits as each kernel's own).
  [[nodiscard]] double volume_below(double zc, double r, double z) const noexcept {
    return std::visit([&](const auto& k) noexcept { return k.volume_below(zc, r, z); }, kernel);
  }
  /// \brief The kernel's share of a branch vector in [\p lo, \p hi). The sampler shares branch
  /// vectors slab by slab with it; the Gaussian kernel compiled in takes differences of its
  /// cumulative segment instead, so the contact stress differs from that Model's by round-off
  /// (it feeds nothing back: the grains and the fluid keep their bits).
  [[nodiscard]] double segment(double z1, double z2, double lo, double hi,
                               double r) const noexcept {
    return std::visit([&](const auto& k) noexcept { return k.segment(z1, z2, lo, hi, r); }, kernel);
  }
};

}  // namespace averaging

/// \brief The paper's contact law with the drag, mixing length and kernel the configuration
/// names (drag_choice, mixing_length_choice, kernel_choice): the Model of bedload_rheometer's
/// --drag, --mixing-length and --kernel.
using SelectableModel = Model<contact::LinearSpringDashpot, drag::SelectableDrag,
                              fluid::SelectableMixingLength, averaging::SelectableKernel>;

}  // namespace bedload

BEDLOAD_SIMD_KERNELS_END
