#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/random.hpp>
#include <bedload/coupling/drag_accumulator.hpp>
#include <bedload/coupling/fluid_forces.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/drag/di_felice.hpp>
#include <bedload/drag/schiller_naumann.hpp>
#include <bedload/drag/stokes.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/implicit_drag.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/simd_width.hpp"

using namespace bedload;
using bedload_test::ThreadCount;

TEST_CASE("coupling conserves momentum: the fluid loses exactly the drag impulse of the grains") {
  // A loose bed under a sheared column: during one coupling period the DEM runs with the fluid
  // velocity frozen and the drag impulses are collected per cell; then the column advances
  // the same period with that drag as its sink. The two sides are measured apart from the
  // accumulator and from the drag buffer it reads: the grains' side as the streamwise force the
  // fluid forces add to each grain (force.x after them minus before), the fluid's side from the
  // column's own velocities, gravity and wall stress.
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
  const coupling::FluidForces<drag::DallavalleRichardsonZaki> forces({}, {});
  coupling::DragAccumulator collected(column.cells(), column.cell_size(), sys.domain().area());
  std::vector<double> drag_x;
  std::vector<double> applied;  // the streamwise force the fluid forces added, per grain, N
  double grain_impulse = 0.0;
  const double period = 0.005;
  auto add_fluid = [&](dem::ParticleStore& p) {
    const std::vector<double> before = p.force.x;
    forces.apply(p, sys.domain(), column, &drag_x);
    applied.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i)
      applied[i] = p.force.x[i] - before[i];  // buoyancy acts along the bed normal: drag only
  };
  while (sys.time() < period) {
    sys.step(add_fluid);
    // The forces of this step's last evaluation act over the step that follows it (velocity
    // Verlet's kicks).
    collected.add(sys.particles(), drag_x, sys.time_step());
    for (double f : applied)
      grain_impulse += f * sys.time_step();
  }
  REQUIRE(grain_impulse > 0.0);  // the grains are dragged downstream
  // Equal to round-off (2e-16 here): force.x after minus before is the drag to the last bit
  // of the larger force.
  REQUIRE(collected.total() == Approx(grain_impulse).epsilon(1e-12));
  // The fluid's momentum ρ_f Σ ε u dz per unit area, from its velocities.
  auto momentum = [&] {
    double m = 0.0;
    for (std::size_t c = 0; c < column.cells(); ++c)
      m += 1000.0 * (1.0 - phi[c]) * column.velocity()[c] * column.cell_size();
    return m;
  };
  double water = 0.0;  // Σ ε dz
  for (std::size_t c = 0; c < column.cells(); ++c)
    water += (1.0 - phi[c]) * column.cell_size();
  const double before = momentum();
  const auto sink = collected.sink(period);
  const auto budget = column.advance(period, 0.001, sink);
  const double gravity = 1000.0 * 9.81 * std::sin(0.1) * water * period;
  const double fluid_loss =
      (gravity - budget.wall_impulse - (momentum() - before)) * sys.domain().area();
  INFO("grain drag impulse " << grain_impulse << " N s, fluid loss " << fluid_loss << " N s");
  // The loss is a difference of impulses a few times larger, summed over 5 fluid steps:
  // round-off (3e-14 here).
  REQUIRE(fluid_loss == Approx(grain_impulse).epsilon(1e-12));
  REQUIRE(budget.drag_impulse * sys.domain().area() == Approx(grain_impulse).epsilon(1e-12));
  REQUIRE(std::abs(budget.momentum_change -
                   (budget.gravity_impulse - budget.wall_impulse - budget.drag_impulse)) <=
          1e-13 * budget.gravity_impulse);
  // The bottom cell takes its share (the fixed grains sit there).
  REQUIRE(collected.impulse()[0] != 0.0);
}

TEST_CASE("the drag accumulator shares each grain's impulse by its volume in each cell") {
  coupling::DragAccumulator acc(10, 0.001, 1.0);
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
  BEDLOAD_REQUIRE_THROWS_NAMING(coupling::DragAccumulator(10, 0.0, 1.0), "dz");
  BEDLOAD_REQUIRE_THROWS_NAMING(acc.sink(0.0), "duration");
}

