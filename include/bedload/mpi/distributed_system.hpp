#pragma once
/// \file
/// \brief The grain phase cut into slabs along x, one per MPI rank: ghosts, migration with the
/// contact histories, the periodic wrap across ranks, and forces summed in an order that does not
/// depend on the decomposition, so that any number of ranks and threads gives the same bits.

#include <algorithm>
#include <bedload/contact/concepts.hpp>
#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/exact_sum.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/integrator.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/io/binary.hpp>
#include <bedload/mpi/communicator.hpp>
#include <bedload/mpi/decomposition.hpp>
#include <bedload/mpi/grain_records.hpp>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

namespace bedload::mpi {

/// \brief The numerical parameters of a DistributedSystem.
struct DistributedParameters {
  /// \brief DEM time step, s (> 0, at most the contacts' stability limit).
  double time_step = 0.0;
  /// \brief Verlet skin, m (0: a fifth of the largest radius, as dem::System).
  double skin = 0.0;
  /// \brief Numerical damping λ ∈ [0, 1) (as dem::SystemParameters::local_damping).
  double local_damping = 0.0;
  /// \brief Neighbor-list builds between two re-balancings of the cut by the measured cost of
  /// each rank's grains (0: the cut balanced by grain count at the start is kept).
  std::size_t rebalance_interval = 0;
  /// \brief Whether the first cut gives each rank an equal share of the grains (else equal
  /// slabs).
  bool balance_grains = true;
};

/// \brief No force beyond the contacts and gravity.
struct NoExternalForce {
  /// \brief Adds nothing.
  void operator()(dem::ParticleStore& /*grains*/, std::size_t /*owned*/) const noexcept {}
};

/// \brief Spheres with contacts and gravity in a box periodic in x and y, cut into one slab along
/// x per rank of a Communicator, advanced by velocity Verlet as dem::System.
///
/// Each rank holds the grains of its slab (grains()[0 … owned_count())) followed by ghosts: the
/// grains of the neighbouring slabs within ghost_range() of its edges, and copies through the
/// periodic images in x and y, each a raw position plus the image shift it is seen through.
/// The ghosts' positions and velocities are exchanged at every step; at each neighbor-list
/// build (when some grain moved more than half the skin, decided by all ranks together) the
/// grains are wrapped into the box, the grains that left a slab move to their new rank with the
/// histories of their contacts, the ghosts are chosen anew and the pairs listed.
///
/// The same bits for any number of ranks and threads: a pair's force is computed from the
/// grain with the smaller id to the other, from a separation taken as (x_b + s l_x) − x_a with
/// s the image shift of b seen from a, so its bits do not depend on where it is computed; a pair
/// between two ranks is computed on both, with the same inputs and so the same history; and each
/// grain adds its contacts in the order of its partners' ids. The sum order of dem::System
/// follows its spatial sort instead, which a decomposition cannot reproduce, so the two agree in
/// their physics and not in their last bits.
template <ContactLaw Law>
class DistributedSystem {
 public:
  /// \brief The contact law's per-contact memory.
  using History = typename Law::history_type;

  /// \brief Build from the grains this rank is handed, \p grains (any share: every rank's
  /// grains together are the bed, each grain once); they are sent to the ranks whose slabs hold
  /// them. Collective over \p comm. Throws ParameterError (on every rank) for a time step above
  /// the stability limit, a box shorter than twice the interaction range, side walls, repeated
  /// ids, or more ranks than the bed has slabs of ghost_range().
  DistributedSystem(Communicator comm, dem::ParticleStore grains, const dem::Domain& domain,
                    const Law& law, const DistributedParameters& parameters)
      : m_comm(std::move(comm)),
        m_domain(checked(domain, parameters)),
        m_law(law),
        m_parameters(parameters),
        m_decomposition(1.0, 1, 1.0) {
    m_dt = parameters.time_step;
    m_p = std::move(grains);
    m_owned = m_p.size();
    m_total = static_cast<std::size_t>(m_comm.sum(static_cast<std::int64_t>(m_owned)));
    if (m_total == 0) throw_parameter_error("particle_count", 0, ">= 1");
    m_max_radius = m_comm.max(m_p.max_radius());
    m_skin = parameters.skin > 0.0 ? parameters.skin : 0.2 * m_max_radius;
    if constexpr (acts_across_gaps_v<Law>) {
      m_reach = m_law.interaction_gap(m_max_radius, m_max_radius);
    }
    const double range = 2.0 * m_max_radius + m_skin + m_reach;
    const std::string periodic_range = ">= 2 x interaction range (2 r_max + skin" +
                                       std::string(m_reach > 0.0 ? " + the film's reach" : "") +
                                       ") = " + bedload::detail::format_value(2.0 * range) + " m";
    if (domain.length_x() < 2.0 * range)
      throw_parameter_error("length_x", domain.length_x(), periodic_range);
    if (domain.length_y() < 2.0 * range)
      throw_parameter_error("length_y", domain.length_y(), periodic_range);
    m_ghost_range = 2.0 * m_max_radius + m_reach + 3.0 * m_skin;
    m_decomposition = Decomposition(domain.length_x(), m_comm.size(), m_ghost_range);
    check_unique_ids();
    check_time_step();
    m_reference.assign(m_owned, Vec3::Zero());
    m_carried[0].assign(m_owned, 0.0);
    m_carried[1].assign(m_owned, 0.0);
    // The first cut balances the grain count; the bed is then laid out as any build does.
    wrap_owned();
    const std::vector<double> histogram = column_histogram(std::vector<double>(m_owned, 1.0));
    if (parameters.balance_grains) balance_by(histogram);
    rebuild(Build::first);
  }

  /// \brief Format version of save_checkpoint()'s files (those of bedload::Simulation have
  /// their own, and either refuses the other's).
  static constexpr std::uint32_t checkpoint_version = 1001;

  /// \brief Restore what save_checkpoint() wrote to \p path, on any number of ranks, for the same
  /// box, time step and skin: the run continues with the bits it would have had. Rank 0 reads
  /// the file and hands each rank its grains and their contacts' histories. Collective; throws
  /// (on every rank) Error for a file that is not such a checkpoint or was written for another
  /// box, time step or skin, and ParameterError naming `ranks` when the bed has fewer slabs of
  /// ghost_range() than ranks.
  DistributedSystem(Communicator comm, const std::filesystem::path& path, const dem::Domain& domain,
                    const Law& law, const DistributedParameters& parameters)
      : m_comm(std::move(comm)),
        m_domain(checked(domain, parameters)),
        m_law(law),
        m_parameters(parameters),
        m_decomposition(1.0, 1, 1.0) {
    m_dt = parameters.time_step;
    std::vector<GrainRecord> all;
    std::vector<HistoryRecord<History>> histories;
    // Scalars: skin, time, steps, builds, forces valid, damping, r_max.
    std::vector<double> head(7, 0.0);
    std::vector<char> failure;
    if (m_comm.rank() == 0) {
      try {
        read_checkpoint(path, all, histories, head);
      } catch (const std::exception& e) {
        const std::string what = e.what();
        failure.assign(what.begin(), what.end());
      }
    }
    m_comm.broadcast(failure);
    if (!failure.empty()) throw Error(std::string(failure.begin(), failure.end()));
    m_comm.broadcast(head);
    m_skin = head[0];
    m_time = head[1];
    m_steps = static_cast<std::size_t>(head[2]);
    m_builds = static_cast<std::size_t>(head[3]);
    m_forces_valid = head[4] != 0.0;
    m_parameters.local_damping = head[5];
    m_max_radius = head[6];
    m_total = static_cast<std::size_t>(m_comm.sum(static_cast<std::int64_t>(all.size())));
    if constexpr (acts_across_gaps_v<Law>) {
      m_reach = m_law.interaction_gap(m_max_radius, m_max_radius);
    }
    m_ghost_range = 2.0 * m_max_radius + m_reach + 3.0 * m_skin;
    m_decomposition = Decomposition(domain.length_x(), m_comm.size(), m_ghost_range);
    // Rank 0 keeps them all for now; the restore build sends each to its slab's rank with the
    // histories of its contacts.
    take_owned(all);
    m_restored_histories = std::move(histories);
    balance_by(column_histogram(std::vector<double>(m_owned, 1.0)));
    rebuild(Build::restore);
  }

