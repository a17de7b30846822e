// shapestudy: angle-of-repose studies of particle shape representations on one DEM solver.
//   shapestudy [run] [--case F] --shape clump --device II --seed 3 --out runs/x.h5
//   shapestudy info  [same options]      resolved case, pipeline, mass properties, time step
//   shapestudy report FILE.h5 --csv F    export the reference sphere centres (round-robin format)
#include "contact/pair_table.h"
#include "core/config.h"
#include "core/error.h"
#include "core/version.h"
#include "io/libversions.h"
#include "io/binary.h"
#include "io/results.h"
#include "io/frames.h"
#include "io/submission.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "app.h"
#include "contact/registry.h"
#include "solver/threads.h"

#include <CLI/CLI.hpp>
#include <omp.h>
#ifdef SS_HAVE_MPI
#include <mpi.h>
#endif

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace app {

void add_case_options(CLI::App& app, Options& o) {
  std::string shapes;
  for (const auto& r : ss::representations())
    shapes += std::string("\n    ") + r.name + ": " + r.summary;
  app.add_option("--case", o.co.case_path,
                 "Case file (TOML). Without it the built-in case of --device is used "
                 "(cases/device1.toml or cases/device2.toml).");
  app.add_option("--shape", o.co.shape, "Particle representation (run.shape):" + shapes);
  app.add_option("--device", o.co.device,
                 "TC105 device (run.device): I = plane-strain box, front panel lifted; "
                 "II = cylinder on a plate, wall lowered. Default: II.");
  app.add_option("--seed", o.co.seed, "Random seed for particle generation (run.seed).")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 62));
  app.add_option("--particles", o.co.particles,
                 "Number of particles (run.particles). Below the full count (2150 / 2700) every "
                 "device length is scaled by (N / N_full)^(1/3) so a pile still forms.")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{10000000}));
  app.add_flag("--no-scale", o.co.no_scale, "Keep the full device geometry with --particles.");
  app.add_option("--set", o.co.sets,
                 "Override any case value: --set key=value (TOML value), e.g. "
                 "--set contact.normal=hertz --set time.dt_fraction=0.1. Repeatable.");
  app.add_flag("--force", o.co.force, "Run even with a time step above the stable one.");
}

void print_setup(const ss::CaseSetup& c, std::ostream& os) {
  os << "case        " << c.case_source << "\n";
  os << "device      " << c.device << ", shape " << c.shape << ", seed " << c.seed << ", "
     << c.particles << " particles";
  if (c.scale != 1.0) os << " (device lengths scaled by " << c.scale << ")";
  os << "\n";
  const auto& t = c.tmpl;
  os << "particle    mass " << t.mass << " kg, volume " << t.volume * 1e9 << " mm^3, inertia ("
     << t.inertia.x() << ", " << t.inertia.y() << ", " << t.inertia.z() << ") kg m^2"
     << (t.isotropic ? " [isotropic]" : "") << "; " << t.elements.size() << " element(s); "
     << t.mass_method << "\n";
  if (t.reference_volume > 0) {
    const double dv = t.volume - t.reference_volume;
    os << "vs clump    volume " << (dv >= 0 ? "+" : "") << dv * 1e9 << " mm^3 ("
       << (dv >= 0 ? "+" : "") << 100.0 * dv / t.reference_volume << " %) against the clump's "
       << t.reference_volume * 1e9 << " mm^3"
       << (t.representation == "potential" ? " (shape.potential.match_clump_mass scales the density)" : "")
       << "\n";
  }
  os << "time step   dt = " << c.dt << " s = " << c.dt / c.ts.dt_cr << " dt_cr (dt_cr = sqrt(M/K_n) = "
     << c.ts.dt_cr << " s); stable limit " << c.ts.dt_stable << " s (m_eff = " << c.ts.m_eff
     << " kg = " << c.ts.m_eff / c.ts.mass << " M, " << c.ts.how << ")\n";
}

