// A study of many bedload_rheometer runs, driven by a manifest (sweep_plan.hpp has its form):
//
//   bedload_sweep plan.json --jobs 4          every case, four at a time on this machine
//   bedload_sweep plan.json --case 3          case 3 alone (a Slurm array task, GNU parallel)
//   bedload_sweep plan.json --list            the cases, their state and command lines
//   bedload_sweep collect plan.json           OUT/sweep.csv: one row per case
//
// Each case runs as its own bedload_rheometer process (the one beside this program, or
// --program), into OUT/NAME, its messages into OUT/logs/NAME.log, with a checkpoint every
// checkpoint_every s. A finished case (its summary.json complete) is skipped; one killed is
// resumed from its checkpoint (--restart), or started again if it had none; a fork waits for
// its parent; a case another sweep is running (its OUT/logs/NAME.lock held) is left alone.
// Progress: one line per running case with its phase and ETA, and the sweep's. Exit status: 0 every
// case asked for finished; 2 bad manifest or flags (nothing run); 3 the logs or the table could not
// be written; 5 SIGINT/SIGTERM (passed to the running cases, which checkpoint: run the sweep again
// to resume); 6 a case failed (its status and log named); 7 --case K is a fork whose parent has not
// finished.
#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <thread>

#include "sweep_plan.hpp"

extern char** environ;

namespace {

using namespace bedload_sweep;

enum Exit : int {
  exit_done = 0,
  exit_internal = 1,
  exit_bad_input = 2,
  exit_output = 3,
  exit_interrupted = 5,
  exit_failed = 6,
  exit_waiting = 7
};

std::atomic<int> stop_signal{0};
extern "C" void on_stop(int s) {
  stop_signal.store(s);
}

// The last progress line ("[phase] t = ...") of a case's log, or "".
std::string last_progress(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line.front() == '[') last = line;
  return last;
}

double summary_wall_time(const fs::path& dir) {
  try {
    std::ifstream in(dir / "summary.json");
    return nlohmann::json::parse(in).value("wall_time", 0.0);
  } catch (const std::exception&) {
    return 0.0;
  }
}

struct Running {
  pid_t pid;
  std::size_t index;
  std::chrono::steady_clock::time_point start;
  int lock;  // the case's lock file, held (and inherited by the run) until it ends
};

// Take OUT/logs/NAME.lock for case \p c (flock, released when the sweep and the run it starts
// have both closed it, or died): a case that another sweep, or another array task, is running
// is not started twice. Returns the descriptor, or -1 if another holds it.
int lock_case(const Plan& plan, const Case& c) {
  const fs::path logs = plan.out / "logs";
  fs::create_directories(logs);
  const fs::path path = logs / (c.name + ".lock");
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) throw std::runtime_error("cannot open the lock '" + path.string() + "'");
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Start case \p c: bedload_rheometer with case_command(), stdout and stderr into its log.
pid_t start(const Plan& plan, const Case& c, const std::string& program, int threads) {
  const fs::path logs = plan.out / "logs";
  fs::create_directories(logs);
  const fs::path log = logs / (c.name + ".log");
  std::vector<std::string> args = {program};
  for (auto& a : case_command(plan, c, threads))
    args.push_back(a);
  {
    std::ofstream f(log, std::ios::app);
    f << "bedload_sweep: case " << c.index << ":";
    for (std::size_t k = 1; k < args.size(); ++k)
      f << ' ' << rh::detail::quoted(args[k]);
    f << '\n';
    if (!f) throw std::runtime_error("cannot write the log '" + log.string() + "'");
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw std::runtime_error("cannot start '" + program + "': " + std::strerror(rc));
  }
  return pid;
}