  /// \brief Write the whole state to \p path (rank 0 writes; atomically, checksummed): grains by
  /// id with their forces and reference positions, the touching contacts' histories, the clock.
  /// Collective.
  void save_checkpoint(const std::filesystem::path& path) const {
    const std::vector<GrainRecord> all = gather(0);
    const std::vector<HistoryRecord<History>> histories = gather_histories(0);
    std::vector<char> failure;
    if (m_comm.rank() == 0) {
      try {
        io::BinaryWriter w;
        w.put(m_domain.length_x());
        w.put(m_domain.length_y());
        w.put(m_dt);
        w.put(m_skin);
        w.put(m_max_radius);
        w.put(m_time);
        w.put(static_cast<std::uint64_t>(m_steps));
        w.put(static_cast<std::uint64_t>(m_builds));
        w.put(static_cast<std::uint8_t>(m_forces_valid));
        w.put(m_parameters.local_damping);
        w.put(static_cast<std::uint64_t>(sizeof(History)));
        w.put(all);
        w.put_raw(histories);
        w.write_file(path, checkpoint_version);
      } catch (const std::exception& e) {
        const std::string what = e.what();
        failure.assign(what.begin(), what.end());
      }
    }
    m_comm.broadcast(failure);
    if (!failure.empty()) throw Error(std::string(failure.begin(), failure.end()));
  }