int cmd_info(Options& o) {
  ss::CaseSetup c = ss::resolve_case(o.co);
  std::cout << ss::code_version() << "\n" << ss::library_versions() << "\n\n";
  print_setup(c, std::cout);
  const auto& t = c.tmpl;
  std::cout << "bounding    radius " << t.bound_radius * 1e3 << " mm, largest lever arm "
            << t.lever_arm * 1e3 << " mm, mass tolerance " << t.mass_rel_tolerance << "\n";
  std::cout << "elements   ";
  for (const auto& e : t.elements)
    std::cout << " (" << e.local.x() * 1e3 << ", " << e.local.y() * 1e3 << ", " << e.local.z() * 1e3
              << ") mm r = " << e.radius * 1e3 << " mm;";
  std::cout << "\n";
  const auto& pp = c.phys.particle_particle;
  const auto& pw = c.phys.particle_wall;
  std::cout << "contact     " << c.phys.law.describe() << "\n";
  std::cout << "  particle-particle: k_n " << pp.kn << " N/m, k_t/k_n " << pp.kt_over_kn
            << ", mu " << pp.mu << ", e " << pp.restitution << " (zeta " << pp.zeta << ")\n";
  std::cout << "  particle-wall:     k_n " << pw.kn << " N/m, k_t/k_n " << pw.kt_over_kn
            << ", mu " << pw.mu << ", e " << pw.restitution << " (zeta " << pw.zeta << ")\n";
  std::cout << "  moduli (contact.normal = hertz reads them): E* " << pp.e_star << " Pa, G* "
            << pp.g_star << " Pa\n";
  ss::Trial trial(c);
  std::cout << "device      ";
  for (const auto& l : trial.device().describe()) std::cout << l << "\n";
  std::cout << "walls       " << trial.world().walls.size() << ":";
  for (const auto& w : trial.world().walls) std::cout << " " << w.name << ";";
  std::cout << "\nstages     ";
  for (const auto& s : trial.device().stages()) std::cout << " " << s.name << ";";
  std::cout << "\npipeline (one step):\n";
  int k = 1;
  for (const auto& s : trial.simulation().stages()) std::cout << "  " << k++ << ". " << s << "\n";
  if (!c.tmpl.details.empty()) std::cout << c.tmpl.representation << "   " << c.tmpl.details << "\n";
  ss::reset_kernel_counters();
  trial.simulation().refresh_forces();
  const auto counters = ss::read_kernel_counters();
  if (!counters.empty()) {
    std::cout << "kernel counters on the initial state:";
    for (const auto& [name, value] : counters) std::cout << " " << name << " " << value << ";";
    std::cout << "\n";
  }
  std::cout << "\nresolved case:\n" << c.cfg.resolved_toml() << "\n";
  return 0;
}

std::string default_out(const ss::CaseSetup& c) {
  std::ostringstream s;
  s << "runs/device" << c.device << "-" << c.shape << "-n" << c.particles << "-s" << c.seed << ".h5";
  return s.str();
}

Ranks g_ranks;



std::string trial_group(std::int64_t k) {
  char g[32];
  std::snprintf(g, sizeof g, "/trials/%03lld", static_cast<long long>(k));
  return g;
}

std::string part_file(const std::string& dir, std::int64_t k) {
  char g[32];
  std::snprintf(g, sizeof g, "/trial-%03lld.h5", static_cast<long long>(k));
  return dir + g;
}

/// The case stored in a result or checkpoint file ("" when it holds none).
std::string stored_case_of_checkpoint(const std::string& path) {
  ss::io::BinReader in(path);
  return in.str();
}

/// Refuses option combinations that would be ignored or lose work, before anything runs.
void check_options(const Options& o) {
  auto refuse = [](const std::string& opt, const std::string& why) {
    throw ss::ConfigError(opt, "", "", why);
  };
  if (!o.resume.empty()) {
    const auto& c = o.co;
    if (!c.case_path.empty() || !c.shape.empty() || !c.device.empty() || c.seed >= 0 ||
        c.particles >= 0 || c.no_scale || !c.sets.empty() || c.force)
      refuse("--resume", "takes the case from the checkpoint: --case, --shape, --device, --seed, "
                         "--particles, --no-scale, --set and --force cannot be combined with it");
    if (o.trials > 1)
      refuse("--resume", "resumes one trial; to resume a run of several trials, run the same "
                         "command again (finished trials are kept, the checkpoint is resumed)");
  }
  if (o.stop_after >= 0 && o.checkpoint.empty())
    refuse("--stop-after", "writes a checkpoint to resume from: give --checkpoint FILE");
  if (o.stop_after == 0) refuse("--stop-after", "must be a positive step count");
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}