// Run \p wanted (indices into the plan), \p jobs at a time; returns the exit status.
int run_cases(const Plan& plan, const std::vector<std::size_t>& wanted, int jobs, int threads,
              const std::string& program, double progress_every) {
  std::vector<std::size_t> pending;
  std::size_t finished_before = 0;
  for (std::size_t k : wanted) {
    if (case_state(plan, plan.cases[k]) == CaseState::finished) {
      std::fprintf(stderr, "case %zu (%s): finished before, skipped\n", k,
                   plan.cases[k].name.c_str());
      ++finished_before;
    } else {
      pending.push_back(k);
    }
  }
  std::map<std::string, std::size_t> by_name;
  for (const auto& c : plan.cases)
    by_name[c.name] = c.index;
  std::vector<Running> running;
  std::vector<std::string> failures;
  std::set<std::size_t> failed;
  double finished_wall = 0.0;
  std::size_t finished_now = 0;
  auto last_report = std::chrono::steady_clock::now();
  const auto t0 = last_report;
  bool forwarded = false;
  while (!pending.empty() || !running.empty()) {
    if (stop_signal.load() != 0 && !forwarded) {
      for (const auto& r : running)
        kill(r.pid, SIGTERM);
      forwarded = true;
      pending.clear();
    }
    // Start what is ready: a fork once its parent finished; a fork of a failed case fails.
    for (auto it = pending.begin();
         it != pending.end() && static_cast<int>(running.size()) < jobs;) {
      const Case& c = plan.cases[*it];
      if (c.fork) {
        const std::size_t parent = by_name.at(*c.fork);
        if (failed.count(parent)) {
          failures.push_back("case " + std::to_string(c.index) + " (" + c.name + "): its parent '" +
                             *c.fork + "' failed");
          failed.insert(c.index);
          it = pending.erase(it);
          continue;
        }
        if (case_state(plan, plan.cases[parent]) != CaseState::finished) {
          const bool coming = std::find(pending.begin(), pending.end(), parent) != pending.end() ||
                              std::any_of(running.begin(), running.end(),
                                          [&](const Running& r) { return r.index == parent; });
          if (!coming) {
            failures.push_back("case " + std::to_string(c.index) + " (" + c.name +
                               "): its parent '" + *c.fork + "' is not finished");
            failed.insert(c.index);
            it = pending.erase(it);
          } else {
            ++it;
          }
          continue;
        }
      }
      const int lock = lock_case(plan, c);
      if (lock < 0) {
        failures.push_back("case " + std::to_string(c.index) + " (" + c.name +
                           "): running elsewhere (another sweep holds " +
                           (plan.out / "logs" / (c.name + ".lock")).string() + "); not started");
        failed.insert(c.index);
        it = pending.erase(it);
        continue;
      }
      std::fprintf(
          stderr, "case %zu (%s): %s\n", c.index, c.name.c_str(),
          case_state(plan, c) == CaseState::resumable ? "resumed from its checkpoint" : "started");
      running.push_back(
          {start(plan, c, program, threads), c.index, std::chrono::steady_clock::now(), lock});
      it = pending.erase(it);
    }
    // Reap what ended.
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t done = waitpid(it->pid, &status, WNOHANG);
      if (done == 0) {
        ++it;
        continue;
      }
      const Case& c = plan.cases[it->index];
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      const fs::path log = plan.out / "logs" / (c.name + ".log");
      if (code == 0 && case_state(plan, c) == CaseState::finished) {
        ++finished_now;
        finished_wall += summary_wall_time(case_dir(plan, c));
        std::fprintf(stderr, "case %zu (%s): finished\n", c.index, c.name.c_str());
      } else if (code == 5) {
        std::fprintf(stderr, "case %zu (%s): interrupted, checkpointed (run again to resume)\n",
                     c.index, c.name.c_str());
      } else {
        failures.push_back("case " + std::to_string(c.index) + " (" + c.name + "): exit status " +
                           std::to_string(code) + "; see " + log.string());
        failed.insert(c.index);
      }
      ::close(it->lock);
      it = running.erase(it);
    }
    const auto now = std::chrono::steady_clock::now();
    if (!running.empty() &&
        std::chrono::duration<double>(now - last_report).count() >= progress_every) {
      last_report = now;
      const double mean =
          finished_now > 0 ? finished_wall / static_cast<double>(finished_now) : 0.0;
      const std::size_t total = wanted.size();
      std::fprintf(stderr, "sweep: %zu of %zu finished, %zu running, %zu waiting, %.0f s",
                   finished_before + finished_now, total, running.size(), pending.size(),
                   std::chrono::duration<double>(now - t0).count());
      if (mean > 0.0)
        std::fprintf(stderr, ", ETA about %.0f s",
                     mean * static_cast<double>(pending.size() + running.size()) /
                         static_cast<double>(std::max(1, jobs)));
      std::fprintf(stderr, "\n");
      for (const auto& r : running) {
        const Case& c = plan.cases[r.index];
        std::fprintf(stderr, "  case %zu (%s): %s\n", c.index, c.name.c_str(),
                     last_progress(plan.out / "logs" / (c.name + ".log")).c_str());
      }
    }
    if (!running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  for (const auto& f : failures)
    std::fprintf(stderr, "bedload_sweep: %s\n", f.c_str());
  if (stop_signal.load() != 0) {
    std::fprintf(stderr, "bedload_sweep: stopped by signal %d; run it again to resume\n",
                 stop_signal.load());
    return exit_interrupted;
  }
  return failures.empty() ? exit_done : exit_failed;
}

// One value of \p j at the JSON pointer \p path, as CSV text ("" if absent).
std::string field(const nlohmann::json& j, const std::string& path) {
  const nlohmann::json::json_pointer p(path);
  if (!j.contains(p)) return "";
  const auto& v = j.at(p);
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    char b[32];
    std::snprintf(b, sizeof b, "%.10g", v.get<double>());
    return b;
  }
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

std::string csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s)
    q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

