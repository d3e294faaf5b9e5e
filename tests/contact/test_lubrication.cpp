// The lubrication film of contact::NormalLubrication: its force against the formula, the
// rebound it allows against lubrication theory, no rebound below the critical Stokes number,
// the dry restitution at large ones, no energy created, and its bad inputs.
#include <algorithm>
#include <bedload/contact/concepts.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/lubrication.hpp>
#include <bedload/contact/stokes_restitution.hpp>
#include <bedload/core/random.hpp>
#include <bedload/dem/binary_collision.hpp>
#include <bedload/dem/immersed_rebound.hpp>
#include <bedload/simulation_config.hpp>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "support/catch.hpp"

using namespace bedload;
using contact::LubricatedSpringDashpot;
using contact::NormalLubrication;

namespace {

constexpr double d = 0.006;
constexpr double density = 2500.0;

LubricatedSpringDashpot lubricated(double restitution, double viscosity,
                                   double roughness = 1e-3 * d, double range = 0.1) {
  return LubricatedSpringDashpot(contact::LinearSpring{1e5},
                                 contact::RestitutionDamping(restitution), contact::CoulombSpring{},
                                 NormalLubrication{viscosity, roughness, range});
}

// A 6 mm glass grain arriving at 0.2 m/s on a wall or a fixed grain at the Stokes number
// \p stokes (ρ_p v d/(9η)), which sets η.
dem::ImmersedReboundSetup arrival(double stokes, dem::ReboundTarget target) {
  dem::ImmersedReboundSetup s;
  s.diameter = d;
  s.density = density;
  s.speed = 0.2;
  s.viscosity = density * s.speed * d / (9.0 * stokes);
  s.target = target;
  return s;
}

// Its rebound through the film, the time step a fraction \p resolution of the time to cross
// the roughness.
dem::ImmersedReboundResult rebound(double restitution, double stokes, dem::ReboundTarget target,
                                   double resolution = 0.02) {
  dem::ImmersedReboundSetup s = arrival(stokes, target);
  s.roughness = 1e-3 * d;
  s.film_resolution = resolution;
  return dem::measure_immersed_rebound(lubricated(restitution, s.viscosity), s);
}

// Lubrication theory for the same film: e = e_dry (1 − L/St*) − L/St*, 0 below St_c.
double theory(double restitution, double pair_stokes, double reduced_radius) {
  const double log_ratio = NormalLubrication{1.0, 1e-3 * d, 0.1}.log_gap_ratio(reduced_radius);
  return std::max(0.0, restitution * (1.0 - log_ratio / pair_stokes) - log_ratio / pair_stokes);
}

bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Slot k of \p g: the normal \p n, \p overlap and relative velocity \p v given, the mass and
// radii drawn from \p rng, and the history entry count − 1 − k (another order).
void set_slot(contact::ContactGeometryBatch& g, std::size_t k, std::size_t count, const Vec3& n,
              double overlap, const Vec3& v, Random& rng) {
  g.normal_x[k] = n.x();
  g.normal_y[k] = n.y();
  g.normal_z[k] = n.z();
  g.overlap[k] = overlap;
  g.velocity_x[k] = v.x();
  g.velocity_y[k] = v.y();
  g.velocity_z[k] = v.z();
  g.effective_mass[k] = rng.uniform(1e-4, 1e-3);
  g.radius_i[k] = rng.uniform(2e-3, 4e-3);
  g.radius_j[k] = rng.uniform(2e-3, 4e-3);
  g.entry[k] = static_cast<std::int32_t>(count - 1 - k);
}

// \p law's batch over the \p count slots of \p g against its pair-by-pair force: the same bits
// in every result and every history (a per-contact damping's ratios included). Returns the
// pair-by-pair forces.
template <class Law>
std::vector<contact::ContactForce> batch_against_pairs(
    const Law& law, const contact::ContactGeometryBatch& g, std::size_t count,
    std::vector<typename Law::history_type>& histories, double dt) {
  auto one_by_one = histories;
  contact::ContactForceBatch batch;
  law.force_batch(g, count, histories.data(), dt, batch);
  std::vector<contact::ContactForce> forces;
  for (std::size_t k = 0; k < count; ++k) {
    auto& h = one_by_one[g.entry[k]];
    const auto c = law.force(g[k], h, dt);
    const auto b = batch[k];
    const auto& hb = histories[g.entry[k]];
    CAPTURE(k);
    for (int a = 0; a < 3; ++a) {
      REQUIRE(same(b.force[a], c.force[a]));
      REQUIRE(same(b.torque_i[a], c.torque_i[a]));
      REQUIRE(same(b.torque_j[a], c.torque_j[a]));
      REQUIRE(same(hb.spring[a], h.spring[a]));
    }
    REQUIRE(same(b.normal_force, c.normal_force));
    REQUIRE(same(hb.previous_approach, h.previous_approach));
    if constexpr (Law::per_contact) {
      REQUIRE(same(hb.damping_ratio, h.damping_ratio));
      REQUIRE(same(hb.time_step_correction, h.time_step_correction));
    }
    forces.push_back(c);
  }
  return forces;
}

}  // namespace

