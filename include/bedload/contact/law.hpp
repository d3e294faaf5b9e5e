#pragma once
/// \file
/// \brief `contact::Law<Normal, Damping, Tangential>`: a contact law composed of a normal
/// elastic part, a normal damping part and a tangential part, evaluated by one formula for a
/// single pair and for SIMD lanes of pairs.
///
/// The parts are stateless kernels (contact/normal.hpp, contact/damping.hpp,
/// contact/tangential.hpp and contact/hertz.hpp). Each is templated on the value type, a double
/// for one pair or a `simd::Pack` for several, so one expression serves both paths and they give
/// the same bits. The Law owns what they share: the per-contact history (the tangential spring
/// and the previous approach speed), the first-step impulse of a contact, the extrapolation of
/// the approach speed to the current instant, the cut of a pulling normal force, and the
/// calibration of the damping for the restitution requested.

#include <bedload/contact/contact_geometry.hpp>
#include <bedload/contact/lubrication.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/core/types.hpp>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::contact {

/// \brief Which of the library's contact laws a configuration is for: the normal part of each
/// library law refuses a configuration that names another (its `from_config`).
enum class ContactModel : std::uint64_t {
  /// \brief LinearSpringDashpot: the linear spring (the paper's law).
  linear_spring_dashpot = 0,
  /// \brief HertzMindlin: the Hertz spring.
  hertz_mindlin = 1
};

/// \brief What the normal elastic part hands the others for one pair or a pack of pairs.
/// \tparam T the value type of the lanes; \tparam K that of the stiffness (double when the
/// part's stiffness does not depend on the overlap, so it is computed once per call).
template <class T, class K>
struct NormalResponse {
  /// \brief Elastic normal force, N.
  T force;
  /// \brief Tangent stiffness dF/dδ, N/m.
  K stiffness;
  /// \brief 2 √(stiffness), √(N/m).
  K two_sqrt_stiffness;
};

/// \brief The requirements on a normal elastic part of a Law (docs/contact.md).
template <class N>
concept NormalPart = std::copy_constructible<N> && requires(const N& n, double m, double e) {
  { N::constant_stiffness } -> std::convertible_to<bool>;
  { N::damping_jumps_at_touch } -> std::convertible_to<bool>;
  { n.response(m, m, m, std::declval<NormalResponse<double, double>&>()) }
  noexcept;
  { n.reference_stiffness(m) } -> std::convertible_to<double>;
  { n.contact_time(m, e) } -> std::convertible_to<double>;
  { n.damping_ratio_for_restitution(e) } -> std::convertible_to<double>;
  { n.unit() } -> std::same_as<N>;
  n.validate();
};

/// \brief The per-contact memory of a Law: the tangential spring elongation ξ and the last
/// approach speed, 32 bytes (two per cache line; the contact pass streams one per listed pair).
struct SpringHistory {
  /// \brief Tangential spring elongation, m.
  Vec3 spring = Vec3::Zero();
  /// \brief Approach speed δ̇ at the previous step (half-step velocities), m/s; NaN (a fresh
  /// history) while the pair did not touch at the previous step. Every bit pattern is valid,
  /// as a checkpointed history must be: any NaN means "not touching".
  double previous_approach = std::numeric_limits<double>::quiet_NaN();
  /// \brief Whether the pair already touched at the previous step.
  ///
  /// Tested on the bits, not with std::isnan(), so that it holds in a user's build with
  /// -ffast-math, which lets the compiler assume that no NaN exists.
  [[nodiscard]] bool touching() const noexcept {
    const auto bits = std::bit_cast<std::uint64_t>(previous_approach);
    constexpr std::uint64_t exponent = 0x7ff0000000000000u;
    constexpr std::uint64_t mantissa = 0x000fffffffffffffu;
    return (bits & exponent) != exponent || (bits & mantissa) == 0;  // not a NaN
  }
};
static_assert(sizeof(SpringHistory) == 32);

