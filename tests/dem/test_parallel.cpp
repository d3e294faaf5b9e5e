// Threads and memory order change nothing a user can see: the DEM step is bit-identical for
// any thread count, a spatial sort only permutes the grains (their histories follow them), and
// the averaging agrees across thread counts to round-off.
#include <algorithm>
#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/contact/concepts.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/fastest_of.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/io/binary.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/profiles.hpp"
#include "support/random_gas.hpp"
#include "support/simd_width.hpp"
#include "support/temp_path.hpp"

using namespace bedload;
using bedload_test::state_by_id;
using bedload_test::ThreadCount;
using Law = contact::LinearSpringDashpot;

namespace {

// A dense, moving, polydisperse gas with fixed grains, under gravity on a slope: every code
// path of the step (contacts starting and ending, sliding, rebuilds across the boundaries).
// The paper's law seen through its pair-by-pair interface only: System then calls force()
// for each touching pair instead of force_batch().
struct PairByPairLaw {
  using history_type = Law::history_type;
  Law law;
  [[nodiscard]] contact::ContactForce force(const contact::ContactGeometry& g, history_type& h,
                                            double dt) const noexcept {
    return law.force(g, h, dt);
  }
  [[nodiscard]] double contact_time(double m) const noexcept { return law.contact_time(m); }
  [[nodiscard]] double max_stable_time_step(double m) const noexcept {
    return law.max_stable_time_step(m);
  }
};
static_assert(ContactLaw<PairByPairLaw> && !BatchedContactLaw<PairByPairLaw>);
static_assert(BatchedContactLaw<Law>);

template <class L = Law>
dem::System<L> make_gas(
    std::size_t sort_interval, std::uint64_t seed = 3,
    dem::SystemParameters::Prefetch prefetch = dem::SystemParameters::Prefetch::automatic,
    double local_damping = 0.0, std::size_t strip_grains = dem::default_sort_strip_grains) {
  bedload_test::GasParameters g;
  g.seed = seed;
  g.count = 5000;  // above parallel::min_parallel_items, so that the loops do split
  g.length = 0.15;
  g.height = 0.11;  // solid fraction about 0.23
  g.speed = 0.3;
  g.radius_spread = 0.2;
  g.fixed_fraction = 0.1;
  g.min_gap = 1e-5;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  dem::SystemParameters sp;
  sp.sort_interval = sort_interval;
  sp.prefetch = prefetch;
  sp.local_damping = local_damping;
  sp.sort_strip_grains = strip_grains;
  return dem::System<L>(bedload_test::random_gas(g), dem::Domain(g.length, g.length, 0.3),
                        L{Law(lp)}, sp);
}

// A squeezed lattice: 16 × 16 × 20 grains (the bottom layer fixed) at a spacing 0.3% below the
// mean diameter, radii spread by ±0.3% and random velocities, so that most neighbours touch
// (about three touching pairs per grain, dozens per chunk of list entries: every lane of the
// widest pack is used), contacts open and close, and some slide.
template <class L = Law>
dem::System<L> make_dense_lattice(std::uint64_t seed = 5) {
  constexpr int side = 16;
  constexpr int layers = 20;
  const double r = 0.002;
  const double spacing = 2.0 * r * (1.0 - 0.003);
  Random rng(seed);
  dem::ParticleStore p;
  for (int k = 0; k < layers; ++k) {
    for (int j = 0; j < side; ++j) {
      for (int i = 0; i < side; ++i) {
        const Vec3 c((i + 0.5) * spacing, (j + 0.5) * spacing, (k + 0.5) * spacing);
        const Vec3 v(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05));
        p.add(c, r * (1.0 + 0.003 * rng.uniform(-1.0, 1.0)), 2500.0, k == 0,
              k == 0 ? Vec3::Zero() : v);
      }
    }
  }
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  dem::SystemParameters sp;
  sp.sort_interval = 2;
  return dem::System<L>(std::move(p), dem::Domain(side * spacing, side * spacing, 0.3), L{Law(lp)},
                        sp);
}

}  // namespace