  /// \brief Advance one time step. \p external(grains(), owned_count()) may add forces to the
  /// owned grains after the contacts and gravity (fluid forces). Collective.
  template <class External = NoExternalForce>
  void step(External&& external = {}) {
    if (!m_forces_valid) evaluate_forces(external);
    dem::kick_rows(m_p, m_dt, 0, m_owned);
    dem::drift_rows(m_p, m_dt, 0, m_owned);
    m_forces_valid = false;
    const auto start = std::chrono::steady_clock::now();
    const bool due = m_comm.any(moved_beyond_skin());
    if (due) {
      rebuild(Build::step);
    } else {
      exchange_ghost_state();
      m_timings.exchange +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    evaluate_forces(external);
    dem::kick_rows(m_p, m_dt, 0, m_owned);
    m_time += m_dt;
    ++m_steps;
  }

  /// \brief Advance \p count steps.
  template <class External = NoExternalForce>
  void run(std::size_t count, External&& external = {}) {
    for (std::size_t s = 0; s < count; ++s)
      step(external);
  }

  /// \brief This rank's grains (the first owned_count()) and ghosts.
  [[nodiscard]] const dem::ParticleStore& grains() const noexcept { return m_p; }
  /// \brief This rank's grains and ghosts; a caller may change the owned grains' velocities
  /// (then invalidate_forces()).
  [[nodiscard]] dem::ParticleStore& grains() noexcept { return m_p; }
  /// \brief Number of grains this rank owns.
  [[nodiscard]] std::size_t owned_count() const noexcept { return m_owned; }
  /// \brief Number of ghosts this rank holds.
  [[nodiscard]] std::size_t ghost_count() const noexcept { return m_p.size() - m_owned; }
  /// \brief Number of grains on all ranks.
  [[nodiscard]] std::size_t total_count() const noexcept { return m_total; }
  /// \brief The communicator (a duplicate of the user's).
  [[nodiscard]] const Communicator& communicator() const noexcept { return m_comm; }
  /// \brief The current cut.
  [[nodiscard]] const Decomposition& decomposition() const noexcept { return m_decomposition; }
  /// \brief The box.
  [[nodiscard]] const dem::Domain& domain() const noexcept { return m_domain; }
  /// \brief The contact law.
  [[nodiscard]] const Law& law() const noexcept { return m_law; }
  /// \brief Time step, s.
  [[nodiscard]] double time_step() const noexcept { return m_dt; }
  /// \brief Simulated time, s.
  [[nodiscard]] double time() const noexcept { return m_time; }
  /// \brief Steps taken.
  [[nodiscard]] std::size_t steps() const noexcept { return m_steps; }
  /// \brief Neighbor-list builds so far (the first included).
  [[nodiscard]] std::size_t build_count() const noexcept { return m_builds; }
  /// \brief The Verlet skin, m.
  [[nodiscard]] double skin() const noexcept { return m_skin; }
  /// \brief How far from its slab's edges a rank holds ghosts, 2 r_max + reach + 3 skin, m:
  /// the pairs of a build (within r_i + r_j + reach + skin), and after a restore (up to two
  /// skins more, as the grains may lie half a skin outside their slab), have both grains on the
  /// rank. It is also the narrowest slab.
  [[nodiscard]] double ghost_range() const noexcept { return m_ghost_range; }
  /// \brief Number of listed pairs this rank computes.
  [[nodiscard]] std::size_t pair_count() const noexcept { return m_pairs.size(); }
  /// \brief Where this rank's time went, s: the ghosts' exchange of the steps without a list
  /// build (with the collective skin test), the list builds (wrap, migration, ghosts, pairs)
  /// and the force evaluations.
  struct Timings {
    /// \brief Ghost exchange and the skin test's collective.
    double exchange = 0.0;
    /// \brief List builds with their migrations.
    double layout = 0.0;
    /// \brief Force evaluations (pairs, sums, weight, external force).
    double forces = 0.0;
  };
  /// \brief This rank's timings since construction or reset_timings().
  [[nodiscard]] const Timings& timings() const noexcept { return m_timings; }
  /// \brief Start the timings again.
  void reset_timings() noexcept { m_timings = {}; }
  /// \brief Bytes this rank sends per step to refresh its neighbours' ghosts.
  [[nodiscard]] std::size_t ghost_bytes_per_step() const noexcept {
    return (m_send[0].size() + m_send[1].size()) * sizeof(GhostState);
  }

  /// \brief Mark the forces stale, after the caller changed the owned grains' state.
  void invalidate_forces() noexcept { m_forces_valid = false; }
  /// \brief Change the numerical damping λ ∈ [0, 1) (the same on every rank).
  void set_local_damping(double lambda) {
    require_in_range("local_damping", lambda, 0.0, 1.0, Bounds::right_open);
    m_parameters.local_damping = lambda;
  }

  /// \brief Value \p k (0 or 1) of each owned grain, which travels with the grain when it
  /// changes rank and is gathered and checkpointed with it: a caller's per-grain sum (a drag
  /// impulse over a coupling period, say).
  [[nodiscard]] std::vector<double>& carried(std::size_t k) noexcept { return m_carried[k]; }
  /// \brief See carried().
  [[nodiscard]] const std::vector<double>& carried(std::size_t k) const noexcept {
    return m_carried[k];
  }

  /// \brief Call \p visit(a, b, branch, force) for every contact of the last force evaluation
  /// whose grain with the smaller id, a, this rank owns (so each contact once over the ranks):
  /// local indices a and b into grains(), the branch vector from a to the image of b, and the
  /// force on a. The contacts are those that push (positive normal force) or, across a
  /// lubrication film, carry a force.
  template <class Visitor>
  void for_each_contact(Visitor&& visit) const {
    for (std::size_t k = 0; k < m_pairs.size(); ++k) {
      const Pair& q = m_pairs[k];
      if (m_touching[k] == 0 || static_cast<std::size_t>(q.a) >= m_owned) continue;
      const PairForce& c = m_forces[k];
      const Vec3 force(c.force[0], c.force[1], c.force[2]);
      if (m_touching[k] != 2 && force.squaredNorm() == 0.0) continue;
      const auto a = static_cast<std::size_t>(q.a);
      const auto b = static_cast<std::size_t>(q.b);
      const Vec3 branch((m_p.position.x[b] + q.shift_x * m_domain.length_x()) - m_p.position.x[a],
                        (m_p.position.y[b] + q.shift_y * m_domain.length_y()) - m_p.position.y[a],
                        m_p.position.z[b] - m_p.position.z[a]);
      visit(a, b, branch, force);
    }
  }

  /// \brief Kinetic energy of all grains, J (an exact sum: the same on every rank count).
  /// Collective.
  [[nodiscard]] double kinetic_energy() const {
    ExactSums e(1);
    const dem::ParticleStore& p = m_p;
    for (std::size_t i = 0; i < m_owned; ++i) {
      if (p.fixed[i]) continue;
      const double v2 = p.velocity.x[i] * p.velocity.x[i] + p.velocity.y[i] * p.velocity.y[i] +
                        p.velocity.z[i] * p.velocity.z[i];
      const double w2 = p.angular_velocity.x[i] * p.angular_velocity.x[i] +
                        p.angular_velocity.y[i] * p.angular_velocity.y[i] +
                        p.angular_velocity.z[i] * p.angular_velocity.z[i];
      e.add(0, 0.5 * (p.mass[i] * v2 + p.inertia[i] * w2));
    }
    reduce(e);
    return e.value(0);
  }

  /// \brief Replace the exact sums \p sums with their sum over the ranks, on every rank (added
  /// as integers: exact in any order). Collective.
  void reduce(ExactSums& sums) const {
    std::vector<std::int64_t> digits = std::move(sums.digits());
    m_comm.sum_integers(digits);
    sums.set_digits(std::move(digits));
  }

  /// \brief Number of mobile grains on all ranks. Collective.
  [[nodiscard]] std::size_t mobile_count() const {
    std::int64_t mobile = 0;
    for (std::size_t i = 0; i < m_owned; ++i)
      mobile += m_p.fixed[i] ? 0 : 1;
    return static_cast<std::size_t>(m_comm.sum(mobile));
  }

  /// \brief The numerical damping λ.
  [[nodiscard]] double local_damping() const noexcept { return m_parameters.local_damping; }

  /// \brief Throw StateError on every rank if a grain of any rank has a non-finite position,
  /// velocity or angular velocity (naming it on its rank). Collective.
  void check_state() const {
    std::string what;
    for (std::size_t i = 0; i < m_owned && what.empty(); ++i) {
      if (!m_p.position[i].allFinite() || !m_p.velocity[i].allFinite() ||
          !m_p.angular_velocity[i].allFinite()) {
        what = "bedload: grain " + std::to_string(m_p.id[i]) +
               " has a non-finite position or velocity at t = " +
               bedload::detail::format_value(m_time) + " s";
      }
    }
    if (m_comm.any(!what.empty())) {
      throw StateError(what.empty() ? "bedload: a grain on another rank has a non-finite state"
                                    : what);
    }
  }

  /// \brief Number of touching pairs (positive normal force) at the last force evaluation, over
  /// all ranks. Collective.
  [[nodiscard]] std::size_t contact_count() const {
    return static_cast<std::size_t>(m_comm.sum(static_cast<std::int64_t>(m_contacts)));
  }

  /// \brief Every grain's record (position at the end of the last step, velocities, forces…),
  /// ordered by id, on \p root (empty on the other ranks). Collective.
  [[nodiscard]] std::vector<GrainRecord> gather(int root = 0) const {
    std::vector<GrainRecord> mine(m_owned);
    for (std::size_t i = 0; i < m_owned; ++i)
      mine[i] = record_of(i);
    std::vector<GrainRecord> all = m_comm.gather_v(mine, root);
    std::sort(all.begin(), all.end(),
              [](const GrainRecord& a, const GrainRecord& b) { return a.id < b.id; });
    return all;
  }

  /// \brief The histories of every touching contact, ordered by the pair's ids, on \p root
  /// (empty elsewhere); each pair once. Collective.
  [[nodiscard]] std::vector<HistoryRecord<History>> gather_histories(int root = 0) const {
    std::vector<HistoryRecord<History>> mine;
    for (std::size_t k = 0; k < m_pairs.size(); ++k) {
      const Pair& q = m_pairs[k];
      // The pair once: on the rank that owns its first grain.
      if (m_touching[k] == 0 || static_cast<std::size_t>(q.a) >= m_owned) continue;
      mine.push_back(HistoryRecord<History>::make(m_p.id[q.a], m_p.id[q.b], m_history[k]));
    }
    std::vector<HistoryRecord<History>> all = m_comm.gather_v(mine, root);
    std::sort(all.begin(), all.end());
    return all;
  }

 private:
  // A listed pair: local entries a (the grain with the smaller id) and b, and the image shift of
  // b seen from a, in box lengths.
  struct Pair {
    std::int32_t a;
    std::int32_t b;
    std::int8_t shift_x;
    std::int8_t shift_y;
  };
  // What a pair hands its two grains.
  struct PairForce {
    double force[3];     // on a; b gets the opposite
    double torque_a[3];  // on a
    double torque_b[3];  // on b
  };
  enum class Build { first, step, restore };

  void read_checkpoint(const std::filesystem::path& path, std::vector<GrainRecord>& all,
                       std::vector<HistoryRecord<History>>& histories,
                       std::vector<double>& head) const {
    {
      std::ifstream probe(path, std::ios::binary);
      char magic[8] = {};
      std::uint32_t version = 0;
      if (probe.read(magic, 8) && probe.read(reinterpret_cast<char*>(&version), sizeof version) &&
          std::memcmp(magic, io::BinaryWriter::magic, 8) == 0 && version != checkpoint_version) {
        throw Error("bedload: checkpoint '" + path.string() + "' has format version " +
                    std::to_string(version) + ", not a decomposed run's (" +
                    std::to_string(checkpoint_version) +
                    "): a single-process checkpoint cannot restart a decomposed run");
      }
    }
    io::BinaryReader r(path, checkpoint_version);
    double lx = 0.0, ly = 0.0, dt = 0.0, skin = 0.0, max_radius = 0.0, time = 0.0, damping = 0.0;
    std::uint64_t steps = 0, builds = 0, history_bytes = 0;
    std::uint8_t valid = 0;
    r.get(lx);
    r.get(ly);
    r.get(dt);
    r.get(skin);
    r.get(max_radius);
    r.get(time);
    r.get(steps);
    r.get(builds);
    r.get(valid);
    r.get(damping);
    r.get(history_bytes);
    const auto differs = [&](const char* what, double saved, double now) {
      if (saved != now) {
        throw Error("bedload: checkpoint '" + path.string() + "' was written for another " + what +
                    " (" + bedload::detail::format_value(saved) + ", this run " +
                    bedload::detail::format_value(now) + ")");
      }
    };
    differs("length_x", lx, m_domain.length_x());
    differs("length_y", ly, m_domain.length_y());
    differs("time_step", dt, m_dt);
    if (m_parameters.skin > 0.0) differs("skin", skin, m_parameters.skin);
    if (history_bytes != sizeof(History)) {
      throw Error("bedload: checkpoint '" + path.string() +
                  "' was written for another contact law (histories of " +
                  std::to_string(history_bytes) + " bytes, this law's " +
                  std::to_string(sizeof(History)) + ")");
    }
    r.get(all);
    r.get_raw(histories);
    r.finish();
    head = {skin,
            time,
            static_cast<double>(steps),
            static_cast<double>(builds),
            static_cast<double>(valid),
            damping,
            max_radius};
  }

  // Owned grain \p i as a record, with its reference position and carried values.
  [[nodiscard]] GrainRecord record_of(std::size_t i) const {
    GrainRecord g = to_record(m_p, i, m_reference[i]);
    g.carried[0] = m_carried[0][i];
    g.carried[1] = m_carried[1][i];
    return g;
  }

  // Append \p records as the owned grains, in order.
  void take_owned(const std::vector<GrainRecord>& records) {
    m_p = dem::ParticleStore{};
    m_p.reserve(records.size());
    m_reference.resize(records.size());
    m_carried[0].resize(records.size());
    m_carried[1].resize(records.size());
    for (std::size_t i = 0; i < records.size(); ++i) {
      append_record(m_p, records[i]);
      m_reference[i] =
          Vec3(records[i].reference[0], records[i].reference[1], records[i].reference[2]);
      m_carried[0][i] = records[i].carried[0];
      m_carried[1][i] = records[i].carried[1];
    }
    m_owned = records.size();
  }

  // ---- Checks ----

  // \p domain, after the checks of it and of \p parameters that need no grains.
  static const dem::Domain& checked(const dem::Domain& domain, const DistributedParameters& p) {
    require_positive("time_step", p.time_step);
    require_non_negative("skin", p.skin);
    require_in_range("local_damping", p.local_damping, 0.0, 1.0, Bounds::right_open);
    if (!domain.periodic_y()) {
      throw ParameterError("side_walls", "walls",
                           "none: a decomposed run is periodic in y (the side walls are planes "
                           "of dem::System alone)");
    }
    return domain;
  }

  void check_unique_ids() const {
    // Each id goes to rank id mod P, which looks for repeats among those it gets.
    const auto ranks = static_cast<std::size_t>(m_comm.size());
    std::vector<std::vector<std::int64_t>> out(ranks);
    for (std::size_t i = 0; i < m_owned; ++i) {
      const std::int64_t id = m_p.id[i];
      out[static_cast<std::size_t>(
              ((id % static_cast<std::int64_t>(ranks)) + static_cast<std::int64_t>(ranks)) %
              static_cast<std::int64_t>(ranks))]
          .push_back(id);
    }
    std::vector<std::int64_t> ids;
    for (const auto& v : m_comm.all_to_all(out))
      ids.insert(ids.end(), v.begin(), v.end());
    std::sort(ids.begin(), ids.end());
    const auto repeated = std::adjacent_find(ids.begin(), ids.end());
    const double found = repeated != ids.end() ? static_cast<double>(*repeated) : -1.0;
    const double any = m_comm.max(found);
    if (any >= 0.0) throw_parameter_error("id", any, "unique per grain over all ranks");
  }

  void check_time_step() const {
    // The two lightest mobile grains of the whole bed: each rank's two, gathered.
    double light[2] = {std::numeric_limits<double>::infinity(),
                       std::numeric_limits<double>::infinity()};
    for (std::size_t i = 0; i < m_owned; ++i) {
      if (m_p.fixed[i]) continue;
      const double m = m_p.mass[i];
      if (m < light[0]) {
        light[1] = light[0];
        light[0] = m;
      } else if (m < light[1]) {
        light[1] = m;
      }
    }
    std::vector<double> mine{light[0], light[1]};
    std::vector<double> all = m_comm.all_gather_v(mine);
    std::sort(all.begin(), all.end());
    if (!std::isfinite(all[0])) return;  // no mobile grain
    const double pair = std::isfinite(all[1]) ? all[0] * all[1] / (all[0] + all[1]) : all[0];
    const double stable = m_law.max_stable_time_step(pair);
    if (m_dt > stable) {
      throw_parameter_error(
          "time_step", m_dt,
          "(0, " + bedload::detail::format_value(stable) + "] s (the contacts' stability limit)");
    }
  }

  // ---- Layout: wrap, balance, migrate, ghosts, pairs ---------------------------------------

  void wrap_owned() noexcept {
    const double lx = m_domain.length_x();
    const double ly = m_domain.length_y();
    for (std::size_t i = 0; i < m_owned; ++i) {
      m_p.position.x[i] = dem::Domain::wrap_coordinate(m_p.position.x[i], lx);
      m_p.position.y[i] = dem::Domain::wrap_coordinate(m_p.position.y[i], ly);
    }
  }

  // The columns of the cost histogram: about a quarter of the narrowest slab each.
  [[nodiscard]] std::size_t histogram_columns() const noexcept {
    const double columns = std::floor(4.0 * m_domain.length_x() / m_ghost_range);
    return static_cast<std::size_t>(std::clamp(columns, 1.0, 65536.0));
  }

  // The bed's cost per column, the owned grains' \p cost summed on each rank and the ranks'
  // histograms added in rank order, so that every rank has the same one.
  [[nodiscard]] std::vector<double> column_histogram(const std::vector<double>& cost) const {
    const std::size_t columns = histogram_columns();
    const double lx = m_domain.length_x();
    std::vector<double> mine(columns, 0.0);
    for (std::size_t i = 0; i < m_owned; ++i) {
      const double x = dem::Domain::wrap_coordinate(m_p.position.x[i], lx);
      const auto c = std::min(columns - 1, static_cast<std::size_t>(x / lx * columns));
      mine[c] += cost[i];
    }
    const std::vector<double> all = m_comm.all_gather_v(mine);
    std::vector<double> total(columns, 0.0);
    for (std::size_t r = 0; r < static_cast<std::size_t>(m_comm.size()); ++r) {
      for (std::size_t c = 0; c < columns; ++c)
        total[c] += all[r * columns + c];
    }
    return total;
  }

  void balance_by(const std::vector<double>& histogram) { m_decomposition.balance(histogram); }

  // The owner of an owned grain at \p x: its slab, x clamped to the box rather than wrapped (a
  // restored grain may lie half a skin outside the box; its ghosts' shifts assume its own side).
  [[nodiscard]] int owner_of(double x) const noexcept {
    const std::vector<double>& cuts = m_decomposition.cuts();
    const auto at = std::upper_bound(cuts.begin() + 1, cuts.end() - 1, x);
    return static_cast<int>(at - (cuts.begin() + 1));
  }

  // The histories of the touching pairs this rank holds.
  [[nodiscard]] std::vector<HistoryRecord<History>> touching_histories() const {
    std::vector<HistoryRecord<History>> records;
    for (std::size_t k = 0; k < m_pairs.size(); ++k) {
      if (m_touching[k] == 0) continue;
      const Pair& q = m_pairs[k];
      records.push_back(HistoryRecord<History>::make(m_p.id[q.a], m_p.id[q.b], m_history[k]));
    }
    return records;
  }

  // Lay the grains out anew (see the class comment). \p kind: Build::first and Build::step
  // wrap the grains and take their positions as the skin test's reference; Build::restore keeps
  // both as restored and lists the pairs with two skins more.
  void rebuild(Build kind) {
    const auto start = std::chrono::steady_clock::now();
    if (kind != Build::restore) {
      int bad = 0;
      for (std::size_t i = 0; i < m_owned; ++i)
        bad |= m_p.position[i].allFinite() ? 0 : 1;
      if (m_comm.any(bad != 0)) {
        throw StateError("bedload: a grain has a non-finite position at the neighbor-list build" +
                         std::string(bad != 0 ? " (on this rank)" : " (on another rank)"));
      }
    }
    // 1. The histories to carry over, with the grains' ids.
    std::vector<HistoryRecord<History>> carried = touching_histories();
    if (kind == Build::restore) carried.swap(m_restored_histories);
    // 2. Wrap, re-balance when due, and send each grain that left its slab to its new rank,
    // with the histories of its contacts.
    if (kind != Build::restore) wrap_owned();
    if (kind == Build::step && m_parameters.rebalance_interval > 0 &&
        m_builds % m_parameters.rebalance_interval == 0 && m_comm.size() > 1) {
      rebalance();
    }
    migrate(carried);
    if (kind != Build::restore) {
      for (std::size_t i = 0; i < m_owned; ++i)
        m_reference[i] = m_p.position[i];
    }
    // 3. Ghosts, pairs, and each grain's pairs in its partners' order.
    make_ghosts();
    list_pairs(kind == Build::restore ? 2.0 * m_skin : m_skin, carried);
    m_forces_valid = kind == Build::restore && m_forces_valid;
    ++m_builds;
    m_timings.layout +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  // Cuts by the measured cost: each rank's force seconds since the last re-balancing, shared
  // evenly among its grains.
  void rebalance() {
    const double per_grain = m_owned > 0 ? m_force_seconds / static_cast<double>(m_owned) : 0.0;
    balance_by(column_histogram(std::vector<double>(m_owned, per_grain)));
    m_force_seconds = 0.0;
  }

  // Send every owned grain whose slab is another rank's there, with the histories of its
  // contacts; keep the rest (ghosts are dropped).
  void migrate(std::vector<HistoryRecord<History>>& carried) {
    const auto ranks = static_cast<std::size_t>(m_comm.size());
    const int me = m_comm.rank();
    std::vector<std::vector<GrainRecord>> out(ranks);
    std::vector<std::vector<HistoryRecord<History>>> out_histories(ranks);
    std::vector<int> destination(m_owned);
    std::vector<std::int64_t> leaving;  // ids that leave, with their rank, for the histories
    std::vector<int> leaving_rank;
    std::vector<std::size_t> keep;
    for (std::size_t i = 0; i < m_owned; ++i) {
      destination[i] = owner_of(m_p.position.x[i]);
      if (destination[i] == me) {
        keep.push_back(i);
      } else {
        out[static_cast<std::size_t>(destination[i])].push_back(record_of(i));
        leaving.push_back(m_p.id[i]);
        leaving_rank.push_back(destination[i]);
      }
    }
    if (!leaving.empty()) {
      std::vector<std::size_t> order(leaving.size());
      std::iota(order.begin(), order.end(), std::size_t{0});
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return leaving[a] < leaving[b]; });
      auto rank_of = [&](std::int64_t id) -> int {
        const auto at =
            std::lower_bound(order.begin(), order.end(), id,
                             [&](std::size_t k, std::int64_t v) { return leaving[k] < v; });
        return at != order.end() && leaving[*at] == id ? leaving_rank[*at] : -1;
      };
      for (const auto& h : carried) {
        const int r1 = rank_of(h.first);
        const int r2 = rank_of(h.second);
        if (r1 >= 0) out_histories[static_cast<std::size_t>(r1)].push_back(h);
        if (r2 >= 0 && r2 != r1) out_histories[static_cast<std::size_t>(r2)].push_back(h);
      }
    }
    const std::vector<std::vector<GrainRecord>> in = m_comm.all_to_all(out);
    const std::vector<std::vector<HistoryRecord<History>>> in_histories =
        m_comm.all_to_all(out_histories);
    // The kept grains, then the arrivals in rank order.
    std::vector<GrainRecord> grains;
    grains.reserve(keep.size());
    for (std::size_t i : keep)
      grains.push_back(record_of(i));
    for (const auto& v : in)
      grains.insert(grains.end(), v.begin(), v.end());
    take_owned(grains);
    for (const auto& v : in_histories)
      carried.insert(carried.end(), v.begin(), v.end());
    std::sort(carried.begin(), carried.end());
    // A pair computed on two ranks arrives with the same bits from both: keep one.
    carried.erase(std::unique(carried.begin(), carried.end(),
                              [](const auto& a, const auto& b) {
                                return a.first == b.first && a.second == b.second;
                              }),
                  carried.end());
  }