/// \brief The per-contact memory of a Law whose damping is chosen per collision
/// (StokesRestitutionDamping): SpringHistory plus the contact's ζ and ζ₂, 48 bytes.
struct ImpactHistory : SpringHistory {
  /// \brief ζ of this contact, chosen at its first step; negative: the pair does not part
  /// (a critical dashpot that may pull).
  double damping_ratio = 0.0;
  /// \brief ζ₂ of this contact's time-step correction.
  double time_step_correction = 0.0;
};
static_assert(sizeof(ImpactHistory) == 48);

/// \brief Whether the damping part \p D chooses its ratio per contact (its `per_contact`).
template <class D>
inline constexpr bool per_contact_damping_v = [] {
  if constexpr (requires { D::per_contact; }) {
    return static_cast<bool>(D::per_contact);
  } else {
    return false;
  }
}();

/// \brief A ContactLaw (and BatchedContactLaw) composed of a normal elastic part \p Normal, a
/// normal damping part \p Damping, a tangential part \p Tangential and, optionally, a
/// lubrication part \p Lubrication that acts across the gap of pairs not yet touching.
///
/// F_n = max(0, F_e(δ) + c_n δ̇), with F_e and its tangent stiffness k(δ) from Normal and c_n
/// from Damping (a function of k, m_eff and dt); the tangential force and the torques come from
/// Tangential, which may use k (Mindlin's k_t ∝ k_n). The parts are composed here:
/// - the first step of a contact, where the touch fell at an instant inside the step: the
///   first step uses F_e + J/dt, J the dashpot's impulse up to t + dt/2, u = δ + δ̇ dt/2 the
///   overlap then: J = c_n u where the dashpot jumps from 0 to c_n δ̇ at the touch (a linear
///   spring), the normal part's first_step_impulse() where it grows from 0 (Hertz: c_n ∝ δ^¼).
///   This removes the phase of the touch from the restitution;
/// - later steps, where the approach speed is the half-step one, dt/2 behind the positions:
///   it is extrapolated to the current instant, (3 δ̇ − δ̇_prev)/2, which makes the dashpot
///   second order in dt;
/// - a contact never pulls (restitution.hpp);
/// - the damping is calibrated once, at construction, so that a head-on collision delivers the
///   restitution requested (Damping::calibrate());
/// - with a lubrication part, a pair within its reach but not touching (δ ≤ 0) feels the
///   film's normal force alone, and its history stays that of a pair not touching, so the
///   solid contact that may follow starts as a fresh one.
///
/// \tparam Normal a NormalPart: LinearSpring or HertzSpring.
/// \tparam Damping RestitutionDamping.
/// \tparam Tangential CoulombSpring.
/// \tparam Lubrication NoLubrication (the default) or NormalLubrication.
template <NormalPart Normal, class Damping, class Tangential, class Lubrication = NoLubrication>
class Law {
 public:
  /// \brief The normal elastic part.
  using normal_type = Normal;
  /// \brief The normal damping part.
  using damping_type = Damping;
  /// \brief The tangential part.
  using tangential_type = Tangential;
  /// \brief The lubrication part.
  using lubrication_type = Lubrication;
  /// \brief Whether the damping is chosen per contact (StokesRestitutionDamping).
  static constexpr bool per_contact = per_contact_damping_v<Damping>;
  /// \brief The per-contact memory.
  using history_type = std::conditional_t<per_contact, ImpactHistory, SpringHistory>;
  /// \brief The lubrication a configuration for this law names: the lubrication part's, or
  /// the damping part's when it models the film itself.
  static constexpr LubricationModel lubrication_model = [] {
    if constexpr (requires { Damping::lubrication_model; }) {
      return Damping::lubrication_model;
    } else {
      return Lubrication::model;
    }
  }();
  /// \brief Whether the law acts on pairs that do not touch (a lubrication part): the
  /// contact pass and the walls then hand it every pair within interaction_gap().
  static constexpr bool acts_across_gaps = Lubrication::enabled;

