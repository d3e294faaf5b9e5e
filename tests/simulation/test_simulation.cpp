#include <algorithm>
#include <bedload/coupling/no_fluctuations.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/simulation.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <type_traits>
#include <vector>

#include "fuzz/checkpoint_bytes.hpp"
#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/profiles.hpp"
#include "support/small_config.hpp"
#include "support/temp_path.hpp"

using namespace bedload;

namespace {

// A user-written drag closure: Stokes drag with a constant C_D floor, plugged into the paper's
// model with PaperModel::with_drag.
struct FloorDrag {
  double floor = 0.5;
  // The configuration has no floor: a user's closure reads what it needs, here the paper's.
  static FloorDrag from_config(const SimulationConfig&) { return FloorDrag{0.5}; }
  void validate() const { require_non_negative("floor", floor); }
  [[nodiscard]] double drag_coefficient(double re, double phi) const noexcept {
    return (24.0 / re + floor) * std::pow(1.0 - phi, -3.1);
  }
};

using MyModel = PaperModel::with_drag<FloorDrag>;

using bedload_test::small_config;

// Deposit, flow 20 periods: the water moves the grains, and the fluid loses exactly the drag
// impulse they gain (to round-off).
template <class Sim>
void deposit_and_flow(Sim& sim) {
  sim.deposit();
  for (int k = 0; k < 20; ++k)
    sim.advance_period();
  REQUIRE(sim.column().surface_velocity() > 0.0);
  REQUIRE(sim.drag_impulse_to_grains() > 0.0);
  REQUIRE(sim.drag_impulse_from_fluid() == Approx(sim.drag_impulse_to_grains()).epsilon(1e-12));
}

}  // namespace

static_assert(ModelBundle<PaperModel>);
static_assert(ModelBundle<MyModel>);
static_assert(std::is_same_v<MyModel::contact_law, contact::LinearSpringDashpot>);

TEST_CASE("Hertz-Mindlin contacts run coupled from a user's bundle") {
  // The bundle is one line; the configuration names the law, and the law reads its modulus
  // from the rigid-grain rule. The coupled run keeps the fluid's exact momentum balance.
  using Hertz = PaperModel::with_contact_law<contact::HertzMindlin>;
  static_assert(std::is_same_v<Hertz, HertzMindlinModel>);
  SimulationConfig c = small_config();
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<Hertz>{c}, "contact_model");
  c.contact_model = contact::ContactModel::hertz_mindlin;
  Simulation<Hertz> sim(c);
  const auto& law = sim.grains().law();
  REQUIRE(law.normal().reference_radius == 0.25 * c.diameter);
  // The time step resolves the reference impact: contact time / steps_per_contact.
  REQUIRE(sim.grains().time_step() == Approx(sim.grains().contact_time() / c.steps_per_contact));
  deposit_and_flow(sim);
  // A linear run of the same configuration is refused: the checkpoint would not match either.
  SimulationConfig linear = c;
  linear.contact_model = contact::ContactModel::linear_spring_dashpot;
  REQUIRE(c.first_difference(linear) == "contact_model");
}

TEST_CASE("a configuration lists every field once") {
  // for_each_field is how checkpoints compare configurations: a field it missed would let a
  // checkpoint of another run through. Every field is 8 bytes.
  std::size_t fields = 0;
  SimulationConfig{}.for_each_field([&](const char*, auto) { ++fields; });
  REQUIRE(fields * 8 == sizeof(SimulationConfig));
  SimulationConfig a, b;
  REQUIRE(a.first_difference(b).empty());
  b.seed = 2;
  REQUIRE(a.first_difference(b) == "seed");
  a.mixing_phi_max = b.mixing_phi_max = std::numeric_limits<double>::quiet_NaN();
  b.seed = a.seed;
  REQUIRE(a.first_difference(b).empty());  // NaN equals itself, bit for bit
}

TEST_CASE("a user-written drag closure plugs into the paper's model") {
  Simulation<MyModel> sim(small_config(), FloorDrag{.floor = 0.44});
  deposit_and_flow(sim);
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<MyModel>(small_config(), FloorDrag{.floor = -1}),
                                "floor");
}

