#pragma once
/// \file
/// \brief Particle snapshots for ParaView: binary VTK XML PolyData (`.vtp`, raw appended data,
/// little-endian, 64-bit headers) and the `.pvd` collection that gives each file its time; and
/// a reader of both, for post-processing in C++ and for the tests that prove what was written
/// reads back.

#include <Eigen/Core>
#include <bedload/core/error.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/io/binary.hpp>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <sstream>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace bedload::io {

static_assert(std::endian::native == std::endian::little,
              "the VTK writer writes the machine's bytes and declares them little-endian");

/// \brief One data array of a VTK file: its name, VTK type, components per tuple and values.
struct VtkArray {
  /// \brief The array's name (ParaView's field name).
  std::string name;
  /// \brief "Float64", "Int64", "UInt64", "Int32" or "UInt8".
  std::string type;
  /// \brief Components per tuple (3 for a vector).
  int components = 1;
  /// \brief The values, in the machine's (little-endian) byte order.
  std::vector<std::byte> bytes;

  /// \brief The array \p name of \p values (double, std::int64_t, std::uint64_t, std::int32_t or
  /// std::uint8_t), \p components per tuple.
  template <class T>
  static VtkArray of(std::string name, std::span<const T> values, int components = 1) {
    VtkArray a{std::move(name), type_name<T>(), components, {}};
    a.bytes.resize(values.size_bytes());
    if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), values.size_bytes());
    return a;
  }

  /// \brief The values as \p T (which must be the array's type).
  template <class T>
  [[nodiscard]] std::vector<T> values() const {
    if (type != type_name<T>())
      throw Error("bedload: VTK array '" + name + "' is " + type + ", not " + type_name<T>());
    std::vector<T> v(bytes.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
    return v;
  }

  /// \brief Tuples held.
  [[nodiscard]] std::size_t tuples() const {
    return bytes.size() / (static_cast<std::size_t>(components) * type_size(type));
  }

  /// \brief The VTK name of the type \p T.
  template <class T>
  static std::string type_name() {
    if constexpr (std::is_same_v<T, double>) return "Float64";
    if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
    if constexpr (std::is_same_v<T, std::uint64_t>) return "UInt64";
    if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
    if constexpr (std::is_same_v<T, std::uint8_t>) return "UInt8";
  }

  /// \brief Bytes per value of the VTK type \p type; throws Error for a type not taken.
  static std::size_t type_size(const std::string& type) {
    if (type == "Float64" || type == "Int64" || type == "UInt64") return 8;
    if (type == "Int32") return 4;
    if (type == "UInt8") return 1;
    throw Error("bedload: VTK type '" + type + "' is not one this reader takes");
  }
};

/// \brief A VTK PolyData data set: points, one cell per point (vertices) or line cells, their
/// data, and the time and seed of the run it comes from (FieldData TimeValue and seed).
struct VtkPolyData {
  /// \brief Three coordinates per point, m.
  std::vector<double> points;
  /// \brief Cells: vertices (one point each) unless `lines`.
  bool lines = false;
  /// \brief The cells' points, cell after cell.
  std::vector<std::int64_t> connectivity;
  /// \brief Where each cell's points end in `connectivity`.
  std::vector<std::int64_t> offsets;
  /// \brief Arrays of one tuple per point.
  std::vector<VtkArray> point_data;
  /// \brief Arrays of one tuple per cell.
  std::vector<VtkArray> cell_data;
  /// \brief The time of the data set (FieldData TimeValue), s.
  double time = 0.0;
  /// \brief The seed of the run it comes from.
  std::uint64_t seed = 0;

  /// \brief The point or cell array named \p name.
  [[nodiscard]] const VtkArray& array(const std::string& name) const {
    for (const auto* list : {&point_data, &cell_data}) {
      for (const auto& a : *list)
        if (a.name == name) return a;
    }
    throw Error("bedload: no VTK array '" + name + "'");
  }
};

namespace detail {

// Write \p text to \p path through a temporary file renamed into place.
inline void write_atomically(const std::filesystem::path& path, const std::string& text) {
  io::write_atomically(path, "", [&](std::ofstream& out) {
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  });
}

inline std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("bedload: cannot open '" + path.string() + "'");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The value of attribute \p key in the XML tag \p tag, or "".
inline std::string attribute(const std::string& tag, const std::string& key) {
  const std::string k = " " + key + "=\"";
  const auto at = tag.find(k);
  if (at == std::string::npos) return "";
  const auto from = at + k.size();
  return tag.substr(from, tag.find('"', from) - from);
}

}  // namespace detail