static_assert(BatchedContactLaw<LubricatedSpringDashpot>);
static_assert(acts_across_gaps_v<LubricatedSpringDashpot>);
static_assert(!acts_across_gaps_v<contact::LinearSpringDashpot>);
// No lubrication costs nothing: the paper's law keeps its size.
static_assert(sizeof(contact::Law<contact::LinearSpring, contact::RestitutionDamping,
                                  contact::CoulombSpring>) == sizeof(contact::LinearSpringDashpot));

TEST_CASE("the film's force is 6 pi eta R*^2 v_n/(h + roughness) across the gap, with no torque") {
  const double eta = 0.05;
  const auto law = lubricated(0.9, eta);
  for (double ri : {0.002, 0.003}) {
    for (double rj : {0.003, 0.004}) {
      for (double gap : {0.0, 1e-6, 1e-5, 5e-5}) {
        for (double approach : {0.3, -0.1}) {
          const Vec3 n = Vec3(1.0, 2.0, -0.5).normalized();
          const Vec3 t = n.cross(Vec3::UnitZ()).normalized();
          const contact::ContactGeometry g{n, -gap, approach * n + 0.05 * t, 1e-4, ri, rj};
          contact::SpringHistory h;
          const auto f = law.force(g, h, 1e-6);
          const double reduced = ri * rj / (ri + rj);
          const double expected =
              6.0 * std::numbers::pi * eta * reduced * reduced * approach / (gap + 1e-3 * d);
          CAPTURE(ri, rj, gap, approach);
          REQUIRE(f.normal_force == Approx(expected).epsilon(1e-12));
          REQUIRE((f.force + expected * n).norm() <= 1e-12 * std::abs(expected));
          REQUIRE(f.torque_i.isZero(0.0));
          REQUIRE(f.torque_j.isZero(0.0));
          REQUIRE(!h.touching());                    // the solid contact that follows starts fresh
          REQUIRE(f.normal_force * approach > 0.0);  // it always opposes the normal motion
        }
      }
    }
  }
}

TEST_CASE("a lubricated batch gives the bits of the pair-by-pair law, films and contacts mixed") {
  const auto law = lubricated(0.5, 0.01);
  using History = LubricatedSpringDashpot::history_type;
  Random rng(7);
  const std::size_t count = 61;  // not a whole number of packs of any width
  contact::ContactGeometryBatch g;
  std::vector<History> histories(count);
  const double dt = 1e-6;
  int films = 0, contacts = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const Vec3 n =
        Vec3(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)).normalized();
    const Vec3 v(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
    const bool film = k % 3 != 0;
    const double overlap = film ? -rng.uniform(0.0, 1e-4) : rng.uniform(1e-8, 1e-5);
    films += film ? 1 : 0;
    contacts += film ? 0 : 1;
    set_slot(g, k, count, n, overlap, v, rng);
    History& h = histories[g.entry[k]];
    if (k % 2 == 0) {  // touching at the last step, with a spring
      h.previous_approach = rng.uniform(-0.1, 0.1);
      h.spring = n.cross(Vec3::UnitX()) * 1e-7;
    }
  }
  batch_against_pairs(law, g, count, histories, dt);
  for (std::size_t k = 0; k < count; ++k)  // a film leaves the history of a pair apart
    REQUIRE(histories[g.entry[k]].touching() == (g.overlap[k] > 0.0));
  REQUIRE(films > 20);
  REQUIRE(contacts > 10);
}

