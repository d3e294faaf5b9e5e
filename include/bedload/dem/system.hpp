#pragma once
/// \file
/// \brief The grain phase (paper §2.1, Eq. 1): contacts, gravity and any external force,
/// integrated with velocity Verlet.

#include <algorithm>
#include <bedload/contact/concepts.hpp>
#include <bedload/contact/contact_geometry.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/core/team_barrier.hpp>
#include <bedload/dem/checkpoint.hpp>
#include <bedload/dem/contact_pass.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/integrator.hpp>
#include <bedload/dem/neighbor_list.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/system_parameters.hpp>
#include <bedload/dem/thread_partition.hpp>
#include <bedload/dem/walls.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::dem {

/// \brief Spheres with contacts, gravity g (sin α, 0, −cos α) and optional external forces in
/// a periodic box, advanced by velocity Verlet (kick–drift–kick).
///
/// Velocity Verlet is second order, symplectic for conservative forces (energy does not drift
/// in an elastic gas) and gives positions and velocities at the same instant, which the
/// averaging needs for the kinetic stress. The contact force of a step is evaluated with the
/// new positions and the half-step velocities, so the tangential spring grows by exactly the
/// tangential displacement of the step. Fixed grains have zero inverse mass and inertia and
/// never move.
template <ContactLaw Law>
class System {
 public:
  /// \brief The contact law's per-contact memory.
  using History = typename Law::history_type;

  /// \brief Validate everything and prepare the first step. Throws ParameterError for a time
  /// step above the stability limit, a periodic length shorter than twice the interaction
  /// range or grains that overlap more than allowed.
  System(ParticleStore particles, const Domain& domain, const Law& law,
         const SystemParameters& parameters = {})
      : m_particles(std::move(particles)),
        m_domain(domain),
        m_law(law),
        m_parameters(parameters),
        m_pass(parameters.prefetch),
        m_list(resolved_skin(parameters, m_particles), parameters.sort_interval,
               parameters.sort_strip_grains) {
    require_in_range("local_damping", parameters.local_damping, 0.0, 1.0, Bounds::right_open);
    require_non_negative("max_initial_overlap", parameters.max_initial_overlap);
    require_non_negative("time_step", parameters.time_step);
    require_prefetch(parameters.prefetch);
    parameters.floor.validate();
    if (!domain.periodic_y()) parameters.side_walls.validate();
    if (m_particles.size() == 0) throw_parameter_error("particle_count", 0, ">= 1");
    if (m_particles.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      throw_parameter_error("particle_count", m_particles.size(), "<= 2^31 - 1");
    }
    check_unique_ids();
    if constexpr (acts_across_gaps_v<Law>) {  // the film's reach between the largest grains
      m_list.set_reach(m_law.interaction_gap(m_particles.max_radius(), m_particles.max_radius()));
    }

    const double range = 2.0 * m_particles.max_radius() + m_list.skin() + m_list.reach();
    const std::string periodic_range = std::string(">= 2 x interaction range (2 r_max + skin") +
                                       (m_list.reach() > 0.0 ? " + the film's reach" : "") +
                                       ") = " + detail::format_value(2.0 * range) + " m";
    if (domain.length_x() < 2.0 * range) {
      throw_parameter_error("length_x", domain.length_x(), periodic_range);
    }
    if (domain.periodic_y() && domain.length_y() < 2.0 * range) {
      throw_parameter_error("length_y", domain.length_y(), periodic_range);
    }
    if (!domain.periodic_y() && domain.length_y() < 2.0 * m_particles.max_radius()) {
      throw_parameter_error("length_y", domain.length_y(),
                            ">= the largest diameter " +
                                detail::format_value(2.0 * m_particles.max_radius()) +
                                " m (the width between the side walls)");
    }
    if (std::vector<Plane> planes = system_planes(parameters.floor, parameters.side_walls, domain);
        !planes.empty()) {
      check_between_planes(m_particles, planes, parameters.max_initial_overlap);
      m_walls.emplace(std::move(planes), m_particles.size());
    }

    m_lightest_pair_mass = lightest_pair_mass(m_particles);
    m_contact_time = m_law.contact_time(m_lightest_pair_mass);
    const double stable = m_law.max_stable_time_step(m_lightest_pair_mass);
    // A lubricated law's film has a limit of its own (NormalLubrication::max_stable_time_step).
    double film = std::numeric_limits<double>::infinity();
    if constexpr (acts_across_gaps_v<Law>) {
      film = m_law.max_stable_lubrication_step(
          least_mass_over_radius2(m_particles, m_walls ? m_walls->planes() : std::vector<Plane>{}));
    }
    if (parameters.time_step > 0.0) {
      m_dt = parameters.time_step;
      if (m_dt > std::min(stable, film)) {
        throw_parameter_error("time_step", m_dt,
                              "(0, " + detail::format_value(std::min(stable, film)) + "] s (" +
                                  (film < stable ? "the lubrication film's" : "the contacts'") +
                                  " stability limit)");
      }
    } else {
      require_positive("steps_per_contact", parameters.steps_per_contact);
      m_dt = std::min(m_contact_time / parameters.steps_per_contact, film);
      if (m_dt > stable) {
        throw_parameter_error(
            "steps_per_contact", parameters.steps_per_contact,
            ">= " + detail::format_value(m_contact_time / stable) + " (stability limit)");
      }
    }
    rebuild_list();
    check_initial_overlaps();
  }

