// bedload_rheometer under mpirun / srun: the same protocol (deposition, spin-up, wait for a steady
// transport rate, averaging) and the same outputs, on a bed decomposed over the MPI ranks
// (mpi::DistributedSimulation). Every rank runs the protocol in step with the others (every value
// it decides on is the same on every rank); rank 0 alone prints and writes.
#include <mpi.h>

#include <bedload/mpi/communicator.hpp>
#include <bedload/mpi/distributed_simulation.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include "rheometer_mpi.hpp"
#include "rheometer_run.hpp"

namespace bedload_rheometer_mpi {
namespace {

using bedload::SimulationConfig;
namespace fs = std::filesystem;
namespace rh = bedload_rheometer;
namespace run = bedload_rheometer_run;

// SIGINT/SIGTERM as the ranks received it; the ranks agree on a stop at each period's end.
std::atomic<int> raw_signal{0};
extern "C" void on_signal(int s) {
  raw_signal.store(s);
}

// The world communicator the adapters share (set by run()), and the ranks along y (--ranks-y).
std::optional<bedload::mpi::Communicator> world;
int ranks_y = 1;

// The grain counts of the whole bed, as the protocol's summary reads them (size(),
// mobile_count()); the arrays stay empty (the flags that would read them are refused).
struct WholeBed : bedload::dem::ParticleStore {
  std::size_t total = 0, mobile = 0;
  [[nodiscard]] std::size_t size() const noexcept { return total; }
  [[nodiscard]] std::size_t mobile_count() const noexcept { return mobile; }
};

// The Simulation interface the protocol (bedload_rheometer_run::Rheometer) uses, on a
// DistributedSimulation. Collective calls happen in advance_period() and deposit() alone; the
// rest read values every rank holds alike.
template <class Model>
class Decomposed {
 public:
  using Inner = bedload::mpi::DistributedSimulation<Model>;
  using Law = typename Inner::ContactLawType;
  struct Sample {
    double time;
    bedload::averaging::Profile profile;
    std::vector<bedload::averaging::Profile> classes;
  };
  // What the protocol reads of the grains.
  struct Grains {
    const Decomposed* owner;
    [[nodiscard]] WholeBed& particles() const noexcept { return owner->m_bed; }
    [[nodiscard]] double time_step() const noexcept { return owner->m_sim.grains().time_step(); }
    [[nodiscard]] const Law& law() const noexcept { return owner->m_sim.grains().law(); }
    struct List {
      double s;
      [[nodiscard]] double skin() const noexcept { return s; }
    };
    [[nodiscard]] List neighbor_list() const noexcept { return {owner->m_sim.grains().skin()}; }
  };

  explicit Decomposed(const SimulationConfig& c)
      : m_sim(*world, c, ranks_y), m_classes(c.size_classes()), m_contacts(m_empty) {
    m_bed.total = m_sim.grains().total_count();
    m_bed.mobile = m_sim.grains().mobile_count();
    refresh();
  }

  [[nodiscard]] const SimulationConfig& config() const noexcept { return m_sim.config(); }
  [[nodiscard]] double time() const noexcept { return m_sim.time(); }
  [[nodiscard]] double shields_number() const { return m_sim.shields_number(); }
  [[nodiscard]] double transport_rate() const noexcept { return m_q; }
  [[nodiscard]] double particle_steps() const noexcept { return m_sim.particle_steps(); }
  [[nodiscard]] double drag_impulse_to_grains() const noexcept {
    return m_sim.drag_impulse_to_grains();
  }
  [[nodiscard]] double drag_impulse_from_fluid() const noexcept {
    return m_sim.drag_impulse_from_fluid();
  }
  [[nodiscard]] Grains grains() const noexcept { return {this}; }
  [[nodiscard]] const bedload::dem::SizeClasses& size_classes() const noexcept { return m_classes; }
  [[nodiscard]] double mixture_diameter() const noexcept { return m_sim.config().diameter; }
  [[nodiscard]] double transport_scale() const noexcept { return m_sim.transport_scale(); }
  [[nodiscard]] std::vector<double> class_transport_rates() const { return {m_q}; }
  [[nodiscard]] std::vector<double> class_centroids() const { return {0.0}; }
  [[nodiscard]] const std::vector<Sample>& samples() const noexcept { return m_samples; }
  [[nodiscard]] const bedload::averaging::SlabGrid& grid() const noexcept { return m_sim.grid(); }
  [[nodiscard]] const auto& column() const noexcept { return m_sim.column(); }
  [[nodiscard]] auto& column() noexcept { return m_sim.column(); }
  [[nodiscard]] bedload::analysis::RheologySettings rheology_settings() const {
    return m_sim.rheology_settings();
  }
  [[nodiscard]] std::vector<double> fluid_profile() const { return m_sim.fluid_profile(); }