TEST_CASE("the DEM step gives the same bits for one, two and three threads", "[threads]") {
  std::vector<std::vector<double>> results;
  std::size_t builds = 0;
  for (int threads : {1, 2, 3}) {
    ThreadCount use(threads);
    auto sys = make_gas(5);
    const std::vector<std::size_t> before(sys.grain_blocks().begin(), sys.grain_blocks().end());
    REQUIRE(before == std::vector<std::size_t>{0, sys.particles().size()});  // no pass yet
    for (int s = 0; s < 1200; ++s)
      sys.step();
    results.push_back(state_by_id(sys.particles()));
    builds = sys.neighbor_list().build_count();
    // The blocks every per-grain loop of the step used: one per thread, covering the grains.
    const auto blocks = sys.grain_blocks();
    const std::size_t n = sys.particles().size();
    REQUIRE(n >= static_cast<std::size_t>(parallel::min_parallel_items));
    REQUIRE(blocks.size() == static_cast<std::size_t>(parallel::thread_count()) + 1);
    REQUIRE(blocks.front() == 0);
    REQUIRE(blocks.back() == n);
    for (std::size_t t = 0; t + 1 < blocks.size(); ++t)
      REQUIRE(blocks[t] < blocks[t + 1]);
  }
  REQUIRE(builds > 10);  // rebuilds and sorts were exercised
  // Exact equality: every sum runs in an order fixed by indices, not by threads.
  REQUIRE(results[1] == results[0]);
  REQUIRE(results[2] == results[0]);
  if (!parallel::enabled()) WARN("built without OpenMP: one thread only was really used");
}

TEST_CASE("the end of a step gives the same bits with and without an external force callable",
          "[threads]") {
  // Without an external force the gather, the local damping and the closing half kick run in one
  // parallel region; with a callable (here one that adds nothing) they run one after the other,
  // around it. Both must give the same bits, at one, two and three threads, damped or not.
  const auto nothing = [](dem::ParticleStore&) {};
  for (double damping : {0.0, 0.3}) {
    std::vector<std::vector<double>> results;
    for (int threads : {1, 2, 3}) {
      ThreadCount use(threads);
      auto fused = make_gas(5, 3, dem::SystemParameters::Prefetch::automatic, damping);
      auto apart = make_gas(5, 3, dem::SystemParameters::Prefetch::automatic, damping);
      for (int s = 0; s < 1200; ++s) {
        fused.step();
        apart.step(nothing);
      }
      CAPTURE(damping, threads);
      REQUIRE(fused.neighbor_list().build_count() > 10);
      results.push_back(state_by_id(fused.particles()));
      REQUIRE(state_by_id(apart.particles()) == results.back());
    }
    REQUIRE(results[1] == results[0]);
    REQUIRE(results[2] == results[0]);
  }
}

