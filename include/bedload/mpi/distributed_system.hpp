#pragma once
/// \file
/// \brief The grain phase cut into slabs along x, one per MPI rank: ghosts, migration with the
/// contact histories, the periodic wrap across ranks, and forces summed in an order that does not
/// depend on the decomposition, so that any number of ranks and threads gives the same bits.

#include <algorithm>
#include <array>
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
#include <filesystem>
#include <limits>
#include <numeric>
#include <optional>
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
  /// \brief Ranks along y: the ranks form a grid of ranks / ranks_y slabs in x by ranks_y in y
  /// (rank = i_x ranks_y + i_y), for a bed wide enough that slabs in x alone would be too thin
  /// or too many. A divisor of the rank count; 1: slabs in x alone. The cut in y is even; the
  /// cut in x is balanced as above.
  int ranks_y = 1;
};

/// \brief The effective mass m₁m₂/(m₁ + m₂) of the two lightest mobile grains among the first
/// \p count of \p grains on every rank of \p comm (the lightest's own mass when the bed has one
/// mobile grain, infinity when it has none), kg: the pair whose contact time sets the time step.
/// Collective.
[[nodiscard]] inline double lightest_pair_mass(const Communicator& comm,
                                               const dem::ParticleStore& grains,
                                               std::size_t count) {
  const std::array<double, 2> mine = dem::two_lightest_mobile(grains, count);
  std::vector<double> all = comm.all_gather_v(std::vector<double>(mine.begin(), mine.end()));
  std::sort(all.begin(), all.end());
  return std::isfinite(all[1]) ? all[0] * all[1] / (all[0] + all[1]) : all[0];
}

/// \brief No force beyond the contacts and gravity.
struct NoExternalForce {
  /// \brief Adds nothing.
  void operator()(dem::ParticleStore& /*grains*/, std::size_t /*owned*/) const noexcept {}
};

