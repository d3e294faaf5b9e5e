// Tutorial 1: what does the contact law deliver?
//
// Two equal grains collide in an empty periodic box without gravity. The program measures the
// restitution coefficient and the contact time that the linear spring-dashpot law delivers at
// the chosen time resolution, next to the values requested and predicted, and prints them as
// one JSON object on stdout:
//
//   binary_collision --restitution 0.5 --impact-angle 30 --steps-per-contact 10
//
// Every failure (a bad flag, a value out of range) is reported on stderr with a non-zero exit.
#include <CLI/CLI.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/dem/binary_collision.hpp>
#include <iostream>
#include <nlohmann/json.hpp>

int main(int argc, char** argv) {
  CLI::App app{"Collide two equal grains and measure the restitution and contact time"};
  bedload::contact::LinearSpringDashpotParameters law;
  bedload::dem::BinaryCollisionSetup setup;
  double impact_angle_degrees = 0.0;
  app.add_option("--restitution", law.restitution, "normal restitution e_n, in (0, 1]")
      ->capture_default_str();
  app.add_option("--friction", law.friction, "Coulomb friction coefficient, >= 0")
      ->capture_default_str();
  app.add_option("--impact-angle", impact_angle_degrees,
                 "angle between relative velocity and line of centres, degrees, [0, 90)")
      ->capture_default_str();
  app.add_option("--speed", setup.speed, "relative speed before impact, m/s")
      ->capture_default_str();
  app.add_option("--diameter", setup.diameter, "grain diameter, m")->capture_default_str();
  app.add_option("--density", setup.density, "grain density, kg/m^3")->capture_default_str();
  app.add_option("--stiffness", law.normal_stiffness, "normal stiffness k_n, N/m")
      ->capture_default_str();
  app.add_option("--tangential-ratio", law.tangential_stiffness_ratio, "k_t / k_n")
      ->capture_default_str();
  app.add_option("--steps-per-contact", setup.steps_per_contact, "time step = contact time / this")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    setup.impact_angle = impact_angle_degrees * bedload::constants::pi / 180.0;
    bedload::require_in_range("impact-angle", impact_angle_degrees, 0.0, 90.0,
                              bedload::Bounds::right_open);
    const bedload::contact::LinearSpringDashpot contact_law(law);
    const auto result = bedload::dem::measure_binary_collision(contact_law, setup);
    nlohmann::json out;
    out["restitution_requested"] = law.restitution;
    out["restitution_normal"] = result.restitution_normal;
    out["restitution_tangential"] = result.restitution_tangential;
    out["contact_time"] = result.contact_time;
    out["contact_time_analytic"] = result.contact_time_analytic;
    out["steps_in_contact"] = result.steps_in_contact;
    out["time_step"] = result.time_step;
    out["normal_damping_ratio"] = contact_law.normal_damping_ratio();
    out["parameters"] = {{"friction", law.friction},
                         {"impact_angle_degrees", impact_angle_degrees},
                         {"speed", setup.speed},
                         {"diameter", setup.diameter},
                         {"density", setup.density},
                         {"normal_stiffness", law.normal_stiffness},
                         {"tangential_stiffness_ratio", law.tangential_stiffness_ratio},
                         {"steps_per_contact", setup.steps_per_contact}};
    std::cout << out.dump(2) << '\n';
  } catch (const bedload::Error& e) {
    std::cerr << "binary_collision: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
