#pragma once
/// \file
/// \brief Measure the restitution of a grain that meets a fixed grain or a wall through a
/// viscous film: e against the Stokes number, for a lubricated contact law or one whose
/// restitution depends on the Stokes number.

#include <algorithm>
#include <bedload/contact/concepts.hpp>
#include <bedload/core/error.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <numbers>

namespace bedload::dem {

/// \brief What the grain meets.
enum class ReboundTarget {
  /// \brief A fixed grain of the same diameter (R* = r/2, m_eff = m).
  grain,
  /// \brief A plane of infinite mass (R* = r, m_eff = m), as in the experiments of Joseph et
  /// al. (2001) and Gondret et al. (2002).
  wall
};

/// \brief The collision to measure, SI units.
struct ImmersedReboundSetup {
  /// \brief Grain diameter d, m.
  double diameter = 0.006;
  /// \brief Grain density ρ_p, kg/m³.
  double density = 2500.0;
  /// \brief Dynamic viscosity η of the fluid, m; sets the Stokes numbers reported (the law's
  /// own viscosity sets the forces).
  double viscosity = 1e-3;
  /// \brief Normal speed at which the grain arrives, m/s (> 0).
  double speed = 0.1;
  /// \brief What it meets.
  ReboundTarget target = ReboundTarget::grain;
  /// \brief Time steps per contact time (≥ 1).
  double steps_per_contact = 10.0;
  /// \brief And at most this fraction of the time to cross the roughness ε_r at the impact
  /// speed (> 0), for a law with a film: the film's force changes over ε_r.
  double film_resolution = 0.1;
  /// \brief The roughness ε_r the resolution refers to, m (0: not limited).
  double roughness = 0.0;
  /// \brief The gap the grain starts from, m; 0: 1.5 × the law's reach, or 0.05 d.
  double start_gap = 0.0;
};

/// \brief What measure_immersed_rebound() found.
struct ImmersedReboundResult {
  /// \brief Normal speed leaving the law's reach over the speed entering it (0: no rebound).
  double restitution = 0.0;
  /// \brief Whether the grain left the reach again.
  bool rebounded = false;
  /// \brief Whether the surfaces touched (δ > 0 at some step).
  bool touched = false;
  /// \brief St = ρ_p v d/(9η), the experiments' Stokes number (m_eff v/(6πη R*²) against a
  /// wall).
  double stokes = 0.0;
  /// \brief St* = m_eff v/(6πη R*²) of the pair (4 St against a fixed grain of the same size).
  double pair_stokes = 0.0;
  /// \brief Normal speed at the first solid contact over the arrival speed (0: never touched).
  double speed_at_touch = 0.0;
  /// \brief Time step used, s.
  double time_step = 0.0;
};

/// \brief One grain arrives at \p setup.speed along −z at a fixed grain below it, or at the
/// floor z = 0, from outside the reach of \p law (no gravity, no fluid but the law's own film),
/// and leaves again or does not. The restitution is the ratio of the normal speeds when it
/// leaves the law's reach and when it entered it; the grain that comes to rest within the
/// reach (its speed below 10⁻⁹ of the arrival speed) or turns back towards the target has
/// not rebounded.
template <ContactLaw Law>
ImmersedReboundResult measure_immersed_rebound(const Law& law, const ImmersedReboundSetup& s) {
  require_positive("diameter", s.diameter);
  require_positive("density", s.density);
  require_positive("viscosity", s.viscosity);
  require_positive("speed", s.speed);
  require_positive("film_resolution", s.film_resolution);
  require_non_negative("roughness", s.roughness);
  require_non_negative("start_gap", s.start_gap);
  const double d = s.diameter;
  const double r = 0.5 * d;
  const bool wall = s.target == ReboundTarget::wall;
  const double reduced = wall ? r : 0.5 * r;
  const double reach = law.interaction_gap(r, wall ? 1e12 * r : r);
  const double start = s.start_gap > 0.0 ? s.start_gap : (reach > 0.0 ? 1.5 * reach : 0.05 * d);
  const double box = 20.0 * d;
  const double centre = 0.5 * box;

  ParticleStore p;
  double target_top = 0.0;  // where the arriving grain touches: its centre's height then
  if (wall) {
    target_top = r;
  } else {
    p.add(Vec3(centre, centre, 2.0 * d), r, s.density, true);
    target_top = 2.0 * d + d;
  }
  p.add(Vec3(centre, centre, target_top + start), r, s.density, false, Vec3(0.0, 0.0, -s.speed));
  const std::size_t moving = p.size() - 1;
  const double mass = p.mass[moving];

  SystemParameters sp;
  sp.steps_per_contact = s.steps_per_contact;
  if (wall) sp.floor = FloorParameters{true, 0.0, 1.0};
  {
    const System<Law> probe(p, Domain(box, box, 0.0, 0.0), law, sp);
    double dt = probe.time_step();
    if (s.roughness > 0.0) dt = std::min(dt, s.film_resolution * s.roughness / s.speed);
    sp.time_step = dt;
  }
  System<Law> sys(std::move(p), Domain(box, box, 0.0, 0.0), law, sp);

  ImmersedReboundResult out;
  out.time_step = sys.time_step();
  out.stokes = s.density * s.speed * d / (9.0 * s.viscosity);
  out.pair_stokes = mass * s.speed / (6.0 * std::numbers::pi * s.viscosity * reduced * reduced);
  const double leave = std::max(reach, 0.0);
  // Every way out ends the loop well before this: leaving the reach, or coming to rest.
  const auto max_steps = static_cast<long>(10.0 * (start + d) / s.speed / out.time_step) + 1000000;
  double previous_speed = s.speed;
  bool separating = false;
  for (long step = 0; step < max_steps; ++step) {
    sys.step();
    const ParticleStore& q = sys.particles();
    const double gap = q.position.z[moving] - target_top;
    const double v = q.velocity.z[moving];  // > 0: leaving
    if (!out.touched) {
      if (gap < 0.0) {
        out.touched = true;
        out.speed_at_touch = previous_speed / s.speed;
      } else if (v > -1e-9 * s.speed) {
        break;  // the film stopped it before the surfaces met
      }
      previous_speed = -v;
      continue;
    }
    if (gap > leave) {
      out.rebounded = v > 0.0;
      out.restitution = out.rebounded ? v / s.speed : 0.0;
      break;
    }
    if (gap >= 0.0 && v > 0.0) separating = true;
    // At rest in the contact or the film, or turned back towards the target after parting.
    if (std::abs(v) < 1e-9 * s.speed || (separating && !(v > 0.0))) break;
  }
  return out;
}

}  // namespace bedload::dem