TrialOutcome run_trial(const Options& o, const ss::CaseSetup& ck, const TrialPlan& p, int threads,
                       bool adaptive) {
  TrialOutcome out;
  const std::string case_text = ck.cfg.resolved_toml();
  ss::Trial trial(ck);
  ss::RunControl rc;
  rc.threads = threads;
  rc.adaptive_threads = adaptive;
  rc.progress = !o.quiet && g_ranks.size == 1;
  rc.checkpoint_path = p.checkpoint;
  rc.stop_after_steps = o.stop_after;
  rc.resume_path = p.resume;
  rc.frames_dir = p.result + ".frames";
  // The same command again resumes this trial's checkpoint (when it is this trial's).
  if (rc.resume_path.empty() && !p.checkpoint.empty() && std::filesystem::exists(p.checkpoint)) {
    if (stored_case_of_checkpoint(p.checkpoint) == case_text) {
      rc.resume_path = p.checkpoint;
      if (!o.quiet) std::cout << "trial " << p.index << ": resuming from " << p.checkpoint << "\n";
    }
  }
  bool complete = false;
  try {
    complete = trial.run(rc);
  } catch (const ss::UnstableError& e) {
    trial.mark_failed(e.what());
    out.code = kExitUnstable;
    complete = true;
  }
  if (!complete) {
    std::cout << "stopped at step " << trial.world().step << "; checkpoint " << rc.checkpoint_path
              << " (run the same command again, or --resume " << rc.checkpoint_path
              << ", to go on)\n";
    out.code = kExitStopped;
    return out;
  }
  out.record = trial.record();
  {
    ss::io::H5Writer h5(p.result);
    ss::io::write_trial(h5, p.root, out.record);
    h5.commit();
  }
  std::error_code ec;
  std::filesystem::remove_all(rc.frames_dir, ec);  // the frames are in the result now
  if (!p.checkpoint.empty()) std::filesystem::remove(p.checkpoint, ec);
  return out;
}

/// The XDMF file for ParaView beside a result whose trials hold frames: OUT.xdmf for one trial,
/// OUT.trialNNN.xdmf for each trial of several. Returns the files written.
std::vector<std::string> write_xdmf_files(const std::string& out, std::int64_t trials, bool many) {
  std::vector<std::string> files;
  const std::string stem = (std::filesystem::path(out).parent_path() /
                            std::filesystem::path(out).stem()).string();
  for (std::int64_t k = 0; k < (many ? trials : 1); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, ".trial%03lld.xdmf", static_cast<long long>(k));
    const std::string x = many ? stem + name : stem + ".xdmf";
    if (ss::io::write_xdmf_of_result(out, many ? trial_group(k) : "/", x)) files.push_back(x);
  }
  return files;
}

void print_outcome(const Options& o, const TrialOutcome& t, const ss::CaseSetup& ck, bool many,
                   std::int64_t k) {
  const ss::io::TrialRecord& r = t.record;
  if (o.quiet && !many && t.code == 0 && !o.profile) return;
  std::ostringstream line;
  line << "trial " << k << " seed " << r.seed;
  if (g_ranks.size > 1) line << " (rank " << g_ranks.rank << ")";
  line << ": ";
  if (t.kept) line << "[done in an earlier run, kept] ";
  if (r.status == "failed") {
    line << "FAILED (" << r.failure << ")\n";
  } else {
    if (r.has_aor)
      line << "AOR " << r.aor.theta_deg << " deg (from body centres " << r.aor_body.theta_deg
           << " deg)";
    else
      line << "no AOR";
    line << "; " << r.n_left << " left, " << r.n_sunk << " sunk of " << r.n_generated << "; "
         << r.steps << " steps, " << r.sim_time << " s simulated in " << r.wall_time_s << " s ("
         << static_cast<double>(r.steps) * static_cast<double>(ck.tmpl.elements.size()) *
                static_cast<double>(r.n_generated) / std::max(1e-9, r.wall_time_s)
         << " sphere-steps/s)\n";
    if (!r.warnings.empty()) line << "warnings:\n" << r.warnings;
  }
  if (!o.quiet || many || r.status == "failed") std::cout << line.str() << std::flush;
  if (o.profile && !t.kept)
    std::cout << ss::io::format_profile(r) << "  threads: " << r.thread_policy << "\n" << std::flush;
}

