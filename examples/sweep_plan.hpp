#pragma once
// The plan of bedload_sweep: a manifest (JSON) of bedload_rheometer cases, read, expanded and
// checked before any case runs, and the state of each case on disk. In a header of its own so
// that the tests can drive exactly the reader the program uses.
//
// A manifest:
//   {
//     "out": "sweep-output",                       (the cases' directories go under it)
//     "base": {"preset": "quick", "duration": 4},  (flags every case gets, without "--")
//     "grid": {"shields": [0.2, 0.3], "seed": [1, 2]},  (every combination: a case each)
//     "cases": [{"name": "steep", "slope": 0.15, "fork": "shields-0.3_seed-1"}],
//     "checkpoint_every": 1.0                      (s of simulated time; 0: the program's 5 s)
//   }
// A case is base, then its grid values or its own entry's keys, over it. Its name, and so its
// directory under "out", is its entry's "name" or, for a grid case, KEY-VALUE of each grid key
// joined by "_". "fork": NAME starts the case from the end state of the case NAME, with its own
// flags (a changed --slope, --water-depth or --shields), skipping the deposition.
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheometer_options.hpp"

namespace bedload_sweep {

namespace fs = std::filesystem;
namespace rh = bedload_rheometer;

/// A manifest or a case that cannot be run: the message names the case and the key.
struct PlanError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One case: its name, its flags for bedload_rheometer (name without "--" -> value as text;
/// a flag given as true has the value "", a flag repeated, as --grain-class, the values in a
/// list), and the case it forks from.
struct Case {
  std::size_t index = 0;
  std::string name;
  std::vector<std::pair<std::string, std::vector<std::string>>> flags;
  std::optional<std::string> fork;
  // The keys that vary across the sweep, with this case's value: the table's columns.
  std::map<std::string, std::string> varied;
};

struct Plan {
  fs::path manifest;
  fs::path out;
  double checkpoint_every = 5.0;
  std::vector<Case> cases;
  // The keys that vary, in the order first met: the table's parameter columns.
  std::vector<std::string> varied_keys;
};

/// Keys of a manifest's top level.
inline const std::set<std::string>& manifest_keys() {
  static const std::set<std::string> keys = {"out", "base", "grid", "cases", "checkpoint_every"};
  return keys;
}

/// The flags a case may set: bedload_rheometer's, but for those the sweep owns (--out,
/// --restart, --fork as a path, --overwrite, --checkpoint-every).
inline const std::set<std::string>& case_flags() {
  static const std::set<std::string> flags = [] {
    std::set<std::string> f = {
        "preset",  "conventions",        "seed",       "mobile-grains", "threads",
        "batches", "samples-per-period", "grain-class"};
    for (const auto& n : rh::numeric_flags())
      f.insert(n.name);
    for (const auto& c : rh::choice_flags())
      f.insert(c.name);
    f.erase("checkpoint-every");
    return f;
  }();
  return flags;
}

namespace detail {

// A JSON value as a flag's text: numbers as the shortest text that reads back the same.
inline std::string text(const nlohmann::json& v, const std::string& where) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return bedload::detail::format_value(v.get<double>());
  throw PlanError(where + ": a number or a string (it is " + v.dump() + ")");
}

inline std::vector<std::string> values(const nlohmann::json& v, const std::string& where) {
  std::vector<std::string> out;
  if (v.is_array()) {
    for (const auto& e : v)
      out.push_back(text(e, where));
  } else {
    out.push_back(text(v, where));
  }
  return out;
}

// Whether \p name can be a directory of its own under the sweep's out.
inline bool safe_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.front() != '.' &&
         name.find_first_not_of(
             "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.+"
             "=") == std::string::npos;
}

// Set \p key of \p c to \p v (replacing an earlier value of it).
inline void set_flag(Case& c, const std::string& key, std::vector<std::string> v) {
  for (auto& [k, vals] : c.flags) {
    if (k == key) {
      vals = std::move(v);
      return;
    }
  }
  c.flags.emplace_back(key, std::move(v));
}

// Read an object of flags (base, a case) into \p c; \p where names it in messages.
inline void read_flags(Case& c, const nlohmann::json& object, const std::string& where,
                       bool is_case) {
  if (!object.is_object())
    throw PlanError(where + ": an object of flags (it is " + object.dump() + ")");
  for (const auto& [key, value] : object.items()) {
    if (is_case && key == "name") continue;
    if (is_case && key == "fork") {
      c.fork = text(value, where + ", key 'fork'");
      continue;
    }
    if (!case_flags().count(key)) {
      std::string hint;
      if (key == "out" || key == "restart" || key == "overwrite" || key == "checkpoint-every")
        hint = " (the sweep sets it for every case)";
      throw PlanError(where + ": unknown key '" + key + "'" +
                      (hint.empty() ? " (the keys are bedload_rheometer's flags without '--', "
                                      "and a case's 'name' and 'fork')"
                                    : hint));
    }
    set_flag(c, key, values(value, where + ", key '" + key + "'"));
  }
}

}  // namespace detail

