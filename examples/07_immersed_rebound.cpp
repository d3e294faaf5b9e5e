// Tutorial 7: how does a grain rebound in a viscous fluid?
//
// One grain arrives at a wall (or at a fixed grain of its size) through a viscous fluid, and
// the contact law decides whether it rebounds: the lubricated law (--model film,
// contact::LubricatedSpringDashpot), or the law whose restitution is a function of the Stokes
// number (--model stokes, contact::StokesSpringDashpot). Over a range of Stokes numbers
// St = rho_p v d / (9 eta), set through the viscosity, the program prints one CSV row per
// collision: the restitution delivered against the analytic one (lubrication theory for the
// same film, or the law's own e_dry f(St)), and whether the grain rebounded at all:
//
//   immersed_rebound --target wall --restitution 0.9 > rebound.csv
//   python3 examples/plot_rebound.py rebound.csv rebound.png
//
// The plot draws e/e_dry against St beside the fit of Legendre et al. (2006) to the
// experiments of Joseph et al. (2001) and Gondret et al. (2002). Only the film acts here (no
// gravity, no drag on the grain): the collision the theory describes. Every failure (a bad
// flag, a value out of range) is reported on stderr with exit status 2.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/stokes_restitution.hpp>
#include <bedload/dem/immersed_rebound.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <string>