  // Append a ghost: \p g seen through the image shift (\p sx, \p sy), a copy of owned grain
  // \p origin of this rank (-1: of another rank's).
  void add_ghost(const GrainRecord& g, int sx, int sy, std::int32_t origin) {
    append_record(m_p, g);
    m_shift_x.push_back(static_cast<std::int8_t>(sx));
    m_shift_y.push_back(static_cast<std::int8_t>(sy));
    m_origin.push_back(origin);
  }

  // The ghosts: in x, the owned grains within ghost_range() of each edge of every slab, sent to
  // the neighbouring rank (through the periodic image across the box's ends), this rank's own
  // when it is alone; then, in y, a copy of every grain and x ghost within ghost_range() of
  // y = 0 or l_y through the image on the other side.
  void make_ghosts() {
    const int ranks = m_comm.size();
    const int me = m_comm.rank();
    const double g = m_ghost_range;
    const double lo = m_decomposition.begin(me);
    const double hi = m_decomposition.end(me);
    m_shift_x.assign(m_owned, 0);
    m_shift_y.assign(m_owned, 0);
    m_origin.resize(m_owned);
    std::iota(m_origin.begin(), m_origin.end(), std::int32_t{0});
    m_neighbour[0] = (me - 1 + ranks) % ranks;
    m_neighbour[1] = (me + 1) % ranks;
    // Direction 0 goes left (to the rank below), 1 right.
    m_send[0].clear();
    m_send[1].clear();
    for (std::size_t i = 0; i < m_owned; ++i) {
      const double x = m_p.position.x[i];
      if (x < lo + g) m_send[0].push_back(static_cast<std::int32_t>(i));
      if (x >= hi - g) m_send[1].push_back(static_cast<std::int32_t>(i));
    }
    for (int d = 0; d < 2; ++d) {
      std::vector<GrainRecord> out;
      out.reserve(m_send[d].size());
      for (std::int32_t i : m_send[d])
        out.push_back(to_record(m_p, static_cast<std::size_t>(i), Vec3::Zero()));
      // What goes left here comes from the right neighbour, which sends left too.
      const int to = m_neighbour[d];
      const int from = m_neighbour[1 - d];
      const std::vector<GrainRecord> in = m_comm.send_receive(out, to, from, 100 + d);
      m_ghost_begin[d] = m_p.size();
      const bool self = ranks == 1;  // the copies are this rank's own grains
      for (std::size_t k = 0; k < in.size(); ++k) {
        add_ghost(in[k], shift_from(from, d), 0, self ? m_send[d][k] : -1);
      }
      m_ghost_end[d] = m_p.size();
    }
    // y: copies of this rank's grains and x ghosts near y = 0 and y = l_y.
    const double ly = m_domain.length_y();
    m_copy_source.clear();
    const std::size_t before = m_p.size();
    for (std::size_t e = 0; e < before; ++e) {
      const double y = m_p.position.y[e];
      for (int sy : {1, -1}) {
        if (sy == 1 ? !(y < g) : !(y >= ly - g)) continue;
        const GrainRecord r = to_record(m_p, e, Vec3::Zero());
        add_ghost(r, m_shift_x[e], sy, m_origin[e]);
        m_copy_source.push_back(static_cast<std::int32_t>(e));
      }
    }
  }