  /// \brief Compose the parts; each is validated, then the damping is calibrated for
  /// \p normal.
  Law(const Normal& normal, const Damping& damping, const Tangential& tangential,
      const Lubrication& lubrication = {})
      : m_normal(normal), m_damping(damping), m_tangential(tangential), m_lubrication(lubrication) {
    m_normal.validate();
    m_damping.validate();
    m_tangential.validate();
    if constexpr (Lubrication::enabled) m_lubrication.validate();
    m_damping.calibrate(*this);
  }

  /// \brief The law's parts, each from the configuration (their `from_config`): any object
  /// with the fields they read, such as a SimulationConfig.
  /// A configuration with a `lubrication` field must name this law's (Lubrication::model).
  template <class Config>
  [[nodiscard]] static Law from_config(const Config& c) {
    require_lubrication(c, lubrication_model);
    if constexpr (Lubrication::enabled) {
      return Law(Normal::from_config(c), Damping::from_config(c), Tangential::from_config(c),
                 Lubrication::from_config(c));
    } else {
      return Law(Normal::from_config(c), Damping::from_config(c), Tangential::from_config(c));
    }
  }

  /// \brief The lubrication part.
  [[nodiscard]] const Lubrication& lubrication() const noexcept { return m_lubrication; }

  /// \brief The largest gap at which the law acts on grains of radii \p ri and \p rj, m: 0
  /// without a lubrication part, the film's h_c with one.
  [[nodiscard]] double interaction_gap(double ri, double rj) const noexcept {
    if constexpr (Lubrication::enabled) {
      return m_lubrication.reach(ri, rj);
    } else {
      return 0.0 * (ri + rj);
    }
  }

  /// \brief The largest step that keeps the lubrication part stable for pairs whose
  /// m_eff/R*² is at least \p mass_over_radius2 (kg/m²); infinite without one.
  [[nodiscard]] double max_stable_lubrication_step(double mass_over_radius2) const noexcept {
    if constexpr (Lubrication::enabled) {
      return m_lubrication.max_stable_time_step(mass_over_radius2);
    } else {
      return std::numeric_limits<double>::infinity() + 0.0 * mass_over_radius2;
    }
  }

  /// \brief The normal elastic part.
  [[nodiscard]] const Normal& normal() const noexcept { return m_normal; }
  /// \brief The damping part, calibrated.
  [[nodiscard]] const Damping& damping() const noexcept { return m_damping; }
  /// \brief The tangential part.
  [[nodiscard]] const Tangential& tangential() const noexcept { return m_tangential; }

  /// \brief Duration of the normal force in a binary collision of effective mass \p m_eff (at
  /// the normal part's reference impact for a stiffness that grows with the overlap), s.
  [[nodiscard]] double contact_time(double m_eff) const noexcept {
    return m_normal.contact_time(m_eff, m_damping.damping_ratio());
  }

  /// \brief Largest stable velocity-Verlet step for a pair of effective mass \p m_eff, s.
  ///
  /// The fastest mode is the normal spring (ω² = k/m_eff, k the normal part's reference
  /// stiffness) or the tangential one, whose effective stiffness includes rotation: for solid
  /// spheres 1/m_t = (1 + r²m/I)/m_eff = 3.5/m_eff. Verlet with a dashpot of ratio ζ is stable
  /// for ω dt < 2(√(1 + ζ²) − ζ).
  [[nodiscard]] double max_stable_time_step(double m_eff) const noexcept {
    const double k = m_normal.reference_stiffness(m_eff);
    double zeta_n = m_damping.damping_ratio();
    if constexpr (per_contact) zeta_n = m_damping.largest_damping_ratio();
    const double omega_n = std::sqrt(k / m_eff);
    const double omega_t = std::sqrt(3.5 * m_tangential.stiffness(k) / m_eff);
    const double limit_n = 2.0 * (std::sqrt(1.0 + zeta_n * zeta_n) - zeta_n) / omega_n;
    const double zt = m_tangential.damping_ratio;
    const double limit_t = 2.0 * (std::sqrt(1.0 + zt * zt) - zt) / omega_t;
    return limit_n < limit_t ? limit_n : limit_t;
  }

