#pragma once
/// \file
/// \brief The paper's contact law (§2.1): linear spring-dashpot normal force with a constant
/// restitution coefficient, tangential spring with a Coulomb limit.

#include <bedload/contact/contact_geometry.hpp>
#include <bedload/contact/restitution.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/core/types.hpp>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

BEDLOAD_SIMD_KERNELS_BEGIN
namespace bedload::contact {

/// \brief Parameters of LinearSpringDashpot, SI units.
struct LinearSpringDashpotParameters {
  /// \brief Normal spring stiffness k_n, N/m (> 0). See rigid_grain_stiffness() for the paper's
  /// rule.
  double normal_stiffness = 1e5;
  /// \brief k_t / k_n (> 0). 0.5 in the published runs.
  double tangential_stiffness_ratio = 0.5;
  /// \brief Normal restitution coefficient e_n ∈ (0, 1], delivered exactly by a binary collision.
  double restitution = 0.5;
  /// \brief Coulomb friction coefficient μ ≥ 0: |F_t| ≤ μ F_n.
  double friction = 0.4;
  /// \brief Tangential damping ratio ζ_t ≥ 0, c_t = 2 ζ_t √(m_eff k_t); 0 (off) by default.
  double tangential_damping_ratio = 0.0;
};

/// \brief The paper's stiffness rule for rigid grains: k_n = ratio × P_max × d, where P_max is
/// the largest static granular pressure in the bed (at the bottom of the mobile layers).
/// ratio ≥ 10⁴ keeps the overlaps below about 10⁻⁴ d there.
inline double rigid_grain_stiffness(double max_pressure, double diameter, double ratio = 1e4) {
  require_positive("max_pressure", max_pressure);
  require_positive("diameter", diameter);
  require_positive("stiffness_ratio", ratio);
  return ratio * max_pressure * diameter;
}

/// \brief Linear spring-dashpot with Coulomb friction; a ContactLaw.
///
/// Normal: F_n = max(0, k_n δ + c_n δ̇), c_n = 2 ζ_n √(m_eff k_n), with ζ_n chosen by
/// damping_ratio_for_restitution() so that the cut-off force delivers e_n exactly.
/// Tangential: a spring ξ (the history) that is first rotated into the current tangent plane
/// (keeping its length, so a rolling pair does not lose or gain stored force), then
/// incremented by v_t dt; F_t = −k_t ξ − c_t v_t, capped at μ F_n, in which case ξ is truncated
/// to the spring length that gives the capped force. Torques are r n × F_t on both grains.
class LinearSpringDashpot {
 public:
  /// \brief The per-contact memory: the tangential spring elongation ξ and the last approach
  /// speed, 32 bytes (two per cache line; the contact pass streams one per listed pair).
  struct history_type {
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
  static_assert(sizeof(history_type) == 32);

  /// \brief Validate \p parameters and precompute the damping ratios.
  explicit LinearSpringDashpot(const LinearSpringDashpotParameters& parameters = {})
      : m_p(parameters) {
    require_positive("normal_stiffness", m_p.normal_stiffness);
    require_positive("tangential_stiffness_ratio", m_p.tangential_stiffness_ratio);
    require_in_range("restitution", m_p.restitution, 0.0, 1.0, Bounds::left_open);
    require_non_negative("friction", m_p.friction);
    require_non_negative("tangential_damping_ratio", m_p.tangential_damping_ratio);
    m_kt = m_p.normal_stiffness * m_p.tangential_stiffness_ratio;
    m_inverse_kt = 1.0 / m_kt;
    m_zeta_n = damping_ratio_for_restitution(m_p.restitution);
    m_two_sqrt_kn = 2.0 * std::sqrt(m_p.normal_stiffness);
    m_two_zeta_t_sqrt_kt = 2.0 * m_p.tangential_damping_ratio * std::sqrt(m_kt);
    if (m_zeta_n > 0.0) m_zeta_dt2 = calibrate_time_step_correction();
  }

  /// \brief The parameters this law was built from.
  [[nodiscard]] const LinearSpringDashpotParameters& parameters() const noexcept { return m_p; }
  /// \brief Normal damping ratio ζ_n that delivers the requested restitution.
  [[nodiscard]] double normal_damping_ratio() const noexcept { return m_zeta_n; }
  /// \brief Tangential stiffness k_t, N/m.
  [[nodiscard]] double tangential_stiffness() const noexcept { return m_kt; }