  // The x shift of a ghost that rank \p from sent in direction \p d: the image across the box's
  // ends when the message crossed them.
  [[nodiscard]] int shift_from(int from, int d) const noexcept {
    const int ranks = m_comm.size();
    // Going left (d 0), the message crossed x = 0 when it came from rank 0 (to rank P − 1):
    // the grain is seen at x + l_x. Going right, from rank P − 1: seen at x − l_x.
    if (d == 0) return from == 0 ? 1 : 0;
    return from == ranks - 1 ? -1 : 0;
  }

  // The ghosts' positions and velocities of this step, from their owners, then the y copies'.
  void exchange_ghost_state() {
    for (int d = 0; d < 2; ++d) {
      std::vector<GhostState> out(m_send[d].size());
      for (std::size_t k = 0; k < out.size(); ++k)
        out[k] = ghost_state(static_cast<std::size_t>(m_send[d][k]));
      const std::vector<GhostState> in =
          m_comm.send_receive(out, m_neighbour[d], m_neighbour[1 - d], 200 + d);
      if (in.size() != m_ghost_end[d] - m_ghost_begin[d]) {
        throw CommunicationError("bedload: a neighbour sent " + std::to_string(in.size()) +
                                 " ghosts, " + std::to_string(m_ghost_end[d] - m_ghost_begin[d]) +
                                 " were listed");
      }
      for (std::size_t k = 0; k < in.size(); ++k)
        set_ghost_state(m_ghost_begin[d] + k, in[k]);
    }
    const std::size_t first_copy = m_ghost_end[1];
    for (std::size_t k = 0; k < m_copy_source.size(); ++k)
      set_ghost_state(first_copy + k, ghost_state(static_cast<std::size_t>(m_copy_source[k])));
  }