TEST_CASE("the coupled run conserves momentum between the phases and puts z = 0 at the bed") {
  Simulation<PaperModel> sim(small_config());
  // z = 0 is the mean height of the fixed grains' centres.
  double mean = 0.0;
  std::size_t fixed = 0;
  const auto& p = sim.grains().particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) mean += p.position.z[i], ++fixed;
  }
  REQUIRE(std::abs(mean / fixed) < 1e-15);
  sim.deposit();
  REQUIRE(sim.column().height() == Approx(8 * sim.config().diameter).epsilon(1e-12));
  for (int k = 0; k < 50; ++k)
    sim.advance_period(k % 10 == 9 ? 3 : 0);
  // Every newton-second of drag the grains received, the fluid lost, to round-off.
  REQUIRE(sim.drag_impulse_from_fluid() == Approx(sim.drag_impulse_to_grains()).epsilon(1e-12));
  REQUIRE(sim.drag_impulse_to_grains() > 0.0);
  REQUIRE(sim.samples().size() == 3);
  REQUIRE(sim.shields_number() > 0.0);
  REQUIRE(sim.transport_rate() > 0.0);  // the bed moves downstream
  // The drag those impulses count is the force the grains were given. At the end of a period
  // the grains' forces are those of its last step: contacts, which cancel pair by pair over all
  // grains (fixed ones included), the weight of the mobile grains and the fluid forces, whose
  // streamwise part is the drag. So Σ force_x − Σ_mobile m g sin α, summed independently of
  // the drag buffer, must be Σ grain_drag(). Round-off: the contact forces, a bed's weight, are
  // about 50 times the drag; 1e-16 of each, over some 2000 pairs.
  double total = 0.0;
  double weight = 0.0;
  const double g_x = sim.grains().domain().gravity().x();
  for (std::size_t i = 0; i < p.size(); ++i) {
    total += p.force.x[i];
    if (!p.fixed[i]) weight += p.mass[i] * g_x;
  }
  double drag = 0.0;
  for (const double f : sim.grain_drag())
    drag += f;
  INFO("sum of forces " << total << " N, weight " << weight << " N, drag " << drag << " N");
  REQUIRE(drag > 0.0);
  REQUIRE(total - weight == Approx(drag).epsilon(1e-10));
}

TEST_CASE("the profile a period ends with is a fresh pass over its end state, samples or not") {
  Simulation<PaperModel> sim(small_config());
  sim.deposit();
  for (int k = 0; k < 5; ++k)
    sim.advance_period();
  // 1 sample: taken at the period's last step, it is reused as the end profile; 2 and 3: the
  // end state is sampled again (2 on an even step count also ends on a sample).
  for (std::size_t samples : {0, 1, 2, 3}) {
    INFO(samples << " samples per period");
    sim.advance_period(samples);
    const auto fresh = sim.sampler().sample(sim.grains().particles(), sim.grain_drag());
    const auto& end = sim.profile();
    bedload_test::require_same_grain_fields(end, fresh);
    REQUIRE(sim.samples().size() == samples);
    for (std::size_t c = 0; c < sim.column().cells(); ++c)
      REQUIRE(sim.column().solid_fraction()[c] == fresh.phi[sim.first_fluid_slab() + c]);
    if (samples > 0) {
      REQUIRE(end.contact_stress == sim.samples().back().profile.contact_stress);
    }
  }
}

TEST_CASE("bad simulation parameters are refused before anything is built") {
  auto bad = [](auto change) {
    SimulationConfig c = small_config();
    change(c);
    return Simulation<PaperModel>(c);
  };
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.diameter = 0; }), "diameter");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.particle_density = 900; }), "particle_density");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.restitution = 0; }), "restitution");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.friction = -1; }), "friction");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.water_depth = 0; }), "water_depth");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.dz = 0.01; }), "dz");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.length_x = 0.01; }), "length_x");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.coupling_period = 0; }), "coupling_period");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.fluid_time_step = -1; }), "fluid_time_step");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.time_step = 1.0; }), "time_step");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.slope = -0.1; }), "slope");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.fluid.kinematic_viscosity = 0; }), "viscosity");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.phi_max = 1; }), "phi_max");
  // Interactions between parameters.
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.water_depth = 0.5; }), "water_depth");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.dz = c.diameter / 200; }), "dz");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.fluid_time_step = 0.02; }), "fluid_time_step");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) {
                                  c.coupling_period = 1e-6;
                                  c.fluid_time_step = 1e-6;
                                }),
                                "coupling_period");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.steps_per_contact = 1.0; }),
                                "steps_per_contact");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.skin = -1e-4; }), "skin");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) { c.skin = 2.0 * c.diameter; }), "skin");
  // A skin that leaves the periodic cell less than two interaction ranges wide.
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& c) {
                                  c.length_x = 3.0 * c.diameter;
                                  c.skin = 0.6 * c.diameter;
                                }),
                                "length_x");
}

TEST_CASE("the neighbor skin is the config's, 0.25 d by default") {
  SimulationConfig c = small_config();
  REQUIRE(Simulation<PaperModel>(c).grains().neighbor_list().skin() == 0.25 * c.diameter);
  c.skin = 0.1 * c.diameter;
  REQUIRE(Simulation<PaperModel>(c).grains().neighbor_list().skin() == c.skin);
}

