#pragma once
/// \file
/// \brief The policy bundle a Simulation is specialised on, and the paper's model.

#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/concepts.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/fluid/li_sawamoto.hpp>

namespace bedload {

/// \brief A bundle of the four policies: contact law, drag closure, mixing length, averaging
/// kernel. Change one slot by deriving:
/// `struct MyModel : bedload::PaperModel { using drag = MyDrag; };`
template <class ContactLawT, class DragT, class MixingLengthT, class KernelT>
struct Model {
  /// \brief The contact law (a ContactLaw).
  using contact_law = ContactLawT;
  /// \brief The drag closure (a DragClosure).
  using drag = DragT;
  /// \brief The mixing-length model (a MixingLength).
  using mixing_length = MixingLengthT;
  /// \brief The averaging kernel (an AveragingKernel).
  using kernel = KernelT;
};

/// \brief The paper's model: linear spring-dashpot contacts with Coulomb friction, the
/// Dallavalle/Richardson-Zaki drag (Eq. 7), Li & Sawamoto's mixing length (Eq. 5) and Jackson's
/// step kernel.
struct PaperModel : Model<contact::LinearSpringDashpot, drag::DallavalleRichardsonZaki,
                          fluid::LiSawamoto, averaging::Slab> {};

/// \brief A bundle whose four slots satisfy their concepts.
template <class M>
concept ModelBundle = ContactLaw<typename M::contact_law> && DragClosure<typename M::drag> &&
    MixingLength<typename M::mixing_length> && AveragingKernel<typename M::kernel>;

}  // namespace bedload