  /// \brief Force and torques of one touching pair; updates the history \p h.
  [[nodiscard]] BEDLOAD_INLINE ContactForce force(const ContactGeometry& g, history_type& h,
                                                  double dt) const noexcept {
    Lane<double> l;
    l.nx = g.normal.x();
    l.ny = g.normal.y();
    l.nz = g.normal.z();
    l.overlap = g.overlap;
    l.vx = g.relative_velocity.x();
    l.vy = g.relative_velocity.y();
    l.vz = g.relative_velocity.z();
    l.mass = g.effective_mass;
    l.ri = g.radius_i;
    l.rj = g.radius_j;
    l.sx = h.spring.x();
    l.sy = h.spring.y();
    l.sz = h.spring.z();
    const bool touching = h.touching();
    l.previous = touching ? h.previous_approach : 0.0;
    l.touching = touching ? 1.0 : 0.0;
    if constexpr (per_contact) {
      l.zeta = touching ? h.damping_ratio : 0.0;
      l.zeta2 = touching ? h.time_step_correction : 0.0;
    }
    lane_force(l, terms(dt));
    h.spring = Vec3(l.sx, l.sy, l.sz);
    h.previous_approach = l.previous;  // the approach now: touching at the next step
    if constexpr (per_contact) {
      h.damping_ratio = l.zeta;
      h.time_step_correction = l.zeta2;
    }
    return ContactForce{Vec3(l.fx, l.fy, l.fz), Vec3(l.tix, l.tiy, l.tiz),
                        Vec3(l.tjx, l.tjy, l.tjz), l.fn};
  }

  /// \brief The same as force() for each of the first \p count pairs of \p g, several pairs
  /// per instruction: a BatchedContactLaw. The histories are \p histories[g.entry[k]]. The
  /// arithmetic is force()'s, operation for operation, so the results are the same bits.
  /// \p P is the pack the lanes run on (System picks it at run time, see simd.hpp): every
  /// width gives the same bits.
  template <class P = simd::Pack>
  BEDLOAD_INLINE void force_batch(const ContactGeometryBatch& g, std::size_t count,
                                  history_type* histories, double dt,
                                  ContactForceBatch& out) const noexcept {
    constexpr std::size_t capacity = ContactGeometryBatch::capacity;
    alignas(64) double sx[capacity];
    alignas(64) double sy[capacity];
    alignas(64) double sz[capacity];
    alignas(64) double previous[capacity];
    alignas(64) double touching[capacity];
    alignas(64) double zeta[per_contact ? capacity : 1];
    alignas(64) double zeta2[per_contact ? capacity : 1];
    count = count < capacity ? count : capacity;
    for (std::size_t k = 0; k < count; ++k) {
      const history_type& h = histories[g.entry[k]];
      sx[k] = h.spring.x();
      sy[k] = h.spring.y();
      sz[k] = h.spring.z();
      const bool was_touching = h.touching();
      previous[k] = was_touching ? h.previous_approach : 0.0;
      touching[k] = was_touching ? 1.0 : 0.0;
      if constexpr (per_contact) {
        zeta[k] = was_touching ? h.damping_ratio : 0.0;
        zeta2[k] = was_touching ? h.time_step_correction : 0.0;
      }
    }
    const Terms t = terms(dt);
    // Whole packs of P's width, then the rest one by one: the same arithmetic.
    constexpr std::size_t w = simd::width_of<P>;
    const std::size_t packed = count - count % w;
    for (std::size_t k = 0; k < packed; k += w)
      lanes<P>(g, k, sx, sy, sz, previous, touching, zeta, zeta2, t, out);
    for (std::size_t k = packed; k < count; ++k)
      lanes<double>(g, k, sx, sy, sz, previous, touching, zeta, zeta2, t, out);
    for (std::size_t k = 0; k < count; ++k) {
      history_type& h = histories[g.entry[k]];
      h.spring = Vec3(sx[k], sy[k], sz[k]);
      h.previous_approach = previous[k];
      if constexpr (per_contact) {
        h.damping_ratio = zeta[k];
        h.time_step_correction = zeta2[k];
      }
    }
  }