/// A part file from an earlier run of the same command: its record when it holds this trial.
bool kept_part(const std::string& file, const std::string& case_text, TrialOutcome& t) {
  if (!std::filesystem::exists(file)) return false;
  ss::io::H5Reader in(file);
  if (in.attr_string("/run", "case_toml") != case_text)
    throw ss::RuntimeError("'" + file + "' holds a trial of another run (its case differs): remove "
                           "it, or give another --out");
  t.kept = true;
  t.record.seed = in.attr_int("/run", "seed");
  t.record.status = in.attr_string("/run", "status");
  t.record.failure = in.attr_string("/run", "failure");
  t.record.has_aor = in.exists("/measure/aor");
  if (t.record.has_aor) {
    t.record.aor.theta_deg = in.attr_double("/measure/aor", "theta_deg");
    t.record.aor_body.theta_deg = in.attr_double("/measure/aor", "theta_body_deg");
  }
  t.record.n_left = in.attr_int("/run", "n_left");
  t.record.n_sunk = in.attr_int("/run", "n_sunk");
  t.record.n_generated = in.attr_int("/run", "n_generated");
  t.record.steps = in.attr_int("/run", "steps");
  t.record.sim_time = in.attr_double("/run", "sim_time_s");
  t.record.wall_time_s = in.attr_double("/run", "wall_time_s");
  t.code = t.record.status == "failed" ? kExitUnstable : 0;
  return true;
}