TEST_CASE("a step whose closing kick is deferred to the next step gives the bits of step()",
          "[threads]") {
  // step_deferring_kick() leaves the closing half kick to the next step's kick-and-drift pass,
  // and run() uses it between its steps. Plain steps, deferred steps (ended by a plain step or
  // by finish_kick()) and run() must give the same bits, with and without damping and an
  // external force, at one and two threads, over rebuilds and sorts.
  const auto nothing = [](dem::ParticleStore&) {};
  for (double damping : {0.0, 0.3}) {
    for (int threads : {1, 2}) {
      ThreadCount use(threads);
      CAPTURE(damping, threads);
      auto plain = make_gas(5, 3, dem::SystemParameters::Prefetch::automatic, damping);
      auto deferred = make_gas(5, 3, dem::SystemParameters::Prefetch::automatic, damping);
      auto pushed = make_gas(5, 3, dem::SystemParameters::Prefetch::automatic, damping);
      auto batch = make_gas(5, 3, dem::SystemParameters::Prefetch::automatic, damping);
      for (int s = 0; s < 600; ++s) {
        plain.step();
        pushed.step(nothing);
        if (s % 100 == 42) {
          deferred.step();  // a synchronised step now and then
          REQUIRE_FALSE(deferred.kick_pending());
        } else {
          deferred.step_deferring_kick();
          REQUIRE(deferred.kick_pending());
          // Between steps the positions and forces are already those of step().
          if (s % 50 == 7) {
            REQUIRE(deferred.particles().position.x == plain.particles().position.x);
            REQUIRE(deferred.particles().force.z == plain.particles().force.z);
          }
        }
      }
      batch.run(300, nothing);
      batch.run(300, nothing);
      REQUIRE(deferred.kick_pending());
      // The velocities lag half a step behind until the kick is given.
      REQUIRE(deferred.particles().velocity.z != plain.particles().velocity.z);
      deferred.finish_kick();
      REQUIRE_FALSE(deferred.kick_pending());
      deferred.finish_kick();  // nothing left to give
      REQUIRE(plain.neighbor_list().build_count() > 5);
      REQUIRE(plain.steps() == 600);
      REQUIRE(deferred.steps() == 600);
      REQUIRE(deferred.time() == plain.time());
      const std::vector<double> expected = state_by_id(plain.particles());
      REQUIRE(state_by_id(deferred.particles()) == expected);
      REQUIRE(state_by_id(pushed.particles()) == expected);
      REQUIRE(state_by_id(batch.particles()) == expected);
      REQUIRE_FALSE(batch.kick_pending());
    }
  }
}

TEST_CASE("a checkpoint is refused while a closing kick is pending, and allowed after it") {
  auto sys = make_gas(5);
  sys.step_deferring_kick();
  io::BinaryWriter refused;
  REQUIRE_THROWS_AS(sys.save(refused), StateError);
  REQUIRE_THROWS_WITH(sys.save(refused), Catch::Contains("finish_kick()"));
  REQUIRE(sys.kick_pending());  // the refusal changed nothing
  sys.finish_kick();
  io::BinaryWriter w;
  sys.save(w);
  const auto file = bedload_test::temp_path("bedload_test_deferred_kick.bin");
  w.write_file(file, 1);
  auto copy = make_gas(5);
  copy.step_deferring_kick();  // a pending kick of its own, which the restore drops
  io::BinaryReader r(file, 1);
  copy.load(r);
  r.finish();
  std::filesystem::remove(file);
  REQUIRE_FALSE(copy.kick_pending());
  sys.step();
  copy.step();
  REQUIRE(state_by_id(copy.particles()) == state_by_id(sys.particles()));
}

TEST_CASE("the batched contact law (SIMD lanes) gives the bits of the pair-by-pair one") {
  auto batched = make_gas(5);
  auto one_by_one = make_gas<PairByPairLaw>(5);
  std::size_t contacts = 0;
  for (int s = 0; s < 1200; ++s) {
    batched.step();
    one_by_one.step();
    contacts += batched.contact_count();
  }
  INFO("SIMD width " << simd::dispatch_width());
  REQUIRE(contacts > 40000);  // about 40 pairs touching at each step
  REQUIRE(batched.neighbor_list().build_count() > 10);
  REQUIRE(state_by_id(batched.particles()) == state_by_id(one_by_one.particles()));
  // Full packs: a squeezed lattice.
  auto dense = make_dense_lattice();
  auto dense_one_by_one = make_dense_lattice<PairByPairLaw>();
  for (int s = 0; s < 300; ++s) {
    dense.step();
    dense_one_by_one.step();
  }
  REQUIRE(dense.contact_count() > 2 * dense.particles().size());
  REQUIRE(state_by_id(dense.particles()) == state_by_id(dense_one_by_one.particles()));
}