/// \brief Spheres with contacts and gravity in a box periodic in x and y, cut into one slab along
/// x per rank of a Communicator (or a grid of slabs in x and y, DistributedParameters::ranks_y),
/// advanced by velocity Verlet as dem::System.
///
/// Each rank holds the grains of its slab (grains()[0 … owned_count())) followed by ghosts: the
/// grains of the neighbouring slabs within ghost_range() of its edges, and copies through the
/// periodic images in x and y, each a raw position plus the image shift it is seen through.
/// The ghosts come in two passes: in x from the neighbours of the same row, then in y from the
/// neighbours of the same column, which forward the x ghosts near their y edges too, so that the
/// diagonal neighbours' grains arrive. The ghosts' positions and velocities are exchanged at every
/// step, in the same two passes; at each neighbor-list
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
      : DistributedSystem(Members{}, std::move(comm), domain, law, parameters) {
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
    make_cuts();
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
      : DistributedSystem(Members{}, std::move(comm), domain, law, parameters) {
    Saved saved;
    on_root(m_comm, [&] {
      check_format(path);
      io::BinaryReader r(path, checkpoint_version);
      saved = read_part(r);
      r.finish();
    });
    restore(std::move(saved));
  }

  /// \brief Restore what save() wrote into a larger checkpoint, read by \p reader on rank 0 (the
  /// other ranks may pass nullptr), as the constructor from a file does. Collective; throws as
  /// it does, with \p reader's name in the messages.
  DistributedSystem(Communicator comm, io::BinaryReader* reader, const dem::Domain& domain,
                    const Law& law, const DistributedParameters& parameters)
      : DistributedSystem(Members{}, std::move(comm), domain, law, parameters) {
    Saved saved;
    on_root(m_comm, [&] {
      if (reader == nullptr) throw Error("bedload: no checkpoint reader on rank 0");
      saved = read_part(*reader);
    });
    restore(std::move(saved));
  }

  /// \brief Append the whole state to \p w on rank 0 (the other ranks' writers are left as they
  /// are): grains by id with their forces, reference positions and carried values, the touching
  /// contacts' histories, the clock. Collective.
  void save(io::BinaryWriter& w) const {
    const std::vector<GrainRecord> all = gather(0);
    const std::vector<HistoryRecord<History>> histories = gather_histories(0);
    if (m_comm.rank() != 0) return;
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
  }

  /// \brief Write the whole state (save()) to \p path: rank 0 writes, atomically and checksummed.
  /// Collective; a failure to write throws Error on every rank.
  void save_checkpoint(const std::filesystem::path& path) const {
    io::BinaryWriter w;
    save(w);
    on_root(m_comm, [&] { w.write_file(path, checkpoint_version); });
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
  /// \brief The current cut in x (ranks / ranks_y slabs).
  [[nodiscard]] const Decomposition& decomposition() const noexcept { return m_decomposition; }
  /// \brief The cut in y (ranks_y slabs, even).
  [[nodiscard]] const Decomposition& cut_y() const noexcept { return m_cut_y; }
  /// \brief The box.
  [[nodiscard]] const dem::Domain& domain() const noexcept { return m_domain; }
  /// \brief The contact law.
  [[nodiscard]] const Law& law() const noexcept { return m_law; }
  /// \brief The numerical parameters (local_damping as set_local_damping() left it).
  [[nodiscard]] const DistributedParameters& parameters() const noexcept { return m_parameters; }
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
    return (m_send[0].size() + m_send[1].size() + m_send_y[0].size() + m_send_y[1].size()) *
           sizeof(GhostState);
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

  // The members every constructor sets from its arguments, after the checks that need no grains.
  struct Members {};
  DistributedSystem(Members, Communicator comm, const dem::Domain& domain, const Law& law,
                    const DistributedParameters& parameters)
      : m_comm(std::move(comm)),
        m_domain(checked(domain, parameters)),
        m_law(law),
        m_parameters(parameters),
        m_decomposition(1.0, 1, 1.0),
        m_dt(parameters.time_step) {}

  // What save() wrote, as rank 0 read it (empty on the other ranks).
  struct Saved {
    std::vector<GrainRecord> grains;
    std::vector<HistoryRecord<History>> histories;
    std::vector<double> head;  // skin, time, steps, builds, forces valid, damping, r_max
  };

  // Refuse a file of another format with a message that names the two kinds of checkpoint.
  static void check_format(const std::filesystem::path& path);

  // Read save()'s part from \p r, checked against this run's box, time step, skin and law.
  [[nodiscard]] Saved read_part(io::BinaryReader& r) const;

  // Take over \p saved (collective): the clock broadcast, the grains sent to their slabs with
  // their contacts' histories.
  void restore(Saved saved);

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

  void check_unique_ids() const;

  void check_time_step() const;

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

  // The grid of ranks: ranks / ranks_y slabs in x by ranks_y in y. Throws ParameterError naming
  // `ranks_y` for one that does not divide the ranks, `ranks` or `ranks_y` for too many slabs.
  void make_cuts() {
    const int py = m_parameters.ranks_y;
    if (py < 1 || m_comm.size() % py != 0) {
      throw ParameterError("ranks_y", std::to_string(py),
                           "a divisor of the " + std::to_string(m_comm.size()) + " ranks");
    }
    m_decomposition = Decomposition(m_domain.length_x(), m_comm.size() / py, m_ghost_range);
    m_cut_y = Decomposition(m_domain.length_y(), py, m_ghost_range, "ranks_y", "length_y");
  }

  // The rank of slab \p ix in x and \p iy in y.
  [[nodiscard]] int rank_at(int ix, int iy) const noexcept {
    return ix * m_parameters.ranks_y + iy;
  }

  // The slab of \p v among \p cuts, v clamped to the box rather than wrapped (a restored grain
  // may lie half a skin outside the box; its ghosts' shifts assume its own side).
  [[nodiscard]] static int slab_of(const std::vector<double>& cuts, double v) noexcept {
    const auto at = std::upper_bound(cuts.begin() + 1, cuts.end() - 1, v);
    return static_cast<int>(at - (cuts.begin() + 1));
  }

  // The owner of an owned grain at (\p x, \p y).
  [[nodiscard]] int owner_of(double x, double y) const noexcept {
    return rank_at(slab_of(m_decomposition.cuts(), x), slab_of(m_cut_y.cuts(), y));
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
  void rebuild(Build kind);

  // Cuts by the measured cost: each rank's force seconds since the last re-balancing, shared
  // evenly among its grains.
  void rebalance() {
    const double per_grain = m_owned > 0 ? m_force_seconds / static_cast<double>(m_owned) : 0.0;
    balance_by(column_histogram(std::vector<double>(m_owned, per_grain)));
    m_force_seconds = 0.0;
  }

  // Send every owned grain whose slab is another rank's there, with the histories of its
  // contacts; keep the rest (ghosts are dropped).
  void migrate(std::vector<HistoryRecord<History>>& carried);

  // Append a ghost: \p g seen through the image shift (\p sx, \p sy), a copy of owned grain
  // \p origin of this rank (-1: of another rank's).
  void add_ghost(const GrainRecord& g, int sx, int sy, std::int32_t origin) {
    append_record(m_p, g);
    m_shift_x.push_back(static_cast<std::int8_t>(sx));
    m_shift_y.push_back(static_cast<std::int8_t>(sy));
    m_origin.push_back(origin);
  }

  // The ghosts: in x, the owned grains within ghost_range() of each edge of every slab, sent to
  // the neighbouring rank of the same row (through the periodic image across the box's ends),
  // this rank's own when the row has one slab; then, in y, every grain and x ghost within
  // ghost_range() of the slab's y edges, sent to the neighbouring rank of the same column, or,
  // with one slab in y, copied through the image on the other side.
  void make_ghosts();

  // The shift of a ghost that the rank at \p from (of \p count slabs along an axis) sent in
  // direction \p d along it: the image across the box's ends when the message crossed them.
  [[nodiscard]] static int shift_from(int from, int count, int d) noexcept {
    // Going down (d 0), the message crossed 0 when it came from the first slab (to the last):
    // the grain is seen at x + l. Going up, from the last slab: seen at x − l.
    if (d == 0) return from == 0 ? 1 : 0;
    return from == count - 1 ? -1 : 0;
  }

  // The ghosts' positions and velocities of this step, from their owners: the x pass, then the
  // y pass (which forwards the x ghosts' fresh states) or the y copies.
  void exchange_ghost_state();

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
  void list_pairs(double margin, const std::vector<HistoryRecord<History>>& carried);

  // Each owned grain's pairs (through its copies too), ordered by the partner's id (then the
  // image, for a partner seen twice, which can touch through one image only).
  void index_pairs();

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
  void evaluate_pair(std::size_t k) noexcept;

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
  Decomposition m_decomposition;       // the cut in x
  Decomposition m_cut_y{1.0, 1, 1.0};  // the cut in y
  dem::ParticleStore m_p;              // owned grains, then ghosts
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
  std::vector<std::int32_t> m_send_y[2];  // entries sent down (0) and up (1) in y
  int m_neighbour_y[2] = {0, 0};
  std::size_t m_ghost_y_begin[2] = {0, 0};  // the ghosts of the y pass, by direction
  std::size_t m_ghost_y_end[2] = {0, 0};
  std::vector<std::int32_t> m_copy_source;  // with one slab in y: the entries the y copies copy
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

#include <bedload/mpi/detail/distributed_layout.hpp>