  /// \brief Restitution that this law's discrete velocity-Verlet collision delivers for a
  /// head-on impact of the normal part's unit pair (Normal::unit(): stiffness 1, effective
  /// mass 1, radii 1, approach speed 1) with time step \p unit_dt, averaged over \p phases
  /// evenly spread instants of first touch within a step. For a LinearSpring, \p unit_dt is
  /// ω₀ dt. Used by the damping's calibration and by the tests.
  [[nodiscard]] double discrete_restitution(double unit_dt, int phases = 16) const noexcept {
    Law unit = *this;
    unit.m_normal = m_normal.unit();
    double sum = 0.0;
    for (int k = 0; k < phases; ++k) {
      const double dt = unit_dt;
      double overlap = -(k + 0.5) / phases * dt;
      double approach = 1.0;
      double fn = 0.0;
      bool touched = false;
      history_type h;
      for (int step = 0; step < 1000000; ++step) {
        const double half = approach - 0.5 * dt * fn;
        overlap += dt * half;
        if (overlap > 0.0) {
          const ContactGeometry g{Vec3::UnitX(), overlap, Vec3(half, 0.0, 0.0), 1.0, 1.0, 1.0};
          fn = unit.force(g, h, dt).normal_force;
          touched = true;
        } else {
          fn = 0.0;
          h = history_type{};
          if (touched) {
            approach = half;
            break;
          }
        }
        approach = half - 0.5 * dt * fn;
      }
      sum += -approach;
    }
    return sum / phases;
  }

  /// \brief The damping part, for its calibration (Damping::calibrate()) alone.
  [[nodiscard]] Damping& damping_for_calibration() noexcept { return m_damping; }

 private:
  // One pair's (T = double) or a pack of pairs' (T = simd::Pack) inputs, history and results.
  template <class T>
  struct Lane {
    T nx, ny, nz, overlap, vx, vy, vz, mass, ri, rj;  // the geometry
    T sx, sy, sz, previous, touching;                 // the history, updated in place
    T zeta, zeta2;                                    // a per-contact damping's ratios
    T fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, fn;   // the results
  };
  using ConstantResponse = NormalResponse<double, double>;
  // What depends on the time step and the parts alone, computed once per call: with a
  // constant stiffness, the damping's and the tangential part's stiffness terms too.
  struct Terms {
    double dt, half_dt;
    ConstantResponse normal;  // the stiffness terms (force unused) for a constant stiffness
    typename Damping::template Terms<double> damping;
    typename Tangential::template Terms<double> tangential;
  };
  [[nodiscard]] Terms terms(double dt) const noexcept {
    Terms t{dt, 0.5 * dt, {}, {}, {}};
    if constexpr (Normal::constant_stiffness) {
      m_normal.response(0.0, 1.0, 1.0, t.normal);
      m_damping.terms(t.normal.stiffness, dt, t.damping);
      m_tangential.terms(t.normal.stiffness, t.tangential);
    }
    return t;
  }