namespace {

// The column seen only through velocity_at, solid_fraction_at and height: FluidForces then
// evaluates the closure grain by grain.
struct PointwiseView {
  const fluid::Column<fluid::LiSawamoto>* column;
  double velocity_at(double z) const noexcept { return column->velocity_at(z); }
  double solid_fraction_at(double z) const noexcept { return column->solid_fraction_at(z); }
  double height() const noexcept { return column->height(); }
};

// 6000 grains (above the one-thread threshold) scattered from below the wall to above the
// free surface of \p column, with random velocities.
dem::ParticleStore scattered_grains(const fluid::Column<fluid::LiSawamoto>& column) {
  Random rng(20261214);
  dem::ParticleStore p;
  const double r = 0.003;
  for (int k = 0; k < 6000; ++k) {
    const auto i = p.add(Vec3(rng.uniform(0.0, 0.1), rng.uniform(0.0, 0.1),
                              rng.uniform(-2 * r, column.height() + 2 * r)),
                         r, 2500.0);
    p.velocity.x[i] = rng.uniform(-0.2, 0.8);
    p.velocity.y[i] = rng.uniform(-0.1, 0.1);
    p.velocity.z[i] = rng.uniform(-0.1, 0.1);
  }
  return p;
}

fluid::Column<fluid::LiSawamoto> sheared_column() {
  fluid::ColumnParameters cp;
  cp.height = 0.066;
  cp.cell_size = 0.0002;
  fluid::Column<fluid::LiSawamoto> column(cp);
  std::vector<double> u(column.cells());
  std::vector<double> phi(column.cells());
  for (std::size_t c = 0; c < column.cells(); ++c) {
    const double z = column.cell_centre(c);
    u[c] = 0.6 * z / cp.height;
    phi[c] = z < 0.02 ? 0.6 * (1.0 - z / 0.02) : 0.0;  // a bed with a graded top
  }
  column.set_velocity(u);
  column.set_solid_fraction(phi);
  return column;
}

}  // namespace

TEST_CASE("the Richardson-Zaki closures factor their hindrance out bit for bit") {
  static_assert(SeparableDragClosure<drag::DallavalleRichardsonZaki>);
  static_assert(SeparableDragClosure<drag::SchillerNaumann>);
  static_assert(SeparableDragClosure<drag::Stokes>);
  static_assert(!SeparableDragClosure<drag::DiFelice>);  // its exponent depends on Re
  static_assert(CellwiseField<fluid::Column<fluid::LiSawamoto>>);
  static_assert(!CellwiseField<PointwiseView>);
  const drag::DallavalleRichardsonZaki drz;
  const drag::SchillerNaumann sn{.exponent = 3.1};
  const drag::Stokes stokes{.exponent = 3.1};
  for (double re : {1e-12, 0.37, 12.0, 999.0, 1001.0, 4.2e4}) {
    for (double phi : {0.0, 0.05, 0.3, 0.58}) {
      REQUIRE(drz.drag_coefficient(re, phi) ==
              drz.drag_coefficient_hindered(re, drz.hindrance(phi)));
      REQUIRE(sn.drag_coefficient(re, phi) == sn.drag_coefficient_hindered(re, sn.hindrance(phi)));
      REQUIRE(stokes.drag_coefficient(re, phi) ==
              stokes.drag_coefficient_hindered(re, stokes.hindrance(phi)));
    }
  }
  REQUIRE(drz.hindrance(0.0) == 1.0);
  REQUIRE(drz.hindrance(0.5) == Approx(std::pow(2.0, 3.1)).epsilon(1e-15));
}