  [[nodiscard]] GhostState ghost_state(std::size_t i) const noexcept {
    return GhostState{{m_p.position.x[i], m_p.position.y[i], m_p.position.z[i], m_p.velocity.x[i],
                       m_p.velocity.y[i], m_p.velocity.z[i], m_p.angular_velocity.x[i],
                       m_p.angular_velocity.y[i], m_p.angular_velocity.z[i]}};
  }
  void set_ghost_state(std::size_t i, const GhostState& s) noexcept {
    m_p.position.x[i] = s.value[0];
    m_p.position.y[i] = s.value[1];
    m_p.position.z[i] = s.value[2];
    m_p.velocity.x[i] = s.value[3];
    m_p.velocity.y[i] = s.value[4];
    m_p.velocity.z[i] = s.value[5];
    m_p.angular_velocity.x[i] = s.value[6];
    m_p.angular_velocity.y[i] = s.value[7];
    m_p.angular_velocity.z[i] = s.value[8];
  }

  // Whether this rank computes the pair of local entries \p e and \p f (see list_pairs()).
  [[nodiscard]] bool computes(std::size_t e, std::size_t f) const noexcept {
    const bool owned_e = e < m_owned;
    const bool owned_f = f < m_owned;
    if (owned_e && owned_f) return true;
    if (!owned_e && !owned_f) return false;
    const std::size_t ghost = owned_e ? f : e;
    const std::size_t own = owned_e ? e : f;
    if (m_origin[ghost] < 0) return true;  // another rank's grain: both ranks compute the pair
    // A copy of one of this rank's grains: the pair once, from the copy of the larger id.
    return m_p.id[own] < m_p.id[ghost];
  }

