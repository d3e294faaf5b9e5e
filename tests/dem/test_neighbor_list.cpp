#include <algorithm>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/dem/neighbor_list.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/io/binary.hpp>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <utility>

#include "fuzz/checkpoint_bytes.hpp"
#include "support/catch.hpp"
#include "support/random_gas.hpp"
#include "support/temp_path.hpp"

using namespace bedload;
using Pair = std::pair<std::size_t, std::size_t>;

namespace {

// All pairs closer than r_i + r_j + reach, by the O(N²) minimum-image search.
std::set<Pair> brute_force_pairs(const dem::ParticleStore& p, const dem::Domain& box,
                                 double reach) {
  std::set<Pair> pairs;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if (p.fixed[i] && p.fixed[j]) continue;
      const double d = box.minimum_image(p.position[j] - p.position[i]).norm();
      if (d < p.radius[i] + p.radius[j] + reach) pairs.insert({i, j});
    }
  }
  return pairs;
}

// The listed pairs as {partner, row}; every row names only partners of smaller index.
template <class List>
std::set<Pair> listed_pairs(const List& list) {
  std::set<Pair> pairs;
  for (std::size_t i = 0; i + 1 < list.offsets().size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(list.neighbors()[e]);
      REQUIRE(j < i);
      pairs.insert({j, i});
    }
  }
  return pairs;
}

// The gas of the history tests: 300 grains at a solid fraction of about 0.27, many pairs.
bedload_test::GasParameters history_gas() {
  bedload_test::GasParameters g;
  g.count = 300;
  g.length = 0.04;
  g.height = 0.08;
  return g;
}

}  // namespace

TEST_CASE("the neighbor list holds exactly the brute-force pairs, across periodic boundaries") {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    bedload_test::GasParameters g;
    g.seed = seed;
    g.count = 400;
    g.length = 0.04;  // 6.7 diameters: few cells, many pairs across the boundaries
    g.height = 0.1;   // solid fraction about 0.3
    g.radius_spread = 0.3;
    g.fixed_fraction = 0.2;
    auto p = bedload_test::random_gas(g);
    const dem::Domain box(g.length, g.length);
    const double skin = 0.0006;
    dem::NeighborList<int> list(skin);
    Random rng(seed + 100);
    std::size_t across = 0;
    for (int round = 0; round < 25; ++round) {
      list.build(p, box);
      const auto expected = brute_force_pairs(p, box, skin);
      REQUIRE(listed_pairs(list) == expected);
      REQUIRE(list.pair_count() == expected.size());
      for (std::size_t e = 0; e < list.pair_count(); ++e) {
        across += list.image_x()[e] != 0 || list.image_y()[e] != 0;
      }
      REQUIRE_FALSE(list.needs_rebuild(p));
      // Move the grains far (up to two diameters), so they wrap around the box.
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.fixed[i]) continue;
        p.position.add(i, Vec3(rng.uniform(-0.012, 0.012), rng.uniform(-0.012, 0.012),
                               rng.uniform(-0.002, 0.002)));
      }
      REQUIRE(list.needs_rebuild(p));
    }
    REQUIRE(across > 0);
    REQUIRE(list.build_count() == 25);
  }
}

TEST_CASE("a rebuild is due exactly when a grain has moved more than half the skin") {
  bedload_test::GasParameters g;
  g.count = 50;
  auto p = bedload_test::random_gas(g);
  const dem::Domain box(g.length, g.length);
  dem::NeighborList<int> list(0.001);
  list.build(p, box);
  const Vec3 start = p.position[7];
  p.position.set(7, start + Vec3(0.000499, 0.0, 0.0));
  REQUIRE_FALSE(list.needs_rebuild(p));
  p.position.set(7, start + Vec3(0.0, 0.0, -0.000501));
  REQUIRE(list.needs_rebuild(p));
  // Block by block, as the DEM step checks it: only a block holding grain 7 sees the move.
  REQUIRE(list.built_for(p.size()));
  REQUIRE_FALSE(list.built_for(p.size() + 1));
  REQUIRE_FALSE(dem::NeighborList<int>(0.001).built_for(p.size()));  // never built
  REQUIRE(list.moved_beyond_skin(p, 0, p.size()));
  REQUIRE(list.moved_beyond_skin(p, 7, 8));
  REQUIRE_FALSE(list.moved_beyond_skin(p, 0, 7));
  REQUIRE_FALSE(list.moved_beyond_skin(p, 8, p.size()));
  // A NaN position counts as moved, so that the build reports it.
  p.position.set(7, start);
  p.position.z[30] = std::numeric_limits<double>::quiet_NaN();
  REQUIRE(list.moved_beyond_skin(p, 20, 40));
  REQUIRE_FALSE(list.moved_beyond_skin(p, 0, 20));
  REQUIRE(list.needs_rebuild(p));
}