/// \brief Write \p d to \p path as a VTK XML PolyData file (binary, raw appended), atomically.
inline void write_vtp(const std::filesystem::path& path, const VtkPolyData& d) {
  if (d.points.size() % 3 != 0) throw Error("bedload: VTK points need three coordinates each");
  const std::size_t n = d.points.size() / 3;
  const std::size_t cells = d.offsets.size();
  std::string xml, blob;
  auto add = [&](const VtkArray& a, const std::string& indent) {
    xml += indent + "<DataArray type=\"" + a.type + "\" Name=\"" + a.name +
           "\" NumberOfComponents=\"" + std::to_string(a.components) +
           "\" format=\"appended\" offset=\"" + std::to_string(blob.size()) + "\"/>\n";
    const std::uint64_t size = a.bytes.size();
    blob.append(reinterpret_cast<const char*>(&size), sizeof size);
    blob.append(reinterpret_cast<const char*>(a.bytes.data()), a.bytes.size());
  };
  xml =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" "
      "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n    <FieldData>\n";
  add(VtkArray::of<double>("TimeValue", std::span<const double>(&d.time, 1)), "      ");
  add(VtkArray::of<std::uint64_t>("seed", std::span<const std::uint64_t>(&d.seed, 1)), "      ");
  xml += "    </FieldData>\n    <Piece NumberOfPoints=\"" + std::to_string(n) +
         "\" NumberOfVerts=\"" + std::to_string(d.lines ? 0 : cells) + "\" NumberOfLines=\"" +
         std::to_string(d.lines ? cells : 0) + "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  for (const auto& [tag, list] :
       {std::pair{"PointData", &d.point_data}, std::pair{"CellData", &d.cell_data}}) {
    xml += std::string("      <") + tag + ">\n";
    for (const auto& a : *list) {
      if (a.tuples() != (list == &d.point_data ? n : cells)) {
        throw Error("bedload: VTK array '" + a.name + "' has " + std::to_string(a.tuples()) +
                    " tuples for " + std::to_string(list == &d.point_data ? n : cells));
      }
      add(a, "        ");
    }
    xml += std::string("      </") + tag + ">\n";
  }
  xml += "      <Points>\n";
  add(VtkArray::of<double>("Points", d.points, 3), "        ");
  xml += "      </Points>\n";
  xml += d.lines ? "      <Lines>\n" : "      <Verts>\n";
  add(VtkArray::of<std::int64_t>("connectivity", d.connectivity), "        ");
  add(VtkArray::of<std::int64_t>("offsets", d.offsets), "        ");
  xml += d.lines ? "      </Lines>\n" : "      </Verts>\n";
  xml += "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
  detail::write_atomically(path, xml + blob + "\n  </AppendedData>\n</VTKFile>\n");
}

/// \brief Read a file write_vtp() wrote (or any VTK XML PolyData file with raw appended data,
/// UInt64 headers, little-endian, of the types VtkArray takes). Throws Error for anything else.
inline VtkPolyData read_vtp(const std::filesystem::path& path) {
  const std::string text = detail::read_all(path);
  const std::string name = "VTK file '" + path.string() + "'";
  const auto head = text.find("<VTKFile");
  const auto data = text.find("<AppendedData encoding=\"raw\">");
  if (head == std::string::npos || data == std::string::npos)
    throw Error("bedload: " + name + " is not VTK XML with raw appended data");
  const std::string root = text.substr(head, text.find('>', head) - head);
  if (detail::attribute(root, "type") != "PolyData" ||
      detail::attribute(root, "byte_order") != "LittleEndian" ||
      detail::attribute(root, "header_type") != "UInt64")
    throw Error("bedload: " + name + " is not little-endian PolyData with UInt64 headers");
  const auto blob = text.find('_', data) + 1;
  VtkPolyData d;
  std::string section;
  for (auto at = text.find('<', head); at < data; at = text.find('<', at + 1)) {
    const std::string tag = text.substr(at, text.find('>', at) - at);
    for (const char* s : {"FieldData", "PointData", "CellData", "Points", "Verts", "Lines"})
      if (tag == std::string("<") + s) section = s;
    if (tag.rfind("<DataArray", 0) != 0) continue;
    VtkArray a;
    a.name = detail::attribute(tag, "Name");
    a.type = detail::attribute(tag, "type");
    const std::string comps = detail::attribute(tag, "NumberOfComponents");
    a.components = comps.empty() ? 1 : std::stoi(comps);
    if (detail::attribute(tag, "format") != "appended")
      throw Error("bedload: " + name + ": array '" + a.name + "' is not appended");
    const std::size_t offset = blob + std::stoull(detail::attribute(tag, "offset"));
    std::uint64_t size = 0;
    if (offset + sizeof size > text.size())
      throw Error("bedload: " + name + " is truncated (array '" + a.name + "')");
    std::memcpy(&size, text.data() + offset, sizeof size);
    if (offset + sizeof size + size > text.size())
      throw Error("bedload: " + name + " is truncated (array '" + a.name + "')");
    a.bytes.resize(size);
    if (size > 0) std::memcpy(a.bytes.data(), text.data() + offset + sizeof size, size);
    (void)VtkArray::type_size(a.type);
    if (section == "FieldData" && a.name == "TimeValue") {
      d.time = a.values<double>().at(0);
    } else if (section == "FieldData" && a.name == "seed") {
      d.seed = a.values<std::uint64_t>().at(0);
    } else if (section == "PointData") {
      d.point_data.push_back(std::move(a));
    } else if (section == "CellData") {
      d.cell_data.push_back(std::move(a));
    } else if (section == "Points") {
      d.points = a.values<double>();
    } else if (section == "Verts" || section == "Lines") {
      d.lines = section == "Lines";
      (a.name == "connectivity" ? d.connectivity : d.offsets) = a.values<std::int64_t>();
    }
  }
  return d;
}