TEST_CASE("every SIMD width this CPU runs gives the bits of one pair at a time") {
  // Width 1 runs the geometry and the law on one double at a time; 2, 4 and 8 on packs
  // (SSE2, AVX, AVX-512F), compiled for the CPU's width at run time where the build is generic.
  std::vector<std::size_t> widths;
  for (std::size_t w : {1, 2, 4, 8}) {
    if (w <= simd::supported_width()) widths.push_back(w);
  }
  INFO("compile-time width " << simd::width << ", this CPU " << simd::supported_width());
  std::vector<std::vector<double>> results;
  for (std::size_t w : widths) {
    bedload_test::WidthLimit limit(w);
    REQUIRE(simd::dispatch_width() == w);
    auto gas = make_gas(5);  // contacts starting and ending, rebuilds and sorts
    for (int s = 0; s < 1200; ++s)
      gas.step();
    REQUIRE(gas.neighbor_list().build_count() > 10);
    auto dense = make_dense_lattice();  // full packs
    for (int s = 0; s < 300; ++s)
      dense.step();
    REQUIRE(dense.contact_count() > 2 * dense.particles().size());
    results.push_back(state_by_id(gas.particles()));
    const auto d = state_by_id(dense.particles());
    results.back().insert(results.back().end(), d.begin(), d.end());
  }
  for (std::size_t k = 1; k < results.size(); ++k) {
    INFO("width " << widths[k] << " against width 1");
    REQUIRE(results[k] == results[0]);
  }
  if (simd::supported_width() < 4) WARN("this CPU runs " << simd::supported_width() << " lanes");
}

TEST_CASE("software prefetch in the contact pass changes no bit, at one and two threads",
          "[threads]") {
  using Prefetch = dem::SystemParameters::Prefetch;
  for (int threads : {1, 2}) {
    ThreadCount use(threads);
    std::vector<std::vector<double>> results;
    for (Prefetch mode :
         {Prefetch::never, Prefetch::always, Prefetch::histories, Prefetch::automatic}) {
      // Automatic runs all three ways in its first parallel::FastestOf<3>::trial() passes.
      auto gas = make_gas(5, 3, mode);
      for (int s = 0; s < 600; ++s)
        gas.step();
      REQUIRE(gas.neighbor_list().build_count() > 5);  // rebuilds and sorts were exercised
      results.push_back(state_by_id(gas.particles()));
    }
    INFO(threads << " threads");
    REQUIRE(results[1] == results[0]);
    REQUIRE(results[2] == results[0]);
    REQUIRE(results[3] == results[0]);
  }
  // The mode changed between steps (set_prefetch()) changes no bit either, and an
  // out-of-range one is refused with the state kept.
  ThreadCount use(2);
  auto fixed = make_gas(5, 3, Prefetch::never);
  auto switched = make_gas(5, 3, Prefetch::never);
  const Prefetch turns[] = {Prefetch::histories, Prefetch::always, Prefetch::automatic,
                            Prefetch::never};
  for (int s = 0; s < 400; ++s) {
    if (s % 100 == 50) switched.set_prefetch(turns[s / 100]);
    fixed.step();
    switched.step();
  }
  REQUIRE(switched.prefetch() == Prefetch::never);
  REQUIRE(state_by_id(switched.particles()) == state_by_id(fixed.particles()));
  const auto before = state_by_id(switched.particles());
  BEDLOAD_REQUIRE_THROWS_NAMING(switched.set_prefetch(static_cast<Prefetch>(4)), "prefetch");
  REQUIRE(switched.prefetch() == Prefetch::never);
  REQUIRE(state_by_id(switched.particles()) == before);
}

TEST_CASE("automatic prefetch reports the fixed mode its trial kept") {
  using Prefetch = dem::SystemParameters::Prefetch;
  auto gas = make_gas(5, 3, Prefetch::automatic);
  gas.step();  // the first step also evaluates the forces at the start: two timed passes
  gas.set_prefetch(Prefetch::never);
  gas.set_prefetch(Prefetch::automatic);  // a new trial, one timed pass per step
  // During the trial the modes are tried in turn: never, histories, always.
  const Prefetch order[] = {Prefetch::never, Prefetch::histories, Prefetch::always};
  for (std::size_t s = 0; s < parallel::FastestOf<3>::trial(); ++s) {
    REQUIRE(gas.prefetch_in_use() == order[s % 3]);
    gas.step();
  }
  const Prefetch kept = gas.prefetch_in_use();
  REQUIRE(kept != Prefetch::automatic);
  for (int s = 0; s < 100; ++s) {  // kept until the next trial
    gas.step();
    REQUIRE(gas.prefetch_in_use() == kept);
  }
  gas.set_prefetch(Prefetch::histories);
  REQUIRE(gas.prefetch_in_use() == Prefetch::histories);
}

