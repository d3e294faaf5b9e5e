// Fit μ(I) (paper Eq. 8) and φ(I) (Eq. 9) on the dense part of one or more finished
// bedload_rheometer runs, each alone and all together, as the paper fits its two Shields numbers
// with one law.
//
//   bedload_fit theta-0.25 theta-0.5 --out combined
//
// Each run directory must hold the profiles.csv and summary.json that bedload_rheometer wrote.
// The analysis is redone from the averaged columns (z, phi, vp_x, tau_p_xz, p_p, tau_f_xz,
// reynolds_xz and their standard errors), so the shear-rate window and the smallest I may be
// changed here without rerunning. Writes OUT/fit.csv (one row per run, law and parameter; the
// run "combined" fits every run's dense points together) and OUT/fit.json (the same with the
// covariances, each run's momentum balance and split).
//
// The combined fit's errors count each run's points as independent of the other runs'. A run
// whose averaged profiles are those of an earlier one (the same directory given twice, a copy,
// or a rerun with the same seed and parameters) holds no new information: it is reported, but
// its points enter the combined fit once, and fit.json names it under "duplicate_of".
#include <CLI/CLI.hpp>
#include <bedload/analysis/rheology.hpp>
#include <bedload/analysis/rheology_fit.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "rheology_report.hpp"

namespace {

namespace fs = std::filesystem;
namespace analysis = bedload::analysis;

// A numeric CSV table with a header row, read whole; columns by name.
struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;

  static Table read(const fs::path& path) {
    std::ifstream in(path);
    if (!in)
      throw bedload::ParameterError("run directory", path.string(), "a readable profiles.csv");
    Table t;
    std::string line;
    if (!std::getline(in, line)) {
      throw bedload::ParameterError("profiles.csv", path.string(), "a header row and data rows");
    }
    std::stringstream header(line);
    for (std::string name; std::getline(header, name, ',');)
      t.names.push_back(name);
    t.columns.resize(t.names.size());
    std::size_t row = 1;
    while (std::getline(in, line)) {
      ++row;
      if (line.empty()) continue;
      std::stringstream fields(line);
      std::size_t col = 0;
      for (std::string field; std::getline(fields, field, ','); ++col) {
        if (col >= t.names.size()) break;
        std::size_t used = 0;
        double value = 0.0;
        try {
          value = std::stod(field, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != field.size() || field.empty()) {
          throw bedload::ParameterError(
              path.string() + " row " + std::to_string(row) + " column '" + t.names[col] + "'",
              field, "a number");
        }
        t.columns[col].push_back(value);
      }
      if (col != t.names.size()) {
        bedload::throw_parameter_error(path.string() + " row " + std::to_string(row) + " fields",
                                       static_cast<double>(col),
                                       std::to_string(t.names.size()) + " (the header's count)");
      }
    }
    return t;
  }

  [[nodiscard]] const std::vector<double>& column(const std::string& name,
                                                  const fs::path& path) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return columns[i];
    }
    throw bedload::ParameterError(path.string() + " column", name, "a column of profiles.csv");
  }
};

struct Run {
  std::string name;
  analysis::MeanProfiles profiles;
  analysis::RheologySettings settings;
  nlohmann::json summary;
  std::string duplicate_of;  // the earlier run with the same averaged profiles, if any
};

// Whether two runs hold the same averaged columns, value for value.
bool same_data(const analysis::MeanProfiles& a, const analysis::MeanProfiles& b) {
  return a.z == b.z && a.phi == b.phi && a.velocity == b.velocity &&
         a.particle_shear_stress == b.particle_shear_stress &&
         a.particle_pressure == b.particle_pressure &&
         a.fluid_viscous_stress == b.fluid_viscous_stress && a.reynolds_stress == b.reynolds_stress;
}

