// The bedload Python module (pybind11): SimulationConfig, Simulation over the compiled models,
// numpy views of the grains, profiles and their time averages, the rheology fits, and the
// rheometer's protocol (bedload.rheometer.run). docs/python.md is its guide.
#include <pybind11/eval.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <bedload/analysis/rheology_fit.hpp>
#include <bedload/averaging/time_average.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/watchdog.hpp>
#include <bedload/version.hpp>
#include <csignal>
#include <cstdint>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "../rheometer_options.hpp"
#include "../rheometer_run.hpp"
#include "../simulation_handle.hpp"

namespace py = pybind11;
using bedload::SimulationConfig;
using bedload_python::SimulationHandle;

namespace {

// A copy of \p v as a 1-D numpy array.
py::array_t<double> array_of(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// A copy of \p v (Eigen vectors or matrices of \p n doubles each) as an array of \p shape.
template <class T>
py::array_t<double> array_of(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
  py::array_t<double> a(shape);
  double* out = a.mutable_data();
  for (const auto& x : v) {
    // Row by row: out[i][j] = x(i, j) (Eigen stores columns first).
    for (Eigen::Index i = 0; i < x.rows(); ++i)
      for (Eigen::Index j = 0; j < x.cols(); ++j)
        *out++ = x(i, j);
  }
  return a;
}

// A profile as a dict of numpy arrays, with the slab centres z of \p grid.
py::dict profile_dict(const bedload::averaging::Profile& p,
                      const bedload::averaging::SlabGrid& grid) {
  const auto n = static_cast<py::ssize_t>(p.size());
  std::vector<double> z(p.size()), pressure(p.size()), shear(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    z[k] = grid.centre(k);
    pressure[k] = p.pressure(k);
    shear[k] = p.shear_stress(k);
  }
  std::vector<bedload::averaging::Tensor> stress(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    stress[k] = p.stress(k);
  py::dict d;
  d["z"] = array_of(z);
  d["volume"] = array_of(p.volume);
  d["phi"] = array_of(p.phi);
  d["velocity"] = array_of(p.velocity, {n, 3});
  d["drag"] = array_of(p.drag);
  d["fluctuation"] = array_of(p.fluctuation, {n, 3, 3});
  d["centres"] = array_of(p.centres);
  d["kinetic_stress"] = array_of(p.kinetic_stress, {n, 3, 3});
  d["contact_stress"] = array_of(p.contact_stress, {n, 3, 3});
  d["stress"] = array_of(stress, {n, 3, 3});
  d["pressure"] = array_of(pressure);
  d["shear_stress"] = array_of(shear);
  return d;
}

// A numpy view of \p v (no copy), kept alive by \p owner; read-only unless \p writeable.
template <class T>
py::array view_of(std::vector<T>& v, const py::object& owner, bool writeable) {
  py::array a(py::dtype::of<T>(), {static_cast<py::ssize_t>(v.size())},
              {static_cast<py::ssize_t>(sizeof(T))}, v.data(), owner);
  if (!writeable) a.attr("flags").attr("writeable") = false;
  return a;
}

// The choice flags of bedload_rheometer that set SimulationConfig fields (not the protocol's),
// as properties named with underscores: contact, lubrication, drag, mixing_length, ...
bool configures_the_simulation(const bedload_rheometer::ChoiceFlag& flag) {
  const std::string name = flag.name;
  return name != "deposition" && name != "vtk-fields";
}

std::string underscored(std::string s) {
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

py::dict fit_dict(const bedload::analysis::FitResult& f) {
  py::dict d;
  py::dict value, error;
  for (std::size_t i = 0; i < f.names.size(); ++i) {
    value[py::str(f.names[i])] = f.value[static_cast<Eigen::Index>(i)];
    error[py::str(f.names[i])] = f.standard_error[static_cast<Eigen::Index>(i)];
  }
  d["value"] = value;
  d["standard_error"] = error;
  py::array_t<double> cov({f.covariance.rows(), f.covariance.cols()});
  for (Eigen::Index i = 0; i < f.covariance.rows(); ++i)
    for (Eigen::Index j = 0; j < f.covariance.cols(); ++j)
      cov.mutable_at(i, j) = f.covariance(i, j);
  d["covariance"] = cov;
  d["chi_square"] = f.chi_square;
  d["reduced_chi_square"] = f.reduced_chi_square();
  d["residual_correlation"] = f.residual_correlation;
  d["points"] = f.points;
  d["weighted"] = f.weighted;
  d["iterations"] = f.iterations;
  return d;
}

// A run's time averages: the grains' profiles and the fluid column's (Simulation::
// fluid_profile(), three blocks per slab), over one window.
struct RunAverage {
  bedload::averaging::TimeAverage grains;
  bedload::averaging::BatchMeans fluid;
};

py::dict fluid_dict(const std::vector<double>& f, std::size_t n) {
  py::dict d;
  const char* names[] = {"u", "viscous_stress", "reynolds_stress"};
  for (std::size_t b = 0; b < 3; ++b) {
    d[names[b]] =
        array_of(std::vector<double>(f.begin() + static_cast<std::ptrdiff_t>(b * n),
                                     f.begin() + static_cast<std::ptrdiff_t>((b + 1) * n)));
  }
  return d;
}

// The rheometer's analysis of \p a (rheometer_run.hpp's for profiles.csv, on the same input).
py::dict rheology_dict(const RunAverage& a, const SimulationHandle& s, double shear_rate_window,
                       double min_inertial_number) {
  const auto mean = bedload_report::mean_profiles(s.grid(), a.grains.result(), a.fluid.mean());
  auto settings = s.rheology_settings();
  settings.derivative_half_width = shear_rate_window * s.config().diameter;  // as the rheometer
  const auto rheo = bedload::analysis::analyse(mean, settings);
  const auto dense = bedload::analysis::dense_points(mean, rheo, min_inertial_number);
  py::dict d;
  d["z"] = array_of(mean.z);
  d["shear_rate"] = array_of(rheo.shear_rate);
  d["shear_rate_se"] = array_of(rheo.shear_rate_se);
  d["inertial_number"] = array_of(rheo.inertial_number);
  d["inertial_number_se"] = array_of(rheo.inertial_number_se);
  d["friction"] = array_of(rheo.friction);
  d["friction_se"] = array_of(rheo.friction_se);
  d["weight"] = array_of(rheo.weight);
  d["residual"] = array_of(rheo.residual);
  std::vector<double> part(rheo.part.size());
  for (std::size_t k = 0; k < part.size(); ++k)
    part[k] = static_cast<double>(rheo.part[k]);
  d["part"] = array_of(part);
  d["shields"] = rheo.shields;
  d["bed_shear_stress"] = rheo.bed_shear_stress;
  d["max_relative_residual"] = rheo.max_relative_residual;
  std::vector<double> di, dmu, dphi;
  for (const auto& p : dense) {
    di.push_back(p.inertial_number);
    dmu.push_back(p.friction);
    dphi.push_back(p.phi);
  }
  py::dict points;
  points["inertial_number"] = array_of(di);
  points["friction"] = array_of(dmu);
  points["phi"] = array_of(dphi);
  d["dense"] = points;
  // Three parameters need more than three points; a failed fit is None, with the reason.
  for (const auto& [key, friction] : {std::pair{"mu_fit", true}, std::pair{"phi_fit", false}}) {
    try {
      d[key] = fit_dict(friction ? bedload::analysis::fit_mu_of_i(dense)
                                 : bedload::analysis::fit_phi_of_i(dense));
    } catch (const bedload::Error& e) {
      d[key] = py::none();
      d[(std::string(key) + "_error").c_str()] = e.what();
    }
  }
  return d;
}

// Points of a fit from numpy arrays: x, y and optional standard errors of y.
std::vector<bedload::analysis::RheologyPoint> points_of(
    const std::vector<double>& i, const std::vector<double>& y,
    const std::optional<std::vector<double>>& se, bool friction) {
  if (y.size() != i.size() || (se && se->size() != i.size())) {
    throw bedload::ParameterError(
        friction ? "friction" : "phi", std::to_string(y.size()) + " values",
        "one per inertial number (" + std::to_string(i.size()) + "), and as many standard errors");
  }
  std::vector<bedload::analysis::RheologyPoint> points(i.size());
  for (std::size_t k = 0; k < i.size(); ++k) {
    points[k].inertial_number = i[k];
    (friction ? points[k].friction : points[k].phi) = y[k];
    if (se) (friction ? points[k].friction_se : points[k].phi_se) = (*se)[k];
  }
  return points;
}

// The Python words of a rheometer flag's value.
std::string flag_text(const py::handle& v) {
  if (py::isinstance<py::float_>(v)) {
    return py::str(py::module_::import("builtins").attr("repr")(v)).cast<std::string>();
  }
  return py::str(v).cast<std::string>();
}

}  // namespace

PYBIND11_MODULE(bedload, m) {
  m.doc() =
      "bedload: DEM bedload transport two-way coupled to a 1D turbulent fluid, and the "
      "granular rheology mu(I), phi(I) it measures (docs/python.md).";
  m.attr("__version__") = bedload::version_string;

  static py::exception<bedload::WatchdogError> watchdog(m, "WatchdogError", PyExc_RuntimeError);
  static py::exception<int> rheometer_error(m, "RheometerError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const bedload::ParameterError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const bedload::WatchdogError& e) {
      watchdog(e.what());
    } catch (const bedload::Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });

  m.def("set_threads", &bedload::parallel::set_thread_count, py::arg("threads"),
        "Threads of the DEM step (OpenMP); a run gives the same bits on any count.");
  m.def("threads", &bedload::parallel::thread_count, "Threads of the DEM step.");

  // SimulationConfig: every numeric field by its C++ name (SI units), the enumerations by the
  // rheometer's flag names and words.
  py::class_<SimulationConfig> config(m, "SimulationConfig",
                                      "The parameters of a run (SI units), as "
                                      "bedload::SimulationConfig; keyword arguments set fields.");
  config.def(py::init([](const py::kwargs& kw) {
               py::object c = py::cast(SimulationConfig{});
               for (const auto& [key, value] : kw) {
                 const auto name = key.cast<std::string>();
                 if (name.rfind("__", 0) == 0 || !py::hasattr(c, key)) {
                   throw py::type_error("SimulationConfig: no parameter '" + name + "'");
                 }
                 c.attr(key) = value;
               }
               return c.cast<SimulationConfig>();
             }),
             "SimulationConfig(**fields): the defaults (the paper's bed), then each field "
             "given; an unknown name raises TypeError.");
#define BEDLOAD_FIELD(name) config.def_readwrite(#name, &SimulationConfig::name)
  BEDLOAD_FIELD(diameter);
  BEDLOAD_FIELD(particle_density);
  BEDLOAD_FIELD(restitution);
  BEDLOAD_FIELD(friction);
  BEDLOAD_FIELD(tangential_stiffness_ratio);
  BEDLOAD_FIELD(normal_stiffness);
  BEDLOAD_FIELD(effective_modulus);
  BEDLOAD_FIELD(lubrication_roughness);
  BEDLOAD_FIELD(lubrication_range);
  BEDLOAD_FIELD(critical_stokes);
  BEDLOAD_FIELD(stokes_decay);
  BEDLOAD_FIELD(layers);
  BEDLOAD_FIELD(mobile_grains);
  BEDLOAD_FIELD(size_min);
  BEDLOAD_FIELD(size_max);
  BEDLOAD_FIELD(size_sigma);
  BEDLOAD_FIELD(phi_max);
  BEDLOAD_FIELD(mixing_phi_max);
  BEDLOAD_FIELD(kappa);
  BEDLOAD_FIELD(kernel_width);
  BEDLOAD_FIELD(drag_inertial);
  BEDLOAD_FIELD(drag_viscous);
  BEDLOAD_FIELD(drag_exponent);
  BEDLOAD_FIELD(length_x);
  BEDLOAD_FIELD(length_y);
  BEDLOAD_FIELD(fluctuation_lifetime);
  BEDLOAD_FIELD(fluctuation_streamwise);
  BEDLOAD_FIELD(fluctuation_normal);
  BEDLOAD_FIELD(fluctuation_spanwise);
  BEDLOAD_FIELD(fluctuation_bed_fraction);
  BEDLOAD_FIELD(roughness);
  BEDLOAD_FIELD(seed);
  BEDLOAD_FIELD(water_depth);
  BEDLOAD_FIELD(slope);
  BEDLOAD_FIELD(gravity);
  BEDLOAD_FIELD(dz);
  BEDLOAD_FIELD(coupling_period);
  BEDLOAD_FIELD(time_step);
  BEDLOAD_FIELD(steps_per_contact);
  BEDLOAD_FIELD(skin);
  BEDLOAD_FIELD(fluid_time_step);
  BEDLOAD_FIELD(sort_interval);
  BEDLOAD_FIELD(drag_spread_interval);
#undef BEDLOAD_FIELD
  config.def_property(
      "fluid_density", [](const SimulationConfig& c) { return c.fluid.density; },
      [](SimulationConfig& c, double v) { c.fluid.density = v; });
  config.def_property(
      "viscosity", [](const SimulationConfig& c) { return c.fluid.kinematic_viscosity; },
      [](SimulationConfig& c, double v) { c.fluid.kinematic_viscosity = v; });
  for (const auto& flag : bedload_rheometer::choice_flags()) {
    if (!configures_the_simulation(flag)) continue;
    const bedload_rheometer::ChoiceFlag* f = &flag;
    const std::string name = underscored(flag.name);
    config.def_property(
        name.c_str(),
        [f](const SimulationConfig& c) { return f->get(c, bedload_rheometer::Protocol{}); },
        [f, name](SimulationConfig& c, const std::string& v) {
          if (std::find(f->choices.begin(), f->choices.end(), v) == f->choices.end()) {
            std::string allowed;
            for (const auto& k : f->choices)
              allowed += (allowed.empty() ? "" : ", ") + k;
            throw bedload::ParameterError(name, v, "one of " + allowed);
          }
          bedload_rheometer::Protocol p;
          f->set(c, p, v);
        },
        flag.help);
  }
  config.def_property(
      "grain_classes",
      [](const SimulationConfig& c) {
        py::list out;
        for (const auto& g : c.grain_classes) {
          if (g.diameter <= 0.0) break;
          py::dict d;
          d["diameter"] = g.diameter;
          d["layers"] = g.layers;
          d["share"] = g.share;
          d["placement"] = g.placement == bedload::dem::Placement::top ? "top" : "mixed";
          out.append(d);
        }
        return out;
      },
      [](SimulationConfig& c, const py::list& classes) {
        if (classes.size() > c.grain_classes.size()) {
          throw bedload::ParameterError("grain_classes",
                                        std::to_string(classes.size()) + " classes",
                                        "at most " + std::to_string(c.grain_classes.size()));
        }
        c.grain_classes = {};
        std::size_t k = 0;
        for (const auto& item : classes) {
          const auto d = item.cast<py::dict>();
          for (const auto& [key, value] : d) {
            const auto name = key.cast<std::string>();
            if (name != "diameter" && name != "layers" && name != "share" && name != "placement")
              throw py::type_error("grain_classes: no field '" + name + "'");
          }
          auto& g = c.grain_classes[k++];
          g.diameter = d.contains("diameter") ? d["diameter"].cast<double>() : 0.0;
          g.layers = d.contains("layers") ? d["layers"].cast<double>() : 0.0;
          g.share = d.contains("share") ? d["share"].cast<double>() : 0.0;
          const std::string placement =
              d.contains("placement") ? d["placement"].cast<std::string>() : "mixed";
          if (placement != "mixed" && placement != "top")
            throw bedload::ParameterError("grain_classes placement", placement, "mixed or top");
          g.placement =
              placement == "top" ? bedload::dem::Placement::top : bedload::dem::Placement::mixed;
        }
      },
      "The size classes of the mobile grains: a list of at most 8 dicts {'diameter' (m), "
      "'layers' (of its own diameter) or 'share' (of the volume), 'placement': 'mixed' or "
      "'top'}; empty: one size, `diameter`.");
  config.def("validate", &SimulationConfig::validate,
             "Raise ValueError, naming the parameter, if the configuration cannot run.");
  config.def(
      "fields",
      [](const SimulationConfig& c) {
        py::dict d;
        c.for_each_field([&](const char* name, auto value) { d[name] = value; });
        return d;
      },
      "Every field by its checkpoint name, the enumerations as integers.");
  config.def("__repr__", [](const SimulationConfig& c) {
    return "SimulationConfig(diameter=" + std::to_string(c.diameter) +
           ", slope=" + std::to_string(c.slope) + ", water_depth=" + std::to_string(c.water_depth) +
           ", layers=" + std::to_string(c.layers) + ", seed=" + std::to_string(c.seed) + ", ...)";
  });
  m.def(
      "preset",
      [](const std::string& name) {
        SimulationConfig c;
        bedload_rheometer::Protocol p;
        bedload_rheometer::apply_preset(name, c, p);
        if (bedload_rheometer::flume_preset(name))
          c.mobile_grains = bedload_rheometer::flume_grains(c);
        return c;
      },
      py::arg("name"),
      "The configuration of a bedload_rheometer preset (quick, paper-theta-0.5, ...).");

  // Simulation.
  py::class_<SimulationHandle> sim(m, "Simulation",
                                   "One coupled run of the compiled model its configuration "
                                   "needs (the paper's, hertz, film, stokes or selectable).");
  sim.def(py::init([](const SimulationConfig& c) { return bedload_python::make_simulation(c); }),
          py::arg("config"));
  sim.def_static("load", &bedload_python::load_simulation, py::arg("path"),
                 "The run saved in a checkpoint (save_checkpoint(), or bedload_rheometer's).");
  sim.def_property_readonly("model", &SimulationHandle::model);
  sim.def_property_readonly("config", &SimulationHandle::config, "A copy of the configuration.");
  sim.def_property_readonly("time", &SimulationHandle::time, "Simulated time, s.");
  sim.def_property_readonly("time_step", &SimulationHandle::time_step, "DEM step, s.");
  sim.def_property_readonly("transport_rate", &SimulationHandle::transport_rate,
                            "Dimensionless transport rate q*.");
  sim.def_property_readonly("shields_number", &SimulationHandle::shields_number,
                            "Shields number of the current state (Eq. 12).");
  sim.def_property_readonly("particle_steps", &SimulationHandle::particle_steps);
  sim.def(
      "deposit",
      [](SimulationHandle& s) {
        bedload::dem::DepositionReport r;
        {
          py::gil_scoped_release release;
          r = s.deposit();
        }
        py::dict d;
        d["damped_time"] = r.damped_time;
        d["undamped_time"] = r.undamped_time;
        d["final_kinetic_energy"] = r.final_kinetic_energy;
        return d;
      },
      "Let the grains settle in still water (Simulation::deposit).");
  sim.def(
      "advance_period",
      [](SimulationHandle& s, std::size_t samples) {
        py::gil_scoped_release release;
        s.advance_period(samples);
      },
      py::arg("samples") = 0,
      "One coupling period; with samples > 0, that many recorded samples (samples()).");
  sim.def(
      "run",
      [](SimulationHandle& s, double duration, const py::object& observer, std::size_t samples) {
        const py::object self = py::cast(&s, py::return_value_policy::reference);
        const double end = s.time() + duration;
        const double half = 0.5 * s.config().coupling_period;
        int periods = 0;
        while (s.time() + half < end) {
          {
            py::gil_scoped_release release;
            s.advance_period(samples);
          }
          ++periods;
          if (!observer.is_none()) observer(self);
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        }
        return periods;
      },
      py::arg("duration"), py::arg("observer") = py::none(), py::arg("samples") = 0,
      "Advance duration (s) in whole coupling periods, calling observer(sim) after each "
      "(the C++ steps run without the GIL). An exception in the observer stops the run "
      "after that period and propagates. Returns the periods run.");
  sim.def("save_checkpoint", &SimulationHandle::save_checkpoint, py::arg("path"));
  sim.def(
      "set_flow",
      [](SimulationHandle& s, double slope, std::optional<double> water_depth) {
        s.set_flow(slope, water_depth.value_or(s.config().water_depth));
      },
      py::arg("slope"), py::arg("water_depth") = py::none(),
      "Change the slope (rad) and the water depth (in d above the mobile layers) between two "
      "periods; the grains keep their state.");
  sim.def_property_readonly(
      "grains",
      [](py::object self) {
        auto& s = self.cast<SimulationHandle&>();
        auto& g = s.grains();
        py::dict d;
        const char* names[][3] = {
            {"x", "y", "z"}, {"vx", "vy", "vz"}, {"wx", "wy", "wz"}, {"fx", "fy", "fz"}};
        bedload::dem::Vec3Array* arrays[] = {&g.position, &g.velocity, &g.angular_velocity,
                                             &g.force};
        for (int a = 0; a < 4; ++a) {
          const bool writeable = a == 1 || a == 2;  // velocities: the next step integrates them
          d[names[a][0]] = view_of(arrays[a]->x, self, writeable);
          d[names[a][1]] = view_of(arrays[a]->y, self, writeable);
          d[names[a][2]] = view_of(arrays[a]->z, self, writeable);
        }
        d["radius"] = view_of(g.radius, self, false);
        d["mass"] = view_of(g.mass, self, false);
        d["id"] = view_of(g.id, self, false);
        d["fixed"] = view_of(g.fixed, self, false);
        return py::module_::import("types").attr("SimpleNamespace")(**d);
      },
      "The grains as numpy views of the C++ arrays (no copy): x, y, z, vx..., wx..., fx..., "
      "radius, mass, id, fixed. Velocities are writeable; positions, forces and the rest are "
      "read-only. A spatial sort reorders every array alike: follow a grain by its id.");
  sim.def_property_readonly(
      "grain_drag",
      [](py::object self) {
        auto& s = self.cast<SimulationHandle&>();
        auto& v = const_cast<std::vector<double>&>(s.grain_drag());
        return view_of(v, self, false);
      },
      "Each grain's streamwise drag of the last period, N (a read-only view).");
  sim.def(
      "profile", [](const SimulationHandle& s) { return profile_dict(s.profile(), s.grid()); },
      "The depth profiles of the current state (copies): z, phi, velocity (n, 3), drag, "
      "stress tensors (n, 3, 3), pressure, shear_stress...");
  sim.def(
      "samples",
      [](const SimulationHandle& s) {
        py::list out;
        for (std::size_t k = 0; k < s.sample_count(); ++k)
          out.append(py::make_tuple(s.sample_time(k), profile_dict(s.sample_profile(k), s.grid())));
        return out;
      },
      "The (time, profile) samples recorded by the last advance_period(samples).");
  sim.def(
      "fluid_column",
      [](SimulationHandle& s) {
        const auto c = s.fluid_column();
        py::dict d;
        const char* names[] = {"z", "u", "phi", "nu_t", "reynolds_xz"};
        for (int k = 0; k < 5; ++k)
          d[names[k]] = array_of(c[static_cast<std::size_t>(k)]);
        return d;
      },
      "The fluid column per cell (copies): z, u, phi, nu_t, reynolds_xz.");

  // Time averages with standard errors, and the rheology read off them.
  py::class_<RunAverage> average(
      m, "ProfileAverage",
      "Time averages of a run's recorded samples (and of its fluid column, once per period) over "
      "[start, start + window), with batch-means standard errors; rheology() reads mu(I) and "
      "phi(I) off them as bedload_rheometer does.");
  average.def(
      py::init([](const SimulationHandle& s, double start, double window, std::size_t batches) {
        const std::size_t n = s.grid().size();
        return RunAverage{bedload::averaging::TimeAverage(n, start, window, batches),
                          bedload::averaging::BatchMeans(3 * n, start, window, batches)};
      }),
      py::arg("simulation"), py::arg("start"), py::arg("window"), py::arg("batches") = 10);
  average.def(
      "add_samples",
      [](RunAverage& a, const SimulationHandle& s) {
        for (std::size_t k = 0; k < s.sample_count(); ++k)
          a.grains.add(s.sample_time(k), s.sample_profile(k));
        // The fluid column as the period left it, at the time of its last sample.
        if (s.sample_count() > 0)
          a.fluid.add(s.sample_time(s.sample_count() - 1), s.fluid_profile());
        return s.sample_count();
      },
      py::arg("simulation"),
      "Add the samples of the simulation's last period (run it with samples >= 1) and "
      "its fluid column.");
  average.def_property_readonly("samples", [](const RunAverage& a) { return a.grains.samples(); });
  average.def(
      "result",
      [](const RunAverage& a, const SimulationHandle& s) {
        const auto r = a.grains.result();
        py::dict d;
        d["mean"] = profile_dict(r.mean, s.grid());
        d["standard_error"] = profile_dict(r.standard_error, s.grid());
        d["fluid"] = fluid_dict(a.fluid.mean(), s.grid().size());
        d["fluid_standard_error"] = fluid_dict(a.fluid.standard_error(), s.grid().size());
        d["samples"] = r.samples;
        d["batches"] = r.batches;
        return d;
      },
      py::arg("simulation"),
      "{'mean', 'standard_error': profiles; 'fluid', 'fluid_standard_error': u, "
      "viscous_stress, reynolds_stress per slab; 'samples', 'batches'}");
  average.def("rheology", &rheology_dict, py::arg("simulation"),
              py::arg("shear_rate_window") = 1.0 / 6.0, py::arg("min_inertial_number") = 1e-3,
              "The rheology of the averages (analysis::analyse, as bedload_rheometer): per slab "
              "shear_rate, inertial_number, friction (with _se), weight, residual, part (1 "
              "grain-, 2 fluid-dominated); shields, bed_shear_stress, max_relative_residual; "
              "the dense points and the fits of Eqs. 8-9 on them (None when too few). "
              "shear_rate_window: the regression's half-width, in d.");

  // The rheology fits.
  m.def(
      "fit_mu_of_i",
      [](const std::vector<double>& i, const std::vector<double>& mu,
         const std::optional<std::vector<double>>& se) {
        const auto points = points_of(i, mu, se, true);
        return fit_dict(bedload::analysis::fit_mu_of_i(points));
      },
      py::arg("inertial_number"), py::arg("friction"), py::arg("standard_error") = py::none(),
      "Fit Eq. 8, mu(I) = mu1 + (mu2 - mu1)/(I0/I + 1): value, standard_error, covariance...");
  m.def(
      "fit_phi_of_i",
      [](const std::vector<double>& i, const std::vector<double>& phi,
         const std::optional<std::vector<double>>& se) {
        const auto points = points_of(i, phi, se, false);
        return fit_dict(bedload::analysis::fit_phi_of_i(points));
      },
      py::arg("inertial_number"), py::arg("phi"), py::arg("standard_error") = py::none(),
      "Fit Eq. 9, phi(I) = phi_max/(1 + a I).");

  // The rheometer's protocol, in this process.
  py::module_ rheometer = m.def_submodule(
      "rheometer", "bedload_rheometer's protocol: deposit, spin-up, steady state, averages, fits.");
  rheometer.def(
      "run",
      [](const std::string& preset, const std::string& out, const py::kwargs& kw) {
        std::vector<std::string> args = {"bedload_rheometer", "--preset", preset, "--out", out};
        for (const auto& [key, value] : kw) {
          std::string dashed = key.cast<std::string>();
          std::replace(dashed.begin(), dashed.end(), '_', '-');
          if (py::isinstance<py::bool_>(value)) {
            if (value.cast<bool>()) args.push_back("--" + dashed);
          } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
            for (const auto& v : value) {
              args.push_back("--" + dashed);
              args.push_back(flag_text(v));
            }
          } else {
            args.push_back("--" + dashed);
            args.push_back(flag_text(value));
          }
        }
        std::vector<char*> argv;
        for (auto& a : args)
          argv.push_back(a.data());
        std::ostringstream text, err;
        int status = 0;
        {
          py::gil_scoped_release release;
          bedload_rheometer_run::stop_signal.store(0);
          auto* old_int = std::signal(SIGINT, bedload_rheometer_on_stop_signal);
          auto* old_term = std::signal(SIGTERM, bedload_rheometer_on_stop_signal);
          status = bedload_rheometer_run::run_rheometer(static_cast<int>(argv.size()), argv.data(),
                                                        text, err);
          std::signal(SIGINT, old_int);
          std::signal(SIGTERM, old_term);
        }
        py::print(text.str(), py::arg("end") = "");
        if (!err.str().empty())
          py::print(err.str(), py::arg("end") = "",
                    py::arg("file") = py::module_::import("sys").attr("stderr"));
        if (status == bedload_rheometer::exit_bad_input) throw py::value_error(err.str());
        if (status != 0) {
          PyErr_SetObject(rheometer_error.ptr(),
                          py::make_tuple(status, "bedload_rheometer ended with status " +
                                                     std::to_string(status) + ": " + err.str())
                              .ptr());
          throw py::error_already_set();
        }
        const py::object json = py::module_::import("json");
        const py::object open = py::module_::import("builtins").attr("open");
        return json.attr("load")(open(out + "/summary.json"));
      },
      py::arg("preset") = "quick", py::arg("out"),
      "Run bedload_rheometer's protocol in this process: each keyword is its flag "
      "(water_depth=5 is --water-depth 5, overwrite=True is --overwrite). Returns "
      "summary.json as a dict; bad input raises ValueError with the rheometer's message, "
      "any other failure RheometerError(status, message).");
  // The sweep of many rheometer cases: the bedload_sweep program (it runs each case as a
  // bedload_rheometer process, on local workers or one per job-array task).
  py::module_ sweep = m.def_submodule(
      "sweep", "bedload_sweep: studies of many rheometer cases from a JSON manifest.");
  sweep.attr("PROGRAM") = BEDLOAD_SWEEP_PROGRAM;
  sweep.attr("RheometerError") = m.attr("RheometerError");
  py::exec(R"py(
import csv, json, os, subprocess

def _program(program):
    path = program or os.environ.get("BEDLOAD_SWEEP") or PROGRAM
    if not os.path.exists(path):
        raise FileNotFoundError("bedload.sweep: no bedload_sweep at '%s' (give program= or set "
                                "BEDLOAD_SWEEP)" % path)
    return path

def _call(arguments, program):
    done = subprocess.run([_program(program)] + arguments, stderr=subprocess.PIPE, text=True)
    if done.stderr:
        import sys
        sys.stderr.write(done.stderr)
    if done.returncode == 2:
        raise ValueError(done.stderr.strip())
    if done.returncode != 0:
        raise RheometerError(done.returncode, "bedload_sweep ended with status %d: %s"
                             % (done.returncode, done.stderr.strip()[-2000:]))

def collect(manifest, program=None):
    """Write OUT/sweep.csv (bedload_sweep collect) and return its rows as dicts."""
    _call(["collect", str(manifest)], program)
    with open(manifest) as f:
        out = json.load(f).get("out", "sweep-output")
    if not os.path.isabs(out):
        out = os.path.join(os.path.dirname(os.path.abspath(manifest)), out)
    with open(os.path.join(out, "sweep.csv")) as f:
        return list(csv.DictReader(f))

def run(manifest, jobs=1, case=None, threads_per_case=None, program=None, rheometer=None):
    """Run the manifest's cases (all on `jobs` workers, or case `case` alone), skipping the
    finished ones and resuming the killed ones, then collect(): the table's rows as dicts.
    program: the bedload_sweep to run (default: $BEDLOAD_SWEEP, else the one built with this
    module); rheometer: the bedload_rheometer it starts (default: the one beside it)."""
    arguments = [str(manifest), "--jobs", str(jobs)]
    if case is not None:
        arguments += ["--case", str(case)]
    if threads_per_case is not None:
        arguments += ["--threads-per-case", str(threads_per_case)]
    if rheometer is not None:
        arguments += ["--program", str(rheometer)]
    _call(arguments, program)
    return collect(manifest, program)
)py",
           sweep.attr("__dict__"));
}