TEST_CASE("the watchdog stops a bad state with what, where and when, and never checkpoints it") {
  Simulation<PaperModel> sim(small_config());
  sim.deposit();
  for (int k = 0; k < 3; ++k)
    sim.advance_period();
  REQUIRE_NOTHROW(sim.check_health());
  const auto dir = bedload_test::temp_path("bedload_test_watchdog");
  std::filesystem::create_directories(dir);
  const auto file = dir / "good.bin";
  sim.save_checkpoint(file);
  auto bytes = [](const std::filesystem::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), {});
  };
  const auto good = bytes(file);

  auto& p = sim.grains().particles();
  const std::size_t i = 17;
  auto expect = [&](const char* what, const char* quantity) {
    try {
      sim.check_health();
      FAIL("the watchdog let a bad state pass");
    } catch (const WatchdogError& e) {
      const auto& d = e.diagnostic();
      INFO(e.what());
      REQUIRE(d.what == what);
      REQUIRE(d.quantity == quantity);
      REQUIRE(d.time == sim.time());
      REQUIRE(d.step == sim.grains().steps());
      REQUIRE(std::string(e.what()).find(quantity) != std::string::npos);
      return d;
    }
    return Diagnostic{};
  };
  const double vy = p.velocity.y[i];
  p.velocity.y[i] = std::nan("");
  auto d = expect("non-finite grain state", "velocity.y");
  REQUIRE(d.grain_index == static_cast<std::int64_t>(i));
  REQUIRE(d.grain_id == p.id[i]);
  REQUIRE(d.z == p.position.z[i]);
  // A bad state is never written over the last good checkpoint.
  REQUIRE_THROWS_AS(sim.save_checkpoint(file), WatchdogError);
  REQUIRE(bytes(file) == good);
  p.velocity.y[i] = vy;

  const double z = p.position.z[i];
  p.position.z[i] = sim.grid().top() + 0.01;
  expect("grain outside the domain", "position.z");
  p.position.z[i] = z;
  const double vx = p.velocity.x[i];
  p.velocity.x[i] = 2.0 * sim.speed_limit();
  expect("grain faster than the speed limit", "|velocity|");
  p.velocity.x[i] = vx;
  p.force.z[i] = INFINITY;
  expect("non-finite grain state", "force.z");
  p.force.z[i] = 0.0;
  REQUIRE_NOTHROW(sim.check_health());

  std::vector<double> u(sim.column().velocity().begin(), sim.column().velocity().end());
  const auto saved = u;
  // (Column::set_velocity itself refuses a NaN; only a diverging solve could make one.)
  u[3] = std::nan("");
  BEDLOAD_REQUIRE_THROWS_NAMING(sim.column().set_velocity(u), "velocity");
  u[3] = 1e6;
  sim.column().set_velocity(u);
  d = expect("fluid velocity diverging", "fluid velocity");
  REQUIRE(d.fluid_cell == 3);
  REQUIRE(d.grain_index == -1);
  sim.column().set_velocity(saved);
  REQUIRE_NOTHROW(sim.check_health());

  // A NaN that enters mid-run is caught at the end of the period it spread in.
  p.velocity.z[i] = std::nan("");
  REQUIRE_THROWS_AS(sim.advance_period(), WatchdogError);
  // The last good checkpoint still loads.
  Simulation<PaperModel> again(small_config());
  REQUIRE_NOTHROW(again.load_checkpoint(file));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a run restarted from a checkpoint continues bit for bit") {
  const auto dir = bedload_test::temp_path("bedload_test_checkpoint");
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  Simulation<PaperModel> a(small_config());
  a.deposit();
  for (int k = 0; k < 10; ++k)
    a.advance_period();
  a.save_checkpoint(file);
  for (int k = 0; k < 15; ++k)
    a.advance_period();

  Simulation<PaperModel> b(small_config());  // a fresh run, not deposited
  b.load_checkpoint(file);
  for (int k = 0; k < 15; ++k)
    b.advance_period();
  const auto& pa = a.grains().particles();
  const auto& pb = b.grains().particles();
  REQUIRE(a.time() == b.time());
  REQUIRE(pa.position.x == pb.position.x);
  REQUIRE(pa.position.z == pb.position.z);
  REQUIRE(pa.velocity.x == pb.velocity.x);
  REQUIRE(pa.angular_velocity.y == pb.angular_velocity.y);
  REQUIRE(std::vector<double>(a.column().velocity().begin(), a.column().velocity().end()) ==
          std::vector<double>(b.column().velocity().begin(), b.column().velocity().end()));
  REQUIRE(a.drag_impulse_to_grains() == b.drag_impulse_to_grains());

  // Refused: another configuration, a truncated file, a corrupted byte, not a checkpoint.
  auto other = small_config();
  other.seed = 2;
  Simulation<PaperModel> c(other);
  REQUIRE_THROWS_WITH(c.load_checkpoint(file), bedload_test::contains("another configuration"));
  std::vector<char> bytes;
  {
    std::ifstream in(file, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto write = [&](const std::vector<char>& content) {
    std::ofstream out(dir / "bad.bin", std::ios::binary);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
  };
  write(std::vector<char>(bytes.begin(), bytes.begin() + bytes.size() / 2));
  REQUIRE_THROWS_WITH(b.load_checkpoint(dir / "bad.bin"), bedload_test::contains("truncated"));
  auto flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  write(flipped);
  REQUIRE_THROWS_WITH(b.load_checkpoint(dir / "bad.bin"), bedload_test::contains("corrupt"));
  write(std::vector<char>{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l',
                          'd', '!', '!', '!', '!', '!', '!', '!', '!', '!'});
  REQUIRE_THROWS_WITH(b.load_checkpoint(dir / "bad.bin"),
                      bedload_test::contains("not a bedload checkpoint"));
  REQUIRE_THROWS_WITH(b.load_checkpoint(dir / "missing.bin"),
                      bedload_test::contains("cannot open"));
  std::filesystem::remove_all(dir);
}

TEST_CASE(
    "the grain count's phi_max and the mixing length's are apart; the drag constants, the "
    "stiffness rule and the time step's floor reach their parts") {
  SimulationConfig c = small_config();
  c.phi_max = 0.61;
  c.mixing_phi_max = 0.64;
  Simulation<PaperModel> split(c);
  SimulationConfig one = c;
  one.mixing_phi_max = std::nan("");  // both from phi_max
  Simulation<PaperModel> joint(one);
  SimulationConfig dense = one;
  dense.phi_max = 0.64;
  Simulation<PaperModel> both(dense);
  // The grains are counted with phi_max alone.
  REQUIRE(split.grains().particles().mobile_count() == joint.grains().particles().mobile_count());
  REQUIRE(split.grains().particles().mobile_count() < both.grains().particles().mobile_count());
  // The column's mixing length is Li & Sawamoto's with the mixing phi_max, on its own phi.
  split.deposit();
  const auto& column = split.column();
  std::vector<double> expected(column.cells() + 1);
  fluid::LiSawamoto{.phi_max = 0.64}.lengths(column.cell_size(), column.height(),
                                             column.solid_fraction(), expected);
  REQUIRE(std::vector<double>(column.mixing_length().begin(), column.mixing_length().end()) ==
          expected);
  fluid::LiSawamoto{.phi_max = 0.61}.lengths(column.cell_size(), column.height(),
                                             column.solid_fraction(), expected);
  REQUIRE(column.mixing_length().back() > expected.back());  // 0.64 gives a longer length
  // The drag constants and the stiffness rule.
  SimulationConfig yade = c;
  yade.drag_inertial = 0.44;
  yade.drag_viscous = 24.0;
  yade.drag_exponent = 3.0;
  yade.stiffness_rule = StiffnessRule::grains_in_series;
  Simulation<PaperModel> y(yade);
  REQUIRE(y.drag().inertial == 0.44);
  REQUIRE(y.drag().viscous == 24.0);
  REQUIRE(y.drag().exponent == 3.0);
  REQUIRE(y.grains().law().parameters().normal_stiffness ==
          0.5 * joint.grains().law().parameters().normal_stiffness);
  // Refused, by name: a mixing phi_max outside (0, 1), negative drag constants, a time step
  // that resolves a contact in fewer than min_steps_per_contact steps.
  auto refused = [&](auto&& change, const char* name) {
    SimulationConfig bad = c;
    change(bad);
    BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{bad}, name);
  };
  refused([](auto& b) { b.mixing_phi_max = 0.0; }, "mixing_phi_max");
  refused([](auto& b) { b.mixing_phi_max = -0.64; }, "mixing_phi_max");
  refused([](auto& b) { b.mixing_phi_max = 1.0; }, "mixing_phi_max");
  refused([](auto& b) { b.drag_inertial = -0.4; }, "drag_inertial");
  refused([](auto& b) { b.drag_viscous = -24.4; }, "drag_viscous");
  refused([](auto& b) { b.drag_exponent = -3.1; }, "drag_exponent");
  refused([](auto& b) { b.steps_per_contact = 4.9; }, "steps_per_contact");
  const double contact = joint.grains().contact_time();
  refused([&](auto& b) { b.time_step = contact / 4.0; }, "time_step");
  SimulationConfig coarse = c;
  coarse.time_step = contact / 4.0;
  REQUIRE_THROWS_WITH(Simulation<PaperModel>(coarse),
                      bedload_test::contains("gives 4 steps per contact") &&
                          bedload_test::contains("the least is 5"));
  SimulationConfig fine = c;
  fine.time_step = contact / 5.0;
  REQUIRE_NOTHROW(Simulation<PaperModel>(fine));
}