TEST_CASE("the rebound through the film follows lubrication theory") {
  // Against a wall (R* = r, St* = St) and a fixed grain (R* = r/2, St* = 4 St), e_dry 0.5 and
  // 0.9, from near the critical Stokes number to 3000. What separates the two: the restitution
  // of the dry collision (within 0.2% of e_dry, with the phase of the touch) and the film's
  // force lagging its gap by half a step; at 1/50 of the time to cross the roughness both
  // stay below 2e-3 (measured: 9e-4), and a coarser step is further off.
  for (const auto target : {dem::ReboundTarget::wall, dem::ReboundTarget::grain}) {
    const bool wall = target == dem::ReboundTarget::wall;
    const double reduced = wall ? 0.5 * d : 0.25 * d;
    for (double e : {0.5, 0.9}) {
      for (double stokes : {12.0, 20.0, 50.0, 200.0, 3000.0}) {
        const auto r = rebound(e, stokes, target);
        CAPTURE(wall, e, stokes, r.pair_stokes);
        REQUIRE(r.pair_stokes == Approx((wall ? 1.0 : 4.0) * stokes).epsilon(1e-12));
        const double expected = theory(e, r.pair_stokes, reduced);
        if (expected <= 0.0) continue;  // below the critical St: the next test
        REQUIRE(r.rebounded);
        REQUIRE(r.restitution == Approx(expected).margin(2e-3));
        // The approach alone: the film takes L/St* of the impact speed before the touch.
        const double log_ratio = NormalLubrication{1.0, 1e-3 * d, 0.1}.log_gap_ratio(reduced);
        REQUIRE(r.speed_at_touch == Approx(1.0 - log_ratio / r.pair_stokes).margin(2e-3));
      }
    }
  }
  // The largest difference shrinks with the time step: it is the film's discretisation.
  double coarse = 0.0, fine = 0.0;
  for (double stokes : {12.0, 15.0, 20.0, 30.0, 50.0, 100.0}) {
    const double expected = theory(0.9, stokes, 0.5 * d);
    coarse = std::max(
        coarse,
        std::abs(rebound(0.9, stokes, dem::ReboundTarget::wall, 0.2).restitution - expected));
    fine = std::max(
        fine,
        std::abs(rebound(0.9, stokes, dem::ReboundTarget::wall, 0.02).restitution - expected));
  }
  CAPTURE(coarse, fine);
  REQUIRE(fine < 0.5 * coarse);
}

TEST_CASE("no rebound below the critical Stokes number, no contact below L") {
  // St_c = L (1 + e_dry)/e_dry: the film stops the grain on its way out. Below St* = L it
  // stops it before the surfaces meet.
  const double e = 0.9;
  const double reduced = 0.5 * d;
  const double log_ratio = NormalLubrication{1.0, 1e-3 * d, 0.1}.log_gap_ratio(reduced);
  const double critical = log_ratio * (1.0 + e) / e;
  REQUIRE(critical == Approx(8.30).margin(0.01));  // Joseph et al. (2001): about 10
  for (double f : {0.3, 0.6, 0.9, 0.97}) {
    const auto r = rebound(e, f * critical, dem::ReboundTarget::wall);
    CAPTURE(f, f * critical);
    REQUIRE(!r.rebounded);
    REQUIRE(r.restitution == 0.0);
    REQUIRE(r.touched == (f * critical > log_ratio));
  }
  const auto above = rebound(e, 1.05 * critical, dem::ReboundTarget::wall);
  REQUIRE(above.rebounded);
  REQUIRE(above.restitution > 0.0);
}