TEST_CASE("no touching pair is missed between rebuilds in a moving gas") {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    bedload_test::GasParameters g;
    g.seed = seed;
    g.count = 250;
    g.length = 0.04;
    g.height = 0.07;  // solid fraction about 0.27
    g.speed = 0.5;
    g.radius_spread = 0.2;
    g.min_gap = 1e-5;
    auto p = bedload_test::random_gas(g);
    contact::LinearSpringDashpotParameters lp;
    lp.normal_stiffness = 5e4;
    dem::System<contact::LinearSpringDashpot> sys(
        std::move(p), dem::Domain(g.length, g.length, 0, 0), contact::LinearSpringDashpot(lp));
    for (int s = 0; s < 600; ++s) {
      std::set<Pair> seen;
      sys.step(dem::NoExternalForce{},
               [&](std::size_t i, std::size_t j, const Vec3&, const contact::ContactForce&) {
                 seen.insert({std::min(i, j), std::max(i, j)});
               });
      // Every geometric contact (overlap > 0) must have been visited by the force loop.
      const auto touching = brute_force_pairs(sys.particles(), sys.domain(), 0.0);
      REQUIRE(seen == touching);
    }
    REQUIRE(sys.neighbor_list().build_count() > 5);
  }
}

TEST_CASE("contact history is carried over rebuilds for the pairs that stay listed") {
  const bedload_test::GasParameters g = history_gas();
  auto p = bedload_test::random_gas(g);
  const dem::Domain box(g.length, g.length);
  dem::NeighborList<std::int64_t> list(0.002);
  list.build(p, box);
  // Tag each entry with its pair, then shift all grains (wrapping some) and rebuild.
  auto tag = [&](std::size_t i, std::size_t j) {
    return static_cast<std::int64_t>(p.id[i] * 100000 + p.id[j]);
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      list.history()[e] = tag(i, list.neighbors()[e]);
    }
  }
  const auto before = listed_pairs(list);
  Random rng(5);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.position.add(i, Vec3(0.0195 + rng.uniform(-0.0004, 0.0004), rng.uniform(-0.0004, 0.0004), 0));
  }
  list.build(p, box);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      const std::size_t j = list.neighbors()[e];
      if (before.count({j, i})) {
        REQUIRE(list.history()[e] == tag(i, j));
        ++kept;
      } else {
        REQUIRE(list.history()[e] == 0);
      }
    }
  }
  REQUIRE(kept > 100);
}