TEST_CASE("fluid forces from a cell-wise column (hindrance per cell) are those grain by grain",
          "[threads]") {
  const auto column = sheared_column();
  const dem::Domain domain(0.1, 0.1, 0.1);
  const coupling::FluidForces<drag::DallavalleRichardsonZaki> forces({}, {.lift_coefficient = 0.2});
  for (int threads : {1, 2}) {
    const ThreadCount use(threads);
    auto tabulated = scattered_grains(column);
    auto pointwise = tabulated;
    auto blocked = tabulated;  // uneven thread blocks, as a System's grain_blocks()
    const std::size_t n = tabulated.size();
    const std::vector<std::size_t> blocks =
        threads == 1 ? std::vector<std::size_t>{0, n} : std::vector<std::size_t>{0, n / 5, n};
    // A drag buffer of the wrong size and stale values is sized and every element written.
    std::vector<double> drag_tabulated(17, std::numeric_limits<double>::quiet_NaN());
    std::vector<double> drag_pointwise;
    forces.apply(tabulated, domain, column, &drag_tabulated);
    forces.apply(pointwise, domain, PointwiseView{&column}, &drag_pointwise);
    std::vector<double> drag_blocked;
    forces.apply(blocked, domain, column, &drag_blocked, blocks);
    REQUIRE(drag_tabulated.size() == tabulated.size());
    std::size_t above = 0, hindered = 0;
    for (std::size_t i = 0; i < tabulated.size(); ++i) {
      INFO("threads " << threads << ", grain " << i << " at z = " << tabulated.position.z[i]);
      REQUIRE(drag_tabulated[i] == drag_pointwise[i]);
      REQUIRE(tabulated.force[i] == pointwise.force[i]);
      REQUIRE(drag_blocked[i] == drag_tabulated[i]);
      REQUIRE(blocked.force[i] == tabulated.force[i]);
      if (tabulated.position.z[i] > column.height()) {
        REQUIRE(drag_tabulated[i] == 0.0);
        ++above;
      } else if (column.solid_fraction_at(tabulated.position.z[i]) > 0.0) {
        ++hindered;
      }
    }
    REQUIRE(above > 0);       // grains above the surface are in the sample
    REQUIRE(hindered > 500);  // and many inside the bed, where the hindrance is not 1
  }
}

TEST_CASE("fluid forces in SIMD lanes have the bits of one grain at a time, at every width",
          "[threads]") {
  static_assert(PackedDragClosure<drag::DallavalleRichardsonZaki>);
  static_assert(PackedDragClosure<drag::Stokes>);
  static_assert(!PackedDragClosure<drag::SchillerNaumann>);  // a power of Re: left scalar
  const auto column = sheared_column();
  const dem::Domain domain(0.1, 0.1, 0.1);
  // Grains of random sizes; 6003 of them, so that the last chunk ends in a partial pack.
  auto grains = scattered_grains(column);
  Random rng(11);
  for (int k = 0; k < 3; ++k)
    grains.add(Vec3(0.05, 0.05, rng.uniform(0.0, column.height())), 0.003, 2500.0);
  for (std::size_t i = 0; i < grains.size(); ++i)
    grains.radius[i] = rng.uniform(0.002, 0.004);
  const fluid::FluidProperties water{};
  INFO("compile-time width " << simd::width << ", this CPU " << simd::supported_width());
  for (double lift : {0.0, 0.2}) {
    const coupling::FluidForces<drag::DallavalleRichardsonZaki> forces({},
                                                                       {.lift_coefficient = lift});
    auto one = grains;
    std::vector<double> drag_one;
    {
      const bedload_test::WidthLimit scalar(1);
      const ThreadCount single(1);
      forces.apply(one, domain, column, &drag_one);
    }
    // Width 1 against the closure's own drag force and the buoyancy, grain by grain.
    std::size_t wet = 0;
    for (std::size_t i = 0; i < one.size(); ++i) {
      const double z = one.position.z[i], r = one.radius[i];
      if (z > column.height()) {
        REQUIRE(one.force[i] == Vec3::Zero());
        continue;
      }
      ++wet;
      const Vec3 w(column.velocity_at(z) - one.velocity.x[i], -one.velocity.y[i],
                   -one.velocity.z[i]);
      const Vec3 drag =
          drag::drag_force(forces.drag(), w, 2 * r, column.solid_fraction_at(z), water);
      REQUIRE(drag_one[i] == Approx(drag.x()).epsilon(1e-14).margin(1e-300));
      const double lift_z = 0.5 * 1000 * lift * constants::pi * r * r *
                            (std::pow(column.velocity_at(z + r) - one.velocity.x[i], 2) -
                             std::pow(column.velocity_at(z - r) - one.velocity.x[i], 2));
      const double buoyancy = -1000 * constants::sphere_volume(r) * domain.gravity().z();
      const double scale = drag.norm() + buoyancy + std::abs(lift_z);
      REQUIRE(std::abs(one.force[i].y() - drag.y()) <= 1e-14 * scale);
      REQUIRE(std::abs(one.force[i].z() - (drag.z() + buoyancy + lift_z)) <= 1e-13 * scale);
    }
    REQUIRE(wet > 5000);
    // Every width, on one and two threads: the same bits.
    for (std::size_t width : {2, 4, 8}) {
      for (int threads : {1, 2}) {
        INFO("lift " << lift << ", width " << width << ", threads " << threads);
        const bedload_test::WidthLimit limit(width);
        const ThreadCount use(threads);
        auto packed = grains;
        std::vector<double> drag_packed;
        forces.apply(packed, domain, column, &drag_packed);
        for (std::size_t i = 0; i < packed.size(); ++i) {
          REQUIRE(drag_packed[i] == drag_one[i]);
          REQUIRE(packed.force[i] == one.force[i]);
        }
      }
    }
  }
  // The Stokes closure runs in lanes too.
  const coupling::FluidForces<drag::Stokes> stokes({.exponent = 3.1}, {});
  auto one = grains, packed = grains;
  {
    const bedload_test::WidthLimit scalar(1);
    stokes.apply(one, domain, column);
  }
  stokes.apply(packed, domain, column);
  for (std::size_t i = 0; i < packed.size(); ++i)
    REQUIRE(packed.force[i] == one.force[i]);
}