int cmd_run(Options& o) {
  check_options(o);
  // --threads N (or OMP_NUM_THREADS) fixes the count; by default the governor chooses between
  // one thread and every CPU this process may use, by measurement (src/solver/threads.h).
  const bool adaptive = o.threads == 0 && !std::getenv("OMP_NUM_THREADS");
  const int threads = o.threads > 0 ? o.threads : adaptive ? ss::usable_cpus() : omp_get_max_threads();
  ss::CaseSetup c;
  if (!o.resume.empty()) {
    ss::CaseOverrides co;
    co.force = true;  // the checkpointed case was accepted when it started
    co.case_text = stored_case_of_checkpoint(o.resume);
    co.case_text_source = "case stored in " + o.resume;
    c = ss::resolve_case(co);
  } else {
    c = ss::resolve_case(o.co);
  }
  if (o.out.empty()) o.out = default_out(c);
  const Ranks& R = g_ranks;
  const bool many = o.trials > 1 || R.size > 1;
  // Checkpoints: --checkpoint F, or beside the result when output.checkpoint_interval is set.
  std::string ckpt = o.checkpoint;
  if (!ckpt.empty() && c.checkpoint_interval == 0) {
    c.checkpoint_interval = kDefaultCheckpointInterval;
    if (!o.quiet && R.rank == 0)
      std::cout << "checkpoint  every " << kDefaultCheckpointInterval << " s of wall time to "
                << ckpt << " (output.checkpoint_interval was not set)\n";
  }
  if (ckpt.empty() && c.checkpoint_interval > 0) ckpt = o.out + ".ckpt";
  if (!ckpt.empty() && same_file(ckpt, o.out))
    throw ss::ConfigError("--checkpoint", "", "'" + ckpt + "'", "must differ from --out (the result would overwrite it)");
  if (!ckpt.empty() && R.size > 1) ckpt += ".rank" + std::to_string(R.rank);
  // Every output is checked before the first step: a run must not lose its work at the end.
  const std::uintmax_t est = 64 * 1024 + static_cast<std::uintmax_t>(c.particles) * 600 *
                                              static_cast<std::uintmax_t>(many ? o.trials : 1);
  ss::check_writable(o.out, est, "--out", "result file");
  if (!ckpt.empty()) ss::check_writable(ckpt, est, "--checkpoint", "checkpoint");
  if (!o.quiet && R.rank == 0) {
    print_setup(c, std::cout);
    std::cout << "threads     " << (adaptive ? "1 to " : "") << threads
              << (adaptive ? " (chosen by measurement as the run goes; --threads N fixes it)" : "")
              << "\n" << std::flush;
  }
  const std::string parts = o.out + ".parts";
  if (many) std::filesystem::create_directories(parts);
  int code = 0;
  std::vector<double> thetas;
  for (std::int64_t k = 0; k < o.trials; ++k) {
    if (k % R.size != R.rank) continue;
    // Trials differ only by their seed: the template is built once and shared.
    ss::CaseSetup ck = c;
    if (k > 0) {
      ck.seed = c.seed + static_cast<std::uint64_t>(k);
      ck.cfg.set_override("run.seed=" + std::to_string(ck.seed));
    }
    TrialPlan p;
    p.index = k;
    p.result = many ? part_file(parts, k) : o.out;
    p.checkpoint = ckpt;
    p.resume = k == 0 ? o.resume : "";
    TrialOutcome t;
    if (!(many && kept_part(p.result, ck.cfg.resolved_toml(), t))) t = run_trial(o, ck, p, threads, adaptive);
    if (t.code == kExitStopped) return kExitStopped;
    code = std::max(code, t.code);
    print_outcome(o, t, ck, many, k);
  }
  // The run is complete: a checkpoint left by a kill after the last write is no longer needed.
  if (!ckpt.empty()) {
    std::error_code ec;
    std::filesystem::remove(ckpt, ec);
    std::filesystem::remove(ckpt + ".tmp", ec);
  }
  code = R.max(code);
  R.barrier();
  if (R.rank != 0) return code;
  if (many) {
    // Merge the parts in trial order, then remove them.
    ss::io::H5Writer merged(o.out);
    for (std::int64_t k = 0; k < o.trials; ++k) {
      const std::string f = part_file(parts, k);
      if (!std::filesystem::exists(f))
        throw ss::RuntimeError("trial " + std::to_string(k) + " has no result in " + parts);
      merged.copy_from(f, "/", trial_group(k));
    }
    merged.attr("/trials", "count", o.trials);
    if (R.size > 1) merged.attr("/trials", "mpi_ranks", static_cast<std::int64_t>(R.size));
    merged.commit();
    std::filesystem::remove_all(parts);
    ss::io::H5Reader in(o.out);
    std::size_t failed = 0;
    for (const auto& g : in.children("/trials")) {
      if (in.attr_string("/trials/" + g + "/run", "status") == "failed") ++failed;
      if (in.exists("/trials/" + g + "/measure/aor"))
        thetas.push_back(in.attr_double("/trials/" + g + "/measure/aor", "theta_deg"));
    }
    double m = 0, s2 = 0;
    for (double t : thetas) m += t;
    m /= static_cast<double>(std::max<std::size_t>(1, thetas.size()));
    for (double t : thetas) s2 += (t - m) * (t - m);
    const double sd = thetas.size() > 1 ? std::sqrt(s2 / static_cast<double>(thetas.size() - 1)) : 0.0;
    std::cout << "AOR over " << thetas.size() << " trials: mean " << m << " deg, sd " << sd << " deg";
    if (failed) std::cout << " (" << failed << " failed trial" << (failed > 1 ? "s" : "") << " left out)";
    std::cout << "\n";
  }
  if (c.frame_interval > 0)
    for (const auto& x : write_xdmf_files(o.out, o.trials, many))
      std::cout << "frames      " << x << " (open in ParaView)\n";
  std::cout << "result      " << o.out << (code == kExitUnstable ? " (with failed trials)" : "")
            << "\n";
  return code;
}