  bedload::dem::DepositionReport deposit(const bedload::dem::DepositionParameters& how) {
    auto report = m_sim.deposit(how);
    refresh();
    return report;
  }
  void advance_period(std::size_t samples = 0) {
    m_sim.advance_period(samples);
    m_samples.clear();
    const double dt = m_sim.grains().time_step();
    const double period_start = m_sim.time() - m_sim.config().coupling_period;
    const std::size_t count = m_sim.samples().size();
    const auto steps = static_cast<std::size_t>(
        std::llround(m_sim.config().coupling_period / m_sim.grains().time_step()));
    const std::size_t every = samples > 0 ? std::max<std::size_t>(1, steps / samples) : 0;
    for (std::size_t k = 0; k < count; ++k) {
      // The recorded step k + 1 of `every` started at period_start + ((k + 1) every − 1) dt.
      const double t = period_start + static_cast<double>((k + 1) * every - 1) * dt;
      m_samples.push_back({t, m_sim.samples()[k], {}});
    }
    refresh();
    // A stop signal counts when any rank has it: all ranks then stop after the same period.
    if (world->any(raw_signal.load() != 0))
      run::stop_signal.store(raw_signal.load() != 0 ? raw_signal.load() : SIGTERM);
  }

  // What a decomposed run does not do yet; the flags that would need them are refused first.
  void record_contacts_at_period_end() noexcept {}
  [[nodiscard]] const bedload::averaging::ContactRecorder& contacts() const noexcept {
    return m_contacts;
  }
  [[nodiscard]] double contacts_time() const noexcept { return std::nan(""); }
  void spin_up_fluid(double) {
    throw bedload::ParameterError("deposition", "yade", "settle (in a decomposed run)");
  }
  void set_flow(double, double) {
    throw bedload::ParameterError("target_shields", "> 0", "0 (in a decomposed run)");
  }
  // Collective: the protocol's state (the same on every rank) is written by rank 0 and read by
  // every rank.
  template <class Extra>
  void save_checkpoint(const fs::path& path, Extra&& extra) const {
    m_sim.save_checkpoint(path, std::forward<Extra>(extra));
  }
  template <class Extra>
  void load_checkpoint(const fs::path& path, Extra&& extra) {
    m_sim.load_checkpoint(path, std::forward<Extra>(extra));
    m_samples.clear();
    refresh();
  }

 private:
  void refresh() { m_q = m_sim.transport_rate(); }  // collective