TEST_CASE("spreading the grains' impulses hands over every newton-second, as grain by grain",
          "[threads]") {
  // spread() sums cubic coefficients over runs of faces instead of a cap volume per cell; its
  // shares equal add_impulse()'s exact ones to round-off. Each grain's shares are formed from
  // terms at most (run + 2r)³/(4r³) ≤ 54 times its impulse (a run is at most 4r tall), so a
  // cell is off by a few tens of ulps of the impulses summed into it: 1e-14 of Σ|J| bounds it.
  // Cases: the paper's grains and cells (a grain spans 30 cells, runs of 32 faces, grains
  // straddling the bottom and the surface); mixed sizes from 0.05 mm to 3 mm (many grains
  // inside one cell); and cells larger than the grains (runs of one face).
  const auto column = sheared_column();
  struct Case {
    const char* name;
    std::size_t cells;
    double dz;
    bool mixed;
  };
  for (const Case& k : {Case{"paper cells", column.cells(), column.cell_size(), false},
                        Case{"mixed sizes", column.cells(), column.cell_size(), true},
                        Case{"coarse cells", 7, 0.01, false}}) {
    INFO(k.name);
    auto grains = scattered_grains(column);
    Random rng(7);
    if (k.mixed) {
      for (double& r : grains.radius)
        r = rng.uniform(5e-5, 0.003);
    }
    std::vector<double> impulse(grains.size());
    for (std::size_t i = 0; i < impulse.size(); ++i)
      impulse[i] = i % 7 == 0 ? 0.0 : rng.uniform(-1e-6, 4e-6);
    double total = 0.0;
    double magnitude = 0.0;
    coupling::DragAccumulator one_by_one(k.cells, k.dz, 0.01);
    for (std::size_t i = 0; i < impulse.size(); ++i) {
      total += impulse[i];
      magnitude += std::abs(impulse[i]);
      if (impulse[i] != 0.0)
        one_by_one.add_impulse(grains.position.z[i], grains.radius[i], impulse[i]);
    }
    for (int threads : {1, 2, 3}) {
      const ThreadCount use(threads);
      INFO("threads " << threads);
      coupling::DragAccumulator spread(k.cells, k.dz, 0.01);
      auto left = impulse;
      spread.spread(grains, left);
      for (double value : left)
        REQUIRE(value == 0.0);  // every impulse was handed over once
      REQUIRE(spread.total() == Approx(total).epsilon(1e-12));
      double worst = 0.0;
      for (std::size_t c = 0; c < k.cells; ++c)
        worst = std::max(worst, std::abs(spread.impulse()[c] - one_by_one.impulse()[c]));
      INFO("worst " << worst << " of sum |J| " << magnitude);
      REQUIRE(worst <= 1e-14 * magnitude);
      // Any thread count gives the bits of one thread: the grains are summed in chunks set by
      // their count alone.
      coupling::DragAccumulator again(k.cells, k.dz, 0.01);
      auto left_again = impulse;
      {
        const ThreadCount single(1);
        again.spread(grains, left_again);
      }
      REQUIRE(again.impulse() == spread.impulse());
      // Spreading again hands over nothing more; a second batch adds to the first.
      const auto before = spread.impulse();
      spread.spread(grains, left);
      REQUIRE(spread.impulse() == before);
      auto twice = impulse;
      spread.spread(grains, twice);
      for (std::size_t c = 0; c < k.cells; ++c)
        REQUIRE(spread.impulse()[c] ==
                Approx(2 * one_by_one.impulse()[c]).margin(2e-14 * magnitude));
    }
  }
  // A small grain in one cell, one across a run boundary, one above the surface.
  coupling::DragAccumulator acc(100, 0.001, 1.0);
  dem::ParticleStore few;
  few.add(Vec3(0.0, 0.0, 0.0105), 0.0002, 2500.0);  // inside cell 10
  few.add(Vec3(0.0, 0.0, 0.016), 0.003, 2500.0);    // cells 13 … 18, runs of 8 faces
  few.add(Vec3(0.0, 0.0, 0.5), 0.003, 2500.0);      // above the top: the top cell's
  std::vector<double> j{1.0, 2.0, 4.0};
  acc.spread(few, j);
  coupling::DragAccumulator ref(100, 0.001, 1.0);
  ref.add_impulse(0.0105, 0.0002, 1.0);
  ref.add_impulse(0.016, 0.003, 2.0);
  ref.add_impulse(0.5, 0.003, 4.0);
  REQUIRE(acc.impulse()[10] == ref.impulse()[10]);  // a small grain: add_impulse()'s shares
  REQUIRE(acc.impulse()[10] == Approx(1.0).epsilon(1e-15));
  REQUIRE(acc.impulse()[99] == 4.0);
  for (std::size_t c = 0; c < 100; ++c)
    REQUIRE(acc.impulse()[c] == Approx(ref.impulse()[c]).margin(1e-14 * 7.0));
  // Cell 16 holds the slice from the centre to r/3 above it: G(r/3) − G(0) = 20/27 − 1/2.
  REQUIRE(acc.impulse()[16] == Approx(2.0 * (20.0 / 27.0 - 0.5)).epsilon(1e-12));
  std::vector<double> short_list(10, 1.0);
  BEDLOAD_REQUIRE_THROWS_NAMING(acc.spread(few, short_list), "impulse.size");
  REQUIRE(short_list == std::vector<double>(10, 1.0));  // nothing was touched
}