/// The picture script: scripts/plot_pile.py of the checkout this program was built from.
std::string plot_script() {
  const std::string s = std::string(SS_SOURCE_DIR) + "/scripts/plot_pile.py";
  if (!std::filesystem::exists(s))
    throw ss::RuntimeError("the picture script " + s + " is missing (it comes with the checkout "
                           "this program was built from)");
  return s;
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

int cmd_plot(const std::string& in, const std::string& out, int trial) {
  (void)ss::io::H5Reader(in);  // a clear error for a missing or damaged file
  std::string cmd = "/usr/bin/python3 " + quoted(plot_script()) + " " + quoted(in);
  if (!out.empty()) cmd += " --out " + quoted(out);
  if (trial >= 0) cmd += " --trial " + std::to_string(trial);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) throw ss::RuntimeError("the picture script failed (exit " + std::to_string(rc) + ")");
  return 0;
}

}  // namespace app

using namespace app;

int main(int argc, char** argv) {
  // First of all: the OpenMP waiting policy is read when libgomp loads (may re-execute).
  ss::apply_wait_policy(argv);
#ifdef SS_HAVE_MPI
  // Initialise MPI only when started by mpirun (a plain start stays a plain process).
  if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE")) {
    MPI_Init(&argc, &argv);
    g_ranks.mpi = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_ranks.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_ranks.size);
  }
  struct Finalize {
    ~Finalize() {
      if (g_ranks.mpi) MPI_Finalize();
    }
  } finalize;