/// The command line of \p c for bedload_rheometer, the sweep's flags first, --out and the rest
/// added by the caller.
inline std::vector<std::string> arguments(const Case& c) {
  std::vector<std::string> a;
  for (const auto& [key, vals] : c.flags) {
    for (const auto& v : vals) {
      a.push_back("--" + key);
      a.push_back(v);
    }
  }
  return a;
}

/// Check \p c's flags with bedload_rheometer's own parser (every flag, value and combination it
/// refuses, refused here by the same message), as if its output went to \p out.
inline void check_case(const Case& c, const fs::path& out) {
  std::vector<std::string> a = {"bedload_rheometer"};
  for (const auto& s : arguments(c))
    a.push_back(s);
  a.push_back("--out");
  a.push_back(out.string());
  std::vector<const char*> argv;
  for (const auto& s : a)
    argv.push_back(s.c_str());
  std::ostringstream o, e;
  auto parsed = rh::parse_options(static_cast<int>(argv.size()), argv.data(), o, e);
  if (std::holds_alternative<int>(parsed)) {
    std::string msg = e.str();
    while (!msg.empty() && msg.back() == '\n')
      msg.pop_back();
    const std::string prefix = "bedload_rheometer: ";
    if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
    throw PlanError("case " + std::to_string(c.index) + " ('" + c.name + "'): " + msg);
  }
}

/// Read and check the manifest \p path: every case built, named, checked by the rheometer's
/// parser, no two in one directory, every fork's parent a case of the plan and no fork cycle.
inline Plan read_plan(const fs::path& path) {
  Plan plan;
  plan.manifest = path;
  std::ifstream in(path);
  if (!in) throw PlanError("cannot read the manifest '" + path.string() + "'");
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw PlanError("manifest '" + path.string() + "' is not JSON: " + e.what());
  }
  if (!m.is_object()) throw PlanError("manifest '" + path.string() + "': an object at the top");
  for (const auto& [key, value] : m.items()) {
    if (!manifest_keys().count(key)) {
      throw PlanError("manifest: unknown key '" + key +
                      "' (the keys are out, base, grid, cases and checkpoint_every)");
    }
  }
  const fs::path base_dir = path.parent_path();
  plan.out = m.contains("out") ? fs::path(detail::text(m["out"], "manifest, key 'out'"))
                               : fs::path("sweep-output");
  if (plan.out.is_relative()) plan.out = base_dir / plan.out;
  plan.out = fs::absolute(plan.out).lexically_normal();
  if (m.contains("checkpoint_every")) {
    const auto& v = m["checkpoint_every"];
    if (!v.is_number() || !(v.get<double>() > 0.0) || !(v.get<double>() < 1e9)) {
      throw PlanError("manifest, key 'checkpoint_every': a number of seconds in (0, 1e9) (it is " +
                      v.dump() + ")");
    }
    plan.checkpoint_every = v.get<double>();
  }
  Case base;
  if (m.contains("base")) detail::read_flags(base, m["base"], "manifest, key 'base'", false);

  std::vector<Case> cases;
  if (m.contains("grid")) {
    const auto& g = m["grid"];
    if (!g.is_object() || g.empty())
      throw PlanError("manifest, key 'grid': an object of KEY: [values] (it is " + g.dump() + ")");
    std::vector<std::pair<std::string, std::vector<std::string>>> axes;
    for (const auto& [key, value] : g.items()) {
      if (!case_flags().count(key)) {
        throw PlanError("manifest, key 'grid': unknown key '" + key +
                        "' (the keys are bedload_rheometer's flags without '--')");
      }
      if (!value.is_array() || value.empty())
        throw PlanError("manifest, grid key '" + key + "': a list of values (it is " +
                        value.dump() + ")");
      axes.emplace_back(key, detail::values(value, "manifest, grid key '" + key + "'"));
      plan.varied_keys.push_back(key);
    }
    std::vector<std::size_t> at(axes.size(), 0);
    for (bool more = true; more;) {
      Case c = base;
      std::string name;
      for (std::size_t k = 0; k < axes.size(); ++k) {
        const auto& v = axes[k].second[at[k]];
        detail::set_flag(c, axes[k].first, {v});
        c.varied[axes[k].first] = v;
        name += (name.empty() ? "" : "_") + axes[k].first + "-" + v;
      }
      c.name = name;
      cases.push_back(c);
      more = false;
      for (std::size_t k = axes.size(); k-- > 0;) {
        if (++at[k] < axes[k].second.size()) {
          more = true;
          break;
        }
        at[k] = 0;
      }
    }
  }
  if (m.contains("cases")) {
    const auto& list = m["cases"];
    if (!list.is_array()) throw PlanError("manifest, key 'cases': a list of objects");
    for (std::size_t k = 0; k < list.size(); ++k) {
      std::string where = "manifest, cases[" + std::to_string(k) + "]";
      if (list[k].is_object() && list[k].contains("name") && list[k]["name"].is_string())
        where += " ('" + list[k]["name"].get<std::string>() + "')";
      Case c = base;
      detail::read_flags(c, list[k], where, true);
      if (!list[k].contains("name"))
        throw PlanError(where + ": no 'name' (each listed case has one)");
      c.name = detail::text(list[k]["name"], where + ", key 'name'");
      for (const auto& [key, value] : list[k].items()) {
        if (key == "name") continue;
        if (std::find(plan.varied_keys.begin(), plan.varied_keys.end(), key) ==
            plan.varied_keys.end())
          plan.varied_keys.push_back(key);
        c.varied[key] = key == "fork" ? *c.fork : detail::values(value, where).front();
      }
      cases.push_back(c);
    }
  }
  if (cases.empty()) throw PlanError("manifest: no case (give a 'grid', a 'cases' list, or both)");
  std::map<std::string, std::size_t> by_name;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Case& c = cases[k];
    c.index = k;
    if (!detail::safe_name(c.name)) {
      throw PlanError("case " + std::to_string(k) + ": the name '" + c.name +
                      "' cannot be a directory (letters, digits and - _ . + = only, not "
                      "starting with '.')");
    }
    const auto [it, fresh] = by_name.emplace(c.name, k);
    if (!fresh) {
      throw PlanError("cases " + std::to_string(it->second) + " and " + std::to_string(k) +
                      " would both write to '" + (plan.out / c.name).string() +
                      "' (two cases named '" + c.name + "')");
    }
  }
  for (Case& c : cases) {
    // The rheometer's checks, as if the case ran now into a directory of its own (one that
    // does not exist: the checks of what is already there are the runner's).
    Case probe = c;
    check_case(probe, plan.out / ".plan-check" / c.name);
    if (c.fork) {
      const auto parent = by_name.find(*c.fork);
      if (parent == by_name.end()) {
        throw PlanError("case " + std::to_string(c.index) + " ('" + c.name + "'), key 'fork': '" +
                        *c.fork + "' is no case of this manifest");
      }
      std::size_t steps = 0;
      for (std::optional<std::string> up = c.fork; up; up = cases[by_name.at(*up)].fork) {
        if (*up == c.name || ++steps > cases.size()) {
          throw PlanError("case " + std::to_string(c.index) + " ('" + c.name +
                          "'), key 'fork': the forks make a cycle");
        }
      }
    }
  }
  plan.cases = std::move(cases);
  return plan;
}

