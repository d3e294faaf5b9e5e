#pragma once
/// \file
/// \brief Snapshots of the recorded contacts for ParaView: the force network and the grains
/// with their contact stress, from the contacts a Simulation recorded
/// (Simulation::record_contacts_at_period_end(), Simulation::contacts()).

#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/grain_stress.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/io/vtk.hpp>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace bedload::io {

/// \brief The force network of \p contacts (recorded on the step that left \p grains as they
/// are) as line cells: io::contact_lines() of each record's pair, branch and force.
inline VtkPolyData contact_network(const dem::ParticleStore& grains,
                                   const averaging::ContactRecorder& contacts, double time,
                                   std::uint64_t seed) {
  const auto& records = contacts.records();
  std::vector<std::size_t> first(records.size()), second(records.size());
  std::vector<Eigen::Vector3d> branch(records.size()), force(records.size());
  for (std::size_t c = 0; c < records.size(); ++c) {
    first[c] = contacts.pairs()[c][0];
    second[c] = contacts.pairs()[c][1];
    branch[c] = records[c].branch;
    force[c] = records[c].force;
  }
  return contact_lines(grains, first, second, branch, force, time, seed);
}

/// \brief The grains as grain_snapshot() gives them, with the point tensor "stress":
/// averaging::grain_contact_stress() of \p contacts.
inline VtkPolyData grain_snapshot(const dem::ParticleStore& grains,
                                  const averaging::ContactRecorder& contacts, double time,
                                  std::uint64_t seed) {
  const auto stress = averaging::grain_contact_stress(grains, contacts);
  return grain_snapshot(grains, time, seed, stress);
}

}  // namespace bedload::io