  /// \brief Duration of the normal force in a binary collision of effective mass \p m_eff, s.
  [[nodiscard]] double contact_time(double m_eff) const noexcept {
    return dimensionless_contact_time(m_zeta_n) * std::sqrt(m_eff / m_p.normal_stiffness);
  }

  /// \brief Largest stable velocity-Verlet step for a pair of effective mass \p m_eff, s.
  ///
  /// The fastest mode is the normal spring (ω² = k_n/m_eff) or the tangential one, whose
  /// effective stiffness includes rotation: for solid spheres 1/m_t = (1 + r²m/I)/m_eff
  /// = 3.5/m_eff. Verlet with a dashpot of ratio ζ is stable for ω dt < 2(√(1 + ζ²) − ζ).
  [[nodiscard]] double max_stable_time_step(double m_eff) const noexcept {
    const double omega_n = std::sqrt(m_p.normal_stiffness / m_eff);
    const double omega_t = std::sqrt(3.5 * m_kt / m_eff);
    const double limit_n = 2.0 * (std::sqrt(1.0 + m_zeta_n * m_zeta_n) - m_zeta_n) / omega_n;
    const double zt = m_p.tangential_damping_ratio;
    const double limit_t = 2.0 * (std::sqrt(1.0 + zt * zt) - zt) / omega_t;
    return limit_n < limit_t ? limit_n : limit_t;
  }

  /// \brief Force and torques of one touching pair; updates the tangential spring \p h.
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
    lane_force(l, dt_terms(dt));
    h.spring = Vec3(l.sx, l.sy, l.sz);
    h.previous_approach = l.previous;  // the approach now: touching at the next step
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
    count = count < capacity ? count : capacity;
    for (std::size_t k = 0; k < count; ++k) {
      const history_type& h = histories[g.entry[k]];
      sx[k] = h.spring.x();
      sy[k] = h.spring.y();
      sz[k] = h.spring.z();
      const bool was_touching = h.touching();
      previous[k] = was_touching ? h.previous_approach : 0.0;
      touching[k] = was_touching ? 1.0 : 0.0;
    }
    const DtTerms t = dt_terms(dt);
    // Whole packs of P's width, then the rest one by one: the same arithmetic.
    constexpr std::size_t w = simd::width_of<P>;
    const std::size_t packed = count - count % w;
    for (std::size_t k = 0; k < packed; k += w)
      lanes<P>(g, k, sx, sy, sz, previous, touching, t, out);
    for (std::size_t k = packed; k < count; ++k)
      lanes<double>(g, k, sx, sy, sz, previous, touching, t, out);
    for (std::size_t k = 0; k < count; ++k) {
      history_type& h = histories[g.entry[k]];
      h.spring = Vec3(sx[k], sy[k], sz[k]);
      h.previous_approach = previous[k];
    }
  }

  /// \brief The coefficient ζ₂ of the time-step correction of the damping ratio.
  [[nodiscard]] double damping_time_step_correction() const noexcept { return m_zeta_dt2; }