TEST_CASE("at large Stokes numbers the restitution is the dry one") {
  for (double e : {0.5, 0.9}) {
    const auto r = rebound(e, 1e5, dem::ReboundTarget::grain, 0.1);
    CAPTURE(e);
    REQUIRE(r.rebounded);
    // L (1 + e)/(e St*) = 2e-5 and 4e-5 here; the dry collision itself is within 0.2%.
    REQUIRE(r.restitution == Approx(e).epsilon(2e-3));
  }
}

TEST_CASE("the film never creates energy") {
  // With elastic grains (e_dry = 1) every collision through the film loses energy, at any St;
  // a grain the film stops before contact slows at every step, never turning back.
  for (double stokes : {5.0, 12.0, 40.0, 300.0, 3000.0}) {
    const auto r = rebound(1.0, stokes, dem::ReboundTarget::wall, 0.1);
    CAPTURE(stokes);
    REQUIRE(r.restitution < 1.0);
    REQUIRE(r.restitution <= r.speed_at_touch);
  }
  const auto law = lubricated(0.5, 0.5);
  dem::ParticleStore p;
  const double r = 0.5 * d;
  p.add(Vec3(0.06, 0.06, 2 * d), r, density, true);
  p.add(Vec3(0.06, 0.06, 3 * d + 0.1 * 0.25 * d), r, density, false, Vec3(0.0, 0.0, -0.05));
  dem::SystemParameters sp;
  dem::System<LubricatedSpringDashpot> sys(std::move(p), dem::Domain(0.12, 0.12, 0.0, 0.0), law,
                                           sp);
  double speed = 0.05;
  int slowed = 0;
  for (int step = 0; step < 20000; ++step) {
    sys.step();
    const double v = -sys.particles().velocity.z[1];
    REQUIRE(v <= speed);  // kinetic energy never grows
    REQUIRE(v >= 0.0);    // and the grain never turns back
    slowed += v < speed ? 1 : 0;
    speed = v;
    REQUIRE(sys.contact_count() == 0);
  }
  REQUIRE(slowed > 1000);
  REQUIRE(speed < 1e-3 * 0.05);
}

TEST_CASE("the film's time step keeps it stable, and a longer one is refused") {
  // c dt ≤ m_eff at the touch, c = 6 pi eta R*^2/roughness: for syrup (1 Pa s) and smooth
  // grains the film, not the contact, sets the step.
  const auto law = lubricated(0.5, 1.0, 1e-5 * d);
  dem::ParticleStore p;
  const double r = 0.5 * d;
  p.add(Vec3(0.06, 0.06, 2 * d), r, density, true);
  p.add(Vec3(0.06, 0.06, 3 * d + 1e-4), r, density, false, Vec3(0.0, 0.0, -0.05));
  const double m = p.mass[1];
  const double film = m / (r * r) * 1e-5 * d / (6.0 * std::numbers::pi * 1.0);
  dem::SystemParameters sp;
  const dem::System<LubricatedSpringDashpot> chosen(p, dem::Domain(0.12, 0.12, 0.0, 0.0), law, sp);
  REQUIRE(chosen.time_step() == Approx(film).epsilon(1e-12));
  REQUIRE(chosen.time_step() < chosen.contact_time() / sp.steps_per_contact);
  sp.time_step = 1.01 * film;
  REQUIRE_THROWS_WITH(
      (dem::System<LubricatedSpringDashpot>(p, dem::Domain(0.12, 0.12, 0.0, 0.0), law, sp)),
      Catch::Contains("parameter 'time_step'") && Catch::Contains("lubrication film's"));
}

namespace {
struct NoFluidConfig {  // a dry DEM's configuration: no fluid to lubricate the contacts
  contact::ContactModel contact_model = contact::ContactModel::linear_spring_dashpot;
  double normal_stiffness = 1e5;
  double restitution = 0.5;
  double friction = 0.4;
  double tangential_stiffness_ratio = 0.5;
  double diameter = d;
  double lubrication_roughness = 0.0;
  double lubrication_range = 0.1;
  [[nodiscard]] double rigid_grain_stiffness() const { return 1e5; }
};
}  // namespace