  /// \brief Advance one time step. \p external(particles) may add forces (fluid forces) to
  /// particles.force after the contacts and gravity; \p visit(i, j, branch, force) sees every
  /// touching pair, with the branch vector from i to the image of j and the force on i.
  template <class External = NoExternalForce, class Visitor = NoContactVisitor>
  void step(External&& external = {}, Visitor&& visit = {}) {
    advance(external, visit, true);
  }

  /// \brief step(), leaving the closing half kick to the next step, which gives it in the same
  /// pass over the grains as its own opening kick and drift: one pass over the velocities and
  /// forces fewer per step, and the same operations in the same order, so the same bits as
  /// step(). Until the next step or finish_kick(), the velocities are half a step behind the
  /// positions (the forces are those of the positions): for a loop that reads only positions
  /// and forces between steps (Simulation's coupling period; run()). Do not change the grains,
  /// save a checkpoint or read velocities while a kick is pending (kick_pending()).
  template <class External = NoExternalForce, class Visitor = NoContactVisitor>
  void step_deferring_kick(External&& external = {}, Visitor&& visit = {}) {
    advance(external, visit, false);
  }

  /// \brief Give the closing half kick that step_deferring_kick() left pending (nothing if none
  /// is): positions and velocities are then at the same instant, as after step().
  void finish_kick() noexcept {
    if (!m_kick_pending) return;
    kick();
    m_kick_pending = false;
  }

  /// \brief Whether a closing half kick is pending (see step_deferring_kick()).
  [[nodiscard]] bool kick_pending() const noexcept { return m_kick_pending; }

  /// \brief Advance \p count steps: the same bits as \p count calls of step(), each step's
  /// closing kick given with the next step's opening kick (see step_deferring_kick()).
  template <class External = NoExternalForce>
  void run(std::size_t count, External&& external = {}) {
    for (std::size_t s = 0; s < count; ++s) {
      if (s + 1 < count) {
        step_deferring_kick(external);
      } else {
        step(external);
      }
    }
  }

  /// \brief The grains.
  [[nodiscard]] ParticleStore& particles() noexcept { return m_particles; }
  /// \brief The grains.
  [[nodiscard]] const ParticleStore& particles() const noexcept { return m_particles; }
  /// \brief The box.
  [[nodiscard]] const Domain& domain() const noexcept { return m_domain; }
  /// \brief The contact law.
  [[nodiscard]] const Law& law() const noexcept { return m_law; }
  /// \brief The plane walls: the floor (SystemParameters::floor) first, then the side walls at
  /// y = 0 and y = l_y (a Domain with Spanwise::walls); null if there are none.
  [[nodiscard]] const Walls<Law>* walls() const noexcept { return m_walls ? &*m_walls : nullptr; }
  /// \brief The neighbor list.
  [[nodiscard]] const NeighborList<History>& neighbor_list() const noexcept { return m_list; }
  /// \brief Time step, s.
  [[nodiscard]] double time_step() const noexcept { return m_dt; }
  /// \brief Simulated time, s.
  [[nodiscard]] double time() const noexcept { return m_time; }
  /// \brief Steps taken.
  [[nodiscard]] std::size_t steps() const noexcept { return m_steps; }
  /// \brief Contact time of the lightest pair, s.
  [[nodiscard]] double contact_time() const noexcept { return m_contact_time; }
  /// \brief Effective mass of the lightest pair, kg.
  [[nodiscard]] double lightest_pair_mass() const noexcept { return m_lightest_pair_mass; }
  /// \brief The blocks of grains the threads take in every per-grain loop of the step: thread t
  /// of a team of grain_blocks().size() − 1 works on grains [blocks[t], blocks[t + 1]) (a team
  /// of another size, in the first step after the thread count changed, takes equal blocks
  /// instead). The cuts even out the threads' times in those loops (the contact pass has cuts of
  /// its own) and move at the end of each step. An external force may split its own per-grain loop
  /// the same way (parallel::block_of()), so that each grain's data stays in one core's cache.
  [[nodiscard]] std::span<const std::size_t> grain_blocks() const noexcept {
    return m_partition.grain_cuts();
  }