  // Slots [k, k + width of T) of a batch through lane_force().
  template <class T>
  BEDLOAD_INLINE void lanes(const ContactGeometryBatch& g, std::size_t k, double* sx, double* sy,
                            double* sz, double* previous, const double* touching, double* zeta,
                            double* zeta2, const Terms& t, ContactForceBatch& out) const noexcept {
    Lane<T> l;
    l.nx = simd::load<T>(g.normal_x + k);
    l.ny = simd::load<T>(g.normal_y + k);
    l.nz = simd::load<T>(g.normal_z + k);
    l.overlap = simd::load<T>(g.overlap + k);
    l.vx = simd::load<T>(g.velocity_x + k);
    l.vy = simd::load<T>(g.velocity_y + k);
    l.vz = simd::load<T>(g.velocity_z + k);
    l.mass = simd::load<T>(g.effective_mass + k);
    l.ri = simd::load<T>(g.radius_i + k);
    l.rj = simd::load<T>(g.radius_j + k);
    l.sx = simd::load<T>(sx + k);
    l.sy = simd::load<T>(sy + k);
    l.sz = simd::load<T>(sz + k);
    l.previous = simd::load<T>(previous + k);
    l.touching = simd::load<T>(touching + k);
    if constexpr (per_contact) {
      l.zeta = simd::load<T>(zeta + k);
      l.zeta2 = simd::load<T>(zeta2 + k);
    }
    lane_force(l, t);
    if constexpr (per_contact) {
      simd::store(zeta + k, l.zeta);
      simd::store(zeta2 + k, l.zeta2);
    }
    simd::store(sx + k, l.sx);
    simd::store(sy + k, l.sy);
    simd::store(sz + k, l.sz);
    simd::store(previous + k, l.previous);
    simd::store(out.force_x + k, l.fx);
    simd::store(out.force_y + k, l.fy);
    simd::store(out.force_z + k, l.fz);
    simd::store(out.torque_i_x + k, l.tix);
    simd::store(out.torque_i_y + k, l.tiy);
    simd::store(out.torque_i_z + k, l.tiz);
    simd::store(out.torque_j_x + k, l.tjx);
    simd::store(out.torque_j_y + k, l.tjy);
    simd::store(out.torque_j_z + k, l.tjz);
    simd::store(out.normal_force + k, l.fn);
  }

  // The normal force of the lanes and the tangential part's terms, with the stiffness terms
  // computed once per call (constant stiffness) or per lane.
  template <class T>
  BEDLOAD_INLINE void lane_force(Lane<T>& l, const Terms& t) const noexcept {
    if constexpr (Normal::constant_stiffness) {
      NormalResponse<T, double> r;
      m_normal.response(l.overlap, l.ri, l.rj, r);
      lane_force(l, t, r.force, t.normal, t.damping, t.tangential);
    } else {
      NormalResponse<T, T> r;
      m_normal.response(l.overlap, l.ri, l.rj, r);
      typename Damping::template Terms<T> damping;
      m_damping.terms(r.stiffness, t.dt, damping);
      typename Tangential::template Terms<T> tangential;
      m_tangential.terms(r.stiffness, tangential);
      lane_force(l, t, r.force, r, damping, tangential);
    }
  }