TEST_CASE("limit_width refuses a width that is not 1, 2, 4 or 8") {
  for (std::size_t bad : {0, 3, 16}) {
    BEDLOAD_REQUIRE_THROWS_NAMING(simd::limit_width(bad), "simd_width");
    REQUIRE_THROWS_WITH(simd::limit_width(bad), bedload_test::contains("1, 2, 4 or 8"));
  }
  REQUIRE(simd::dispatch_width() == simd::supported_width());  // unchanged by the refusals
}

TEST_CASE("a spatial sort permutes the grains and carries each contact's history with it",
          "[threads]") {
  // Sort at every build, in whole rows of cells (the default for a box this size) and in
  // strips of a few columns.
  const bool strips = GENERATE(false, true);
  auto sorted = make_gas(1, 3, dem::SystemParameters::Prefetch::automatic, 0.0, strips ? 90 : 0);
  auto plain = make_gas(0);  // never sort
  INFO((strips ? "strips" : "whole rows"));
  REQUIRE(sorted.neighbor_list().strips() == (strips ? 3 : 1));
  for (int s = 0; s < 200; ++s) {
    sorted.step();
    plain.step();
  }
  REQUIRE(sorted.neighbor_list().sort_count() == sorted.neighbor_list().build_count());
  REQUIRE(plain.neighbor_list().sort_count() == 0);
  // The order in memory differs...
  const auto& ps = sorted.particles();
  std::size_t moved = 0;
  for (std::size_t i = 0; i < ps.size(); ++i)
    moved += ps.id[i] != static_cast<std::int64_t>(i) ? 1 : 0;
  REQUIRE(moved > ps.size() / 2);
  // ... the physics does not: the two runs differ only by the order of the force sums, so by
  // round-off amplified over 200 steps of a dense gas (bound 1e-9 of the scale of each field,
  // against differences of order 1 if a history were lost or attached to the wrong pair).
  const auto a = state_by_id(ps);
  const auto b = state_by_id(plain.particles());
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (int field = 0; field < 15; ++field) {
    double scale = 0.0;
    for (std::size_t k = field; k < a.size(); k += 15)
      scale = std::max(scale, std::abs(b[k]));
    for (std::size_t k = field; k < a.size(); k += 15)
      worst = std::max(worst, std::abs(a[k] - b[k]) / (scale > 0.0 ? scale : 1.0));
  }
  REQUIRE(worst < 1e-9);
  // Each grain keeps its own mass and radius after the reordering.
  const auto& pp = plain.particles();
  std::map<std::int64_t, double> radius_of;
  for (std::size_t i = 0; i < pp.size(); ++i)
    radius_of[pp.id[i]] = pp.radius[i];
  for (std::size_t i = 0; i < ps.size(); ++i)
    REQUIRE(ps.radius[i] == radius_of[ps.id[i]]);
}