  /// \brief Number of pairs in contact (positive normal force) at the last force evaluation.
  [[nodiscard]] std::size_t contact_count() const noexcept { return m_contacts; }

  /// \brief Bytes held by the grains, the neighbor list (history included), the touching flags
  /// and the contact pass's contributions for partners in other threads' blocks.
  [[nodiscard]] std::size_t bytes() const noexcept {
    return m_particles.bytes() + m_list.bytes() + m_pass.bytes();
  }

  /// \brief Tilt gravity to the slope \p alpha (rad), keeping the box; e.g. to load a settled bed.
  void set_slope(double alpha) {
    m_domain = m_domain.with_slope(alpha);
    m_forces_valid = false;
  }

  /// \brief Change the numerical damping λ ∈ [0, 1) (deposition switches it off at the end).
  void set_local_damping(double lambda) {
    require_in_range("local_damping", lambda, 0.0, 1.0, Bounds::right_open);
    m_parameters.local_damping = lambda;
  }
  /// \brief The numerical damping λ.
  [[nodiscard]] double local_damping() const noexcept { return m_parameters.local_damping; }

  /// \brief Change the software prefetch of the contact pass (SystemParameters::prefetch)
  /// between two steps; the results are the same bits in every mode. Switching to `automatic`
  /// starts a new trial of the three ways.
  void set_prefetch(SystemParameters::Prefetch mode) {
    require_prefetch(mode);
    m_pass.set_prefetch(mode);
  }
  /// \brief The software prefetch of the contact pass.
  [[nodiscard]] SystemParameters::Prefetch prefetch() const noexcept { return m_pass.prefetch(); }
  /// \brief The fixed mode (never, histories or always) the next contact pass runs: prefetch()
  /// itself, or under `automatic` the mode its last timing trial kept (during a trial, the
  /// mode it tries next).
  [[nodiscard]] SystemParameters::Prefetch prefetch_in_use() const noexcept {
    return m_pass.next_prefetch();
  }

  /// \brief Mark the stored forces stale, after the caller changed positions or velocities.
  void invalidate_forces() noexcept { m_forces_valid = false; }
  /// \brief Whether the stored forces are those of the current positions. When they are not,
  /// the next step first evaluates them there (an extra force evaluation, the external force's
  /// included) before its own at the drifted positions.
  [[nodiscard]] bool forces_valid() const noexcept { return m_forces_valid; }

  /// \brief Write the whole state (grains, forces, neighbor list with history, clock) to a
  /// checkpoint: a run restored from it continues bit for bit.
  template <class Writer>
  void save(Writer& w) const {
    if (m_kick_pending) {
      throw StateError(
          "bedload: a checkpoint while a closing half kick is pending "
          "(step_deferring_kick()): call finish_kick() first");
    }
    save_grains(m_particles, w);
    w.put(m_dt);
    w.put(m_time);
    w.put(static_cast<std::uint64_t>(m_steps));
    w.put(static_cast<std::uint8_t>(m_forces_valid));
    w.put(m_parameters.local_damping);
    m_list.save(w);
    if (m_walls) m_walls->save(w);
  }
  /// \brief Restore what save() wrote; the grains must be as many as now and the time step the
  /// same. Every per-grain array and the neighbor list are checked against the grain count, so
  /// that a crafted or damaged file is refused rather than read out of bounds later. On a throw
  /// the state is partly overwritten: Simulation::load_checkpoint loads into a copy.
  template <class Reader>
  void load(Reader& r) {
    const std::size_t grains = m_particles.size();
    load_grains(m_particles, r);
    double dt = 0.0;
    r.get(dt);
    if (dt != m_dt)
      throw Error("bedload: checkpoint has a time step of " + detail::format_value(dt) +
                  " s, this run " + detail::format_value(m_dt) + " s");
    std::uint64_t steps = 0;
    std::uint8_t valid = 0;
    r.get(m_time);
    r.get(steps);
    r.get(valid);
    r.get(m_parameters.local_damping);
    m_steps = static_cast<std::size_t>(steps);
    m_forces_valid = valid != 0;
    m_kick_pending = false;  // save() refuses a state with a pending kick
    m_forces_cleared = false;
    m_list.load(r, m_particles);
    if (m_list.reference_count() != grains) {
      throw Error("bedload: checkpoint is malformed (the neighbor list holds " +
                  std::to_string(m_list.reference_count()) + " grains, this run " +
                  std::to_string(grains) + ")");
    }
    if (m_walls) {
      m_walls->load(r);
      m_walls_sorts = m_list.sort_count();
    }
    after_list_change();
  }

