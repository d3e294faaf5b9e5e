#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/drag/di_felice.hpp>
#include <bedload/drag/drag_formulas.hpp>
#include <bedload/drag/schiller_naumann.hpp>
#include <bedload/drag/stokes.hpp>
#include <bedload/fluid/fluid_forces.hpp>
#include <cmath>

#include "support/catch.hpp"

using namespace bedload;

namespace {

// Drop one grain from rest in quiescent fluid through the DEM with the fluid forces; return
// its speed once it has settled (after 40 relaxation times).
template <class Drag>
double settle_with_dem(const Drag& closure, double d, double rho_p, double phi) {
  const fluid::FluidProperties water{};
  const double w = drag::terminal_velocity(closure, d, rho_p, phi, water, 9.81);
  const double tau = w / (9.81 * (1.0 - water.density / rho_p));  // relaxation time
  dem::ParticleStore p;
  p.add(Vec3(5 * d, 5 * d, 0.0), 0.5 * d, rho_p);
  // The lone grain never touches anything: the contact stiffness only has to admit dt.
  const double dt = tau / 400;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = p.mass[0] / (dt * dt);
  dem::SystemParameters sp;
  sp.time_step = dt;
  dem::System<contact::LinearSpringDashpot> sys(std::move(p), dem::Domain(10 * d, 10 * d),
                                                contact::LinearSpringDashpot(lp), sp);
  const fluid::FluidForces<Drag> forces(closure, {.fluid = water});
  const fluid::UniformFluid still{.velocity = 0.0, .phi = phi};
  auto add_fluid = [&](dem::ParticleStore& grains) { forces.apply(grains, sys.domain(), still); };
  while (sys.time() < 40 * tau)
    sys.step(add_fluid);
  return -sys.particles().velocity.z[0];
}

template <class Drag>
void check_closure(const Drag& closure, double d, double rho_p, double phi) {
  const fluid::FluidProperties water{};
  const double w = drag::terminal_velocity(closure, d, rho_p, phi, water, 9.81);
  const double weight = (rho_p - water.density) * constants::pi * d * d * d / 6 * 9.81;
  const double re = w * d / water.kinematic_viscosity;
  // The closure's own C_D at that speed balances the buoyant weight (Eq. 6 written out).
  const double drag =
      0.5 * water.density * constants::pi * d * d / 4 * closure.drag_coefficient(re, phi) * w * w;
  REQUIRE(drag == Approx(weight).epsilon(1e-12));
  // Force and β forms agree, for any direction of the relative velocity.
  const Vec3 rel(0.3 * w, -0.2 * w, 0.9 * w);
  const Vec3 f = drag::drag_force(closure, rel, d, phi, water);
  const double re_rel = rel.norm() * d / water.kinematic_viscosity;
  const Vec3 direct = 0.5 * water.density * constants::pi * d * d / 4 *
                      closure.drag_coefficient(re_rel, phi) * rel.norm() * rel;
  REQUIRE((f - direct).norm() <= 1e-12 * direct.norm());
  // The DEM, integrating drag and buoyancy explicitly, reaches that speed.
  const double settled = settle_with_dem(closure, d, rho_p, phi);
  INFO("terminal velocity " << w << " m/s, Re_p = " << re << ", DEM " << settled);
  REQUIRE(settled == Approx(w).epsilon(1e-6));
}

}  // namespace

TEST_CASE("a settling grain reaches the terminal velocity of each drag closure") {
  SECTION("Dallavalle + Richardson-Zaki, 6 mm glass, clear and hindered") {
    check_closure(drag::DallavalleRichardsonZaki{}, 0.006, 2500.0, 0.0);
    check_closure(drag::DallavalleRichardsonZaki{}, 0.006, 2500.0, 0.3);
  }
  SECTION("Stokes, 50 µm glass (Re_p ≈ 0.1)") {
    check_closure(drag::Stokes{}, 50e-6, 2500.0, 0.0);
    const fluid::FluidProperties water{};
    const double stokes =
        1500.0 * 9.81 * 50e-6 * 50e-6 / (18 * water.density * water.kinematic_viscosity);
    REQUIRE(drag::terminal_velocity(drag::Stokes{}, 50e-6, 2500.0, 0.0, water, 9.81) ==
            Approx(stokes).epsilon(1e-12));
  }
  SECTION("Schiller-Naumann, 1 mm sand") {
    check_closure(drag::SchillerNaumann{}, 0.001, 2650.0, 0.0);
  }
  SECTION("Di Felice, 3 mm glass in a suspension") {
    check_closure(drag::DiFelice{}, 0.003, 2500.0, 0.2);
  }
}