// OUT/sweep.csv: one row per case, the values of the keys the sweep varies as the manifest gives
// them (given_KEY), then what its summary.json says.
int collect(const Plan& plan) {
  static const std::vector<std::pair<std::string, std::string>> columns = {
      {"status", "/status"},
      {"seed", "/seed"},
      {"slope", "/parameters/slope"},
      {"water_depth_over_d", "/parameters/water_depth_over_d"},
      {"shields_requested", "/shields_requested"},
      {"shields", "/shields"},
      {"transport_rate", "/transport_rate"},
      {"transport_rate_standard_error", "/transport_rate_standard_error"},
      {"mu1", "/rheology/fits/mu_of_I/parameters/mu1/value"},
      {"mu1_se", "/rheology/fits/mu_of_I/parameters/mu1/standard_error"},
      {"mu2", "/rheology/fits/mu_of_I/parameters/mu2/value"},
      {"mu2_se", "/rheology/fits/mu_of_I/parameters/mu2/standard_error"},
      {"I0", "/rheology/fits/mu_of_I/parameters/I0/value"},
      {"I0_se", "/rheology/fits/mu_of_I/parameters/I0/standard_error"},
      {"phi_max", "/rheology/fits/phi_of_I/parameters/phi_max/value"},
      {"phi_max_se", "/rheology/fits/phi_of_I/parameters/phi_max/standard_error"},
      {"a", "/rheology/fits/phi_of_I/parameters/a/value"},
      {"a_se", "/rheology/fits/phi_of_I/parameters/a/standard_error"},
      {"fits_trusted", "/rheology/fits/trusted"},
      {"dense_points", "/rheology/fits/dense_points"},
      {"flow_time", "/flow_time"},
      {"wall_time", "/wall_time"}};
  std::string table = "case,name";
  for (const auto& k : plan.varied_keys)
    table += "," + csv("given_" + k);
  for (const auto& [name, path] : columns)
    table += "," + name;
  table += "\n";
  std::size_t done = 0;
  for (const auto& c : plan.cases) {
    nlohmann::json j = nlohmann::json::object();
    const fs::path summary = case_dir(plan, c) / "summary.json";
    if (fs::is_regular_file(summary)) {
      try {
        std::ifstream in(summary);
        j = nlohmann::json::parse(in);
      } catch (const std::exception&) {
        j = {{"status", "unreadable summary"}};
      }
    } else {
      j = {{"status", "not started"}};
    }
    done += j.value("complete", false) ? 1 : 0;
    table += std::to_string(c.index) + "," + csv(c.name);
    for (const auto& k : plan.varied_keys) {
      const auto v = c.varied.find(k);
      table += "," + csv(v == c.varied.end() ? "" : v->second);
    }
    for (const auto& [name, path] : columns)
      table += "," + csv(field(j, path));
    table += "\n";
  }
  const fs::path out = plan.out / "sweep.csv";
  const fs::path tmp = plan.out / "sweep.csv.tmp";
  fs::create_directories(plan.out);
  {
    std::ofstream f(tmp);
    f << table;
    f.close();
    if (!f) {
      std::fprintf(stderr, "bedload_sweep: cannot write '%s'\n", tmp.c_str());
      return exit_output;
    }
  }
  fs::rename(tmp, out);
  std::fprintf(stderr, "bedload_sweep: %zu cases (%zu finished) -> %s\n", plan.cases.size(), done,
               out.c_str());
  return exit_done;
}