int main(int argc, char** argv) {
  CLI::App app{"Rebound of a grain on a wall or a fixed grain through a viscous film: e(St)"};
  double restitution = 0.9;
  double roughness = 1e-3;
  double range = 0.1;
  double diameter = 0.006;
  double density = 2500.0;
  double speed = 0.2;
  double stokes_min = 1.0;
  double stokes_max = 3000.0;
  int points = 40;
  double film_resolution = 0.1;
  double stiffness = 1e5;
  std::string target = "wall";
  std::string model = "film";
  std::string correlation = "exponential";
  double critical_stokes = 10.0;
  double stokes_decay = 35.0;
  app.add_option("--restitution", restitution, "dry restitution e_dry, in (0, 1]")
      ->capture_default_str();
  app.add_option("--roughness", roughness, "roughness epsilon_r, in d (> 0)")
      ->capture_default_str();
  app.add_option("--lubrication-range", range, "the film's reach h_c / R*, in (0, 1]")
      ->capture_default_str();
  app.add_option("--stiffness", stiffness, "normal stiffness k_n, N/m")->capture_default_str();
  app.add_option("--diameter", diameter, "grain diameter d, m")->capture_default_str();
  app.add_option("--density", density, "grain density, kg/m^3")->capture_default_str();
  app.add_option("--speed", speed, "impact speed, m/s")->capture_default_str();
  app.add_option("--stokes-min", stokes_min, "smallest St = rho_p v d/(9 eta), > 0")
      ->capture_default_str();
  app.add_option("--stokes-max", stokes_max, "largest St, > stokes-min")->capture_default_str();
  app.add_option("--points", points, "collisions, spread evenly in log St, >= 2")
      ->capture_default_str();
  app.add_option("--film-resolution", film_resolution,
                 "time step as a fraction of the time to cross the roughness at the impact "
                 "speed, > 0")
      ->capture_default_str();
  app.add_option("--target", target, "what the grain meets: wall or grain")
      ->check(CLI::IsMember({"wall", "grain"}))
      ->capture_default_str();
  app.add_option("--model", model,
                 "film (the lubrication film) or stokes (e = e_dry f(St), no film)")
      ->check(CLI::IsMember({"film", "stokes"}))
      ->capture_default_str();
  app.add_option("--stokes-correlation", correlation,
                 "with --model stokes: exponential (exp(-beta/St)) or lubrication-theory "
                 "(1 - St_c/St)")
      ->check(CLI::IsMember({"exponential", "lubrication-theory"}))
      ->capture_default_str();
  app.add_option("--critical-stokes", critical_stokes, "St_c of lubrication-theory, > 0")
      ->capture_default_str();
  app.add_option("--stokes-decay", stokes_decay, "beta of exponential, > 0")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    bedload::require_positive("stokes-min", stokes_min);
    if (!(stokes_max > stokes_min) || !std::isfinite(stokes_max)) {
      bedload::throw_parameter_error("stokes-max", stokes_max,
                                     "(stokes-min = " + std::to_string(stokes_min) + ", inf)");
    }
    if (points < 2) bedload::throw_parameter_error("points", points, ">= 2");
    bedload::require_positive("diameter", diameter);
    bedload::require_positive("roughness", roughness);
    bedload::require_positive("speed", speed);
    bedload::require_positive("density", density);
    const bool wall = target == "wall";
    const double r = 0.5 * diameter;
    const double reduced = wall ? r : 0.5 * r;
    // St* = m_eff v/(6 pi eta R*^2) of the pair is St against a wall, 4 St against a grain.
    const double pair_factor = wall ? 1.0 : 4.0;

    const bool film_model = model == "film";
    const auto stokes_correlation = correlation == "exponential"
                                        ? bedload::contact::StokesCorrelation::exponential
                                        : bedload::contact::StokesCorrelation::lubrication_theory;
    const double stokes_constant = correlation == "exponential" ? stokes_decay : critical_stokes;
    std::fprintf(stderr,
                 "immersed_rebound: model %s, target %s, e_dry %.6g, roughness %.6g d, range "
                 "%.6g R*, correlation %s (%.6g), d %.6g m, rho_p %.6g kg/m^3, v %.6g m/s\n",
                 model.c_str(), target.c_str(), restitution, roughness, range, correlation.c_str(),
                 stokes_constant, diameter, density, speed);
    std::printf(
        "stokes,pair_stokes,viscosity,restitution,restitution_over_dry,analytic,"
        "analytic_over_dry,difference,rebounded,touched,speed_at_touch,time_step\n");
    for (int k = 0; k < points; ++k) {
      const double st =
          stokes_min * std::pow(stokes_max / stokes_min, static_cast<double>(k) / (points - 1));
      const double eta = density * speed * diameter / (9.0 * st);
      const bedload::contact::NormalLubrication film{eta, roughness * diameter, range};
      bedload::dem::ImmersedReboundSetup setup;
      setup.diameter = diameter;
      setup.density = density;
      setup.viscosity = eta;
      setup.speed = speed;
      setup.target = wall ? bedload::dem::ReboundTarget::wall : bedload::dem::ReboundTarget::grain;
      setup.film_resolution = film_resolution;
      bedload::dem::ImmersedReboundResult result;
      double analytic = 0.0;
      const double pair = pair_factor * st;
      if (film_model) {
        const bedload::contact::LubricatedSpringDashpot law(
            bedload::contact::LinearSpring{stiffness},
            bedload::contact::RestitutionDamping(restitution), bedload::contact::CoulombSpring{},
            film);
        setup.roughness = film.roughness;
        result = bedload::dem::measure_immersed_rebound(law, setup);
        // Lubrication theory for this film: e = e_dry (1 - L/St*) - L/St*, none below 0.
        const double log_ratio = film.log_gap_ratio(reduced);
        analytic = std::max(0.0, restitution * (1.0 - log_ratio / pair) - log_ratio / pair);
      } else {
        const bedload::contact::StokesSpringDashpot law(
            bedload::contact::LinearSpring{stiffness},
            bedload::contact::StokesRestitutionDamping(restitution, eta, stokes_correlation,
                                                       stokes_constant),
            bedload::contact::CoulombSpring{});
        result = bedload::dem::measure_immersed_rebound(law, setup);
        analytic = law.damping().restitution_at(pair);
      }
      std::printf("%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d,%.6g,%.6g\n", st, pair, eta,
                  result.restitution, result.restitution / restitution, analytic,
                  analytic / restitution, result.restitution - analytic, result.rebounded ? 1 : 0,
                  result.touched ? 1 : 0, result.speed_at_touch, result.time_step);
    }
  } catch (const bedload::ParameterError& e) {
    // The library's names of the quantities, as the flags that set them.
    std::string flag = e.parameter();
    if (flag == "lubrication_roughness") flag = "roughness";
    if (flag == "lubrication_range") flag = "lubrication-range";
    if (flag == "normal_stiffness") flag = "stiffness";
    std::replace(flag.begin(), flag.end(), '_', '-');
    std::cerr << "immersed_rebound: --" << flag << ": " << e.what() << '\n';
    return 2;
  } catch (const bedload::Error& e) {
    std::cerr << "immersed_rebound: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