TEST_CASE("the momentum-exchange coefficient has the Stokes limit at rest") {
  const fluid::FluidProperties water{};
  const double d = 0.006;
  // β → 3π ρ ν d × (b/24) (1 − φ)^−n as the relative speed vanishes.
  const double beta0 =
      drag::momentum_exchange(drag::DallavalleRichardsonZaki{}, 0.0, d, 0.0, water);
  REQUIRE(beta0 == Approx(3 * constants::pi * 1e-3 * d * 24.4 / 24.0).epsilon(1e-9));
  REQUIRE(drag::drag_force(drag::DallavalleRichardsonZaki{}, Vec3::Zero(), d, 0.5, water) ==
          Vec3::Zero());
}

TEST_CASE("buoyancy acts along the bed normal unless asked otherwise, and lift is optional") {
  const dem::Domain slope(0.1, 0.1, 0.3);
  dem::ParticleStore p;
  p.add(Vec3(0.05, 0.05, 0.01), 0.003, 2500.0);
  p.add(Vec3(0.05, 0.05, 0.50), 0.003, 2500.0);  // above the surface
  const double volume = constants::sphere_volume(0.003);
  const fluid::UniformFluid still{.velocity = 0.0, .phi = 0.0, .surface = 0.2};
  fluid::FluidForces<drag::DallavalleRichardsonZaki> normal({}, {});
  normal.apply(p, slope, still);
  REQUIRE(p.force[0].x() == 0.0);
  REQUIRE(p.force[0].z() == Approx(1000 * volume * 9.81 * std::cos(0.3)).epsilon(1e-12));
  REQUIRE(p.force[1] == Vec3::Zero());  // no fluid force above the free surface
  p.force.zero();
  fluid::FluidForces<drag::DallavalleRichardsonZaki> full({}, {.full_buoyancy = true});
  full.apply(p, slope, still);
  REQUIRE(p.force[0].x() == Approx(-1000 * volume * 9.81 * std::sin(0.3)).epsilon(1e-12));
  // Lift in a shear flow pushes a grain at rest upwards; none without shear.
  struct Shear {
    double velocity_at(double z) const { return 10.0 * z; }
    double solid_fraction_at(double) const { return 0.0; }
    double height() const { return 1.0; }
  };
  p.force.zero();
  fluid::FluidForces<drag::DallavalleRichardsonZaki> lift({}, {.lift_coefficient = 0.2});
  lift.apply(p, dem::Domain(0.1, 0.1), Shear{});
  const double top = 10.0 * 0.013;
  const double bottom = 10.0 * 0.007;
  const double expected_lift =
      0.5 * 1000 * 0.2 * constants::pi * 0.006 * 0.006 / 4 * (top * top - bottom * bottom);
  REQUIRE(p.force[0].z() == Approx(1000 * volume * 9.81 + expected_lift).epsilon(1e-12));
  BEDLOAD_REQUIRE_THROWS_NAMING((fluid::FluidForces<drag::Stokes>({}, {.lift_coefficient = -1})),
                                "lift_coefficient");
  BEDLOAD_REQUIRE_THROWS_NAMING((fluid::FluidForces<drag::Stokes>({.exponent = -1}, {})),
                                "drag_exponent");
  BEDLOAD_REQUIRE_THROWS_NAMING(
      (fluid::FluidForces<drag::DallavalleRichardsonZaki>({.inertial = -0.4}, {})),
      "drag_inertial");
  BEDLOAD_REQUIRE_THROWS_NAMING((fluid::FluidForces<drag::Stokes>({}, {.fluid = {.density = 0}})),
                                "fluid_density");
}
