// io/vtk.hpp: what the VTK XML writer writes reads back, bit for bit, and a damaged file is
// refused.
#include <bedload/dem/bed_builder.hpp>
#include <bedload/io/vtk.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/catch.hpp"
#include "support/temp_path.hpp"

using namespace bedload;

namespace {

std::vector<double> column(const dem::Vec3Array& a) {
  std::vector<double> v;
  for (std::size_t i = 0; i < a.x.size(); ++i)
    v.insert(v.end(), {a.x[i], a.y[i], a.z[i]});
  return v;
}

}  // namespace

TEST_CASE("a grain snapshot reads back bit for bit, with its time and seed") {
  dem::BedParameters bed;
  bed.length_x = bed.length_y = 0.03;
  bed.layers = 1;
  auto grains = dem::build_bed(bed);
  for (std::size_t i = 0; i < grains.size(); ++i) {
    grains.velocity.x[i] = 0.1 * static_cast<double>(i) + 1.0 / 3.0;
    grains.angular_velocity.y[i] = -2.0 / 7.0 * static_cast<double>(i);
    grains.force.z[i] = 1e-3 / 3.0;
  }
  const auto dir = bedload_test::temp_path("bedload_test_vtk");
  std::filesystem::create_directories(dir);
  io::write_vtp(dir / "g.vtp", io::grain_snapshot(grains, 1.0 / 3.0, 42));
  const auto d = io::read_vtp(dir / "g.vtp");
  CHECK(d.time == 1.0 / 3.0);
  CHECK(d.seed == 42);
  CHECK_FALSE(d.lines);
  CHECK(d.points == column(grains.position));
  CHECK(d.array("velocity").values<double>() == column(grains.velocity));
  CHECK(d.array("angular_velocity").values<double>() == column(grains.angular_velocity));
  CHECK(d.array("force").values<double>() == column(grains.force));
  CHECK(d.array("radius").values<double>() == grains.radius);
  CHECK(d.array("velocity").components == 3);
  const auto id = d.array("id").values<std::int64_t>();
  const auto fixed = d.array("fixed").values<std::uint8_t>();
  REQUIRE(id.size() == grains.size());
  std::size_t fixed_count = 0;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    CHECK(id[i] == static_cast<std::int64_t>(grains.id[i]));
    CHECK(fixed[i] == (grains.fixed[i] ? 1 : 0));
    fixed_count += fixed[i];
    CHECK(d.connectivity[i] == static_cast<std::int64_t>(i));
    CHECK(d.offsets[i] == static_cast<std::int64_t>(i + 1));
  }
  CHECK(fixed_count > 0);
  CHECK(fixed_count < grains.size());
  // The header says what ParaView needs: binary appended data, little-endian, 64-bit sizes.
  std::ifstream in(dir / "g.vtp", std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  CHECK(text.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"", 0) == 0);
  CHECK(text.find("NumberOfPoints=\"" + std::to_string(grains.size()) + "\"") != std::string::npos);
  CHECK(text.find("<AppendedData encoding=\"raw\">") != std::string::npos);
  CHECK(text.find("header_type=\"UInt64\"") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "g.vtp.tmp"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("line cells with cell data and a collection of times read back") {
  io::VtkPolyData d;
  d.lines = true;
  d.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 1.5};
  d.connectivity = {0, 1, 2, 3};
  d.offsets = {2, 4};
  const std::vector<double> normal = {0.25, -1e-300};
  const std::vector<std::int32_t> kind = {7, -3};
  d.cell_data.push_back(io::VtkArray::of<double>("normal_force", normal));
  d.cell_data.push_back(io::VtkArray::of<std::int32_t>("kind", kind));
  const auto dir = bedload_test::temp_path("bedload_test_vtk_lines");
  std::filesystem::create_directories(dir);
  io::write_vtp(dir / "l.vtp", d);
  const auto r = io::read_vtp(dir / "l.vtp");
  CHECK(r.lines);
  CHECK(r.points == d.points);
  CHECK(r.connectivity == d.connectivity);
  CHECK(r.offsets == d.offsets);
  CHECK(r.array("normal_force").values<double>() == normal);
  CHECK(r.array("kind").values<std::int32_t>() == kind);
  REQUIRE_THROWS_WITH(r.array("kind").values<double>(), Catch::Contains("is Int32"));
  REQUIRE_THROWS_WITH(r.array("missing"), Catch::Contains("no VTK array 'missing'"));

  const std::vector<io::PvdEntry> entries = {{0.0, "a.vtp"}, {1.0 / 3.0, "b.vtp"}, {2.5, "c.vtp"}};
  io::write_pvd(dir / "all.pvd", entries);
  const auto back = io::read_pvd(dir / "all.pvd");
  REQUIRE(back.size() == 3);
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(back[k].time == entries[k].time);
    CHECK(back[k].file == entries[k].file);
  }

  // An array whose length does not match its points is refused before anything is written.
  d.cell_data.push_back(io::VtkArray::of<double>("short", std::vector<double>{1.0}));
  REQUIRE_THROWS_WITH(io::write_vtp(dir / "bad.vtp", d), Catch::Contains("'short' has 1 tuples"));
  CHECK_FALSE(std::filesystem::exists(dir / "bad.vtp"));
  // A cut file and a file of another kind are refused.
  std::ifstream in(dir / "l.vtp", std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::ofstream(dir / "cut.vtp", std::ios::binary) << text.substr(0, text.size() - 120);
  REQUIRE_THROWS_WITH(io::read_vtp(dir / "cut.vtp"), Catch::Contains("truncated"));
  std::ofstream(dir / "other.vtp") << "# vtk DataFile Version 3.0\n";
  REQUIRE_THROWS_WITH(io::read_vtp(dir / "other.vtp"), Catch::Contains("not VTK XML"));
  std::filesystem::remove_all(dir);
}