TEST_CASE("bad lubrication inputs are refused by name") {
  using Catch::Contains;
  auto refused = [](NormalLubrication film, const char* name) {
    REQUIRE_THROWS_WITH(lubricated(0.5, film.viscosity, film.roughness, film.range),
                        Contains(std::string("'") + name + "'"));
  };
  refused({-1e-3, 6e-6, 0.1}, "viscosity");
  refused({0.0, 6e-6, 0.1}, "viscosity");
  refused({1e-3, -6e-6, 0.1}, "lubrication_roughness");
  refused({1e-3, 0.0, 0.1}, "lubrication_roughness");
  refused({1e-3, 6e-6, 0.0}, "lubrication_range");
  refused({1e-3, 6e-6, 1.5}, "lubrication_range");
  // A configuration without a fluid.
  REQUIRE_THROWS_WITH(LubricatedSpringDashpot::from_config(NoFluidConfig{}),
                      Contains("'lubrication'") && Contains("without a fluid"));
  // The simulation's configuration: its checks, and a law that is not the one it names.
  SimulationConfig c;
  c.lubrication_roughness = -1e-6;
  REQUIRE_THROWS_WITH(c.validate(), Contains("'lubrication_roughness'"));
  c.lubrication_roughness = 0.0;
  c.lubrication_range = 2.0;
  REQUIRE_THROWS_WITH(c.validate(), Contains("'lubrication_range'"));
  c.lubrication_range = 0.1;
  c.lubrication = contact::LubricationModel::film;
  REQUIRE_THROWS_WITH(contact::LinearSpringDashpot::from_config(c), Contains("'lubrication'"));
  const auto law = LubricatedSpringDashpot::from_config(c);  // roughness 0: 1e-3 d
  REQUIRE(law.lubrication().roughness == Approx(1e-3 * c.diameter).epsilon(1e-15));
  REQUIRE(law.lubrication().viscosity ==
          Approx(c.fluid.density * c.fluid.kinematic_viscosity).epsilon(1e-15));
  c.lubrication = contact::LubricationModel::none;
  REQUIRE_THROWS_WITH(LubricatedSpringDashpot::from_config(c), Contains("'lubrication'"));
}

// ---- The restitution as a function of the Stokes number (contact::StokesRestitutionDamping).

namespace {

using contact::StokesCorrelation;
using contact::StokesSpringDashpot;

StokesSpringDashpot stokes_law(double restitution, double viscosity, StokesCorrelation f,
                               double constant) {
  return StokesSpringDashpot(contact::LinearSpring{1e5},
                             contact::StokesRestitutionDamping(restitution, viscosity, f, constant),
                             contact::CoulombSpring{});
}

dem::ImmersedReboundResult stokes_rebound(double restitution, double stokes,
                                          dem::ReboundTarget target, StokesCorrelation f,
                                          double constant) {
  const dem::ImmersedReboundSetup s = arrival(stokes, target);
  return dem::measure_immersed_rebound(stokes_law(restitution, s.viscosity, f, constant), s);
}

}  // namespace

static_assert(BatchedContactLaw<StokesSpringDashpot>);
static_assert(sizeof(StokesSpringDashpot::history_type) == 48);
static_assert(sizeof(contact::LinearSpringDashpot::history_type) == 32);