/// \brief The grains as PolyData, one vertex each: radius, id, fixed, velocity,
/// angular_velocity and force (the last step's contact and external force), at \p time of the
/// run seeded \p seed; with \p stress (one tensor per grain, as
/// averaging::grain_contact_stress() gives), also the point tensor "stress" (Pa, nine
/// components row by row, ParaView's tensor layout).
inline VtkPolyData grain_snapshot(const dem::ParticleStore& p, double time, std::uint64_t seed,
                                  std::span<const Eigen::Matrix3d> stress = {}) {
  VtkPolyData d;
  d.time = time;
  d.seed = seed;
  const std::size_t n = p.size();
  d.points.resize(3 * n);
  std::vector<double> v(3 * n), w(3 * n), f(3 * n);
  std::vector<std::int64_t> id(n);
  std::vector<std::uint8_t> fixed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const dem::Vec3Array* from[] = {&p.position, &p.velocity, &p.angular_velocity, &p.force};
    std::vector<double>* to[] = {&d.points, &v, &w, &f};
    for (int k = 0; k < 4; ++k) {
      (*to[k])[3 * i] = from[k]->x[i];
      (*to[k])[3 * i + 1] = from[k]->y[i];
      (*to[k])[3 * i + 2] = from[k]->z[i];
    }
    id[i] = static_cast<std::int64_t>(p.id[i]);
    fixed[i] = p.fixed[i] ? 1 : 0;
  }
  d.connectivity.resize(n);
  d.offsets.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    d.connectivity[i] = static_cast<std::int64_t>(i);
    d.offsets[i] = static_cast<std::int64_t>(i + 1);
  }
  d.point_data.push_back(VtkArray::of<double>("radius", p.radius));
  d.point_data.push_back(VtkArray::of<std::int64_t>("id", id));
  d.point_data.push_back(VtkArray::of<std::uint8_t>("fixed", fixed));
  d.point_data.push_back(VtkArray::of<double>("velocity", v, 3));
  d.point_data.push_back(VtkArray::of<double>("angular_velocity", w, 3));
  d.point_data.push_back(VtkArray::of<double>("force", f, 3));
  if (!stress.empty()) {
    if (stress.size() != n) {
      throw Error("bedload: a grain snapshot's stress has " + std::to_string(stress.size()) +
                  " tensors for " + std::to_string(n) + " grains");
    }
    std::vector<double> s(9 * n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          s[9 * i + 3 * static_cast<std::size_t>(a) + static_cast<std::size_t>(b)] =
              stress[i](a, b);
    }
    d.point_data.push_back(VtkArray::of<double>("stress", s, 9));
  }
  return d;
}