  /// \brief Restitution that this law's discrete velocity-Verlet collision delivers for a
  /// head-on impact with ω₀ dt = \p omega_dt, averaged over \p phases evenly spread instants
  /// of first touch within a step. Used for the calibration and by the tests.
  [[nodiscard]] double discrete_restitution(double omega_dt, int phases = 16) const noexcept {
    // Dimensionless pair: k_n = 1, m_eff = 1, approach speed 1; the damping ratio and its
    // correction are the same in any units.
    LinearSpringDashpot unit = *this;
    unit.m_p.normal_stiffness = 1.0;
    unit.m_two_sqrt_kn = 2.0;
    double sum = 0.0;
    for (int k = 0; k < phases; ++k) {
      const double dt = omega_dt;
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

 private:
  /// The dashpot integrated by velocity Verlet dissipates a little more than the continuous
  /// one: the delivered restitution falls short of e_n by a relative amount C(e_n) (ω₀ dt)²
  /// (second order, since the first step and the half-step lag are treated above). Raising
  /// the damping ratio to ζ_n + ζ₂ (ω₀ dt)² cancels that term for every pair and time step.
  /// ζ₂ is found once, by bisection on a phase-averaged discrete collision at 10 steps per
  /// contact; what remains is fourth order plus a spread of a few tenths of a percent with the
  /// phase of the touch (see tests/contact and docs/contact.md).
  double calibrate_time_step_correction() const noexcept {
    const double omega_dt = dimensionless_contact_time(m_zeta_n) / 10.0;
    const double x2 = omega_dt * omega_dt;
    LinearSpringDashpot trial = *this;
    auto delivered = [&](double zeta2) {
      trial.m_zeta_dt2 = zeta2;
      return trial.discrete_restitution(omega_dt);
    };
    // Bracket: ζ₂ = −ζ_n/x² means no damping at the reference step (e ≈ 1); raise ζ₂ from 0
    // in small increments until the collision is dissipative enough. (Far larger damping
    // would leave the explicit scheme's accurate range, where e rises again.)
    double lo = -m_zeta_n / x2;
    double hi = 0.0;
    for (int k = 0; k < 100 && delivered(hi) > m_p.restitution; ++k) {
      lo = hi;
      hi += 0.05 * m_zeta_n / x2;
    }
    for (int iteration = 0; iteration < 60; ++iteration) {
      const double mid = 0.5 * (lo + hi);
      (delivered(mid) > m_p.restitution ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

  // One pair's (T = double) or a pack of pairs' (T = simd::Pack) inputs, history and results.
  template <class T>
  struct Lane {
    T nx, ny, nz, overlap, vx, vy, vz, mass, ri, rj;  // the geometry
    T sx, sy, sz, previous, touching;                 // the history, updated in place
    T fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, fn;   // the results
  };
  // What depends on the time step alone, computed once per call.
  struct DtTerms {
    double dt, half_dt, damping_dt2;
  };
  [[nodiscard]] DtTerms dt_terms(double dt) const noexcept {
    return DtTerms{dt, 0.5 * dt, m_zeta_dt2 * m_p.normal_stiffness * dt * dt};
  }

  // Slots [k, k + width of T) of a batch through lane_force().
  template <class T>
  BEDLOAD_INLINE void lanes(const ContactGeometryBatch& g, std::size_t k, double* sx, double* sy,
                            double* sz, double* previous, const double* touching, const DtTerms& t,
                            ContactForceBatch& out) const noexcept {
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
    lane_force(l, t);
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

  // The law for one pair (T = double) or a pack of them (T = simd::Pack), without branches:
  // both cases of each choice are computed and one is selected per lane. force() and
  // force_batch() run the same operations, so they give the same bits (with floating-point
  // contraction off, as in this project's builds).
  template <class T>
  BEDLOAD_INLINE void lane_force(Lane<T>& l, const DtTerms& t) const noexcept {
    using simd::both;
    using simd::select;
    const double dt = t.dt;
    const double kn = m_p.normal_stiffness;
    const double kt = m_kt;
    const T sqrt_m = simd::sqrt(l.mass);
    const T approach = (l.vx * l.nx + l.vy * l.ny) + l.vz * l.nz;
    // ζ = ζ_n + ζ₂ (ω₀ dt)², with (ω₀ dt)² = k_n dt²/m_eff: see calibrate_time_step_correction().
    const T cn = m_two_sqrt_kn * sqrt_m * (m_zeta_n + t.damping_dt2 / l.mass);
    const T vtx = l.vx - approach * l.nx;
    const T vty = l.vy - approach * l.ny;
    const T vtz = l.vz - approach * l.nz;

    // First step of an impact: the grains touched t_in = δ/δ̇ ago, inside the last step.
    // The dashpot force jumps from 0 to c_n δ̇ at the touch; its impulse up to t + dt/2 is
    // exactly c_n u, with u = δ + δ̇ dt/2 the overlap then. Using that impulse instead of
    // c_n δ̇ dt removes the first-order error that the phase of the touch within the step
    // would otherwise put into the delivered restitution. (The spring force starts from 0
    // continuously and needs no such care.)
    const auto first = both(both(simd::equal(l.touching, 0.0), simd::greater(approach, 0.0)),
                            simd::less(l.overlap, approach * dt));
    T fn_first = l.overlap * 0.0;
    T since_touch = fn_first;
    if (simd::any(first)) {  // rare: skip the divisions when no lane needs them
      const T u = l.overlap + t.half_dt * approach;
      fn_first = kn * l.overlap + cn * u / dt;
      since_touch = l.overlap / approach;
    }

    // Later steps: the relative velocity handed over is the half-step one, dt/2 behind the
    // positions; extrapolating the approach speed linearly to the current instant makes the
    // dashpot second order in dt, so the delivered restitution converges as (dt/t_c)².
    const T approach_now = 1.5 * approach - 0.5 * l.previous;
    const T fn_later = kn * l.overlap + cn * approach_now;
    // Rotate the spring into the current tangent plane, keeping its length: project, then
    // rescale by f = (1 − c)^(−1/2), c = (ξ·n)²/|ξ|². The normal turns little in one step
    // (c ~ 1e-6), where the series 1 + c/2 + 3c²/8 + 5c³/16 is exact to round-off (the next
    // term, 35c⁴/128, is below 3e-17 for c < 1e-4).
    const T xi_len2 = (l.sx * l.sx + l.sy * l.sy) + l.sz * l.sz;
    const T xi_n = (l.sx * l.nx + l.sy * l.ny) + l.sz * l.nz;
    const T c = xi_n * xi_n / xi_len2;
    const T series = 1.0 + c * (0.5 + c * (0.375 + c * 0.3125));
    T f = series;
    if (simd::any(simd::greater_equal(c, 1e-4))) {  // rare: a normal that turned fast
      const T exact = 1.0 / simd::sqrt(1.0 - c);
      f = select(simd::less(c, 1e-4), series,
                 select(simd::less(c, 1.0), exact, 0.0));  // c ≥ 1: ξ along n
    }
    const auto has_spring = simd::greater(xi_len2, 0.0);
    const T rx = select(has_spring, (l.sx - xi_n * l.nx) * f, l.sx);
    const T ry = select(has_spring, (l.sy - xi_n * l.ny) * f, l.sy);
    const T rz = select(has_spring, (l.sz - xi_n * l.nz) * f, l.sz);

    T xix = select(first, vtx * since_touch, rx + vtx * dt);
    T xiy = select(first, vty * since_touch, ry + vty * dt);
    T xiz = select(first, vtz * since_touch, rz + vtz * dt);
    T fn = select(first, fn_first, fn_later);
    fn = select(simd::greater(fn, 0.0), fn, 0.0);  // a contact never pulls (see restitution.hpp)

    const T ct = m_two_zeta_t_sqrt_kt * sqrt_m;
    T ftx = -kt * xix - ct * vtx;
    T fty = -kt * xiy - ct * vty;
    T ftz = -kt * xiz - ct * vtz;
    const T ft_max = m_p.friction * fn;
    const T ft_len2 = (ftx * ftx + fty * fty) + ftz * ftz;
    // Sliding lanes: scale the force to the Coulomb limit and truncate the spring to match.
    // Computed for every pack, then selected: in a moving bed enough lanes slide that a branch
    // on "any lane slides" is mispredicted often, which cost more than the square root and
    // division it skips (3.5% of the coupled step). The lanes that do not slide discard it,
    // and take the root of 1 (|F_t| may be 0 there, and 0/0 would raise FE_INVALID).
    const auto sliding = simd::greater(ft_len2, ft_max * ft_max);
    const T scale = ft_max / simd::sqrt(select(sliding, ft_len2, 1.0));
    ftx = select(sliding, ftx * scale, ftx);
    fty = select(sliding, fty * scale, fty);
    ftz = select(sliding, ftz * scale, ftz);
    xix = select(sliding, -(ftx + ct * vtx) * m_inverse_kt, xix);
    xiy = select(sliding, -(fty + ct * vty) * m_inverse_kt, xiy);
    xiz = select(sliding, -(ftz + ct * vtz) * m_inverse_kt, xiz);

    const T cx = l.ny * ftz - l.nz * fty;  // n × F_t
    const T cy = l.nz * ftx - l.nx * ftz;
    const T cz = l.nx * fty - l.ny * ftx;
    l.sx = xix;
    l.sy = xiy;
    l.sz = xiz;
    l.previous = approach;
    l.fx = -fn * l.nx + ftx;
    l.fy = -fn * l.ny + fty;
    l.fz = -fn * l.nz + ftz;
    l.tix = l.ri * cx;
    l.tiy = l.ri * cy;
    l.tiz = l.ri * cz;
    l.tjx = l.rj * cx;
    l.tjy = l.rj * cy;
    l.tjz = l.rj * cz;
    l.fn = fn;
  }

  LinearSpringDashpotParameters m_p;
  double m_kt = 0.0;
  double m_inverse_kt = 0.0;
  double m_zeta_n = 0.0;
  double m_zeta_dt2 = 0.0;
  double m_two_sqrt_kn = 0.0;
  double m_two_zeta_t_sqrt_kt = 0.0;
};

}  // namespace bedload::contact
BEDLOAD_SIMD_KERNELS_END
