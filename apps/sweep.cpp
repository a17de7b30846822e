// shapestudy sweep FILE: the trials of a sweep (src/scene/sweep.h) handed out dynamically, kept
// as they finish, merged into one result and a CSV summary.
//
// Without MPI the trials run as local worker processes (`shapestudy run ...`, one per trial, at
// most `workers` at a time; a worker dies with the sweep). Under mpirun rank 0 hands the next
// trial to whichever rank asks (a slow trial no longer holds back a fixed share) and the other
// ranks run them. Either way each finished trial is OUT.parts/trial-NNN.h5 with its command in
// trial-NNN.spec; the same sweep again skips those whose spec matches and resumes the checkpoint of
// an interrupted one.
#include "app.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "io/h5file.h"
#include "scene/sweep.h"
#include "solver/threads.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

namespace app {

namespace {

constexpr int kTagReady = 11, kTagWork = 12;

std::string spec_text(const ss::SweepTrial& t) {
  std::string s;
  for (const auto& a : t.args) s += a + "\n";
  return s;
}

std::string spec_file(const std::string& parts, std::int64_t k) {
  char g[32];
  std::snprintf(g, sizeof g, "/trial-%03lld.spec", static_cast<long long>(k));
  return parts + g;
}

/// True when trial t finished in an earlier run of this sweep (its spec matches, its result reads).
bool already_done(const std::string& parts, const ss::SweepTrial& t) {
  const std::string part = part_file(parts, t.index), spec = spec_file(parts, t.index);
  if (!std::filesystem::exists(part) || !std::filesystem::exists(spec)) return false;
  try {
    if (ss::read_file(spec) != spec_text(t)) return false;
    ss::io::H5Reader in(part);
    return in.exists("/run");
  } catch (const ss::RuntimeError&) {
    return false;  // damaged: run it again
  }
}

struct Progress {
  std::size_t total = 0, done = 0, failed = 0, errors = 0, kept = 0;
  double busy_s = 0;  ///< wall time of the trials run in this sweep
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  void line(std::size_t running, int workers) const {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::size_t ran = done - kept;
    std::ostringstream s;
    s << "[sweep] " << done << "/" << total << " done";
    if (failed) s << " (" << failed << " failed)";
    if (errors) s << " (" << errors << " errors)";
    s << ", " << running << " running, " << static_cast<int>(el) << " s elapsed";
    if (ran > 0 && done < total) {
      const double per = busy_s / static_cast<double>(ran);
      const double eta = per * static_cast<double>(total - done) / std::max(1, workers);
      s << ", " << static_cast<int>(per) << " s per trial, ETA " << static_cast<int>(eta) << " s";
    }
    std::cout << s.str() << "\n" << std::flush;
  }
};

/// Exit status of a finished worker process: 0 done, 3 failed trial (written), else an error.
int run_local(const ss::SweepPlan& plan, const std::string& parts, std::deque<std::int64_t> queue,
              Progress& pr, bool quiet, char** argv) {
  const int workers = plan.workers > 0 ? plan.workers : std::max(1, ss::usable_cpus() / plan.threads);
  std::map<pid_t, std::pair<std::int64_t, std::chrono::steady_clock::time_point>> running;
  const pid_t parent = getpid();
  int code = 0;
  while (!queue.empty() || !running.empty()) {
    while (static_cast<int>(running.size()) < workers && !queue.empty()) {
      const std::int64_t k = queue.front();
      queue.pop_front();
      const ss::SweepTrial& t = plan.trials[static_cast<std::size_t>(k)];
      ss::write_file_atomic(spec_file(parts, k) + ".running", spec_text(t));
      std::vector<std::string> args = {"shapestudy", "run"};
      args.insert(args.end(), t.args.begin(), t.args.end());
      const std::string part = part_file(parts, k);
      args.insert(args.end(), {"--quiet", "--out", part, "--checkpoint", part + ".ckpt"});
      const std::string log = part + ".log";
      const pid_t pid = fork();
      if (pid < 0) throw ss::RuntimeError("cannot start a worker process: fork failed");
      if (pid == 0) {
        // The worker dies with the sweep (a kill of the sweep must not leave trials running).
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(120);
        std::FILE* f = std::freopen(log.c_str(), "w", stdout);
        if (f) dup2(fileno(stdout), 2);
        std::vector<char*> cargs;
        for (auto& a : args) cargs.push_back(a.data());
        cargs.push_back(nullptr);
        execv("/proc/self/exe", cargs.data());
        _exit(127);
      }
      (void)argv;
      running[pid] = {k, std::chrono::steady_clock::now()};
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) break;
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const std::int64_t k = it->second.first;
    pr.busy_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second.second).count();
    running.erase(it);
    const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    ++pr.done;
    const std::string part = part_file(parts, k);
    if ((rc == 0 || rc == kExitUnstable) && std::filesystem::exists(part)) {
      std::filesystem::rename(spec_file(parts, k) + ".running", spec_file(parts, k));
      if (rc == kExitUnstable) {
        ++pr.failed;
        code = std::max(code, kExitUnstable);
      }
    } else {
      ++pr.errors;
      code = 1;
      std::cerr << "shapestudy sweep: trial " << k << " ('" << plan.trials[static_cast<std::size_t>(k)].variation
                << "', seed " << plan.trials[static_cast<std::size_t>(k)].seed << ") exited " << rc
                << "; its output is in " << part << ".log\n";
    }
    if (!quiet || pr.done == pr.total) pr.line(running.size(), workers);
  }
  return code;
}

#ifdef SS_HAVE_MPI
int run_mpi(const ss::SweepPlan& plan, const std::string& parts, std::deque<std::int64_t> queue,
            Progress& pr, bool quiet) {
  const Ranks& R = g_ranks;
  int code = 0;
  if (R.rank == 0) {
    // Hand the next trial to whichever rank asks; -1 sends it home.
    int active = R.size - 1;
    while (active > 0) {
      int msg[2];
      MPI_Status st;
      MPI_Recv(msg, 2, MPI_INT, MPI_ANY_SOURCE, kTagReady, MPI_COMM_WORLD, &st);
      if (msg[0] >= 0) {
        ++pr.done;
        if (msg[1] == kExitUnstable) ++pr.failed;
        if (msg[1] != 0 && msg[1] != kExitUnstable) ++pr.errors;
        code = std::max(code, msg[1] == kExitUnstable ? kExitUnstable : msg[1] != 0 ? 1 : 0);
        if (!quiet || pr.done == pr.total) pr.line(0, R.size - 1);
      }
      int next = -1;
      if (!queue.empty()) {
        next = static_cast<int>(queue.front());
        queue.pop_front();
      } else {
        --active;
      }
      MPI_Send(&next, 1, MPI_INT, st.MPI_SOURCE, kTagWork, MPI_COMM_WORLD);
    }
    return code;
  }
  int msg[2] = {-1, 0};
  Options o;
  o.quiet = true;
  for (;;) {
    MPI_Send(msg, 2, MPI_INT, 0, kTagReady, MPI_COMM_WORLD);
    int k = -1;
    MPI_Recv(&k, 1, MPI_INT, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (k < 0) break;
    const ss::SweepTrial& t = plan.trials[static_cast<std::size_t>(k)];
    int rc = 0;
    try {
      const ss::CaseSetup ck = ss::resolve_case(t.overrides);
      TrialPlan p;
      p.index = k;
      p.result = part_file(parts, k);
      p.checkpoint = p.result + ".ckpt";
      const TrialOutcome out = run_trial(o, ck, p, plan.threads, false);
      rc = out.code;
      if (rc == 0 || rc == kExitUnstable) ss::write_file_atomic(spec_file(parts, k), spec_text(t));
    } catch (const std::exception& e) {
      std::cerr << "shapestudy sweep: trial " << k << " on rank " << R.rank << ": " << e.what() << "\n";
      rc = 1;
    }
    msg[0] = k;
    msg[1] = rc;
  }
  return 0;
}
#endif

void merge(const ss::SweepPlan& plan, const std::string& parts) {
  ss::io::H5Writer h(plan.out);
  std::ostringstream csv;
  csv << "trial,variation,seed,status,theta_deg,theta_body_deg,theta_top_deg,n_left,n_sunk,steps,"
         "sim_time_s,wall_time_s\n";
  for (const ss::SweepTrial& t : plan.trials) {
    const std::string part = part_file(parts, t.index), g = trial_group(t.index);
    h.copy_from(part, "/", g);
    std::string sets;
    for (const auto& st : t.sets) sets += (sets.empty() ? "" : "\n") + st;
    h.attr(g, "variation", t.variation);
    h.attr(g, "variation_sets", sets);
    ss::io::H5Reader in(part);
    auto num = [&](const char* obj, const char* name) -> std::string {
      if (!in.exists(obj)) return "";
      std::ostringstream v;
      v.precision(10);
      v << in.attr_double(obj, name);
      return v.str();
    };
    std::string var = t.variation;
    if (var.find_first_of(",\"") != std::string::npos) var = "\"" + var + "\"";
    csv << t.index << "," << var << "," << t.seed << "," << in.attr_string("/run", "status") << ","
        << num("/measure/aor", "theta_deg") << "," << num("/measure/aor", "theta_body_deg") << ","
        << num("/measure/aor", "theta_top_deg") << "," << in.attr_int("/run", "n_left") << ","
        << in.attr_int("/run", "n_sunk") << "," << in.attr_int("/run", "steps") << ","
        << num("/run", "sim_time_s") << "," << num("/run", "wall_time_s") << "\n";
  }
  h.attr("/trials", "count", static_cast<std::int64_t>(plan.trials.size()));
  h.attr("/sweep", "file", plan.file);
  h.attr("/sweep", "sweep_toml", plan.text);
  std::string vars;
  for (const auto& v : plan.variations) vars += (vars.empty() ? "" : "\n") + v;
  h.attr("/sweep", "variations", vars);
  h.commit();
  ss::write_file_atomic(plan.csv, csv.str());
}

/// The seeds of --seeds ("N", "A-B", comma lists of them); each must be a seed of the sweep.
std::set<std::uint64_t> parse_seeds(const std::string& file, const ss::SweepPlan& plan,
                                    const std::vector<std::string>& args) {
  std::set<std::uint64_t> in_sweep;
  for (const auto& t : plan.trials) in_sweep.insert(t.seed);
  std::string listed;
  for (const auto s : in_sweep) listed += (listed.empty() ? "" : ", ") + std::to_string(s);
  const std::string allowed = "a seed N, a range A-B (A <= B) or a comma list of them, of this sweep's seeds: " + listed;
  auto number = [&](const std::string& item, const std::string& text) -> std::uint64_t {
    // Digits only (no sign, no space); stoull then fails only beyond 2^64.
    if (!text.empty() && text.find_first_not_of("0123456789") == std::string::npos) try {
        return std::stoull(text);
      } catch (const std::out_of_range&) {
      }
    throw ss::ConfigError(file, "--seeds", "'" + item + "'", allowed);
  };
  std::set<std::uint64_t> out;
  for (const auto& arg : args) {
    std::stringstream ss_(arg);
    std::string item;
    bool any = false;
    while (std::getline(ss_, item, ',')) {
      any = true;
      const auto dash = item.find('-');
      const std::uint64_t a = number(item, item.substr(0, dash));
      const std::uint64_t b = dash == std::string::npos ? a : number(item, item.substr(dash + 1));
      if (b < a) throw ss::ConfigError(file, "--seeds", "'" + item + "'", allowed);
      for (std::uint64_t s = a; s <= b; ++s) {
        if (!in_sweep.count(s))
          throw ss::ConfigError(file, "--seeds", "'" + item + "'", "seeds of this sweep: " + listed);
        out.insert(s);
        if (s == b) break;  // b may be the largest integer
      }
    }
    if (!any) throw ss::ConfigError(file, "--seeds", "''", allowed);
  }
  return out;
}

}  // namespace

int cmd_sweep(const std::string& file, int workers, bool quiet, bool dry_run,
              const std::vector<std::string>& only, const std::vector<std::string>& seeds,
              char** argv) {
  ss::SweepPlan plan = ss::read_sweep(file);
  if (workers > 0) plan.workers = workers;
  const std::set<std::uint64_t> seed_set = parse_seeds(file, plan, seeds);
  for (const auto& v : only)
    if (std::find(plan.variations.begin(), plan.variations.end(), v) == plan.variations.end()) {
      std::string names;
      for (const auto& n : plan.variations) names += (names.empty() ? "'" : ", '") + n + "'";
      throw ss::ConfigError(file, "--only", "'" + v + "'", "not a variation of this sweep; its variations: " + names);
    }
  auto selected = [&](const ss::SweepTrial& t) {
    return (only.empty() || std::find(only.begin(), only.end(), t.variation) != only.end()) &&
           (seed_set.empty() || seed_set.count(t.seed) > 0);
  };
  const Ranks& R = g_ranks;
  const std::string parts = plan.out + ".parts";
  if (dry_run) {
    // A finished trial whose command is unchanged is kept by a real run: say so, so that a user
    // sees before a long sweep which trials it would run.
    if (R.rank == 0)
      for (const auto& t : plan.trials) {
        std::cout << "trial " << t.index << " [" << t.variation << "]"
                  << (already_done(parts, t) ? " (done, kept)" : selected(t) ? "" : " (not selected)")
                  << " shapestudy run";
        for (const auto& a : t.args) std::cout << " '" << a << "'";
        std::cout << "\n";
      }
    return 0;
  }
  if (R.rank == 0) {
    check_sweep(plan);
    ss::check_writable(plan.out, 64 * 1024 * plan.trials.size(), "sweep.out", "merged result");
    ss::check_writable(plan.csv, 4096, "sweep.csv", "summary");
  }
  std::filesystem::create_directories(parts);
  R.barrier();
  Progress pr;
  pr.total = plan.trials.size();
  std::deque<std::int64_t> queue;
  std::size_t left_out = 0;  // trials --only or --seeds did not select, not done yet
  for (const auto& t : plan.trials) {
    if (already_done(parts, t)) {
      ++pr.done;
      ++pr.kept;
    } else if (selected(t)) {
      queue.push_back(t.index);
    } else {
      ++left_out;
    }
  }
  pr.total -= left_out;
  if (R.rank == 0) {
    std::cout << "sweep       " << plan.trials.size() << " trials (" << plan.variations.size()
              << " variations x " << plan.trials.size() / plan.variations.size() << " seeds)";
    if (pr.kept) std::cout << ", " << pr.kept << " done in an earlier run and kept";
    if (left_out) std::cout << ", " << left_out << " not selected by --only or --seeds left for later";
    std::cout << "; " << plan.threads << " thread(s) per trial\n" << std::flush;
  }
  int code = 0;
#ifdef SS_HAVE_MPI
  if (R.size > 1) code = run_mpi(plan, parts, queue, pr, quiet);
  else code = run_local(plan, parts, queue, pr, quiet, argv);
#else
  code = run_local(plan, parts, queue, pr, quiet, argv);
#endif
  code = R.max(code);
  R.barrier();
  if (R.rank != 0) return code;
  if (code == 1) {
    std::cout << "sweep       some trials did not run (see above); the finished ones are kept in "
              << parts << ": run the same sweep again\n";
    return 1;
  }
  if (left_out) {
    std::cout << "sweep       " << left_out << " trials not selected are still to run: "
              << "the finished ones are kept in " << parts
              << "; the same sweep without --only and --seeds runs the rest and merges\n";
    return code;
  }
  merge(plan, parts);
  std::filesystem::remove_all(parts);
  for (const auto& x : write_xdmf_files(plan.out, static_cast<std::int64_t>(plan.trials.size()), true))
    std::cout << "frames      " << x << "\n";
  std::cout << "result      " << plan.out << "\nsummary     " << plan.csv << "\n";
  return code;
}

}  // namespace app