TEST_CASE(
    "the exact drag exchange diverges past its coupling period; Yade's implicit one does not") {
  // In a dense cell the drag relaxes the fluid towards the grains in ρ_f ε / B (B the drag
  // coefficient per volume, about 9e4 kg/(m³ s) for the bed's grains at 0.1 m/s relative
  // speed): the exact exchange, explicit over a coupling period T, is stable while
  // B T < 2 ρ_f ε. At T = 0.05 s (ten times the limit inside the bed) it diverges at once and the
  // watchdog names the way out; DragCoupling::yade, implicit, stays bounded; the paper's
  // 0.01 s is within the limit of these beds (every other coupled test).
  SimulationConfig c = small_config();
  c.coupling_period = 0.05;
  Simulation<PaperModel> exact(c);
  exact.deposit();
  REQUIRE_THROWS_WITH(
      [&] {
        for (int k = 0; k < 20; ++k)
          exact.advance_period();
      }(),
      bedload_test::contains("fluid velocity diverging") &&
          bedload_test::contains("drag_coupling yade"));
  c.drag_coupling = DragCoupling::yade;
  Simulation<PaperModel> yade(c);
  yade.deposit();
  double fastest = 0.0;
  for (int k = 0; k < 40; ++k) {
    yade.advance_period();
    for (const double u : yade.column().velocity())
      fastest = std::max(fastest, std::abs(u));
  }
  REQUIRE(fastest < 2.0);  // the clear-water surface velocity of this column is about 1.3 m/s
  REQUIRE(yade.transport_rate() > 0.0);
  // Not exact: the fluid's loss follows its own velocity, not the grains' impulse.
  REQUIRE(yade.drag_impulse_from_fluid() != yade.drag_impulse_to_grains());
}

