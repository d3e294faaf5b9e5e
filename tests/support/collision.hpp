#pragma once
// Two equal grains collide in an empty periodic box without gravity; the tests measure what
// the contact law delivers.

#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>

namespace bedload_test {

struct CollisionResult {
  double restitution_normal;  // post/pre normal relative speed
  double contact_time;        // steps with a positive normal force × dt, s
  double contact_time_analytic;
  double time_step;
  int steps_in_contact;
  bedload::Vec3 relative_velocity_after;
};

inline CollisionResult collide(const bedload::contact::LinearSpringDashpotParameters& law_params,
                               double speed, double impact_angle, double diameter,
                               double density, double steps_per_contact) {
  using namespace bedload;
  const double r = 0.5 * diameter;
  const double box = 20.0 * diameter;
  dem::ParticleStore p;
  // Grain 1 moves along +x towards grain 0; the impact parameter b = d sin(angle) puts the
  // line of centres at the requested angle to the relative velocity at first touch.
  const double b = diameter * std::sin(impact_angle);
  const double gap = 0.05 * diameter;
  const double x_touch = std::sqrt(diameter * diameter - b * b);
  p.add(Vec3(0.5 * box, 0.5 * box, 0.5 * box), r, density);
  p.add(Vec3(0.5 * box - x_touch - gap, 0.5 * box + b, 0.5 * box), r, density, false,
        Vec3(speed, 0.0, 0.0));
  contact::LinearSpringDashpot law(law_params);
  dem::SystemParameters sp;
  sp.steps_per_contact = steps_per_contact;
  dem::System<contact::LinearSpringDashpot> sys(std::move(p), dem::Domain(box, box, 0.0, 0.0), law,
                                                sp);
  auto normal_speed = [&]() {
    const auto& q = sys.particles();
    const Vec3 n = (q.position[0] - q.position[1]).normalized();
    return (q.velocity[1] - q.velocity[0]).dot(n);  // > 0 approaching
  };
  double before = 0.0;
  int in_contact = 0;
  bool touched = false;
  bool separated = false;
  for (int s = 0; s < 1000000 && !separated; ++s) {
    const double pre = normal_speed();
    sys.step();
    if (sys.contact_count() > 0) {
      if (!touched) before = pre;
      touched = true;
      ++in_contact;
    } else if (touched) {
      separated = true;
    }
  }
  const auto& q = sys.particles();
  CollisionResult result{};
  result.restitution_normal = -normal_speed() / before;
  result.time_step = sys.time_step();
  result.steps_in_contact = in_contact;
  result.contact_time = in_contact * sys.time_step();
  result.contact_time_analytic = sys.contact_time();
  result.relative_velocity_after = q.velocity[1] - q.velocity[0];
  return result;
}

}  // namespace bedload_test