TEST_CASE("the spatial sort lays the grains out row of cell columns by row of cell columns") {
  auto sys = make_gas(1);  // the list built by the constructor sorted the grains
  const auto& p = sys.particles();
  const auto& list = sys.neighbor_list();
  REQUIRE(list.sort_count() == 1);
  // The cells of the build: at least one interaction range wide; in this square box the rows of
  // columns run along x, one row per cell in y.
  const double length = sys.domain().length_y();
  const double range = 2.0 * p.max_radius() + list.skin();
  const int rows_of_columns = static_cast<int>(length / range);
  REQUIRE(rows_of_columns >= 8);
  auto row_of = [&](std::size_t i) {
    return std::clamp(static_cast<int>(p.position.y[i] / (length / rows_of_columns)), 0,
                      rows_of_columns - 1);
  };
  std::vector<std::size_t> per_row(static_cast<std::size_t>(rows_of_columns), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (i > 0) REQUIRE(row_of(i - 1) <= row_of(i));  // row by row in memory
    ++per_row[static_cast<std::size_t>(row_of(i))];
  }
  // So a listed partner (not across the periodic seam in y) lies within two rows of the grain
  // in memory. A Morton order of the columns would send the pairs on either side of its
  // halving lines about n/2 away.
  const std::size_t widest = *std::max_element(per_row.begin(), per_row.end());
  std::size_t farthest = 0;
  for (std::size_t i = 0; i + 1 < list.offsets().size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      if (list.image_y()[e] != 0) continue;
      const auto j = static_cast<std::size_t>(list.neighbors()[e]);
      farthest = std::max(farthest, i > j ? i - j : j - i);
    }
  }
  REQUIRE(farthest < 2 * widest);
}

TEST_CASE("a wide bed is sorted in strips of columns, each row by row") {
  // Strips of about 90 grains per row of cells: this 5000-grain gas, 18 × 18 columns of about
  // 15 grains, is cut into three strips along x (strip_count(): 6 columns a strip).
  auto sys = make_gas(1, 3, dem::SystemParameters::Prefetch::automatic, 0.0, 90);
  const auto& p = sys.particles();
  const auto& list = sys.neighbor_list();
  const double length = sys.domain().length_x();
  const double range = 2.0 * p.max_radius() + list.skin();
  const int columns = static_cast<int>(length / range);  // along x and along y (square box)
  REQUIRE(columns >= 8);
  const int strips = list.strips();
  REQUIRE(strips == dem::NeighborList<Law::history_type>::strip_count(
                        columns, static_cast<double>(p.size()) / (columns * columns), 90));
  INFO(columns << " columns a row, of " << static_cast<double>(p.size()) / (columns * columns)
               << " grains");
  REQUIRE(strips == 3);
  auto cell = [&](double c) {
    return std::clamp(static_cast<int>(c / (length / columns)), 0, columns - 1);
  };
  auto strip_of = [&](std::size_t i) {
    const int cx = cell(p.position.x[i]);
    int s = 0;
    while (s + 1 < strips && cx >= columns * (s + 1) / strips)
      ++s;
    return s;
  };
  // In memory: strip by strip, and in each strip row of cells by row of cells.
  for (std::size_t i = 1; i < p.size(); ++i) {
    const int a = strip_of(i - 1);
    const int b = strip_of(i);
    REQUIRE(a <= b);
    if (a == b) REQUIRE(cell(p.position.y[i - 1]) <= cell(p.position.y[i]));
  }
  // The rule: strips of about strip_grains per row, equal widths, whole rows below 1.5 times
  // that, and none at all for 0.
  using List = dem::NeighborList<Law::history_type>;
  const std::size_t grains = dem::default_sort_strip_grains;  // 1000
  REQUIRE(List::strip_count(272, 15.4, grains) == 4);  // the 1.1e6-grain settled bed, 65 a strip
  REQUIRE(List::strip_count(272, 15.4, 1200) == 3);    // 78 a strip
  REQUIRE(List::strip_count(81, 15.6, grains) == 1);   // the 1e5-grain bed: whole rows
  REQUIRE(List::strip_count(25, 18.2, grains) == 1);   // the paper bed
  REQUIRE(List::strip_count(272, 15.4, 0) == 1);
  REQUIRE(List::strip_count(272, 0.01, grains) == 1);  // a dilute layer
  REQUIRE(List::strip_count(4, 2000.0, grains) == 4);  // at most one column a strip
}