  Inner m_sim;
  bedload::dem::SizeClasses m_classes;
  bedload::dem::ParticleStore m_empty;
  bedload::averaging::ContactRecorder m_contacts;
  mutable WholeBed m_bed;
  std::vector<Sample> m_samples;
  double m_q = 0.0;
};

// The flags a decomposed run refuses, with why (ParameterError naming the parameter the
// rheometer maps to its flag).
void refuse_unsupported(const rh::Options& o) {
  using bedload::ParameterError;
  const auto& c = o.c;
  const auto& p = o.p;
  if (o.fork) throw ParameterError("fork", *o.fork, "none: a decomposed run does not fork yet");
  if (p.vtk_every > 0.0)
    throw ParameterError("vtk-every", bedload::detail::format_value(p.vtk_every),
                         "0 in a decomposed run");
  if (p.target_shields > 0.0) {
    throw ParameterError("shields", bedload::detail::format_value(p.target_shields),
                         "0 in a decomposed run");
  }
  if (p.deposition != "settle")
    throw ParameterError("deposition", p.deposition, "settle in a decomposed run");
  if (p.inject_nan_at >= 0.0)
    throw ParameterError("inject-nan-at", "set", "unset in a decomposed run");
  if (c.polydisperse())
    throw ParameterError("diameter-spread", "a mixture", "one size in a decomposed run");
  if (c.lubrication != bedload::contact::LubricationModel::none)
    throw ParameterError("lubrication", "film or stokes", "none in a decomposed run");
  if (bedload_rheometer::selectable(c)) {
    throw ParameterError("drag_choice", "a drag, mixing length or kernel other than the paper's",
                         "the paper's in a decomposed run");
  }
}

template <class Model>
int run_with(const rh::Options& o, const SimulationConfig& c) {
  const bool root = world->rank() == 0;
  ranks_y = o.p.ranks_y;
  using Sim = Decomposed<Model>;
  std::optional<run::Rheometer<Sim>> rheometer;
  try {
    rheometer.emplace(o, c);
    if (o.restart) rheometer->restart(*o.restart);
  } catch (const bedload::ParameterError& e) {  // thrown alike on every rank
    std::cerr << "bedload_rheometer: " << rh::describe(e, &o) << '\n';
    return rh::exit_bad_input;
  } catch (const bedload::Error& e) {  // a checkpoint refused, on every rank
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_bad_input;
  }
  run::Rheometer<Sim>& r = *rheometer;
  r.set_writes_outputs(root);
  const rh::Options& options = r.options();
  const fs::path out = options.p.out;
  const Sim& sim = r.sim();
  std::fprintf(stderr,
               "bedload_rheometer %s: %zu grains (%zu mobile) on %d ranks (%d x %d in x and y) x "
               "%d threads, seed %llu, dt %.3g s, %zu fluid cells\n",
               bedload::version_string, sim.grains().particles().size(),
               sim.grains().particles().mobile_count(), world->size(), world->size() / ranks_y,
               ranks_y, options.p.threads, static_cast<unsigned long long>(sim.config().seed),
               sim.grains().time_step(), sim.column().cells());
  // Every input accepted: the output directory, proven writable, and the command line (rank 0
  // writes; every rank learns whether it could, before any rank writes a checkpoint there).
  std::string output_failure;
  if (root) {
    try {
      run::prepare_output(out, options.overwrite && !options.restart, false);
      std::ofstream f(out / "command.txt", options.restart ? std::ios::app : std::ios::trunc);
      f << (options.restart ? "restart: " : "") << "mpirun -np " << world->size()
        << " bedload_rheometer " << options.command_line << "\n";
      if (!f) throw run::OutputError("cannot write '" + (out / "command.txt").string() + "'");
      run::publish(out, {{"summary.json", r.status_summary("running")}});
    } catch (const std::exception& e) {
      output_failure = e.what();
    }
  }
  if (world->any(!output_failure.empty())) {
    std::cerr << "bedload_rheometer: " << output_failure << '\n';
    return rh::exit_output;
  }
  try {
    if (!options.restart) r.deposit();
    const bool finished = r.run();
    if (finished && options.p.checkpoint_every > 0.0) r.save_final_checkpoint();
    const auto files = r.outputs(finished);
    if (root) run::publish(out, files);
    if (!finished) {
      std::fprintf(stderr,
                   "bedload_rheometer: stopped by signal %d at t = %.6g s; the outputs so far are "
                   "marked incomplete and %s holds the run: --restart it to continue (on any "
                   "number of ranks)\n",
                   run::stop_signal.load(), sim.time() - r.flow_start(),
                   (out / "checkpoint.bin").c_str());
      return rh::exit_interrupted;
    }
  } catch (const run::OutputError& e) {  // rank 0's alone: the others cannot be told
    bedload::mpi::abort_all(MPI_COMM_WORLD, e.what(), rh::exit_output);
  } catch (const fs::filesystem_error& e) {
    bedload::mpi::abort_all(MPI_COMM_WORLD, e.what(), rh::exit_output);
  } catch (const bedload::Error& e) {  // collective failures: the same on every rank
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    if (root) {
      try {
        run::publish(out, {{"summary.json", r.status_summary("failed")}});
      } catch (const std::exception&) {
      }
    }
    return rh::exit_failed;
  }
  return rh::exit_done;
}

}  // namespace

bool launched_by_mpi() noexcept {
  for (const char* name :
       {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_STEP_NUM_TASKS"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

int run(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  int status = 0;
  {
    world.emplace(MPI_COMM_WORLD);
    const bool root = world->rank() == 0;
    if (!root) {  // progress and messages from rank 0 alone
      if (std::freopen("/dev/null", "w", stderr) == nullptr) status = rh::exit_internal;
    }
    std::ostringstream quiet_out, quiet_err;
    auto parsed =
        rh::parse_options(argc, argv, root ? std::cout : quiet_out, root ? std::cerr : quiet_err);
    if (const int* s = std::get_if<int>(&parsed)) {
      status = *s;
    } else {
      const rh::Options& o = std::get<rh::Options>(parsed);
      status = bedload::mpi::run_guarded(
          MPI_COMM_WORLD,
          [&]() -> int {
            try {
              refuse_unsupported(o);
              // A restart's configuration is the checkpoint's (its head is the same for every
              // contact law).
              const SimulationConfig c =
                  o.restart
                      ? bedload::mpi::DistributedSimulation<bedload::PaperModel>::checkpoint_config(
                            *world, *o.restart)
                      : o.c;
              if (c.contact_model == bedload::contact::ContactModel::hertz_mindlin)
                return run_with<bedload::HertzMindlinModel>(o, c);
              return run_with<bedload::PaperModel>(o, c);
            } catch (const bedload::ParameterError& e) {  // the same on every rank
              std::cerr << "bedload_rheometer: " << rh::describe(e, &o) << '\n';
              return rh::exit_bad_input;
            } catch (const run::OutputError& e) {
              std::cerr << "bedload_rheometer: " << e.what() << '\n';
              return rh::exit_output;
            } catch (const bedload::Error& e) {  // a checkpoint that cannot be read, say
              std::cerr << "bedload_rheometer: " << e.what() << '\n';
              return rh::exit_bad_input;
            }
          },
          [](const std::exception& e) {
            return dynamic_cast<const bedload::StateError*>(&e) != nullptr ? rh::exit_failed
                                                                           : rh::exit_internal;
          });
    }
    world.reset();
  }
  MPI_Finalize();
  return status;
}

}  // namespace bedload_rheometer_mpi