TEST_CASE("the Stokes-number restitution gives each collision e_dry f(St)") {
  // f = exp(-35/St) and 1 - 10/St; St* = St against a wall, 4 St against a fixed grain. The
  // damping of each collision is interpolated from 48 calibrated ones: the delivered e is
  // within 0.5% of e_dry f(St*) (the dry collision's spread with the phase of the touch is
  // 0.2%).
  for (const auto f : {StokesCorrelation::exponential, StokesCorrelation::lubrication_theory}) {
    const double constant = f == StokesCorrelation::exponential ? 35.0 : 10.0;
    for (const auto target : {dem::ReboundTarget::wall, dem::ReboundTarget::grain}) {
      for (double e : {0.5, 0.9}) {
        const auto law = stokes_law(e, 1e-3, f, constant);
        for (double stokes : {20.0, 30.0, 100.0, 1000.0}) {
          const auto r = stokes_rebound(e, stokes, target, f, constant);
          const double expected = law.damping().restitution_at(r.pair_stokes);
          CAPTURE(static_cast<int>(f), static_cast<int>(target), e, stokes, r.pair_stokes);
          REQUIRE(expected > 0.0);
          REQUIRE(r.rebounded);
          REQUIRE(r.restitution == Approx(expected).epsilon(5e-3));
        }
      }
    }
  }
}

TEST_CASE("the Stokes-number restitution: no rebound at small St, the dry one at large St") {
  // Lubrication theory's f vanishes at St_c; below e = 0.05 the grain comes to rest.
  for (double stokes : {2.0, 5.0, 9.9, 10.4}) {
    const auto r = stokes_rebound(0.9, stokes, dem::ReboundTarget::wall,
                                  StokesCorrelation::lubrication_theory, 10.0);
    CAPTURE(stokes);
    REQUIRE(r.touched);
    REQUIRE(!r.rebounded);
    REQUIRE(r.restitution == 0.0);
  }
  // The exponential f gives e_dry f below 0.05 under St = 12.1.
  REQUIRE(!stokes_rebound(0.9, 11.0, dem::ReboundTarget::wall, StokesCorrelation::exponential, 35.0)
               .rebounded);
  REQUIRE(stokes_rebound(0.9, 12.5, dem::ReboundTarget::wall, StokesCorrelation::exponential, 35.0)
              .rebounded);
  for (double e : {0.5, 0.9}) {
    const auto r =
        stokes_rebound(e, 1e6, dem::ReboundTarget::grain, StokesCorrelation::exponential, 35.0);
    REQUIRE(r.restitution == Approx(e).epsilon(3e-3));
  }
}

TEST_CASE("the Stokes-number restitution never creates energy") {
  // Elastic grains (e_dry = 1) lose energy in every collision; a pair that does not part ends
  // at rest, its dashpot having pulled it no faster than it came.
  for (double stokes : {3.0, 20.0, 200.0, 5000.0}) {
    const auto r =
        stokes_rebound(1.0, stokes, dem::ReboundTarget::wall, StokesCorrelation::exponential, 35.0);
    CAPTURE(stokes);
    REQUIRE(r.restitution < 1.0);
  }
  const auto law = stokes_law(0.9, 1.0, StokesCorrelation::exponential, 35.0);
  dem::ParticleStore p;
  const double r = 0.5 * d;
  p.add(Vec3(0.06, 0.06, 2 * d), r, density, true);
  p.add(Vec3(0.06, 0.06, 3 * d + 1e-5), r, density, false, Vec3(0.0, 0.0, -0.05));
  dem::System<StokesSpringDashpot> sys(std::move(p), dem::Domain(0.12, 0.12, 0.0, 0.0), law);
  double energy = 0.05 * 0.05;
  for (int step = 0; step < 3000; ++step) {
    sys.step();
    const double v = sys.particles().velocity.z[1];
    const double overlap = r + r - (sys.particles().position.z[1] - 2 * d);
    const double e =
        v * v + 1e5 / sys.particles().mass[1] * std::max(0.0, overlap) * std::max(0.0, overlap);
    REQUIRE(e <= energy * (1.0 + 1e-9));  // kinetic + elastic, per unit mass/2
    energy = e;
  }
  REQUIRE(std::abs(sys.particles().velocity.z[1]) < 1e-6 * 0.05);
}

