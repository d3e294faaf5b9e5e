#pragma once
/// \file
/// \brief How a Simulation checks its Model bundle: the slots, one message per missing
/// requirement, and the policies' `from_config` customisation point.

#include <bedload/averaging/concepts.hpp>
#include <bedload/contact/concepts.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/coupling/concepts.hpp>
#include <bedload/drag/concepts.hpp>
#include <bedload/fluid/concepts.hpp>
#include <bedload/model.hpp>
#include <bedload/simulation_config.hpp>
#include <concepts>
#include <span>
#include <type_traits>

namespace bedload {

/// \brief A policy that reads its own parameters from a configuration: `P::from_config(c)`
/// returns a P for a `const Config& c`. Every slot of a Simulation's bundle must be one, so a
/// configuration is never silently ignored.
template <class P, class Config = SimulationConfig>
concept ConfigurablePolicy = requires(const Config& c) {
  { P::from_config(c) } -> std::same_as<P>;
};

namespace detail {

// The slots of a bundle: only a Model has them (model.hpp says why).
template <class M>
struct Slots {
  static constexpr bool bundle = false;
  using contact_law = contact::LinearSpringDashpot;
  using drag = PaperModel::drag;
  using mixing_length = PaperModel::mixing_length;
  using kernel = PaperModel::kernel;
  using fluctuations = PaperModel::fluctuations;
};
template <class C, class D, class L, class K, class F>
struct Slots<Model<C, D, L, K, F>> {
  static constexpr bool bundle = true;
  using contact_law = C;
  using drag = D;
  using mixing_length = L;
  using kernel = K;
  using fluctuations = F;
};

template <class L>
concept has_history = requires {
  typename L::history_type;
}
&&std::default_initializable<typename L::history_type>;
template <class L>
concept has_force = requires(const L& law, const contact::ContactGeometry& g,
                             typename L::history_type& h, double dt) {
  { law.force(g, h, dt) }
  noexcept->std::same_as<contact::ContactForce>;
};
template <class L>
concept has_contact_time = requires(const L& law, double m) {
  { law.contact_time(m) } -> std::convertible_to<double>;
};
template <class L>
concept has_stable_step = requires(const L& law, double m) {
  { law.max_stable_time_step(m) } -> std::convertible_to<double>;
};
template <class P>
concept has_validate = requires(const P& p) {
  p.validate();
};
template <class D>
concept has_drag_coefficient = requires(const D& drag, double re, double phi) {
  { drag.drag_coefficient(re, phi) }
  noexcept->std::convertible_to<double>;
};
template <class M>
concept has_lengths = requires(const M& model, double dz, double h, std::span<const double> phi,
                               std::span<double> faces) {
  { model.lengths(dz, h, phi, faces) }
  noexcept;
};
template <class K>
concept has_reach = requires(const K& kernel, double r) {
  { kernel.reach(r) }
  noexcept->std::convertible_to<double>;
};
template <class K>
concept has_volume = requires(const K& kernel, double z, double r, double lo, double hi) {
  { kernel.volume(z, r, lo, hi) }
  noexcept->std::convertible_to<double>;
};
template <class K>
concept has_segment = requires(const K& kernel, double z, double r, double lo, double hi) {
  { kernel.segment(z, z, lo, hi, r) }
  noexcept->std::convertible_to<double>;
};

// What each slot must be: its concept, and built from a configuration.
template <class L>
concept LawSlot = ContactLaw<L> && ConfigurablePolicy<L>;
template <class D>
concept DragSlot = DragClosure<D> && ConfigurablePolicy<D>;
template <class X>
concept MixingSlot = MixingLength<X> && ConfigurablePolicy<X>;
template <class K>
concept KernelSlot = AveragingKernel<K> && ConfigurablePolicy<K>;
template <class F>
concept FluctuationSlot = coupling::VelocityFluctuations<F> && ConfigurablePolicy<F>;

// The checks of a bundle, each requirement with its own message, and the slots' types: a slot
// that fails is replaced by the paper's policy, so that the failed assertion is the only error.
template <class M>
struct CheckedModel {
  using S = Slots<M>;
  static constexpr bool bundle = S::bundle;
  static_assert(bundle,
                "a Simulation's model must be a bedload::Model<contact law, drag, mixing length, "
                "kernel[, fluctuations]>; change a slot with PaperModel::with_contact_law<L>, "
                "with_drag<D>, with_mixing_length<M>, with_kernel<K> or with_fluctuations<F> (a "
                "derived struct could hide a misspelled slot)");

  using L = typename S::contact_law;
  static_assert(!bundle || std::copy_constructible<L>,
                "Model::contact_law must be copy-constructible (bedload::ContactLaw)");
  static_assert(!bundle || has_history<L>,
                "Model::contact_law needs a default-constructible history_type, the per-contact "
                "memory (bedload::ContactLaw, docs/policies.md)");
  static_assert(!bundle || !has_history<L> || has_force<L>,
                "Model::contact_law needs a noexcept force(ContactGeometry, history_type&, dt) "
                "returning contact::ContactForce (bedload::ContactLaw, docs/policies.md)");
  static_assert(!bundle || has_contact_time<L>,
                "Model::contact_law needs contact_time(m_eff), the duration of a binary "
                "collision in s (bedload::ContactLaw, docs/policies.md)");
  static_assert(!bundle || has_stable_step<L>,
                "Model::contact_law needs max_stable_time_step(m_eff) in s (bedload::ContactLaw, "
                "docs/policies.md)");
  static_assert(!bundle || ConfigurablePolicy<L>,
                "Model::contact_law needs a static from_config(const SimulationConfig&) returning "
                "the law (bedload::ConfigurablePolicy, docs/policies.md)");