// The bedload_rheometer beside this program.
std::string default_program(const char* argv0) {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) self = fs::absolute(argv0);
  return (self.parent_path() / "bedload_rheometer").string();
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  CLI::App app{
      "Run a study of bedload_rheometer cases from a manifest (JSON): the cases on local "
      "workers (--jobs), one case (--case, for job arrays), or collect their results in "
      "one table."};
  app.footer(
      "Exit status: 0 done; 1 internal error; 2 bad manifest or flags (nothing run); 3 an output "
      "could not be written; 5 interrupted by SIGINT/SIGTERM (cases checkpointed: run again to "
      "resume); 6 a case failed (named, with its log); 7 --case K is a fork whose parent has not "
      "finished.");
  app.set_version_flag("--version", std::string("bedload_sweep ") + bedload::version_string);
  std::string manifest;
  int jobs = 1;
  int threads = 0;
  std::optional<long long> one;
  bool list = false;
  double progress_every = 10.0;
  std::string program;
  app.add_option("manifest", manifest, "the sweep's manifest (JSON)")->required();
  app.add_option("--jobs", jobs, "cases run at once on this machine")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_option("--threads-per-case", threads,
                 "--threads of each case (0: the number of cores over --jobs)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--case", one,
                 "run case K alone (0-based, in the order of --list): one Slurm array task "
                 "(--array=0-N-1, K = $SLURM_ARRAY_TASK_ID) or GNU parallel job");
  app.add_flag("--list", list, "list the cases with their state and command line, run nothing");
  app.add_option("--progress-every", progress_every, "seconds between progress lines")
      ->check(CLI::Range(0.1, 1e6))
      ->capture_default_str();
  app.add_option("--program", program,
                 "the bedload_rheometer to run (default: the one beside "
                 "this program)");
  CLI::App* collect_cmd = app.add_subcommand(
      "collect",
      "write OUT/sweep.csv: every case's parameters, theta, q* with its error, the "
      "fitted rheology constants and the wall time");
  std::string collect_manifest;
  collect_cmd->add_option("manifest", collect_manifest, "the sweep's manifest (JSON)")->required();
  // "collect" comes first: the main app's manifest is then not required.
  if (argc > 1 && std::string(argv[1]) == "collect") app.get_option("manifest")->required(false);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return exit_bad_input;
  }
  try {
    if (collect_cmd->parsed()) return collect(read_plan(collect_manifest));
    const Plan plan = read_plan(manifest);
    if (list) {
      for (const auto& c : plan.cases) {
        static constexpr const char* states[] = {"fresh", "started", "resumable", "finished"};
        std::printf("%zu %s %s%s:", c.index, c.name.c_str(),
                    states[static_cast<int>(case_state(plan, c))],
                    c.fork ? (" fork of " + *c.fork).c_str() : "");
        for (const auto& a : case_command(plan, c, threads))
          std::printf(" %s", rh::detail::quoted(a).c_str());
        std::printf("\n");
      }
      return exit_done;
    }
    if (program.empty()) program = default_program(argv[0]);
    if (access(program.c_str(), X_OK) != 0) {
      std::fprintf(stderr, "bedload_sweep: --program: '%s' is not an executable\n",
                   program.c_str());
      return exit_bad_input;
    }
    std::vector<std::size_t> wanted;
    if (one) {
      if (*one < 0 || *one >= static_cast<long long>(plan.cases.size())) {
        std::fprintf(stderr,
                     "bedload_sweep: --case: %lld is not a case of this manifest (0 to %zu)\n",
                     *one, plan.cases.size() - 1);
        return exit_bad_input;
      }
      const Case& c = plan.cases[static_cast<std::size_t>(*one)];
      if (c.fork) {
        const auto parent = std::find_if(plan.cases.begin(), plan.cases.end(),
                                         [&](const Case& p) { return p.name == *c.fork; });
        if (case_state(plan, *parent) != CaseState::finished) {
          std::fprintf(stderr,
                       "bedload_sweep: case %zu (%s) forks from case %zu (%s), which has not "
                       "finished: run it first (with Slurm, --dependency=afterok on its task)\n",
                       c.index, c.name.c_str(), parent->index, parent->name.c_str());
          return exit_waiting;
        }
      }
      wanted.push_back(c.index);
      jobs = 1;
    } else {
      for (const auto& c : plan.cases)
        wanted.push_back(c.index);
    }
    if (threads == 0) {
      const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      threads = std::max(1, cores / jobs);
    }
    return run_cases(plan, wanted, jobs, threads, program, progress_every);
  } catch (const PlanError& e) {
    std::fprintf(stderr, "bedload_sweep: %s\n", e.what());
    return exit_bad_input;
  } catch (const fs::filesystem_error& e) {
    std::fprintf(stderr, "bedload_sweep: %s\n", e.what());
    return exit_output;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bedload_sweep: %s\n", e.what());
    return exit_output;
  }
}
