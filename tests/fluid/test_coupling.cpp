#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/fluid_forces.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <cmath>
#include <vector>

#include "support/catch.hpp"

using namespace bedload;

TEST_CASE("coupling conserves momentum: the fluid loses exactly the drag impulse of the grains") {
  // A loose bed under a sheared column: during one coupling period the DEM runs with the fluid
  // velocity frozen and the drag impulses are collected per cell; then the column advances
  // the same period with that drag as its sink.
  const double d = 0.006;
  dem::BedParameters bed;
  bed.length_x = bed.length_y = 6 * d;
  bed.layers = 3;
  auto grains = dem::build_bed(bed);
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = dem::default_normal_stiffness(bed, 1000.0);
  dem::System<contact::LinearSpringDashpot> sys(std::move(grains),
                                                dem::Domain(bed.length_x, bed.length_y, 0.1),
                                                contact::LinearSpringDashpot(lp));
  fluid::ColumnParameters cp;
  cp.height = 12 * d;
  cp.cell_size = d / 10;
  cp.slope = 0.1;
  fluid::Column<fluid::LiSawamoto> column(cp);
  std::vector<double> u(column.cells());
  std::vector<double> phi(column.cells());
  for (std::size_t c = 0; c < column.cells(); ++c) {
    u[c] = 0.5 * column.cell_centre(c) / cp.height;
    phi[c] = column.cell_centre(c) < 3 * d ? 0.5 : 0.0;
  }
  column.set_velocity(u);
  column.set_solid_fraction(phi);
  const fluid::FluidForces<drag::DallavalleRichardsonZaki> forces({}, {});
  fluid::DragAccumulator collected(column.cells(), column.cell_size(), sys.domain().area());
  std::vector<double> drag_x;
  double grain_impulse = 0.0;
  const double period = 0.005;
  auto add_fluid = [&](dem::ParticleStore& p) { forces.apply(p, sys.domain(), column, &drag_x); };
  while (sys.time() < period) {
    sys.step(add_fluid);
    // The forces of this step act over the step that follows it (velocity Verlet's kicks).
    collected.add(sys.particles(), drag_x, sys.time_step());
    for (double f : drag_x)
      grain_impulse += f * sys.time_step();
  }
  REQUIRE(grain_impulse > 0.0);  // the grains are dragged downstream
  REQUIRE(collected.total() == Approx(grain_impulse).epsilon(1e-13));
  const auto sink = collected.sink(period);
  const auto budget = column.advance(period, 0.001, sink);
  const double fluid_loss = budget.drag_impulse * sys.domain().area();
  INFO("grain drag impulse " << grain_impulse << " N s, fluid loss " << fluid_loss << " N s");
  REQUIRE(fluid_loss == Approx(grain_impulse).epsilon(1e-13));
  REQUIRE(std::abs(budget.momentum_change -
                   (budget.gravity_impulse - budget.wall_impulse - budget.drag_impulse)) <=
          1e-13 * budget.gravity_impulse);
  // The bottom cell takes its share (the fixed grains sit there).
  REQUIRE(collected.impulse()[0] != 0.0);
}

TEST_CASE("the drag accumulator shares each grain's impulse by its volume in each cell") {
  fluid::DragAccumulator acc(10, 0.001, 1.0);
  acc.add(0.0035, 0.001, 2.0, 0.5);  // a grain spanning cells 2, 3 and 4, symmetric about 3.5 mm
  REQUIRE(acc.total() == Approx(1.0).epsilon(1e-14));
  REQUIRE(acc.impulse()[3] == Approx(1.0 - 2 * acc.impulse()[2]).epsilon(1e-14));
  REQUIRE(acc.impulse()[2] == Approx(acc.impulse()[4]).epsilon(1e-14));
  REQUIRE(acc.impulse()[2] ==
          Approx(5.0 / 32.0).epsilon(1e-12));  // cap of height r/2: 5/32 of the sphere
  acc.reset();
  acc.add(-0.002, 0.001, 1.0, 1.0);  // fully below z = 0: all in the bottom cell
  acc.add(0.2, 0.001, 1.0, 1.0);     // above the top: all in the top cell
  REQUIRE(acc.impulse()[0] == Approx(1.0).epsilon(1e-14));
  REQUIRE(acc.impulse()[9] == Approx(1.0).epsilon(1e-14));
  // Straddling z = 0: the part below counts in the bottom cell, which holds the cap of height
  // 1.8 r below its top, h²(3r − h)/(4r³) = 0.972 of the grain.
  acc.reset();
  acc.add_impulse(0.0002, 0.001, 1.0);
  REQUIRE(acc.impulse()[0] == Approx(0.972).epsilon(1e-12));
  REQUIRE(acc.impulse()[1] == Approx(0.028).epsilon(1e-10));
  REQUIRE(acc.total() == Approx(1.0).epsilon(1e-14));
  BEDLOAD_REQUIRE_THROWS_NAMING(fluid::DragAccumulator(10, 0.0, 1.0), "dz");
  BEDLOAD_REQUIRE_THROWS_NAMING(acc.sink(0.0), "duration");
}