TEST_CASE("a run on a floor, its grains re-sorted, restarts from a checkpoint bit for bit") {
  // The floor's tangential springs are one per grain: they must follow the grains through the
  // spatial sort and the checkpoint, or a grain resting on the floor continues differently.
  SimulationConfig c = small_config();
  c.length_x = c.length_y = 12 * c.diameter;
  c.floor = BedFloor::wall_half_mass;
  c.sort_interval = 1;
  const auto dir = bedload_test::temp_path("bedload_test_floor");
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  Simulation<PaperModel> a(c);
  a.deposit();
  const dem::Walls<contact::LinearSpringDashpot>* floor = a.grains().walls();
  REQUIRE(floor != nullptr);
  REQUIRE(floor->planes().size() == 1);
  REQUIRE(floor->planes()[0].mass_factor == 0.5);
  for (int k = 0; k < 10; ++k)
    a.advance_period();
  REQUIRE(floor->touching() > 0);  // some grains rest on it between the fixed ones
  a.save_checkpoint(file);
  const std::size_t sorts = a.grains().neighbor_list().sort_count();
  for (int k = 0; k < 15; ++k)
    a.advance_period();
  REQUIRE(a.grains().neighbor_list().sort_count() > sorts);
  Simulation<PaperModel> b(c);
  b.load_checkpoint(file);
  for (int k = 0; k < 15; ++k)
    b.advance_period();
  REQUIRE(a.grains().particles().position.x == b.grains().particles().position.x);
  REQUIRE(a.grains().particles().velocity.x == b.grains().particles().velocity.x);
  REQUIRE(a.grains().particles().angular_velocity.y == b.grains().particles().angular_velocity.y);
  // No grain's centre sinks below the floor's plane by more than its overlap allows.
  for (std::size_t i = 0; i < a.grains().particles().size(); ++i) {
    const auto& p = a.grains().particles();
    if (!p.fixed[i]) REQUIRE(p.position.z[i] - p.radius[i] > -0.01 * p.radius[i]);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a crafted checkpoint with a valid checksum is refused and changes nothing") {
  // What the fuzzer (tests/fuzz/fuzz_checkpoint.cpp) does at random, here on purpose: real
  // payloads edited and re-wrapped with a correct checksum, so only the structural checks of
  // load_checkpoint can refuse them.
  const auto dir = bedload_test::temp_path("bedload_test_crafted");
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  Simulation<PaperModel> sim(small_config());
  sim.deposit();
  sim.advance_period();
  sim.save_checkpoint(file);
  const auto payload = bedload_test::payload_of(bedload_test::read_bytes(file));
  for (int k = 0; k < 2; ++k)
    sim.advance_period();
  const double time = sim.time();
  const auto x = sim.grains().particles().position.x;
  const auto u =
      std::vector<double>(sim.column().velocity().begin(), sim.column().velocity().end());
  auto refused = [&](std::vector<unsigned char> bad, const char* why) {
    bedload_test::write_bytes(file,
                              bedload_test::wrap(bad, Simulation<PaperModel>::checkpoint_version));
    REQUIRE_THROWS_WITH(sim.load_checkpoint(file), bedload_test::contains(why));
    // Nothing of the refused file was taken over.
    REQUIRE(sim.time() == time);
    REQUIRE(sim.grains().particles().position.x == x);
    REQUIRE(std::equal(u.begin(), u.end(), sim.column().velocity().begin()));
  };
  // Cut short: everything up to the last field read, then the end is missing.
  refused({payload.begin(), payload.end() - 4}, "malformed");
  // One byte more at the end.
  auto longer = payload;
  longer.push_back(0);
  refused(longer, "extra data");
  // The first grain array (positions x) one grain shorter: its length field, right after the
  // configuration, says n − 1, and the array loses its last value.
  auto shorter = payload;
  const std::size_t at = sizeof(SimulationConfig);
  std::uint64_t n = 0;
  std::memcpy(&n, shorter.data() + at, sizeof n);
  REQUIRE(n == sim.grains().particles().size());
  --n;
  std::memcpy(shorter.data() + at, &n, sizeof n);
  shorter.erase(shorter.begin() + static_cast<std::ptrdiff_t>(at + 8 + n * 8),
                shorter.begin() + static_cast<std::ptrdiff_t>(at + 8 + (n + 1) * 8));
  refused(shorter, "a grain array holds");
  // A grain moved outside the domain: well-formed, but the watchdog refuses the state.
  auto outside = payload;
  const double far = 1e3;
  std::memcpy(outside.data() + at + 8, &far, sizeof far);
  refused(outside, "grain outside the domain");
  // The good payload still loads, and puts the clock back.
  bedload_test::write_bytes(
      file, bedload_test::wrap(payload, Simulation<PaperModel>::checkpoint_version));
  REQUIRE_NOTHROW(sim.load_checkpoint(file));
  REQUIRE(sim.time() < time);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the checkpoint container round-trips values, empty arrays included") {
  const auto file = bedload_test::temp_path("bedload_test_binary.bin");
  io::BinaryWriter w;
  w.put(42.5);
  w.put(std::vector<double>{});
  w.put(std::vector<std::int32_t>{1, -2, 3});
  w.put_raw(std::vector<Vec3>{});
  w.write_file(file, 7);
  io::BinaryReader r(file, 7);
  double x = 0;
  std::vector<double> empty{1.0};
  std::vector<std::int32_t> ints;
  std::vector<Vec3> vecs{Vec3::Ones()};
  r.get(x);
  r.get(empty);
  r.get(ints);
  r.get_raw(vecs);
  r.finish();
  REQUIRE(x == 42.5);
  REQUIRE(empty.empty());
  REQUIRE(ints == std::vector<std::int32_t>{1, -2, 3});
  REQUIRE(vecs.empty());
  REQUIRE_THROWS_WITH(io::BinaryReader(file, 8), bedload_test::contains("format version 7"));
  std::filesystem::remove(file);
}

TEST_CASE(
    "coupled periods on threads give the bits of one thread, fluid column and profiles "
    "included, and the fluid every step's drag impulse once",
    "[threads]") {
  // A bed large enough for the step's parallel regions and the reductions over grains (the
  // averaging, the drag spreading) to run on several threads and in several chunks, flowed for
  // a few periods so that its neighbor list is rebuilt and its grains re-sorted during the
  // periods compared.
  SimulationConfig c = small_config();
  c.length_x = c.length_y = 28 * c.diameter;
  c.layers = 4;
  c.sort_interval = 1;  // every list build re-sorts the grains (the impulses must follow them)
  const auto dir = bedload_test::temp_path("bedload_test_threads");
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  const int threads_before = parallel::thread_count();
  {
    Simulation<PaperModel> sim(c);
    sim.deposit({.kinetic_energy_threshold = 1e-4});
    REQUIRE(sim.grains().particles().size() >=
            static_cast<std::size_t>(parallel::min_parallel_items));
    REQUIRE(parallel::reduction_chunks(sim.grains().particles().size()) > 1);
    for (int k = 0; k < 5; ++k)
      sim.advance_period();
    sim.save_checkpoint(file);
  }
  struct Run {
    std::vector<double> x, z, vx, wy;
    std::vector<double> fluid;  // the column's velocities
    averaging::Profile profile;
    double impulse = 0.0;     // drag impulse the grains received over the periods, N s
    double lost = 0.0;        // drag impulse the fluid lost over the periods, N s
    double from_steps = 0.0;  // Σ over the recorded steps of Σ_i drag_i dt, N s
    std::size_t sorts = 0;
  };
  // \p periods periods from the checkpoint; with \p every_step, every step of the first one
  // recorded.
  auto run = [&](int threads, int periods, bool every_step) {
    parallel::set_thread_count(threads);
    Simulation<PaperModel> sim(c);
    sim.load_checkpoint(file);
    // Stale forces: the period's first step evaluates them at its start too, an evaluation
    // whose drag is not the step's impulse.
    sim.grains().invalidate_forces();
    const double to_grains = sim.drag_impulse_to_grains();
    const double from_fluid = sim.drag_impulse_from_fluid();
    const std::size_t sorts = sim.grains().neighbor_list().sort_count();
    const auto steps =
        static_cast<std::size_t>(std::llround(c.coupling_period / sim.grains().time_step()));
    Run r;
    for (int k = 0; k < periods; ++k) {
      // The last period records a few steps, for the contact stress of the profile.
      sim.advance_period(every_step && k == 0 ? steps : k + 1 == periods ? 4 : 0);
      if (k == 0) {
        const double slab = c.length_x * c.length_y * sim.grid().dz();
        for (const auto& sample : sim.samples())
          for (const double drag : sample.profile.drag)
            r.from_steps += drag * slab * sim.grains().time_step();
        r.impulse = sim.drag_impulse_to_grains() - to_grains;  // the first period's
      }
    }
    const auto& p = sim.grains().particles();
    r.x = p.position.x;
    r.z = p.position.z;
    r.vx = p.velocity.x;
    r.wy = p.angular_velocity.y;
    r.fluid.assign(sim.column().velocity().begin(), sim.column().velocity().end());
    r.profile = sim.profile();
    if (periods > 1) r.impulse = sim.drag_impulse_to_grains() - to_grains;
    r.lost = sim.drag_impulse_from_fluid() - from_fluid;
    r.sorts = sim.grains().neighbor_list().sort_count() - sorts;
    return r;
  };
  // Six periods, on one, two and three threads: the same bits everywhere, grains, fluid and
  // profiles (stress included).
  const Run one = run(1, 6, false);
  for (const int threads : {2, 3}) {
    INFO(threads << " threads");
    const Run many = run(threads, 6, false);
    REQUIRE(many.x == one.x);
    REQUIRE(many.z == one.z);
    REQUIRE(many.vx == one.vx);
    REQUIRE(many.wy == one.wy);
    REQUIRE(many.fluid == one.fluid);
    bedload_test::require_same_grain_fields(many.profile, one.profile);
    REQUIRE(many.profile.contact_stress == one.profile.contact_stress);
    REQUIRE(many.impulse == one.impulse);
    REQUIRE(many.lost == one.lost);
  }
  REQUIRE(one.impulse > 0.0);
  REQUIRE(one.sorts > 0);
  REQUIRE(one.lost == Approx(one.impulse).epsilon(1e-12));
  // Every step of one period recorded: its drag is each grain's drag of that step, which the
  // period's impulse must count exactly once per step (the profiles' slabs hold each grain's
  // whole drag), and recording changes no bit of the state.
  const Run single = run(1, 1, false);
  const Run recorded = run(2, 1, true);
  parallel::set_thread_count(threads_before);
  REQUIRE(recorded.x == single.x);
  REQUIRE(recorded.fluid == single.fluid);
  REQUIRE(recorded.impulse == single.impulse);
  REQUIRE(recorded.from_steps == Approx(recorded.impulse).epsilon(1e-9));
  std::filesystem::remove_all(dir);
}

namespace {

// A flume of Frey's width, 6.5 mm between the side walls, 20 d long, 3 layers, 5 d of water.
SimulationConfig flume_config() {
  SimulationConfig c = small_config();
  c.length_x = 20 * c.diameter;
  c.length_y = 0.0065;
  c.side_walls = SideWalls::walls;
  return c;
}

}  // namespace

TEST_CASE("a flume's grains stay between its side walls, averaged over the channel") {
  Simulation<PaperModel> sim(flume_config());
  const auto* walls = sim.grains().walls();
  REQUIRE(walls != nullptr);
  REQUIRE(walls->planes().size() == 2);  // y = 0 and y = width, no floor
  REQUIRE(sim.column().parameters().side_walls.width == 0.0065);
  sim.deposit();
  for (int k = 0; k < 20; ++k)
    sim.advance_period();
  REQUIRE(walls->touching() > 0);
  const auto& p = sim.grains().particles();
  double volume = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE(p.position.y[i] > 0.5 * p.radius[i]);
    REQUIRE(p.position.y[i] < 0.0065 - 0.5 * p.radius[i]);
    volume += constants::sphere_volume(p.radius[i]);
  }
  // The slabs share each grain's volume exactly, and φ is over the channel's cross-section
  // l_x W dz: Σ φ l_x W dz is the grains' volume (to round-off).
  const auto& profile = sim.profile();
  double sampled = 0.0;
  for (double phi : profile.phi)
    sampled += phi * sim.config().length_x * 0.0065 * sim.grid().dz();
  REQUIRE(sampled == Approx(volume).epsilon(1e-12));
  const double phi_max = *std::max_element(profile.phi.begin(), profile.phi.end());
  REQUIRE(phi_max > 0.4);  // a packed single row of 6 mm grains in 6.5 mm: about 0.5
  REQUIRE(phi_max < 0.65);
}