/// \brief The force network as PolyData, one line cell per contact, at \p time of the run
/// seeded \p seed. Contact c joins the centre of grain \p first[c] to \p first[c] +
/// \p branch[c] (grain 2's centre, or its periodic image, so that no line crosses the box),
/// each line with points of its own. \p force[c] is the force on grain 2 by grain 1. Cell
/// data: "force" (N, that vector), "normal_force" (N, its component along the branch, > 0
/// pushing the grains apart), "tangential_force" (N, the rest of it, the friction) and
/// "grains" (the ids of grain 1 and grain 2).
inline VtkPolyData contact_lines(const dem::ParticleStore& p, std::span<const std::size_t> first,
                                 std::span<const std::size_t> second,
                                 std::span<const Eigen::Vector3d> branch,
                                 std::span<const Eigen::Vector3d> force, double time,
                                 std::uint64_t seed) {
  const std::size_t m = first.size();
  if (second.size() != m || branch.size() != m || force.size() != m)
    throw Error("bedload: contact lines need one pair, branch and force per contact");
  VtkPolyData d;
  d.time = time;
  d.seed = seed;
  d.lines = true;
  d.points.resize(6 * m);
  d.connectivity.resize(2 * m);
  d.offsets.resize(m);
  std::vector<double> f(3 * m), ft(3 * m), fn(m);
  std::vector<std::int64_t> ids(2 * m);
  for (std::size_t c = 0; c < m; ++c) {
    if (first[c] >= p.size() || second[c] >= p.size()) {
      throw Error("bedload: contact " + std::to_string(c) + " names a grain beyond the " +
                  std::to_string(p.size()) + " of the snapshot");
    }
    const Eigen::Vector3d a(p.position.x[first[c]], p.position.y[first[c]], p.position.z[first[c]]);
    const Eigen::Vector3d b = a + branch[c];
    const Eigen::Vector3d n = branch[c].normalized();
    const Eigen::Vector3d t = force[c] - force[c].dot(n) * n;
    fn[c] = force[c].dot(n);
    for (int k = 0; k < 3; ++k) {
      d.points[6 * c + static_cast<std::size_t>(k)] = a[k];
      d.points[6 * c + 3 + static_cast<std::size_t>(k)] = b[k];
      f[3 * c + static_cast<std::size_t>(k)] = force[c][k];
      ft[3 * c + static_cast<std::size_t>(k)] = t[k];
    }
    d.connectivity[2 * c] = static_cast<std::int64_t>(2 * c);
    d.connectivity[2 * c + 1] = static_cast<std::int64_t>(2 * c + 1);
    d.offsets[c] = static_cast<std::int64_t>(2 * c + 2);
    ids[2 * c] = static_cast<std::int64_t>(p.id[first[c]]);
    ids[2 * c + 1] = static_cast<std::int64_t>(p.id[second[c]]);
  }
  d.cell_data.push_back(VtkArray::of<double>("force", f, 3));
  d.cell_data.push_back(VtkArray::of<double>("normal_force", fn));
  d.cell_data.push_back(VtkArray::of<double>("tangential_force", ft, 3));
  d.cell_data.push_back(VtkArray::of<std::int64_t>("grains", ids, 2));
  return d;
}

/// \brief A ParaView collection (`.pvd`): each data set's file and time.
struct PvdEntry {
  /// \brief The data set's time, s.
  double time;
  /// \brief Its file, relative to the .pvd's directory.
  std::string file;
};

/// \brief Write the collection \p entries to \p path, atomically (a run rewrites it after each
/// snapshot, so that it always lists the files written so far).
inline void write_pvd(const std::filesystem::path& path, std::span<const PvdEntry> entries) {
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
       "byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (const auto& e : entries)
    x << "    <DataSet timestep=\"" << e.time << "\" group=\"\" part=\"0\" file=\"" << e.file
      << "\"/>\n";
  x << "  </Collection>\n</VTKFile>\n";
  detail::write_atomically(path, x.str());
}

/// \brief The entries of a collection write_pvd() wrote.
inline std::vector<PvdEntry> read_pvd(const std::filesystem::path& path) {
  const std::string text = detail::read_all(path);
  if (text.find("type=\"Collection\"") == std::string::npos)
    throw Error("bedload: '" + path.string() + "' is not a VTK collection");
  std::vector<PvdEntry> entries;
  for (auto at = text.find("<DataSet"); at != std::string::npos;
       at = text.find("<DataSet", at + 1)) {
    const std::string tag = text.substr(at, text.find('>', at) - at);
    entries.push_back(
        {std::stod(detail::attribute(tag, "timestep")), detail::attribute(tag, "file")});
  }
  return entries;
}

}  // namespace bedload::io