TEST_CASE("a parallel build lists the brute-force pairs, and its buffers stay bounded",
          "[threads]") {
  // Enough grains for the build to run on every thread (parallel::min_parallel_items).
  bedload_test::GasParameters g;
  g.seed = 3;
  g.count = 5000;
  g.length = 0.2;
  g.height = 0.11;  // solid fraction about 0.25
  auto dense = bedload_test::random_gas(g);
  REQUIRE(dense.size() >= static_cast<std::size_t>(parallel::min_parallel_items));
  const dem::Domain box(g.length, g.length);
  const double skin = 0.006;  // one diameter: about 8 pairs per grain, so the pairs dominate
  // The same grains four times as high: far fewer pairs.
  auto dilute = dense;
  for (std::size_t i = 0; i < dilute.size(); ++i)
    dilute.position.z[i] *= 4.0;

  for (int threads : {1, 2, 3}) {
    const int saved = parallel::thread_count();
    parallel::set_thread_count(threads);
    using History = contact::LinearSpringDashpot::history_type;  // 32 bytes, as in a run
    dem::NeighborList<History> list(skin);
    Random rng(17);
    std::vector<std::size_t> bytes;
    std::size_t dense_pairs = 0;
    for (int round = 0; round < 6; ++round) {
      for (std::size_t i = 0; i < dense.size(); ++i)  // small moves: the list stays about as long
        dense.position.add(i, Vec3(rng.uniform(-1e-4, 1e-4), rng.uniform(-1e-4, 1e-4), 0.0));
      list.build(dense, box);
      REQUIRE(listed_pairs(list) == brute_force_pairs(dense, box, skin));
      bytes.push_back(list.bytes());
      dense_pairs = list.pair_count();
    }
    // The buffers are kept from build to build, and do not grow while the list does not.
    CHECK(bytes[5] <= bytes[2] + bytes[2] / 16);
    // A list that shrank gives back what it no longer needs: after two builds of the dilute
    // bed it holds no more than twice what a new list of that bed holds.
    dem::NeighborList<History> fresh(skin);
    for (int round = 0; round < 2; ++round) {
      list.build(dilute, box);
      fresh.build(dilute, box);
    }
    REQUIRE(listed_pairs(list) == brute_force_pairs(dilute, box, skin));
    INFO("threads " << threads << ": dense " << dense_pairs << " pairs, " << bytes[2] << " then "
                    << bytes[5] << " bytes; dilute " << list.pair_count() << " pairs, "
                    << list.bytes() << " bytes, a new list " << fresh.bytes());
    REQUIRE(3 * list.pair_count() < dense_pairs);
    CHECK(list.bytes() <= 2 * fresh.bytes());
    REQUIRE(bytes[5] > 2 * fresh.bytes());  // so the check above can fail
    parallel::set_thread_count(saved);
  }
}

TEST_CASE("contact history follows its pair, in the same orientation, across a spatial sort") {
  const bedload_test::GasParameters g = history_gas();
  auto p = bedload_test::random_gas(g);
  const dem::Domain box(g.length, g.length);
  dem::NeighborList<std::int64_t> list(0.002, 1);  // sorts at every build
  list.build(p, box);
  // Tag each entry with its pair by id, from the smaller id (as the contact law sees it), and
  // note which grain held the entry.
  auto tag = [](std::int64_t a, std::int64_t b) { return a * 100000 + b; };
  std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t> row_before;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(list.neighbors()[e]);
      const std::int64_t a = std::min(p.id[i], p.id[j]);
      const std::int64_t b = std::max(p.id[i], p.id[j]);
      REQUIRE(list.row_first()[e] == (p.id[i] == a ? 1 : 0));
      list.history()[e] = tag(a, b);
      row_before[{a, b}] = p.id[i];
    }
  }
  // Shift every grain by about half the box in x (wrapping), so that the sort reorders them.
  Random rng(9);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.position.add(i, Vec3(0.0195 + rng.uniform(-0.0003, 0.0003), 0.0, 0.0));
  list.build(p, box);
  REQUIRE(list.sort_count() == 2);
  REQUIRE_FALSE(list.permutation().empty());
  std::size_t kept = 0;
  std::size_t moved_row = 0;  // pairs now held by the other grain
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(list.neighbors()[e]);
      const std::int64_t a = std::min(p.id[i], p.id[j]);
      const std::int64_t b = std::max(p.id[i], p.id[j]);
      REQUIRE(list.row_first()[e] == (p.id[i] == a ? 1 : 0));
      const auto before = row_before.find({a, b});
      if (before != row_before.end()) {
        REQUIRE(list.history()[e] == tag(a, b));
        ++kept;
        moved_row += before->second != p.id[i] ? 1 : 0;
      } else {
        REQUIRE(list.history()[e] == 0);
      }
    }
  }
  REQUIRE(kept > 100);
  REQUIRE(moved_row > 10);  // so the carry-over from the other grain's old row was exercised
}