Run read_run(const fs::path& dir, std::optional<double> window_over_d) {
  if (!fs::is_directory(dir)) {
    throw bedload::ParameterError("run directory", dir.string(), "an existing directory");
  }
  Run run;
  run.name = fs::absolute(dir).lexically_normal().filename().string();
  if (run.name.empty())
    run.name = fs::absolute(dir).lexically_normal().parent_path().filename().string();
  std::ifstream in(dir / "summary.json");
  if (!in) {
    throw bedload::ParameterError("run directory", dir.string(), "a directory with summary.json");
  }
  try {
    run.summary = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw bedload::ParameterError((dir / "summary.json").string(), "unparsable",
                                  std::string("valid JSON (") + e.what() + ")");
  }
  const auto& par = run.summary["parameters"];
  auto number = [&](const char* key, double fallback = std::nan("")) {
    if (par.contains(key) && par[key].is_number()) return par[key].get<double>();
    if (!std::isnan(fallback)) return fallback;
    throw bedload::ParameterError((dir / "summary.json").string() + " parameters." + key, "missing",
                                  "a number");
  };
  run.settings.diameter = number("diameter");
  run.settings.particle_density = number("particle_density");
  run.settings.fluid_density = number("fluid_density");
  run.settings.gravity = number("gravity", 9.81);
  run.settings.slope = number("slope");
  run.settings.fluid_bottom = 0.0;
  run.settings.surface_height = number("free_surface_height");
  run.settings.derivative_half_width =
      window_over_d.value_or(number("shear_rate_window_over_d", 1.0 / 6.0)) * run.settings.diameter;
  const fs::path csv = dir / "profiles.csv";
  const Table t = Table::read(csv);
  auto& p = run.profiles;
  p.z = t.column("z", csv);
  p.phi = t.column("phi", csv);
  p.velocity = t.column("vp_x", csv);
  p.particle_shear_stress = t.column("tau_p_xz", csv);
  p.particle_pressure = t.column("p_p", csv);
  p.fluid_viscous_stress = t.column("tau_f_xz", csv);
  p.reynolds_stress = t.column("reynolds_xz", csv);
  p.phi_se = t.column("phi_se", csv);
  p.velocity_se = t.column("vp_x_se", csv);
  p.shear_stress_se = t.column("tau_p_xz_se", csv);
  p.pressure_se = t.column("p_p_se", csv);
  p.validate();
  run.settings.validate();
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fit mu(I) and phi(I) on the dense part of finished bedload_rheometer runs"};
  std::vector<std::string> dirs;
  std::string out;
  std::optional<double> window;
  double min_inertial = 1e-3;
  app.add_option("runs", dirs, "output directories of bedload_rheometer")->required();
  app.add_option("--out", out, "directory for fit.csv and fit.json")->required();
  app.add_option("--shear-rate-window", window,
                 "half-width of the shear-rate regression, in d (default: each run's own)");
  app.add_option("--min-inertial-number", min_inertial, "smallest I of a dense point in the fits")
      ->capture_default_str();
  app.footer(
      "Exit status: 0 done; 2 bad input (nothing written); 3 an output could not be written.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  std::vector<Run> runs;
  try {
    bedload::require_in_range("min-inertial-number", min_inertial, 0.0, 10.0,
                              bedload::Bounds::left_open);
    if (window) bedload::require_in_range("shear-rate-window", *window, 0.0, 10.0);
    if (fs::exists(out) && !fs::is_directory(out)) {
      throw bedload::ParameterError("out", out, "a directory (a file of that name exists)");
    }
    for (const auto& dir : dirs) {
      runs.push_back(read_run(dir, window));
      std::size_t same = 0;  // two directories of one name: tell them apart in the outputs
      for (const auto& other : runs)
        same += other.name.rfind(runs.back().name, 0) == 0;
      if (same > 1) runs.back().name += "-" + std::to_string(same);
      for (std::size_t k = 0; k + 1 < runs.size(); ++k) {
        if (runs[k].duplicate_of.empty() && same_data(runs[k].profiles, runs.back().profiles)) {
          runs.back().duplicate_of = runs[k].name;
          break;
        }
      }
    }
  } catch (const bedload::Error& e) {
    std::cerr << "bedload_fit: " << e.what() << '\n';
    return 2;
  }

  nlohmann::json report;
  std::string csv = bedload_report::fit_csv_header();
  std::vector<analysis::RheologyPoint> all;
  for (const auto& run : runs) {
    const auto r = analysis::analyse(run.profiles, run.settings);
    const auto dense = analysis::dense_points(run.profiles, r, min_inertial);
    if (run.duplicate_of.empty()) all.insert(all.end(), dense.begin(), dense.end());
    const auto fits = bedload_report::fit_all(dense);
    auto& j = report["runs"][run.name];
    j = bedload_report::balance_json(r, run.settings);
    j["fits"] = bedload_report::fits_json(fits);
    if (!run.duplicate_of.empty()) {
      j["duplicate_of"] = run.duplicate_of;
      std::cerr << "bedload_fit: warning: " << run.name << " has the averaged profiles of "
                << run.duplicate_of << "; its points enter the combined fit once\n";
    }
    for (const char* key :
         {"preset", "seed", "shields", "transport_rate", "transport_rate_standard_error",
          "wall_time", "particle_steps_per_second", "grains"}) {
      if (run.summary.contains(key)) j[key] = run.summary[key];
    }
    if (run.summary.contains("parameters") && run.summary["parameters"].contains("duration"))
      j["averaging_duration"] = run.summary["parameters"]["duration"];
    csv += bedload_report::fit_csv_rows(run.name, fits);
    std::cerr << run.name << ": " << dense.size()
              << " dense points, theta = " << run.summary.value("shields", 0.0) << ", residual "
              << r.max_relative_residual << " of tau_b\n";
  }
  if (runs.size() > 1) {
    const auto combined = bedload_report::fit_all(all);
    report["combined"] = bedload_report::fits_json(combined);
    csv += bedload_report::fit_csv_rows("combined", combined);
  }
  report["min_inertial_number"] = min_inertial;
  try {
    fs::create_directories(out);
    for (const auto& [name, text] : std::map<std::string, std::string>{
             {"fit.csv", csv}, {"fit.json", report.dump(2) + "\n"}}) {
      const fs::path tmp = fs::path(out) / (name + ".tmp");
      {
        std::ofstream f(tmp);
        f << text;
        f.close();
        if (!f) {
          std::cerr << "bedload_fit: cannot write " << tmp << '\n';
          return 3;
        }
      }
      std::error_code ec;
      fs::rename(tmp, fs::path(out) / name, ec);
      if (ec) {
        std::cerr << "bedload_fit: cannot rename " << tmp << " into place (" << ec.message()
                  << "); it is kept\n";
        return 3;
      }
    }
  } catch (const fs::filesystem_error& e) {
    std::cerr << "bedload_fit: cannot write the outputs: " << e.what() << '\n';
    return 3;
  }
  std::cout << csv;
  return 0;
}
