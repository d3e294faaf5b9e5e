#pragma once
/// \file
/// \brief Records the contacts of one DEM step for the stress average (Eq. 10).

#include <array>
#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/types.hpp>
#include <bedload/dem/grain_sizes.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace bedload::averaging {

/// \brief One touching pair as the stress needs it.
struct ContactRecord {
  /// \brief Height of the centre of grain 1, m.
  double z1;
  /// \brief Mean radius of the pair, m.
  double radius;
  /// \brief Force applied by grain 1 on grain 2, N.
  Vec3 force;
  /// \brief Branch vector from the centre of grain 1 to (the periodic image of) grain 2, m.
  Vec3 branch;
};

/// \brief A contact visitor for dem::System::step(): pass it on the steps to be averaged, then
/// hand it to ProfileSampler::sample(). It keeps the contacts of the last step it saw, with the
/// indices of each contact's two grains (valid until the next step, which may reorder them).
class ContactRecorder {
 public:
  /// \brief Remember the grains, to read their heights and radii.
  explicit ContactRecorder(const dem::ParticleStore& grains) : m_grains(&grains) {}

  /// \brief Also record the size classes of each contact's two grains (\p classes kept by
  /// pointer; null: not), for ProfileSampler::sample_class().
  void set_classes(const dem::SizeClasses* classes) noexcept { m_classes = classes; }

  /// \brief Forget the recorded contacts (call before the step to record).
  void clear() noexcept {
    m_records.clear();
    m_pairs.clear();
    m_labels.clear();
  }

  /// \brief The visitor: grains \p i and \p j, branch from i to j, force on i.
  void operator()(std::size_t i, std::size_t j, const Vec3& branch,
                  const contact::ContactForce& c) {
    if (c.normal_force <= 0.0 && c.force.squaredNorm() == 0.0) return;
    m_records.push_back({m_grains->position.z[i], 0.5 * (m_grains->radius[i] + m_grains->radius[j]),
                         -c.force, branch});
    m_pairs.push_back({i, j});
    if (m_classes) {
      const dem::ParticleStore& g = *m_grains;
      m_labels.push_back({m_classes->label(g.radius[i], g.fixed[i] != 0),
                          m_classes->label(g.radius[j], g.fixed[j] != 0)});
    }
  }

  /// \brief The contacts recorded.
  [[nodiscard]] const std::vector<ContactRecord>& records() const noexcept { return m_records; }
  /// \brief The indices in the grains of each record's grain 1 and grain 2.
  [[nodiscard]] const std::vector<std::array<std::size_t, 2>>& pairs() const noexcept {
    return m_pairs;
  }
  /// \brief The size-class labels (dem::SizeClasses::label) of each record's two grains, when
  /// set_classes() was given classes; else empty.
  [[nodiscard]] const std::vector<std::array<std::uint8_t, 2>>& labels() const noexcept {
    return m_labels;
  }

 private:
  const dem::ParticleStore* m_grains;
  const dem::SizeClasses* m_classes = nullptr;
  std::vector<ContactRecord> m_records;
  std::vector<std::array<std::size_t, 2>> m_pairs;
  std::vector<std::array<std::uint8_t, 2>> m_labels;
};

}  // namespace bedload::averaging