  // List the pairs closer than r_i + r_j + reach + \p margin (seen through the ghosts' images)
  // that this rank computes: those of two owned grains, of an owned grain and another rank's
  // ghost (computed there too), and of an owned grain and a copy of a larger-id grain of this
  // rank. Then each owned grain's pairs, in the order of the partners' ids.
  void list_pairs(double margin, const std::vector<HistoryRecord<History>>& carried) {
    const std::size_t n = m_p.size();
    const double lx = m_domain.length_x();
    const double ly = m_domain.length_y();
    const double cut = 2.0 * m_max_radius + m_reach + margin;
    std::vector<double> sx(n), sy(n);
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
    double ymin = xmin, ymax = -xmin, zmin = xmin, zmax = -xmin;
    for (std::size_t e = 0; e < n; ++e) {
      sx[e] = m_p.position.x[e] + m_shift_x[e] * lx;
      sy[e] = m_p.position.y[e] + m_shift_y[e] * ly;
      xmin = std::min(xmin, sx[e]);
      xmax = std::max(xmax, sx[e]);
      ymin = std::min(ymin, sy[e]);
      ymax = std::max(ymax, sy[e]);
      zmin = std::min(zmin, m_p.position.z[e]);
      zmax = std::max(zmax, m_p.position.z[e]);
    }
    m_pairs.clear();
    if (n > 0) {
      const auto cells_along = [cut](double length) {
        return static_cast<std::size_t>(std::max(1.0, std::floor(length / cut)));
      };
      const std::size_t nx = cells_along(xmax - xmin), ny = cells_along(ymax - ymin);
      const std::size_t nz = std::min<std::size_t>(cells_along(zmax - zmin), 4 * n / (nx * ny) + 1);
      const double cx = std::max(cut, (xmax - xmin) / static_cast<double>(nx));
      const double cy = std::max(cut, (ymax - ymin) / static_cast<double>(ny));
      const double cz = std::max(cut, (zmax - zmin) / static_cast<double>(nz));
      auto cell = [&](double v, double v0, double size, std::size_t count) {
        return std::min(count - 1, static_cast<std::size_t>(std::max(0.0, (v - v0) / size)));
      };
      std::vector<std::size_t> cell_of(n), start(nx * ny * nz + 1, 0), members(n);
      for (std::size_t e = 0; e < n; ++e) {
        cell_of[e] = (cell(m_p.position.z[e], zmin, cz, nz) * ny + cell(sy[e], ymin, cy, ny)) * nx +
                     cell(sx[e], xmin, cx, nx);
        ++start[cell_of[e] + 1];
      }
      std::partial_sum(start.begin(), start.end(), start.begin());
      std::vector<std::size_t> fill(start.begin(), start.end() - 1);
      for (std::size_t e = 0; e < n; ++e)
        members[fill[cell_of[e]]++] = e;
      for (std::size_t e = 0; e < m_owned; ++e) {  // every pair has an owned grain
        const std::size_t c = cell_of[e];
        const auto ix = static_cast<long>(c % nx), iy = static_cast<long>((c / nx) % ny),
                   iz = static_cast<long>(c / (nx * ny));
        for (long oz = -1; oz <= 1; ++oz) {
          for (long oy = -1; oy <= 1; ++oy) {
            for (long ox = -1; ox <= 1; ++ox) {
              const long kx = ix + ox, ky = iy + oy, kz = iz + oz;
              if (kx < 0 || ky < 0 || kz < 0 || kx >= static_cast<long>(nx) ||
                  ky >= static_cast<long>(ny) || kz >= static_cast<long>(nz))
                continue;
              const auto k =
                  (static_cast<std::size_t>(kz) * ny + static_cast<std::size_t>(ky)) * nx +
                  static_cast<std::size_t>(kx);
              for (std::size_t m = start[k]; m < start[k + 1]; ++m) {
                const std::size_t f = members[m];
                // Two owned grains: once, from the lower entry.
                if (f < m_owned && f <= e) continue;
                if (f == e) continue;
                if ((m_p.fixed[e] & m_p.fixed[f]) != 0) continue;
                if (!computes(e, f)) continue;
                const double dx = sx[f] - sx[e], dy = sy[f] - sy[e];
                const double dz = m_p.position.z[f] - m_p.position.z[e];
                const double reach = m_p.radius[e] + m_p.radius[f] + m_reach + margin;
                if (!(dx * dx + dy * dy + dz * dz < reach * reach)) continue;
                const bool e_first = m_p.id[e] < m_p.id[f];
                const std::size_t a = e_first ? e : f, b = e_first ? f : e;
                m_pairs.push_back(Pair{static_cast<std::int32_t>(a), static_cast<std::int32_t>(b),
                                       static_cast<std::int8_t>(m_shift_x[b] - m_shift_x[a]),
                                       static_cast<std::int8_t>(m_shift_y[b] - m_shift_y[a])});
              }
            }
          }
        }
      }
    }
    // Histories carried over by the pair's ids.
    m_history.assign(m_pairs.size(), History{});
    m_touching.assign(m_pairs.size(), 0);
    m_forces.resize(m_pairs.size());
    for (std::size_t k = 0; k < m_pairs.size(); ++k) {
      const auto key =
          HistoryRecord<History>::make(m_p.id[m_pairs[k].a], m_p.id[m_pairs[k].b], History{});
      const auto at = std::lower_bound(carried.begin(), carried.end(), key);
      if (at != carried.end() && at->first == key.first && at->second == key.second) {
        m_history[k] = at->history();
        m_touching[k] = 1;  // until the next evaluation says otherwise
      }
    }
    index_pairs();
  }

  // Each owned grain's pairs (through its copies too), ordered by the partner's id (then the
  // image, for a partner seen twice, which can touch through one image only).
  void index_pairs() {
    struct Incidence {
      std::int32_t grain;
      std::int64_t partner;
      std::int32_t shift;
      std::int32_t code;  // pair × 2 + side (0: a, 1: b)
    };
    std::vector<Incidence> all;
    all.reserve(2 * m_pairs.size());
    for (std::size_t k = 0; k < m_pairs.size(); ++k) {
      const Pair& q = m_pairs[k];
      const std::int32_t ga = m_origin[static_cast<std::size_t>(q.a)];
      const std::int32_t gb = m_origin[static_cast<std::size_t>(q.b)];
      const std::int32_t shift = q.shift_x * 4 + q.shift_y;
      if (ga >= 0) all.push_back({ga, m_p.id[q.b], shift, static_cast<std::int32_t>(2 * k)});
      if (gb >= 0) all.push_back({gb, m_p.id[q.a], -shift, static_cast<std::int32_t>(2 * k + 1)});
    }
    std::sort(all.begin(), all.end(), [](const Incidence& u, const Incidence& v) {
      if (u.grain != v.grain) return u.grain < v.grain;
      if (u.partner != v.partner) return u.partner < v.partner;
      return u.shift < v.shift;
    });
    m_incidence_offsets.assign(m_owned + 1, 0);
    m_incidence.resize(all.size());
    for (std::size_t k = 0; k < all.size(); ++k) {
      ++m_incidence_offsets[static_cast<std::size_t>(all[k].grain) + 1];
      m_incidence[k] = all[k].code;
    }
    std::partial_sum(m_incidence_offsets.begin(), m_incidence_offsets.end(),
                     m_incidence_offsets.begin());
  }

  // ---- Forces ----------------------------------------------------------------------------------

  [[nodiscard]] bool moved_beyond_skin() const noexcept {
    const double limit = 0.25 * m_skin * m_skin;
    for (std::size_t i = 0; i < m_owned; ++i) {
      const Vec3 d = m_p.position[i] - m_reference[i];
      if (!(d.squaredNorm() <= limit)) return true;  // a NaN counts as moved
    }
    return false;
  }