#endif
  CLI::App app{"shapestudy: angle of repose of the TC105 round robin with four particle "
               "representations on one DEM solver.\nWithout a subcommand it runs a case."};
  app.set_version_flag("--version", std::string(ss::code_version()));
  Options o;
  add_case_options(app, o);
  app.add_option("--out", o.out, "Result file (HDF5). Default runs/device<D>-<shape>-n<N>-s<seed>.h5");
  app.add_option("--trials", o.trials, "Run K trials with seeds seed, seed+1, ... into one file.")
      ->check(CLI::Range(1, 100000));
  const char* threads_help =
      "OpenMP threads. Default (0): chosen by measurement during the run, between one thread and "
      "every CPU the process may use, so that other work on the machine never makes the run "
      "slower than one thread would be. A number fixes the count.";
  app.add_option("--threads", o.threads, threads_help)->check(CLI::Range(0, 1024));
  app.add_flag("--quiet", o.quiet, "Print only the result line.");
  const char* profile_help =
      "Print where the trial's time went: per stage, steps, rebuilds, bodies, contacts and wall "
      "time per phase of the step; per kernel family, CPU time per row (always stored in the "
      "result file under /profile).";
  app.add_flag("--profile", o.profile, profile_help);
  app.add_option("--checkpoint", o.checkpoint,
                 "Checkpoint file (written every output.checkpoint_interval s of wall time).");
  app.add_option("--resume", o.resume, "Resume a run from a checkpoint file.");
  app.add_option("--stop-after", o.stop_after,
                 "Stop after this many steps, writing the checkpoint (batch time limits).");

  Options io;
  auto* info = app.add_subcommand("info", "Print the resolved case, pipeline, mass properties and "
                                          "time step without running.");
  add_case_options(*info, io);
  auto* run = app.add_subcommand("run", "Run a case (the default).");
  Options ro;
  add_case_options(*run, ro);
  run->add_option("--out", ro.out, "Result file (HDF5).");
  run->add_option("--trials", ro.trials, "Number of trials.")->check(CLI::Range(1, 100000));
  run->add_option("--threads", ro.threads, threads_help)->check(CLI::Range(0, 1024));
  run->add_flag("--quiet", ro.quiet, "Print only the result line.");
  run->add_flag("--profile", ro.profile, profile_help);
  run->add_option("--checkpoint", ro.checkpoint, "Checkpoint file.");
  run->add_option("--resume", ro.resume, "Resume from a checkpoint.");
  run->add_option("--stop-after", ro.stop_after, "Stop after this many steps.");
  auto* report = app.add_subcommand(
      "report", "Export a result file's reference sphere centres as CSV, or the round robin's "
                "whole submission (--submission DIR).");
  std::string rep_in, rep_csv, rep_dir;
  report->add_option("file", rep_in, "Result file (HDF5)")->required();
  report->add_option("--csv", rep_csv, "CSV file to write (default: FILE with .csv)");
  report->add_option("--submission", rep_dir,
                     "Folder for the TC105 submission: spheres.csv (every sphere of every "
                     "particle at the end) and answers.md (software, parallel environment, contact "
                     "model and parameters, particle, initial configuration, wall speed, trials), "
                     "all from the result file.");
  auto* plot = app.add_subcommand(
      "plot", "Draw the final pile of a result (side and top views, walls, apex, the lines of "
              "Eq. 1 or 2, wall forces over time; a contact sheet for several trials) as PNG.");
  std::string plot_in, plot_out;
  int plot_trial = -1;
  plot->add_option("file", plot_in, "Result file (HDF5)")->required();
  plot->add_option("--out", plot_out, "PNG to write (default: FILE with .png)");
  plot->add_option("--trial", plot_trial, "The picture of one trial of several");
  auto* sweep = app.add_subcommand(
      "sweep", "Run a sweep file: named variations (--set lists) of a base case times seeds, "
               "handed out to local worker processes or, under mpirun, to whichever rank is free; "
               "kept as they finish (the same sweep again skips them), merged into one result "
               "file and a CSV summary.");
  std::string sweep_file;
  int sweep_workers = 0;
  bool sweep_quiet = false, sweep_dry = false;
  sweep->add_option("file", sweep_file, "Sweep file (TOML)")->required();
  sweep->add_option("--workers", sweep_workers,
                    "Local worker processes (default: sweep.workers, else usable CPUs / threads)")
      ->check(CLI::Range(0, 4096));
  sweep->add_flag("--quiet", sweep_quiet, "Print progress only at the end.");
  sweep->add_flag("--dry-run", sweep_dry, "List the trials and their commands, run nothing.");
  std::vector<std::string> sweep_only;
  sweep->add_option("--only", sweep_only,
                    "Run only the trials of this variation (by name; repeat for several). The "
                    "others stay for a later run of the same sweep, which merges once all are done.");
  std::vector<std::string> sweep_seeds;
  sweep->add_option("--seeds", sweep_seeds,
                    "Run only the trials of these seeds: N, A-B or a comma list of them (repeat for "
                    "more), e.g. to go on in another session with the seeds a sweep has not run yet. "
                    "With --only, the trials of those variations and seeds.");
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every bad option is bad input (exit 2), with CLI11's message.
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (*info) return cmd_info(io);
    if (*plot) return cmd_plot(plot_in, plot_out, plot_trial);
    if (*sweep) return cmd_sweep(sweep_file, sweep_workers, sweep_quiet, sweep_dry, sweep_only, sweep_seeds, argv);
    if (*report) {
      if (!rep_dir.empty()) {
        std::cout << ss::io::write_submission(rep_in, rep_dir);
        if (rep_csv.empty()) return 0;
      }
      if (rep_csv.empty()) rep_csv = std::filesystem::path(rep_in).replace_extension(".csv").string();
      if (same_file(rep_csv, rep_in))
        throw ss::ConfigError("--csv", "", "'" + rep_csv + "'",
                              "is the result file itself: give another --csv file name");
      ss::io::export_spheres_csv(rep_in, rep_csv);
      std::cout << "wrote " << rep_csv << "\n";
      return 0;
    }
    if (*run) return cmd_run(ro);
    return cmd_run(o);
  } catch (const ss::ConfigError& e) {
    std::cerr << "shapestudy: error: " << e.what() << "\n";
#ifdef SS_HAVE_MPI
    if (g_ranks.mpi) MPI_Abort(MPI_COMM_WORLD, 2);
#endif
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "shapestudy: error: " << e.what() << "\n";
#ifdef SS_HAVE_MPI
    if (g_ranks.mpi) MPI_Abort(MPI_COMM_WORLD, 1);
#endif
    return 1;
  }
}
