#include "io/submission.h"

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/error.h"
#include "io/h5file.h"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>
#include <vector>

namespace ss::io {

namespace {

struct TrialInfo {
  std::string root;
  std::int64_t seed = 0, threads = 0, n_generated = 0, n_left = 0, n_sunk = 0, steps = 0;
  std::string status, failure, shape, device, label, version, libs, policy, case_toml;
  double dt = 0, dt_cr = 0, mass = 0, volume = 0, wall = 0, theta = NAN, theta_body = NAN;
  std::vector<double> inertia;
};

std::string fmt(double v) {
  std::ostringstream s;
  s << std::setprecision(6) << v;
  return s.str();
}

std::string code_block(const std::string& toml) {
  return "```toml\n" + toml + (toml.empty() || toml.back() == '\n' ? "" : "\n") + "```\n";
}

}  // namespace

std::string write_submission(const std::string& result, const std::string& dir) {
  H5Reader in(result);
  std::vector<std::string> roots;
  if (in.exists("/run")) roots.push_back("");
  else if (in.exists("/trials"))
    for (const auto& c : in.children("/trials")) roots.push_back("/trials/" + c);
  else
    throw RuntimeError(result + ": not a shapestudy result (no /run and no /trials)");
  const std::int64_t ranks = in.exists("/trials") ? [&] {
    try {
      return in.attr_int("/trials", "mpi_ranks");
    } catch (const RuntimeError&) {
      return std::int64_t{1};
    }
  }() : 1;

  std::vector<TrialInfo> trials;
  std::ostringstream csv;
  csv << "# TC105 submission: every reference sphere of every particle left at the end (m), from "
      << result << "\ntrial,seed,body,sphere,x,y,z\n" << std::setprecision(9);
  for (std::size_t t = 0; t < roots.size(); ++t) {
    const std::string r = roots[t] + "/run";
    TrialInfo i;
    i.root = roots[t];
    i.seed = in.attr_int(r, "seed");
    i.threads = in.attr_int(r, "threads");
    i.n_generated = in.attr_int(r, "n_generated");
    i.n_left = in.attr_int(r, "n_left");
    i.n_sunk = in.attr_int(r, "n_sunk");
    i.steps = in.attr_int(r, "steps");
    i.status = in.attr_string(r, "status");
    i.failure = in.attr_string(r, "failure");
    i.shape = in.attr_string(r, "shape");
    i.device = in.attr_string(r, "device");
    i.label = in.attr_string(r, "label");
    i.version = in.attr_string(r, "code_version");
    i.libs = in.attr_string(r, "library_versions");
    i.policy = in.attr_string(r, "thread_policy");
    i.case_toml = in.attr_string(r, "case_toml");
    i.dt = in.attr_double(r, "dt");
    i.dt_cr = in.attr_double(r, "dt_cr");
    i.mass = in.attr_double(r, "particle_mass");
    i.volume = in.attr_double(r, "particle_volume");
    i.wall = in.attr_double(r, "wall_time_s");
    i.inertia = in.attr_doubles(r, "particle_inertia");
    if (in.exists(roots[t] + "/measure/aor")) {
      i.theta = in.attr_double(roots[t] + "/measure/aor", "theta_deg");
      i.theta_body = in.attr_double(roots[t] + "/measure/aor", "theta_body_deg");
    }
    std::vector<std::size_t> dx, db;
    const auto xyz = in.read_doubles(roots[t] + "/spheres/final", &dx);
    const auto body = in.read_ints(roots[t] + "/spheres/body", &db);
    if (dx.size() != 2 || dx[1] != 3 || db.size() != 1 || db[0] != dx[0])
      throw RuntimeError(result + ": " + roots[t] + "/spheres has the wrong layout");
    std::map<std::int64_t, int> count;
    for (std::size_t k = 0; k < body.size(); ++k)
      csv << t << "," << i.seed << "," << body[k] << "," << count[body[k]]++ << "," << xyz[3 * k]
          << "," << xyz[3 * k + 1] << "," << xyz[3 * k + 2] << "\n";
    trials.push_back(i);
  }

  const TrialInfo& f = trials.front();
  const Config cfg = Config::from_string(f.case_toml, "case stored in " + result);
  std::ostringstream a;
  a << "# TC105 round robin test: submission of shapestudy\n\n"
    << "Written by `shapestudy report " << result << " --submission " << dir
    << "` from the result file alone: every answer is taken from the resolved case and the run "
       "record stored in it.\n\n";
  a << "## 1. Software and version\n\nshapestudy " << f.version
    << ", a C++20 discrete element code (one solver for multi-sphere clumps, spheres with rolling "
       "resistance, rounded convex potential particles and level sets).\n\nLibraries: "
    << f.libs << "\n\n";
  a << "## 2. Parallel environment\n\n" << f.threads << " OpenMP thread(s) per trial at most ("
    << f.policy << "); " << (ranks > 1 ? std::to_string(ranks) + " MPI ranks" : "one process")
    << ".\n\n";
  a << "## 3. Contact model and every parameter\n\nTime step " << fmt(f.dt) << " s = "
    << fmt(f.dt / f.dt_cr) << " dt_cr (dt_cr = sqrt(M / K_n) = " << fmt(f.dt_cr)
    << " s).\n\n" << code_block("[contact]\n" + cfg.table_toml("contact"))
    << code_block("[time]\n" + cfg.table_toml("time") + "\n[solver]\n" + cfg.table_toml("solver"));
  a << "\n## 4. Particle shape and size\n\nRepresentation: " << f.shape << ". Mass " << fmt(f.mass)
    << " kg, volume " << fmt(f.volume * 1e9) << " mm^3, principal inertia ("
    << (f.inertia.size() == 3 ? fmt(f.inertia[0]) + ", " + fmt(f.inertia[1]) + ", " + fmt(f.inertia[2]) : "?")
    << ") kg m^2.\n\n" << code_block("[particle]\n" + cfg.table_toml("particle") + "\n[shape." + f.shape +
                                     "]\n" + cfg.table_toml("shape." + f.shape));
  a << "\n## 5. How the initial configuration was made\n\n";
  if (f.device == "I")
    a << "Device I: particles generated without overlap on a lattice in the upper box, with random "
         "orientations and a random jitter (seed per trial), settled under gravity on the plate; "
         "the plate then slides out along +y, they fall into the lower box and come to rest; then "
         "the front panel is lifted.\n\n";
  else if (f.device == "II")
    a << "Device II: particles generated without overlap on a lattice in the hopper, with random "
         "orientations and a random jitter (seed per trial), settled under gravity on the hopper "
         "plate; the plate slides out, they fall into the cylinder and come to rest; then the "
         "cylinder wall moves down.\n\n";
  else
    a << "A custom scene (walls, bodies and stages of the case's [scene] table).\n\n";
  a << code_block("[device]\n" + cfg.table_toml("device") + "\n[rest]\n" + cfg.table_toml("rest") +
                  "\n[stages]\n" + cfg.table_toml("stages"));
  a << "\n## 6. Wall speed\n\n";
  Config values = cfg;
  if (f.device == "I")
    a << "Front panel lifted at " << fmt(1e3 * values.number("device.panel_speed", Bounds::any()))
      << " mm/s; plate slid out at " << fmt(values.number("device.plate_speed", Bounds::any()))
      << " m/s.\n\n";
  else if (f.device == "II")
    a << "Cylinder wall lowered at " << fmt(1e3 * values.number("device.wall_speed", Bounds::any()))
      << " mm/s; hopper plate slid out at "
      << fmt(values.number("device.hopper_plate_speed", Bounds::any())) << " m/s.\n\n";
  else
    a << "As programmed in the scene's [[scene.stages]] motions.\n\n";
  double sum = 0, sum2 = 0;
  int n = 0;
  a << "## 7. Trials and results\n\n" << trials.size()
    << " trial(s).\n\n| trial | seed | status | AOR (deg) | AOR from body centres (deg) | left | sunk | steps | wall time (s) |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t t = 0; t < trials.size(); ++t) {
    const TrialInfo& i = trials[t];
    a << "| " << t << " | " << i.seed << " | " << i.status << " | "
      << (std::isnan(i.theta) ? "-" : fmt(i.theta)) << " | "
      << (std::isnan(i.theta_body) ? "-" : fmt(i.theta_body)) << " | " << i.n_left << " | "
      << i.n_sunk << " | " << i.steps << " | " << fmt(i.wall) << " |\n";
    if (!std::isnan(i.theta)) {
      sum += i.theta;
      sum2 += i.theta * i.theta;
      ++n;
    }
  }
  if (n > 0) {
    const double m = sum / n;
    const double sd = n > 1 ? std::sqrt(std::max(0.0, (sum2 - n * m * m) / (n - 1))) : 0.0;
    a << "\nAOR over " << n << " trial(s): mean " << fmt(m) << " deg, sd " << fmt(sd) << " deg.\n";
  }
  std::filesystem::create_directories(dir);
  const std::string csv_path = dir + "/spheres.csv", md_path = dir + "/answers.md";
  write_file_atomic(csv_path, csv.str());
  write_file_atomic(md_path, a.str());
  return csv_path + "\n" + md_path + "\n";
}

}  // namespace ss::io