  /// \brief Throw StateError naming the grain and the field if any position, velocity or
  /// angular velocity is NaN or infinite.
  void check_state() const {
    const ParticleStore& p = m_particles;
    const std::pair<const char*, const Vec3Array*> fields[] = {
        {"position", &p.position},
        {"velocity", &p.velocity},
        {"angular_velocity", &p.angular_velocity}};
    for (const auto& [name, array] : fields) {
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (!(*array)[i].allFinite()) {
          throw StateError("bedload: grain " + std::to_string(p.id[i]) + " has a non-finite " +
                           name + " at t = " + detail::format_value(m_time) + " s");
        }
      }
    }
  }

 private:
  // One step; \p synchronise: with its closing half kick (else left pending).
  template <class External, class Visitor>
  void advance(External& external, Visitor& visit, bool synchronise) {
    if (!m_forces_valid) {
      finish_kick();  // with the forces it was left with
      evaluate_forces<false>(external, visit, false);
    }
    Evaluation done{};
    bool drifted = false;
    if constexpr (std::is_same_v<std::remove_cvref_t<Visitor>, NoContactVisitor>) {
      if (m_list.built_for(m_particles.size())) {
        // The kicks and the drift, the list check and (unless the list must be rebuilt) the
        // forces in one parallel region.
        done = evaluate_forces<true>(external, visit, synchronise);
        drifted = true;
        if (!done.evaluated) rebuild_list();
      }
    }
    if (!drifted) {
      const bool moved = kick_and_drift();  // a pending closing kick first, in the same pass
      m_kick_pending = false;
      if (moved || !m_list.built_for(m_particles.size())) rebuild_list();
    }
    if (!done.evaluated) done = evaluate_forces<false>(external, visit, synchronise);
    if (synchronise) {
      if (!done.kicked) kick();
    } else {
      m_kick_pending = true;
    }
    // The blocks move once a step, after the last loop that used them (a pass with a visitor,
    // not timed, leaves them as they are).
    m_partition.end_step(m_list.offsets().data(), m_particles.size());
    m_time += m_dt;
    ++m_steps;
  }

  static void require_prefetch(SystemParameters::Prefetch mode) {
    if (mode != SystemParameters::Prefetch::automatic &&
        mode != SystemParameters::Prefetch::always && mode != SystemParameters::Prefetch::never &&
        mode != SystemParameters::Prefetch::histories) {
      throw_parameter_error("prefetch", static_cast<int>(mode),
                            "automatic (0), always (1), never (2) or histories (3)");
    }
  }

  static double resolved_skin(const SystemParameters& parameters, const ParticleStore& p) {
    require_non_negative("skin", parameters.skin);
    return parameters.skin > 0.0 ? parameters.skin : 0.2 * std::max(p.max_radius(), 1e-300);
  }

  static double lightest_pair_mass(const ParticleStore& p) {
    const auto [first, second] = two_lightest_mobile(p, p.size());
    double lightest = first;
    if (!std::isfinite(lightest)) {  // no mobile grain: any value will do
      for (double m : p.mass)
        lightest = std::min(lightest, m);
      return lightest;
    }
    if (!std::isfinite(second)) return lightest;  // one mobile grain, against fixed ones
    return lightest * second / (lightest + second);
  }

  void check_initial_overlaps() const {
    const ParticleStore& p = m_particles;
    const auto& offsets = m_list.offsets();
    const auto& neighbors = m_list.neighbors();
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (std::int32_t e = offsets[i]; e < offsets[i + 1]; ++e) {
        const std::size_t j = static_cast<std::size_t>(neighbors[e]);
        const Vec3 d = pair_separation(i, j, e);
        const double overlap = p.radius[i] + p.radius[j] - d.norm();
        const double smaller_diameter = 2.0 * std::min(p.radius[i], p.radius[j]);
        if (overlap > m_parameters.max_initial_overlap * smaller_diameter) {
          throw ParameterError(
              "initial_overlap",
              detail::format_value(overlap / smaller_diameter) + " diameters (grains " +
                  std::to_string(p.id[i]) + " and " + std::to_string(p.id[j]) + ")",
              "<= max_initial_overlap = " + detail::format_value(m_parameters.max_initial_overlap) +
                  " diameters");
        }
      }
    }
  }

  [[nodiscard]] Vec3 pair_separation(std::size_t i, std::size_t j, std::int32_t e) const {
    const ParticleStore& p = m_particles;
    return {p.position.x[j] + m_list.image_x()[e] * m_domain.length_x() - p.position.x[i],
            p.position.y[j] + m_list.image_y()[e] * m_domain.length_y() - p.position.y[i],
            p.position.z[j] - p.position.z[i]};
  }

  void rebuild_list() {
    m_list.build(m_particles, m_domain);
    if (m_walls && m_list.sort_count() != m_walls_sorts) {  // the grains were reordered
      m_walls->permute(m_list.permutation());
      m_walls_sorts = m_list.sort_count();
    }
    after_list_change();  // the rows' weights changed
  }

  // After a list build or a restore: the threads' blocks for the new rows, and every entry
  // counted as touching (ContactPass::reset()).
  void after_list_change() {
    m_partition.refresh(m_list.offsets().data(), m_particles.size());
    m_pass.reset(m_list, m_partition, m_particles.size());
  }

  // The rows of thread t of a region of team threads in the contact pass.
  [[nodiscard]] std::pair<std::size_t, std::size_t> contact_block(int t, int team) const noexcept {
    return m_partition.contact_block(t, team, m_list.offsets().data(), m_particles.size());
  }

  // The grains of thread t of a region of team threads in the per-grain loops.
  [[nodiscard]] std::pair<std::size_t, std::size_t> grain_block(int t, int team) const noexcept {
    return m_partition.grain_block(t, team, m_particles.size());
  }

  void check_unique_ids() const {
    std::vector<std::int64_t> ids = m_particles.id;
    std::sort(ids.begin(), ids.end());
    const auto repeated = std::adjacent_find(ids.begin(), ids.end());
    if (repeated != ids.end()) {
      throw_parameter_error("id", *repeated,
                            "unique per grain (pairs are evaluated from the smaller id)");
    }
  }

  // The half kick of every grain.
  void kick() noexcept {
    const auto n = static_cast<std::ptrdiff_t>(m_particles.size());
    BEDLOAD_OMP(parallel if (n >= parallel::min_parallel_items)) {
      const auto [begin, end] = grain_block(parallel::thread_index(), parallel::team_size());
      dem::kick_rows(m_particles, m_dt, begin, end);
    }
  }

  // The first half kick (after the last step's closing kick, when that was deferred) and the
  // drift of every grain, one block at a time in one parallel region, and whether some grain
  // moved far enough to need a new list. The forces are left at 0 for the contact pass
  // (m_forces_cleared), so they are no longer valid.
  [[nodiscard]] bool kick_and_drift() noexcept {
    const std::size_t n = m_particles.size();
    const bool listed = m_list.built_for(n);
    const bool pending = m_kick_pending;
    int moved = 0;
    m_partition.prepare_grain_balance(n);
    BEDLOAD_OMP(parallel reduction(|
                                   : moved) if (static_cast<std::ptrdiff_t>(n) >=
                                                parallel::min_parallel_items)) {
      moved |= kick_drift_block(parallel::thread_index(), parallel::team_size(), pending, listed)
                   ? 1
                   : 0;
    }
    m_forces_valid = false;
    m_forces_cleared = true;
    return moved != 0;
  }

  // Thread \p t's part of kick_and_drift() on its grain block (of a team of \p team): the
  // opening half kick (two with \p pending), the drift, and, with \p listed, whether a grain of
  // the block moved beyond the skin; its time goes to the per-grain balancer.
  bool kick_drift_block(int t, int team, bool pending, bool listed) noexcept {
    const auto start = std::chrono::steady_clock::now();
    const auto [begin, end] = grain_block(t, team);
    if (pending) {
      dem::kick_rows<2, true>(m_particles, m_dt, begin, end);
    } else {
      dem::kick_rows<1, true>(m_particles, m_dt, begin, end);
    }
    dem::drift_rows(m_particles, m_dt, begin, end);
    const bool moved = listed && m_list.moved_beyond_skin(m_particles, begin, end);
    m_partition.record_grain_time(t, parallel::seconds_since(start));
    return moved;
  }

  using Prefetch = SystemParameters::Prefetch;

  // Each grain adds the contributions that the rows of later blocks of the contact pass stored for
  // it (ContactPass::gather()), then its weight and the walls' forces.
  //
  // With \p finish (no external force, or a BlockExternalForce), each thread then applies the
  // external force to its block (\p external, null for none), damps it (local_damping) and, with
  // \p then_kick, kicks it, in the same parallel region: fewer forks and joins per step, and the
  // same operations on each grain.
  template <class Block>
  void gather_contributions(bool finish, bool then_kick, Block* external) noexcept;

  // The part of gather_contributions() that thread \p t of a team of \p team threads does, on
  // its grain block (ThreadPartition::prepare_grain_balance() first, outside the region).
  template <class Block>
  void gather_contributions_block(int t, int team, bool finish, bool then_kick,
                                  Block* external) noexcept;

  // Contacts without write conflicts: blocks of rows in parallel (each writes only the forces of
  // its own grains, which are its rows and the partners it adds to, and its own contributions
  // for partners in earlier blocks), then the gather of those contributions, each thread adding
  // them to its own grains in the order they were stored, and of the weights. Every sum runs in an
  // order fixed by the indices, so the forces are bit-identical for any thread count. A visitor
  // (not thread-safe in general) makes the row pass serial, with the same arithmetic.
  //
  // With no external force or a BlockExternalForce, the external force, the damping and (with
  // \p then_kick) the closing half kick of the step are given in the gather's parallel region
  // (gather_contributions()); the Evaluation says whether the kick was. Without a visitor the
  // contact pass and the gather share one parallel region, the gather starting after a barrier (and
  // a step whose list stands also gives its kicks and drift in that region, see evaluate_forces()).

  // What evaluate_forces() did.
  struct Evaluation {
    bool evaluated = false;  // the forces were evaluated (else the list must be rebuilt first)
    bool kicked = false;     // and the closing half kick was given with them
  };

  // The forces, as above; with \p Drift (no visitor, a list built for the grains), first the
  // step's kicks and drift (kick_and_drift()) and its list check in the same parallel region:
  // if some grain moved beyond the skin, the region ends there and the forces are not
  // evaluated (the caller rebuilds the list and calls again without \p Drift). The external
  // force's prepare() then runs inside the region, on thread 0 before its contact block; an
  // exception from it is thrown after the region, the state then as when prepare() throws
  // after the contact pass.
  template <bool Drift, class External, class Visitor>
  Evaluation evaluate_forces(External& external, Visitor& visit, bool then_kick);

  void apply_local_damping() noexcept {
    const auto n = static_cast<std::ptrdiff_t>(m_particles.size());
    BEDLOAD_OMP(parallel if (n >= parallel::min_parallel_items)) {
      const auto [begin, end] = grain_block(parallel::thread_index(), parallel::team_size());
      dem::damp_rows(m_particles, m_parameters.local_damping, begin, end);
    }
  }

  ParticleStore m_particles;
  Domain m_domain;
  Law m_law;
  SystemParameters m_parameters;  // as given, local_damping as set; the prefetch lives in m_pass
  ContactPass<Law> m_pass;
  NeighborList<History> m_list;
  ThreadPartition m_partition;
  std::optional<Walls<Law>> m_walls;  // the floor and the side walls, if any
  std::size_t m_walls_sorts = 0;      // the list's sort count their histories follow
  parallel::TeamBarrier m_barrier;    // the barriers inside the step's parallel region
  std::vector<int> m_moved;  // per thread: whether a grain of its block moved beyond the skin
  double m_dt = 0.0;
  double m_time = 0.0;
  std::size_t m_steps = 0;
  double m_contact_time = 0.0;
  double m_lightest_pair_mass = 0.0;
  std::size_t m_contacts = 0;
  bool m_forces_valid = false;
  bool m_kick_pending = false;    // step_deferring_kick() left the closing half kick
  bool m_forces_cleared = false;  // kick_and_drift() set the forces to 0 for the contact pass
};

}  // namespace bedload::dem
BEDLOAD_SIMD_KERNELS_END

#include <bedload/dem/detail/force_evaluation.hpp>