TEST_CASE("a flume's side walls hold its water back, unless their friction is switched off") {
  // Clear water over the deposited bed for 20 s. Far from the bed the walls' friction alone would
  // balance gravity at u∞ = √(4 W g sin α / f) = 0.93 m/s (f = 0.029 at Re = 1.2e4, as in the
  // turbulent test of tests/fluid/test_side_walls.cpp); the bed holds the water back further, so
  // the surface stays below u∞ (measured 0.86 m/s). Without the walls' friction only the bed holds
  // the 30 mm of water (u* = √(g sin α h) = 0.17 m/s): measured 2.21 m/s.
  double surface[2] = {0.0, 0.0};
  for (const std::uint64_t friction : {1u, 0u}) {
    SimulationConfig c = flume_config();
    c.side_wall_friction = friction;
    Simulation<PaperModel> sim(c);
    REQUIRE(sim.column().parameters().side_walls.width == (friction ? 0.0065 : 0.0));
    sim.deposit();
    const fluid::MomentumBudget b = sim.spin_up_fluid(20.0);
    REQUIRE((b.side_wall_impulse > 0.0) == (friction == 1));
    surface[friction] = sim.column().surface_velocity();
  }
  INFO("surface velocity " << surface[1] << " m/s with the walls' friction, " << surface[0]
                           << " m/s without");
  REQUIRE(surface[1] > 0.3);
  REQUIRE(surface[1] < 1.0);
  REQUIRE(surface[0] > 2.0 * surface[1]);
}