  using D = typename S::drag;
  static_assert(!bundle || std::copy_constructible<D>,
                "Model::drag must be copy-constructible (bedload::DragClosure)");
  static_assert(!bundle || has_drag_coefficient<D>,
                "Model::drag must satisfy bedload::DragClosure: it needs a noexcept "
                "drag_coefficient(Re, phi) (docs/policies.md)");
  static_assert(!bundle || has_validate<D>,
                "Model::drag must satisfy bedload::DragClosure: it needs validate(), throwing "
                "ParameterError for bad parameters (docs/policies.md)");
  static_assert(!bundle || ConfigurablePolicy<D>,
                "Model::drag needs a static from_config(const SimulationConfig&) returning the "
                "closure (bedload::ConfigurablePolicy, docs/policies.md)");

  using X = typename S::mixing_length;
  static_assert(!bundle || std::copy_constructible<X>,
                "Model::mixing_length must be copy-constructible (bedload::MixingLength)");
  static_assert(!bundle || has_lengths<X>,
                "Model::mixing_length must satisfy bedload::MixingLength: it needs a noexcept "
                "lengths(dz, h, phi, faces) (docs/policies.md)");
  static_assert(!bundle || has_validate<X>,
                "Model::mixing_length must satisfy bedload::MixingLength: it needs validate() "
                "(docs/policies.md)");
  static_assert(!bundle || ConfigurablePolicy<X>,
                "Model::mixing_length needs a static from_config(const SimulationConfig&) "
                "returning the model (bedload::ConfigurablePolicy, docs/policies.md)");

  using K = typename S::kernel;
  static_assert(!bundle || std::copy_constructible<K>,
                "Model::kernel must be copy-constructible (bedload::AveragingKernel)");
  static_assert(!bundle || has_reach<K>,
                "Model::kernel must satisfy bedload::AveragingKernel: it needs a noexcept "
                "reach(r) (docs/policies.md)");
  static_assert(!bundle || has_volume<K>,
                "Model::kernel must satisfy bedload::AveragingKernel: it needs a noexcept "
                "volume(z, r, lo, hi) (docs/policies.md)");
  static_assert(!bundle || has_segment<K>,
                "Model::kernel must satisfy bedload::AveragingKernel: it needs a noexcept "
                "segment(za, zb, lo, hi, r) (docs/policies.md)");
  static_assert(!bundle || has_validate<K>,
                "Model::kernel must satisfy bedload::AveragingKernel: it needs validate() "
                "(docs/policies.md)");
  static_assert(!bundle || ConfigurablePolicy<K>,
                "Model::kernel needs a static from_config(const SimulationConfig&) returning the "
                "kernel (bedload::ConfigurablePolicy, docs/policies.md)");

  using F = typename S::fluctuations;
  static_assert(!bundle || coupling::VelocityFluctuations<F>,
                "Model::fluctuations must satisfy bedload::coupling::VelocityFluctuations: it "
                "needs noexcept active() and by_id() (a dem::Vec3Array), update(FlowState, "
                "ParticleStore) and validate() (docs/policies.md)");
  static_assert(!bundle || ConfigurablePolicy<F>,
                "Model::fluctuations needs a static from_config(const SimulationConfig&) "
                "returning the model (bedload::ConfigurablePolicy, docs/policies.md)");

  static constexpr bool law_ok = bundle && LawSlot<L>;
  static constexpr bool drag_ok = bundle && DragSlot<D>;
  static constexpr bool mixing_ok = bundle && MixingSlot<X>;
  static constexpr bool kernel_ok = bundle && KernelSlot<K>;
  static constexpr bool fluctuations_ok = bundle && FluctuationSlot<F>;

  using contact_law = std::conditional_t<law_ok, L, contact::LinearSpringDashpot>;
  using drag = std::conditional_t<drag_ok, D, PaperModel::drag>;
  using mixing_length = std::conditional_t<mixing_ok, X, PaperModel::mixing_length>;
  using kernel = std::conditional_t<kernel_ok, K, PaperModel::kernel>;
  using fluctuations = std::conditional_t<fluctuations_ok, F, PaperModel::fluctuations>;
};

}  // namespace detail

/// \brief A bundle a Simulation accepts: a Model whose five slots satisfy their concepts and
/// read their parameters from a SimulationConfig.
template <class M>
concept ModelBundle = detail::Slots<M>::bundle && detail::LawSlot<typename M::contact_law> &&
    detail::DragSlot<typename M::drag> && detail::MixingSlot<typename M::mixing_length> &&
    detail::KernelSlot<typename M::kernel> && detail::FluctuationSlot<typename M::fluctuations>;

}  // namespace bedload