/// Where a case stands on disk.
enum class CaseState { fresh, started, resumable, finished };

/// The directory of \p c.
inline fs::path case_dir(const Plan& plan, const Case& c) {
  return plan.out / c.name;
}

/// The state of \p c: finished (its summary.json says complete), resumable (a checkpoint), started
/// (its directory holds something else: a run killed before its first checkpoint), or fresh.
inline CaseState case_state(const Plan& plan, const Case& c) {
  const fs::path dir = case_dir(plan, c);
  const fs::path summary = dir / "summary.json";
  if (fs::is_regular_file(summary)) {
    try {
      std::ifstream in(summary);
      const auto j = nlohmann::json::parse(in);
      if (j.value("complete", false)) return CaseState::finished;
    } catch (const std::exception&) {
    }
  }
  if (fs::is_regular_file(dir / "checkpoint.bin")) return CaseState::resumable;
  if (fs::exists(dir) && !fs::is_empty(dir)) return CaseState::started;
  return CaseState::fresh;
}

/// The command line that runs (or resumes) \p c now, given the state on disk: a resumable case
/// continues from its checkpoint (--restart), any other starts anew into its directory (a
/// started one with --overwrite, which removes only the rheometer's own files), a fork from its
/// parent's final checkpoint. \p threads: --threads for it (0: the program's default).
inline std::vector<std::string> case_command(const Plan& plan, const Case& c, int threads) {
  const fs::path dir = case_dir(plan, c);
  std::vector<std::string> a;
  const CaseState state = case_state(plan, c);
  if (state == CaseState::resumable) {
    a = {"--restart", (dir / "checkpoint.bin").string()};
  } else {
    a = arguments(c);
    if (c.fork) {
      a.push_back("--fork");
      a.push_back((plan.out / *c.fork / "checkpoint.bin").string());
    }
    if (state == CaseState::started) a.push_back("--overwrite");
  }
  a.push_back("--out");
  a.push_back(dir.string());
  a.push_back("--checkpoint-every");
  a.push_back(bedload::detail::format_value(plan.checkpoint_every));
  const bool own = std::any_of(c.flags.begin(), c.flags.end(),
                               [](const auto& f) { return f.first == "threads"; });
  if (own && state == CaseState::resumable) {
    for (const auto& [key, vals] : c.flags) {
      if (key == "threads") a.insert(a.end(), {"--threads", vals.front()});
    }
  } else if (threads > 0 && !own) {
    a.push_back("--threads");
    a.push_back(std::to_string(threads));
  }
  return a;
}

}  // namespace bedload_sweep