TEST_CASE("the transpose of the neighbor list holds every entry once, under its partner",
          "[threads]") {
  auto sys = make_gas(1);
  for (int s = 0; s < 50; ++s)
    sys.step();
  const auto& list = sys.neighbor_list();
  // Built when asked for: it must follow each new build, not stay that of the first.
  auto check_transpose = [&list] {
    const auto& offsets = list.partner_offsets();
    const auto& entries = list.partner_entries();
    REQUIRE(offsets.size() == list.offsets().size());
    REQUIRE(entries.size() == list.pair_count());
    std::vector<int> seen(list.pair_count(), 0);
    for (std::size_t j = 0; j + 1 < offsets.size(); ++j) {
      for (auto k = offsets[j]; k < offsets[j + 1]; ++k) {
        REQUIRE(list.neighbors()[entries[k]] == static_cast<std::int32_t>(j));
        if (k > offsets[j]) REQUIRE(entries[k] > entries[k - 1]);  // in entry order
        ++seen[entries[k]];
      }
    }
    REQUIRE(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; }));
  };
  check_transpose();
  const std::size_t builds = list.build_count();
  while (list.build_count() < builds + 2)
    sys.step();
  check_transpose();
  // Rows name partners of smaller index, and row_first() says which grain has the smaller id
  // (both orientations occur after the sort).
  const auto& p = sys.particles();
  std::size_t forward = 0;
  for (std::size_t i = 0; i + 1 < list.offsets().size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(list.neighbors()[e]);
      REQUIRE(j < i);
      REQUIRE(list.row_first()[e] == (p.id[i] < p.id[j] ? 1 : 0));
      forward += list.row_first()[e];
    }
  }
  REQUIRE(forward > 0);
  REQUIRE(forward < list.pair_count());
}

TEST_CASE("grains with the same id are refused") {
  bedload_test::GasParameters g;
  g.count = 20;
  auto p = bedload_test::random_gas(g);
  p.id[5] = p.id[3];
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(p, dem::Domain(0.06, 0.06), Law{}), "id");
}

// Steps \p sys 200 times, then once more recording its contacts (for the averaging tests).
template <class System>
averaging::ContactRecorder flow_and_record(System& sys) {
  for (int s = 0; s < 200; ++s)
    sys.step();
  averaging::ContactRecorder contacts(sys.particles());
  sys.step(dem::NoExternalForce{}, contacts);
  return contacts;
}

TEST_CASE("the averaging gives the same bits for one, two and three threads", "[threads]") {
  // The sampler cuts the grains and the contacts into chunks set by the grain count alone and
  // adds the chunks in chunk order: every field, contact stress included, has the bits of one
  // thread, for either way of sharing a contact.
  auto sys = make_gas(0);
  const auto contacts = flow_and_record(sys);
  REQUIRE(parallel::reduction_chunks(sys.particles().size()) > 1);
  const auto grid = averaging::SlabGrid::covering(-0.01, 0.2, 0.0002);
  std::vector<averaging::Profile> profiles;
  for (int threads : {1, 2, 3}) {
    ThreadCount use(threads);
    for (auto sharing :
         {averaging::ContactSharing::branch_length, averaging::ContactSharing::grain_volume}) {
      const averaging::ProfileSampler<averaging::Slab> sampler(grid, 0.15 * 0.15, {}, true,
                                                               sharing);
      profiles.push_back(sampler.sample(sys.particles(), {}, &contacts));
    }
  }
  double stress_scale = 0.0;
  for (std::size_t k = 0; k < profiles[0].size(); ++k)
    stress_scale = std::max(stress_scale, profiles[0].stress(k).cwiseAbs().maxCoeff());
  REQUIRE(stress_scale > 0.0);
  for (std::size_t k = 2; k < profiles.size(); ++k) {
    INFO("profile " << k);
    bedload_test::require_same_grain_fields(profiles[k], profiles[k % 2]);
    REQUIRE(profiles[k].contact_stress == profiles[k % 2].contact_stress);
  }
}