TEST_CASE("a saved neighbor list whose row names a partner of larger index is refused") {
  bedload_test::GasParameters g;
  g.count = 200;
  auto p = bedload_test::random_gas(g);
  const dem::Domain box(g.length, g.length);
  dem::NeighborList<int> list(0.002);
  list.build(p, box);
  const auto file = bedload_test::temp_path("bedload_test_list.bin");
  io::BinaryWriter w;
  list.save(w);
  w.write_file(file, 1);
  const auto payload = bedload_test::payload_of(bedload_test::read_bytes(file));
  auto load = [&](const std::vector<unsigned char>& bytes) {
    bedload_test::write_bytes(file, bedload_test::wrap(bytes, 1));
    io::BinaryReader r(file, 1);
    dem::NeighborList<int> restored(0.002);
    restored.load(r, p);
    r.finish();
    return restored.pair_count();
  };
  REQUIRE(load(payload) == list.pair_count());
  // The first entry of the first row that has one: skin, build count, the offsets (a length and
  // n + 1 values), the length of the neighbors, then the neighbors.
  std::size_t row = 0;
  while (list.offsets()[row + 1] == 0)
    ++row;
  const std::size_t at = 8 + 8 + 8 + 4 * (p.size() + 1) + 8;
  std::int32_t partner = 0;
  std::memcpy(&partner, payload.data() + at, sizeof partner);
  REQUIRE(partner == list.neighbors()[0]);
  for (const auto bad : {static_cast<std::int32_t>(row), static_cast<std::int32_t>(p.size() - 1)}) {
    auto crafted = payload;
    std::memcpy(crafted.data() + at, &bad, sizeof bad);
    REQUIRE_THROWS_WITH(load(crafted), bedload_test::contains("inconsistent neighbor list"));
  }
  std::filesystem::remove(file);
}

TEST_CASE("a list rebuilt as it shrinks and grows, on several threads, is a new list's",
          "[threads]") {
  // A build writes over the entries the list's buffers held before and lengthens them only
  // where it lists more: after each build of a bed that changes from dense to dilute and back,
  // every array must be what a new list of the same grains holds, and every history the
  // carried one or a fresh one, never a value left behind by an earlier build.
  bedload_test::GasParameters g;
  g.seed = 11;
  g.count = 5000;
  g.length = 0.2;
  g.height = 0.11;
  auto p = bedload_test::random_gas(g);
  REQUIRE(p.size() >= static_cast<std::size_t>(parallel::min_parallel_items));
  const dem::Domain box(g.length, g.length);
  const double skin = 0.006;
  const auto dense_z = p.position.z;
  auto tag = [&](std::size_t i, std::size_t j) {
    return static_cast<std::int64_t>(p.id[i] * 100000 + p.id[j]);
  };
  for (int threads : {1, 2, 3}) {
    const int saved = parallel::thread_count();
    dem::NeighborList<std::int64_t> list(skin);
    Random rng(23);
    // Dense, four times as high, dense, twice as high, dense: the list shrinks and grows.
    for (const double stretch : {1.0, 4.0, 1.0, 2.0, 1.0}) {
      for (std::size_t i = 0; i < p.size(); ++i) {
        p.position.z[i] = stretch * dense_z[i];
        p.position.add(i, Vec3(rng.uniform(-1e-4, 1e-4), rng.uniform(-1e-4, 1e-4), 0.0));
      }
      const auto before = list.pair_count() > 0 ? listed_pairs(list) : std::set<Pair>{};
      parallel::set_thread_count(threads);
      list.build(p, box);
      parallel::set_thread_count(1);
      dem::NeighborList<std::int64_t> fresh(skin);
      fresh.build(p, box);
      parallel::set_thread_count(saved);
      INFO("threads " << threads << ", stretch " << stretch << ": " << list.pair_count()
                      << " pairs");
      REQUIRE(list.offsets() == fresh.offsets());
      REQUIRE(list.neighbors() == fresh.neighbors());
      REQUIRE(list.image_x() == fresh.image_x());
      REQUIRE(list.image_y() == fresh.image_y());
      REQUIRE(list.history().size() == list.pair_count());
      std::size_t kept = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        for (auto e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
          const auto j = static_cast<std::size_t>(list.neighbors()[e]);
          if (before.count({j, i})) {
            REQUIRE(list.history()[e] == tag(i, j));
            ++kept;
          } else {
            REQUIRE(list.history()[e] == 0);
          }
          list.history()[e] = tag(i, j);  // carried by the next build
        }
      }
      if (!before.empty()) REQUIRE(kept > 1000);
    }
  }
}