TEST_CASE("a Stokes-number batch gives the bits of the pair-by-pair law, new and held contacts") {
  const auto law = stokes_law(0.7, 0.02, StokesCorrelation::lubrication_theory, 10.0);
  using History = StokesSpringDashpot::history_type;
  Random rng(9);
  const std::size_t count = 61;
  contact::ContactGeometryBatch g;
  std::vector<History> histories(count);
  int fresh = 0, held = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const Vec3 n =
        Vec3(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)).normalized();
    const Vec3 v = rng.uniform(-0.3, 0.3) * n + Vec3(rng.uniform(-0.1, 0.1), 0.0, 0.0);
    set_slot(g, k, count, n, rng.uniform(1e-8, 1e-6), v, rng);
    History& h = histories[g.entry[k]];
    if (k % 3 != 0) {  // already touching: a held (ζ < 0) or a rebounding contact
      h.previous_approach = rng.uniform(-0.1, 0.1);
      h.damping_ratio = k % 3 == 1 ? -1.0 : 0.3;
      h.time_step_correction = k % 3 == 1 ? 0.0 : 0.01;
      held += k % 3 == 1 ? 1 : 0;
    } else {
      fresh += 1;
    }
  }
  int pulling = 0;
  for (const auto& c : batch_against_pairs(law, g, count, histories, 1e-6)) {
    pulling += c.normal_force < 0.0 ? 1 : 0;
  }
  REQUIRE(fresh > 15);
  REQUIRE(held > 15);
  REQUIRE(pulling > 0);  // a held pair parting is pulled back
}

TEST_CASE("a restitution the dashpot cannot deliver is refused, not delivered wrong") {
  // Below e ≈ 0.03 no time-step correction makes the collision at ten steps per contact that
  // dissipative (it delivered e > 1 before this check).
  contact::LinearSpringDashpotParameters lp;
  lp.restitution = 0.02;
  REQUIRE_THROWS_WITH(contact::LinearSpringDashpot(lp), Catch::Contains("'restitution' = 0.02"));
  lp.restitution = 0.05;
  const contact::LinearSpringDashpot law(lp);
  dem::BinaryCollisionSetup setup;
  // One touch phase: at this damping its spread is a few percent of e (1e-3 absolute).
  REQUIRE(dem::measure_binary_collision(law, setup).restitution_normal ==
          Approx(0.05).epsilon(0.05));
}

TEST_CASE("bad Stokes-number restitution inputs are refused by name") {
  using Catch::Contains;
  REQUIRE_THROWS_WITH(stokes_law(0.5, -1e-3, StokesCorrelation::exponential, 35.0),
                      Contains("'viscosity'"));
  REQUIRE_THROWS_WITH(stokes_law(0.5, 1e-3, StokesCorrelation::exponential, 0.0),
                      Contains("'stokes_decay'"));
  REQUIRE_THROWS_WITH(stokes_law(0.5, 1e-3, StokesCorrelation::lubrication_theory, -1.0),
                      Contains("'critical_stokes'"));
  REQUIRE_THROWS_WITH(stokes_law(1.5, 1e-3, StokesCorrelation::exponential, 35.0),
                      Contains("'restitution'"));
  REQUIRE_THROWS_WITH(StokesSpringDashpot::from_config(NoFluidConfig{}),
                      Contains("'lubrication'") && Contains("without a fluid"));
  SimulationConfig c;
  c.critical_stokes = 0.0;
  REQUIRE_THROWS_WITH(c.validate(), Contains("'critical_stokes'"));
  c.critical_stokes = 10.0;
  c.stokes_decay = -3.0;
  REQUIRE_THROWS_WITH(c.validate(), Contains("'stokes_decay'"));
  c.stokes_decay = 35.0;
  REQUIRE_THROWS_WITH(StokesSpringDashpot::from_config(c), Contains("'lubrication'"));
  c.lubrication = contact::LubricationModel::stokes_restitution;
  REQUIRE_THROWS_WITH(LubricatedSpringDashpot::from_config(c), Contains("'lubrication'"));
  const auto law = StokesSpringDashpot::from_config(c);
  REQUIRE(law.damping().viscosity() ==
          Approx(c.fluid.density * c.fluid.kinematic_viscosity).epsilon(1e-15));
  REQUIRE(law.damping().constant() == 35.0);
}