TEST_CASE("side walls refuse a width below one diameter and unknown choices, by name") {
  SimulationConfig c = flume_config();
  c.length_y = 0.9 * c.diameter;
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "length_y");
  c = flume_config();
  c.side_walls = static_cast<SideWalls>(5);
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "side_walls");
  c = flume_config();
  c.side_wall_friction = 3;
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "side_wall_friction");
  // A periodic box of that width is refused for another reason: two interaction ranges.
  c = flume_config();
  c.side_walls = SideWalls::none;
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "length_y");
}

namespace {

// The flume with the velocity fluctuations of a discrete random walk, every 0.02 s.
SimulationConfig fluctuating_flume() {
  SimulationConfig c = flume_config();
  c.fluctuations = coupling::Fluctuations::discrete_random_walk;
  c.fluctuation_lifetime = 0.02;
  return c;
}

}  // namespace

TEST_CASE("the velocity fluctuations reach the grains, seeded, at any thread count", "[threads]") {
  // The same seed gives the same run at 1 and 2 threads; another seed another run; and the
  // fluctuations change the run (the drag the grains feel) against the same flume without them.
  auto run = [](SimulationConfig c, int threads) {
    bedload_test::ThreadCount scoped(threads);
    Simulation<PaperModel> sim(c);
    sim.deposit();
    for (int k = 0; k < 10; ++k)
      sim.advance_period();
    if (c.fluctuations != coupling::Fluctuations::none) {
      // 0.1 s of flow at 0.02 s per eddy: a draw at the first period and every two after.
      REQUIRE(sim.fluctuations().draws() == 5);
      REQUIRE(sim.fluctuations().lifetime() == 0.02);
      const auto& u = sim.fluctuations().by_id();
      REQUIRE(std::any_of(u.x.begin(), u.x.end(), [](double v) { return v != 0.0; }));
    }
    REQUIRE(sim.drag_impulse_from_fluid() == Approx(sim.drag_impulse_to_grains()).epsilon(1e-12));
    return bedload_test::state_by_id(sim.grains().particles());
  };
  const auto one = run(fluctuating_flume(), 1);
  CHECK(run(fluctuating_flume(), 2) == one);
  auto reseeded = fluctuating_flume();
  reseeded.seed = 2;
  CHECK(run(reseeded, 1) != one);
  CHECK(run(flume_config(), 1) != one);
}

