// The contacts of a period's end (Simulation::record_contacts_at_period_end()), the contact
// stress of each grain (averaging::grain_contact_stress()) and the force network written for
// ParaView (io::contact_network()).
#include <bedload/averaging/grain_stress.hpp>
#include <bedload/simulation.hpp>
#include <bedload/snapshots.hpp>
#include <cmath>
#include <filesystem>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/small_config.hpp"
#include "support/temp_path.hpp"

using namespace bedload;

namespace {

// Grains i and j touching, with \p force the force on i, as the DEM's visitor reports it.
void touch(averaging::ContactRecorder& r, std::size_t i, std::size_t j, const Vec3& branch,
           const Vec3& force_on_i) {
  contact::ContactForce c{force_on_i, Vec3::Zero(), Vec3::Zero(), force_on_i.norm()};
  r(i, j, branch, c);
}

}  // namespace

TEST_CASE("a grain's contact stress shares each contact by the grains' radii") {
  dem::ParticleStore p;
  const double r1 = 0.003, r2 = 0.001;
  p.add(Vec3(0, 0, 0), r1, 2500);
  p.add(Vec3(0, 0, r1 + r2), r2, 2500);
  p.add(Vec3(0.1, 0, 0), r1, 2500);
  averaging::ContactRecorder rec(p);
  // Grain 0 pushes grain 1 up with 2 N (the force on 0 is -2 N in z), and rubs it with 0.5 N
  // along x.
  touch(rec, 0, 1, Vec3(0, 0, r1 + r2), Vec3(-0.5, 0, -2));
  REQUIRE(rec.pairs().size() == 1);
  CHECK(rec.pairs()[0] == std::array<std::size_t, 2>{0, 1});
  const auto s = averaging::grain_contact_stress(p, rec);
  REQUIRE(s.size() == 3);
  // f ⊗ b has f_z b_z = 2 (r1 + r2) and f_x b_z = 0.5 (r1 + r2); grain 0 takes r1/(r1 + r2) of
  // it over its volume, grain 1 the rest over its own; compression is negative.
  const double v1 = constants::sphere_volume(r1), v2 = constants::sphere_volume(r2);
  CHECK(s[0](2, 2) == Approx(-2.0 * r1 / v1).epsilon(1e-14));
  CHECK(s[1](2, 2) == Approx(-2.0 * r2 / v2).epsilon(1e-14));
  CHECK(s[0](0, 2) == Approx(-0.5 * r1 / v1).epsilon(1e-14));
  CHECK(s[0](2, 0) == 0.0);
  CHECK(s[2].isZero(0.0));
  CHECK((v1 * s[0] + v2 * s[1])(2, 2) == Approx(-2.0 * (r1 + r2)).epsilon(1e-14));

  dem::ParticleStore fewer;
  fewer.add(Vec3(0, 0, 0), r1, 2500);
  REQUIRE_THROWS_WITH(averaging::grain_contact_stress(fewer, rec),
                      Catch::Contains("names grain 1 of 1"));
}

TEST_CASE("recording the contacts of a period's end changes no bit of the run") {
  bedload_test::ThreadCount two(2);
  Simulation<PaperModel> a(bedload_test::small_config());
  Simulation<PaperModel> b(bedload_test::small_config());
  a.deposit();
  b.deposit();
  CHECK(std::isnan(b.contacts_time()));
  for (int k = 0; k < 3; ++k) {
    a.advance_period();
    b.record_contacts_at_period_end();
    b.advance_period();
    CHECK(b.contacts_time() == b.time());
  }
  CHECK(std::isnan(a.contacts_time()));
  CHECK(bedload_test::state_by_id(a.grains().particles()) ==
        bedload_test::state_by_id(b.grains().particles()));
  CHECK(std::vector<double>(a.column().velocity().begin(), a.column().velocity().end()) ==
        std::vector<double>(b.column().velocity().begin(), b.column().velocity().end()));
  // Asked for once: the next period records nothing.
  const double recorded = b.contacts_time();
  b.advance_period();
  CHECK(b.contacts_time() == recorded);
  CHECK(b.contacts_time() < b.time());
}

