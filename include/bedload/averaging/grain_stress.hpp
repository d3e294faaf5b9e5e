#pragma once
/// \file
/// \brief The contact stress of each grain (Love–Weber): the per-grain counterpart of the slab
/// average of Eq. 10, for snapshots and for analyses at the grain scale.

#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cstddef>
#include <string>
#include <vector>

namespace bedload::averaging {

/// \brief The contact stress inside each grain of \p grains, Pa, from the contacts \p contacts
/// recorded on the step that left the grains as they are.
///
/// Each contact's moment f ⊗ b (f the force on grain 2, b the branch from grain 1 to grain 2)
/// is shared between its two grains in proportion to their radii, the part of the branch on
/// each side of the contact point, and divided by the grain's volume:
/// σ_i = −Σ_c (R_i / (R_1 + R_2)) f_c ⊗ b_c / V_i. The sign is Profile's, negative in
/// compression. The shares sum to 1, so Σ_i V_i σ_i = −Σ_c f_c ⊗ b_c: the volume integral of
/// the slab-averaged contact stress (ProfileSampler::sample()) over a grid holding every
/// contact. The kinetic part of the stress is a property of a slab, not of a grain, and is not
/// included. Throws Error when a recorded pair names a grain \p grains does not hold.
inline std::vector<Tensor> grain_contact_stress(const dem::ParticleStore& grains,
                                                const ContactRecorder& contacts) {
  const std::size_t n = grains.size();
  std::vector<Tensor> sigma(n, Tensor::Zero());
  const auto& records = contacts.records();
  const auto& pairs = contacts.pairs();
  for (std::size_t r = 0; r < records.size(); ++r) {
    const auto [a, b] = pairs[r];
    if (a >= n || b >= n) {
      throw Error("bedload: a recorded contact names grain " + std::to_string(a >= n ? a : b) +
                  " of " + std::to_string(n) + " (record the contacts on these grains)");
    }
    const Tensor fb = records[r].force * records[r].branch.transpose();
    const double ra = grains.radius[a];
    const double rb = grains.radius[b];
    sigma[a] -= (ra / (ra + rb) / constants::sphere_volume(ra)) * fb;
    sigma[b] -= (rb / (ra + rb) / constants::sphere_volume(rb)) * fb;
  }
  return sigma;
}

}  // namespace bedload::averaging