TEST_CASE("the fluid forces taken block by block in the DEM step have the bits of one call",
          "[threads]") {
  // Two copies of a falling bed under a sheared column: one steps with FluidForces::apply()
  // as a plain external force (its own parallel region), the other with FluidForces::Blocks,
  // which System applies per thread block inside its gather-and-kick region. The grains, the
  // drag buffers and the contact counts must agree to the bit, on one and two threads, with
  // and without local damping, and after the column's solid fraction changes (the hindrance
  // of each cell is then evaluated again).
  dem::BedParameters bed;
  bed.layers = 5;            // about 5000 grains: above the one-thread threshold
  bed.cloud_spacing = 1.01;  // a tight cloud, thrown down so that it collides at once
  auto grains = dem::build_bed(bed);
  for (std::size_t i = 0; i < grains.size(); ++i)
    grains.velocity.z[i] = grains.fixed[i] ? 0.0 : -0.5 - 0.1 * std::sin(1.0 * i);
  REQUIRE(static_cast<std::ptrdiff_t>(grains.size()) > parallel::min_parallel_items);
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = dem::default_normal_stiffness(bed, 1000.0);
  auto column = sheared_column();
  const coupling::FluidForces<drag::DallavalleRichardsonZaki> forces({}, {});
  for (const int threads : {1, 2}) {
    for (const double damping : {0.0, 0.2}) {
      const ThreadCount use(threads);
      INFO(threads << " threads, local damping " << damping);
      column = sheared_column();
      dem::SystemParameters sp;
      sp.local_damping = damping;
      const dem::Domain domain(bed.length_x, bed.length_y, 0.1);
      dem::System<contact::LinearSpringDashpot> a(grains, domain, contact::LinearSpringDashpot(lp),
                                                  sp);
      dem::System<contact::LinearSpringDashpot> b(grains, domain, contact::LinearSpringDashpot(lp),
                                                  sp);
      std::vector<double> drag_a, drag_b;
      auto one_call = [&](dem::ParticleStore& p) {
        forces.apply(p, a.domain(), column, &drag_a, a.grain_blocks());
      };
      coupling::FluidForces<drag::DallavalleRichardsonZaki>::Blocks<
          fluid::Column<fluid::LiSawamoto>>
          blocks(forces, b.domain(), column, &drag_b);
      static_assert(dem::BlockExternalForce<decltype(blocks)>);
      for (int s = 0; s < 60; ++s) {
        if (s == 30) {  // the bed's solid fraction moves up a little
          std::vector<double> phi(column.solid_fraction().begin(), column.solid_fraction().end());
          for (double& value : phi)
            value = std::min(0.6, 1.1 * value);
          column.set_solid_fraction(phi);
        }
        a.step(one_call);
        b.step(blocks);
      }
      const dem::ParticleStore& pa = a.particles();
      const dem::ParticleStore& pb = b.particles();
      REQUIRE(pa.position.z == pb.position.z);
      REQUIRE(pa.velocity.x == pb.velocity.x);
      REQUIRE(pa.velocity.z == pb.velocity.z);
      REQUIRE(pa.angular_velocity.y == pb.angular_velocity.y);
      REQUIRE(pa.force.x == pb.force.x);
      REQUIRE(drag_a == drag_b);
      REQUIRE(a.contact_count() == b.contact_count());
      REQUIRE(a.contact_count() > 0);
      double drag_sum = 0.0;
      for (double f : drag_b)
        drag_sum += f;
      REQUIRE(drag_sum > 0.0);  // the fluid drags the grains downstream
    }
  }
}