TEST_CASE("a sampler used again, at other thread counts, gives a new sampler's profile",
          "[threads]") {
  // The sampler keeps each chunk's weights and partial fields from sample to sample and zeroes
  // them in place: every field of a later sample, at a thread count the sampler has or has not
  // run before, must be the bits a sampler used for the first time gives.
  auto sys = make_gas(0);
  const auto contacts = flow_and_record(sys);
  const auto grid = averaging::SlabGrid::covering(-0.01, 0.2, 0.0002);
  const double area = 0.15 * 0.15;
  const averaging::ProfileSampler<averaging::Slab> reused(grid, area, {}, true,
                                                          averaging::ContactSharing::grain_volume);
  for (int threads : {2, 1, 3, 2}) {
    INFO(threads << " threads");
    ThreadCount use(threads);
    const averaging::ProfileSampler<averaging::Slab> fresh(grid, area, {}, true,
                                                           averaging::ContactSharing::grain_volume);
    const auto expected = fresh.sample(sys.particles(), {}, &contacts);
    reused.sample(sys.particles());  // without contacts, so that stale contact stress would show
    const auto again = reused.sample(sys.particles(), {}, &contacts);
    bedload_test::require_same_grain_fields(again, expected);
    REQUIRE(again.contact_stress == expected.contact_stress);
  }
}

namespace {

// A streamwise push of 0.1 g per unit mass on every mobile grain, as a dem::BlockExternalForce
// (a block at a time, inside the step's parallel region) whose prepare() throws at its
// throw_at-th call (0: never).
struct BlockPush {
  int prepares = 0;
  int throw_at = 0;
  void prepare(dem::ParticleStore&) {
    if (++prepares == throw_at) throw std::runtime_error("BlockPush: prepare() refused");
  }
  void apply_block(dem::ParticleStore& p, std::size_t begin, std::size_t end) const noexcept {
    for (std::size_t i = begin; i < end; ++i)
      if (!p.fixed[i]) p.force.x[i] += 0.981 * p.mass[i];
  }
};

// The same push as a plain callable, applied to all grains after the step's parallel region.
struct Push {
  void operator()(dem::ParticleStore& p) const noexcept { BlockPush{}.apply_block(p, 0, p.size()); }
};

}  // namespace

TEST_CASE(
    "a block external force gives the bits of the same force applied to all grains at "
    "once, and an exception from its prepare() leaves the step",
    "[threads]") {
  static_assert(dem::BlockExternalForce<BlockPush>);
  static_assert(!dem::BlockExternalForce<Push>);
  ThreadCount use(2);
  auto blockwise = make_gas(5);
  auto whole = make_gas(5);
  BlockPush push;
  for (int s = 0; s < 400; ++s) {
    if (s % 3 == 0) {  // deferred closing kicks too, given with the next step's opening kick
      blockwise.step(push);
      whole.step(Push{});
    } else {
      blockwise.step_deferring_kick(push);
      whole.step_deferring_kick(Push{});
    }
  }
  blockwise.finish_kick();
  whole.finish_kick();
  REQUIRE(blockwise.neighbor_list().build_count() > 2);  // steps with and without a build
  REQUIRE(push.prepares >= 400);
  REQUIRE(blockwise.particles().position.x == whole.particles().position.x);
  REQUIRE(blockwise.particles().position.z == whole.particles().position.z);
  REQUIRE(blockwise.particles().velocity.x == whole.particles().velocity.x);
  REQUIRE(blockwise.particles().angular_velocity.y == whole.particles().angular_velocity.y);

  // prepare() throws inside the parallel region of a step whose list stands: the exception
  // reaches the caller (not std::terminate), and the System steps on.
  BlockPush refusing{.throw_at = 3};
  blockwise.step(refusing);
  blockwise.step(refusing);
  const std::size_t builds = blockwise.neighbor_list().build_count();
  REQUIRE_THROWS_WITH(blockwise.step(refusing), "BlockPush: prepare() refused");
  REQUIRE(blockwise.neighbor_list().build_count() == builds);  // the shared region's prepare()
  REQUIRE_FALSE(blockwise.kick_pending());
  for (int s = 0; s < 20; ++s)
    blockwise.step(push);
  for (const double v : blockwise.particles().velocity.x)
    REQUIRE(std::isfinite(v));
}