TEST_CASE("the grains' contact stress integrates to the slab-averaged contact stress") {
  Simulation<PaperModel> sim(bedload_test::small_config());
  sim.deposit();
  sim.advance_period(1);  // one sample, the period's last step: the end profile's contacts
  REQUIRE(sim.contacts_time() == sim.time());
  const auto& grains = sim.grains().particles();
  const auto sigma = averaging::grain_contact_stress(grains, sim.contacts());
  averaging::Tensor by_grain = averaging::Tensor::Zero();
  for (std::size_t i = 0; i < grains.size(); ++i)
    by_grain += constants::sphere_volume(grains.radius[i]) * sigma[i];
  averaging::Tensor by_slab = averaging::Tensor::Zero();
  const double slab_volume = sim.grid().dz() * sim.config().length_x * sim.config().length_y;
  for (const auto& s : sim.profile().contact_stress)
    by_slab += slab_volume * s;
  // Two sums of the same moments in different orders: equal to rounding, and compressive.
  CHECK(by_grain(2, 2) < 0.0);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b)
      CHECK(by_grain(a, b) == Approx(by_slab(a, b)).margin(1e-12 * std::abs(by_slab(2, 2))));
  }
}

TEST_CASE("the force network joins each pair, splits its force and reads back") {
  Simulation<PaperModel> sim(bedload_test::small_config());
  sim.deposit();
  sim.record_contacts_at_period_end();
  sim.advance_period();
  const auto& grains = sim.grains().particles();
  const auto& rec = sim.contacts();
  REQUIRE(rec.records().size() > grains.size());  // a packed bed: several contacts a grain
  const auto net = io::contact_network(grains, rec, 1.25, sim.config().seed);
  const auto dir = bedload_test::temp_path("bedload_test_contact_network");
  std::filesystem::create_directories(dir);
  io::write_vtp(dir / "contacts.vtp", net);
  io::write_vtp(dir / "grains.vtp", io::grain_snapshot(grains, rec, 1.25, sim.config().seed));
  const auto back = io::read_vtp(dir / "contacts.vtp");
  CHECK(back.lines);
  CHECK(back.time == 1.25);
  CHECK(back.seed == sim.config().seed);
  CHECK(back.points == net.points);
  CHECK(back.offsets == net.offsets);
  const auto force = back.array("force").values<double>();
  const auto normal = back.array("normal_force").values<double>();
  const auto tangential = back.array("tangential_force").values<double>();
  const auto ids = back.array("grains").values<std::int64_t>();
  const std::size_t m = rec.records().size();
  REQUIRE(normal.size() == m);
  REQUIRE(ids.size() == 2 * m);
  double pushing = 0.0;
  for (std::size_t c = 0; c < m; ++c) {
    const Vec3 a(back.points[6 * c], back.points[6 * c + 1], back.points[6 * c + 2]);
    const Vec3 b(back.points[6 * c + 3], back.points[6 * c + 4], back.points[6 * c + 5]);
    const Vec3 f(force[3 * c], force[3 * c + 1], force[3 * c + 2]);
    const Vec3 t(tangential[3 * c], tangential[3 * c + 1], tangential[3 * c + 2]);
    const Vec3 n = (b - a).normalized();
    const auto [i, j] = rec.pairs()[c];
    // Each line is the pair's branch (grains no farther apart than their radii), from grain 1.
    CHECK((b - a).norm() <= grains.radius[i] + grains.radius[j]);
    CHECK(a == Vec3(grains.position.x[i], grains.position.y[i], grains.position.z[i]));
    CHECK(ids[2 * c] == static_cast<std::int64_t>(grains.id[i]));
    CHECK(ids[2 * c + 1] == static_cast<std::int64_t>(grains.id[j]));
    // The normal and tangential parts rebuild the force, the tangential one across the branch.
    CHECK((normal[c] * n + t - f).norm() <= 1e-12 * f.norm());
    CHECK(std::abs(t.dot(n)) <= 1e-12 * f.norm());
    pushing += normal[c];
  }
  CHECK(pushing > 0.0);  // a bed under gravity is in compression
  const auto g = io::read_vtp(dir / "grains.vtp");
  const auto stress = g.array("stress").values<double>();
  const auto sigma = averaging::grain_contact_stress(grains, rec);
  REQUIRE(stress.size() == 9 * grains.size());
  for (std::size_t i = 0; i < grains.size(); ++i) {
    CHECK(stress[9 * i + 2] == sigma[i](0, 2));  // row by row: xz is the third
    CHECK(stress[9 * i + 6] == sigma[i](2, 0));
    CHECK(stress[9 * i + 8] == sigma[i](2, 2));
  }
  REQUIRE_THROWS_WITH(io::grain_snapshot(grains, 0.0, 1, std::span(sigma).first(1)),
                      Catch::Contains("has 1 tensors for"));
}