  // The law for one pair (T = double) or a pack of them (T = simd::Pack), without branches:
  // both cases of each choice are computed and one is selected per lane. force() and
  // force_batch() run the same operations, so they give the same bits (with floating-point
  // contraction off, as in this project's builds).
  template <class T, class R, class DT, class TT>
  BEDLOAD_INLINE void lane_force(Lane<T>& l, const Terms& t, const T& elastic, const R& normal,
                                 const DT& damping, const TT& tangential) const noexcept {
    using simd::both;
    using simd::select;
    const double dt = t.dt;
    const T sqrt_m = simd::sqrt(l.mass);
    const T approach = (l.vx * l.nx + l.vy * l.ny) + l.vz * l.nz;
    T cn;
    if constexpr (per_contact) {  // a new contact's ratios from its approach speed
      const auto fresh = simd::equal(l.touching, 0.0);
      if (simd::any(fresh)) m_damping.choose(l, fresh, approach);
      m_damping.coefficient(normal, damping, sqrt_m, l.mass, l.zeta, l.zeta2, cn);
    } else {
      m_damping.coefficient(normal, damping, sqrt_m, l.mass, cn);
    }
    const T vtx = l.vx - approach * l.nx;
    const T vty = l.vy - approach * l.ny;
    const T vtz = l.vz - approach * l.nz;

    // First step of an impact: the grains touched t_in = δ/δ̇ ago, inside the last step; the
    // dashpot's impulse up to t + dt/2 is c_n u for a dashpot that jumps at the touch, and
    // ∫₀ᵘ c_n(s) ds for one that grows from 0 (see the class comment). The spring force starts
    // from 0 continuously and needs no such care.
    const auto first = both(both(simd::equal(l.touching, 0.0), simd::greater(approach, 0.0)),
                            simd::less(l.overlap, approach * dt));
    T fn_first = l.overlap * 0.0;
    T since_touch = fn_first;
    if (simd::any(first)) {  // rare: skip the divisions when no lane needs them
      const T u = l.overlap + t.half_dt * approach;
      if constexpr (Normal::damping_jumps_at_touch) {
        fn_first = elastic + cn * u / dt;
      } else {  // the dashpot grows from 0 with δ: the normal part integrates it up to u
        T impulse;
        m_normal.first_step_impulse(cn, l.overlap, u, impulse);
        fn_first = elastic + impulse / dt;
      }
      since_touch = l.overlap / approach;
    }

    // Later steps: the approach speed extrapolated to the current instant.
    const T approach_now = 1.5 * approach - 0.5 * l.previous;
    const T fn_later = elastic + cn * approach_now;
    T fn = select(first, fn_first, fn_later);
    // A pair that does not part (a per-contact damping's ζ < 0): a critical dashpot on the
    // half-step approach speed, whose discrete motion does not oscillate, so the overlap
    // relaxes to zero without crossing it; it may pull, and the pull is kept out of the
    // Coulomb limit.
    T pull = fn * 0.0;
    if constexpr (per_contact) {
      const auto held = simd::less(l.zeta, 0.0);
      fn = select(held, elastic + normal.two_sqrt_stiffness * sqrt_m * approach, fn);
      pull = select(both(held, simd::less(fn, 0.0)), fn, 0.0);
    }
    fn = select(simd::greater(fn, 0.0), fn, 0.0);  // a contact never pulls (see restitution.hpp)

    m_tangential.apply(l, tangential, first, since_touch, vtx, vty, vtz, sqrt_m, fn, dt);
    if constexpr (per_contact) {
      l.fx = l.fx - pull * l.nx;
      l.fy = l.fy - pull * l.ny;
      l.fz = l.fz - pull * l.nz;
      fn = fn + pull;
    }
    l.previous = approach;
    l.fn = fn;
    if constexpr (Lubrication::enabled) apart_lanes(l, approach);
  }

  // The lanes whose grains do not touch (δ ≤ 0) feel the film's force alone, and their history
  // becomes that of a pair not touching (no spring; a NaN approach speed).
  template <class T>
  BEDLOAD_INLINE void apart_lanes(Lane<T>& l, const T& approach) const noexcept {
    using simd::select;
    const auto solid = simd::greater(l.overlap, 0.0);
    const T gap = select(simd::less(l.overlap, 0.0), -l.overlap, 0.0);
    T film;
    m_lubrication.force(gap, approach, l.ri, l.rj, film);
    constexpr double none = std::numeric_limits<double>::quiet_NaN();
    l.fx = select(solid, l.fx, -film * l.nx);
    l.fy = select(solid, l.fy, -film * l.ny);
    l.fz = select(solid, l.fz, -film * l.nz);
    l.tix = select(solid, l.tix, 0.0);
    l.tiy = select(solid, l.tiy, 0.0);
    l.tiz = select(solid, l.tiz, 0.0);
    l.tjx = select(solid, l.tjx, 0.0);
    l.tjy = select(solid, l.tjy, 0.0);
    l.tjz = select(solid, l.tjz, 0.0);
    l.sx = select(solid, l.sx, 0.0);
    l.sy = select(solid, l.sy, 0.0);
    l.sz = select(solid, l.sz, 0.0);
    l.previous = select(solid, l.previous, none);
    l.fn = select(solid, l.fn, film);
  }

  Normal m_normal;
  Damping m_damping;
  Tangential m_tangential;
  [[no_unique_address]] Lubrication m_lubrication;
};

}  // namespace bedload::contact
BEDLOAD_SIMD_KERNELS_END