TEST_CASE("a run with velocity fluctuations restarts from a checkpoint bit for bit") {
  const auto dir = bedload_test::temp_path("bedload_test_fluctuations");
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  Simulation<PaperModel> a(fluctuating_flume());
  a.deposit();
  for (int k = 0; k < 5; ++k)  // the checkpoint falls within an eddy's lifetime
    a.advance_period();
  a.save_checkpoint(file);
  for (int k = 0; k < 6; ++k)
    a.advance_period();
  Simulation<PaperModel> b(fluctuating_flume());
  b.load_checkpoint(file);
  REQUIRE(b.fluctuations().draws() == 3);
  for (int k = 0; k < 6; ++k)
    b.advance_period();
  REQUIRE(b.fluctuations().draws() == a.fluctuations().draws());
  REQUIRE(bedload_test::state_by_id(a.grains().particles()) ==
          bedload_test::state_by_id(b.grains().particles()));
  // A run without fluctuations does not take the checkpoint.
  Simulation<PaperModel> c(flume_config());
  REQUIRE_THROWS_WITH(c.load_checkpoint(file), bedload_test::contains("fluctuations differs"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("velocity fluctuations are refused without turbulence or with bad parameters") {
  SimulationConfig c = fluctuating_flume();
  using LaminarModel = PaperModel::with_mixing_length<fluid::Laminar>;
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<LaminarModel>{c}, "fluctuations");
  using Still = PaperModel::with_fluctuations<coupling::NoFluctuations>;
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<Still>{c}, "fluctuations");
  static_assert(ModelBundle<Still>);
  c.fluctuation_lifetime = -1.0;
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "fluctuation_lifetime");
  c = fluctuating_flume();
  c.fluctuations = static_cast<coupling::Fluctuations>(3);
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "fluctuations");
  c = fluctuating_flume();
  c.fluctuation_normal = 0.5;  // sigma_u sigma_w = 0.71 u*^2 < u*^2
  BEDLOAD_REQUIRE_THROWS_NAMING(Simulation<PaperModel>{c}, "fluctuation_streamwise");
  // The laminar model itself still runs without them.
  c = flume_config();
  CHECK_NOTHROW(Simulation<LaminarModel>{c});
}
