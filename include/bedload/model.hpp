#pragma once
/// \file
/// \brief The policy bundle a Simulation is specialised on, the paper's model and the
/// Hertz–Mindlin variant.

#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/contact/hertz.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/stokes_restitution.hpp>
#include <bedload/coupling/discrete_random_walk.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <type_traits>

namespace bedload {

/// \brief A bundle of the five policies: contact law, drag closure, mixing length, averaging
/// kernel and the turbulent velocity fluctuations the grains feel (by default
/// coupling::DiscreteRandomWalk, off unless the configuration's `fluctuations` turns it on).
/// Change a slot with the alias templates, which name the slot they change:
/// `using MyModel = bedload::PaperModel::with_drag<MyDrag>;`
///
/// A Simulation accepts only a Model (not a type derived from one), so that a misspelled slot
/// (`using drag_closure = MyDrag;` in a derived struct) cannot silently leave the paper's drag.
template <class ContactLawT, class DragT, class MixingLengthT, class KernelT,
          class FluctuationsT = coupling::DiscreteRandomWalk>
struct Model {
  /// \brief The contact law (a ContactLaw).
  using contact_law = ContactLawT;
  /// \brief The drag closure (a DragClosure).
  using drag = DragT;
  /// \brief The mixing-length model (a MixingLength).
  using mixing_length = MixingLengthT;
  /// \brief The averaging kernel (an AveragingKernel).
  using kernel = KernelT;
  /// \brief The velocity fluctuations (a coupling::VelocityFluctuations).
  using fluctuations = FluctuationsT;

  /// \brief This bundle with the contact law \p L.
  template <class L>
  using with_contact_law = Model<L, DragT, MixingLengthT, KernelT, FluctuationsT>;
  /// \brief This bundle with the drag closure \p D.
  template <class D>
  using with_drag = Model<ContactLawT, D, MixingLengthT, KernelT, FluctuationsT>;
  /// \brief This bundle with the mixing length \p M.
  template <class M>
  using with_mixing_length = Model<ContactLawT, DragT, M, KernelT, FluctuationsT>;
  /// \brief This bundle with the averaging kernel \p K.
  template <class K>
  using with_kernel = Model<ContactLawT, DragT, MixingLengthT, K, FluctuationsT>;
  /// \brief This bundle with the velocity fluctuations \p F.
  template <class F>
  using with_fluctuations = Model<ContactLawT, DragT, MixingLengthT, KernelT, F>;
};

/// \brief Whether \p M is a Model (and not a type derived from one).
template <class M>
inline constexpr bool is_model_v = false;
/// \brief A Model is one.
template <class C, class D, class L, class K, class F>
inline constexpr bool is_model_v<Model<C, D, L, K, F>> = true;

/// \brief The paper's model: linear spring-dashpot contacts with Coulomb friction, the
/// Dallavalle/Richardson-Zaki drag (Eq. 7), Li & Sawamoto's mixing length (Eq. 5) and Jackson's
/// step kernel.
using PaperModel = Model<contact::LinearSpringDashpot, drag::DallavalleRichardsonZaki,
                         fluid::LiSawamoto, averaging::Slab>;

/// \brief The paper's model with Hertz–Mindlin contacts (contact::HertzMindlin); its
/// configuration sets `contact_model = contact::ContactModel::hertz_mindlin`.
using HertzMindlinModel = PaperModel::with_contact_law<contact::HertzMindlin>;

/// \brief The paper's model with the lubrication film between grains about to touch or just
/// parted (contact::LubricatedSpringDashpot); its configuration sets
/// `lubrication = contact::LubricationModel::film`.
using LubricatedModel = PaperModel::with_contact_law<contact::LubricatedSpringDashpot>;

/// \brief The paper's model with each collision's restitution from its Stokes number,
/// e_dry f(St) (contact::StokesSpringDashpot); its configuration sets
/// `lubrication = contact::LubricationModel::stokes_restitution`.
using StokesRestitutionModel = PaperModel::with_contact_law<contact::StokesSpringDashpot>;

}  // namespace bedload