  // Pair k's force, from its grain a to the image of b (the formula of dem::ContactPass), and
  // whether it touches; a pair that does not touch forgets its history.
  void evaluate_pair(std::size_t k) noexcept {
    const Pair& q = m_pairs[k];
    const auto a = static_cast<std::size_t>(q.a);
    const auto b = static_cast<std::size_t>(q.b);
    const dem::ParticleStore& p = m_p;
    const double dx = (p.position.x[b] + q.shift_x * m_domain.length_x()) - p.position.x[a];
    const double dy = (p.position.y[b] + q.shift_y * m_domain.length_y()) - p.position.y[a];
    const double dz = p.position.z[b] - p.position.z[a];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double ra = p.radius[a], rb = p.radius[b];
    double reach = ra + rb;
    if constexpr (acts_across_gaps_v<Law>) reach += m_law.interaction_gap(ra, rb);
    if (!(d2 < reach * reach)) {
      m_touching[k] = 0;
      m_history[k] = History{};
      return;
    }
    const double inverse_distance = 1.0 / std::sqrt(d2);
    const bool apart = d2 > 0.0;
    const Vec3 n = apart ? Vec3(dx * inverse_distance, dy * inverse_distance, dz * inverse_distance)
                         : Vec3(0.0, 0.0, 1.0);
    const double touch = ra + rb;
    const double arm_x = p.angular_velocity.x[a] * ra + p.angular_velocity.x[b] * rb;
    const double arm_y = p.angular_velocity.y[a] * ra + p.angular_velocity.y[b] * rb;
    const double arm_z = p.angular_velocity.z[a] * ra + p.angular_velocity.z[b] * rb;
    const Vec3 relative((p.velocity.x[a] - p.velocity.x[b]) + (arm_y * n.z() - arm_z * n.y()),
                        (p.velocity.y[a] - p.velocity.y[b]) + (arm_z * n.x() - arm_x * n.z()),
                        (p.velocity.z[a] - p.velocity.z[b]) + (arm_x * n.y() - arm_y * n.x()));
    const contact::ContactGeometry g{n,        apart ? touch - d2 * inverse_distance : touch,
                                     relative, 1.0 / (p.inverse_mass[a] + p.inverse_mass[b]),
                                     ra,       rb};
    const contact::ContactForce c = m_law.force(g, m_history[k], m_dt);
    PairForce& out = m_forces[k];
    for (int d = 0; d < 3; ++d) {
      out.force[d] = c.force[d];
      out.torque_a[d] = c.torque_i[d];
      out.torque_b[d] = c.torque_j[d];
    }
    m_touching[k] = c.normal_force > 0.0 ? 2 : 1;
  }

  // The forces of the owned grains: the pairs (each once, in parallel), each grain's sum over
  // its pairs in its partners' order, its weight, the external force and the damping.
  template <class External>
  void evaluate_forces(External& external) {
    const auto start = std::chrono::steady_clock::now();
    const auto pairs = static_cast<std::ptrdiff_t>(m_pairs.size());
    BEDLOAD_OMP(parallel for schedule(static) if (pairs >= parallel::min_parallel_items))
    for (std::ptrdiff_t k = 0; k < pairs; ++k)
      evaluate_pair(static_cast<std::size_t>(k));
    const auto owned = static_cast<std::ptrdiff_t>(m_owned);
    BEDLOAD_OMP(parallel for schedule(static) if (owned >= parallel::min_parallel_items))
    for (std::ptrdiff_t i = 0; i < owned; ++i) {
      double f[3] = {0.0, 0.0, 0.0}, t[3] = {0.0, 0.0, 0.0};
      const auto u = static_cast<std::size_t>(i);
      for (std::int32_t e = m_incidence_offsets[u]; e < m_incidence_offsets[u + 1]; ++e) {
        const std::int32_t code = m_incidence[static_cast<std::size_t>(e)];
        const auto k = static_cast<std::size_t>(code >> 1);
        if (m_touching[k] == 0) continue;
        const PairForce& c = m_forces[k];
        if ((code & 1) == 0) {
          for (int d = 0; d < 3; ++d) {
            f[d] += c.force[d];
            t[d] += c.torque_a[d];
          }
        } else {
          for (int d = 0; d < 3; ++d) {
            f[d] -= c.force[d];
            t[d] += c.torque_b[d];
          }
        }
      }
      m_p.force.x[u] = f[0];
      m_p.force.y[u] = f[1];
      m_p.force.z[u] = f[2];
      m_p.torque.x[u] = t[0];
      m_p.torque.y[u] = t[1];
      m_p.torque.z[u] = t[2];
    }
    dem::add_weight_rows(m_p, m_domain.gravity(), 0, m_owned);
    external(m_p, m_owned);
    if (m_parameters.local_damping > 0.0)
      dem::damp_rows(m_p, m_parameters.local_damping, 0, m_owned);
    std::size_t contacts = 0;
    for (std::size_t k = 0; k < m_pairs.size(); ++k) {
      // Each pair once over the ranks: where its first grain is owned.
      contacts += m_touching[k] == 2 && static_cast<std::size_t>(m_pairs[k].a) < m_owned ? 1 : 0;
    }
    m_contacts = contacts;
    m_forces_valid = true;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    m_force_seconds += seconds;
    m_timings.forces += seconds;
  }

  Communicator m_comm;
  dem::Domain m_domain;
  Law m_law;
  DistributedParameters m_parameters;
  Decomposition m_decomposition;
  dem::ParticleStore m_p;  // owned grains, then ghosts
  std::size_t m_owned = 0;
  std::size_t m_total = 0;
  std::vector<Vec3> m_reference;       // owned grains' positions at the last build
  std::vector<double> m_carried[2];    // owned grains' carried values (carried())
  std::vector<std::int8_t> m_shift_x;  // per entry: the image it is seen through
  std::vector<std::int8_t> m_shift_y;
  std::vector<std::int32_t> m_origin;   // per entry: the owned grain it is, or copies; -1: remote
  std::vector<std::int32_t> m_send[2];  // owned grains sent left (0) and right (1) as ghosts
  int m_neighbour[2] = {0, 0};
  std::size_t m_ghost_begin[2] = {0, 0};  // the ghosts that came with each direction
  std::size_t m_ghost_end[2] = {0, 0};
  std::vector<std::int32_t> m_copy_source;  // the entries the y copies copy
  std::vector<Pair> m_pairs;
  std::vector<History> m_history;
  std::vector<std::uint8_t> m_touching;  // 0 apart, 1 within reach, 2 pushing
  std::vector<PairForce> m_forces;
  std::vector<std::int32_t> m_incidence_offsets;
  std::vector<std::int32_t> m_incidence;
  std::vector<HistoryRecord<History>> m_restored_histories;
  double m_max_radius = 0.0;
  double m_skin = 0.0;
  double m_reach = 0.0;
  double m_ghost_range = 0.0;
  double m_dt = 0.0;
  double m_time = 0.0;
  std::size_t m_steps = 0;
  std::size_t m_builds = 0;
  std::size_t m_contacts = 0;
  bool m_forces_valid = false;
  double m_force_seconds = 0.0;
  Timings m_timings;
};

}  // namespace bedload::mpi