TEST_CASE("Yade's implicit drag sink: rho_f tau (u - v_p), tau from the drag the grains saw") {
  // Hand values, rho_f = 1000, dt_f = 1e-5 s (cap 1e4 1/s): cell 1, drag 100 N/m³ at u = 1.5,
  // v_p = 1.0: tau = 100/(1000 · 0.5) = 0.2 1/s; cell 2, negative drag: nothing; cell 3, a
  // grain as fast as the fluid: |u - v_p| is held at 1e-5 and tau at its cap; cell 0 (the
  // bottom) is never coupled.
  const std::vector<double> drag = {50.0, 100.0, -20.0, 200.0};
  const std::vector<double> u = {0.1, 1.5, 2.0, 0.3};
  const std::vector<double> vp = {0.0, 1.0, 2.5, 0.3};
  const auto s = bedload::fluid::yade_drag_sink(drag, u, vp, 1000.0, 1e-5);
  REQUIRE(s.implicit_coefficient == std::vector<double>{0.0, 200.0, 0.0, 1e7});
  REQUIRE(s.explicit_part[0] == 0.0);
  REQUIRE(s.explicit_part[1] == Approx(-200.0).epsilon(1e-15));
  REQUIRE(s.explicit_part[2] == 0.0);
  REQUIRE(s.explicit_part[3] == Approx(-3e6).epsilon(1e-15));
  // At the velocity the grains saw, the unclipped sink is their drag; it vanishes where the
  // fluid moves with the grains (relaxation towards v_p, not towards rest).
  REQUIRE(s.explicit_part[1] + s.implicit_coefficient[1] * u[1] == Approx(100.0));
  REQUIRE(s.explicit_part[1] + s.implicit_coefficient[1] * vp[1] == 0.0);
}
