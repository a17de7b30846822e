#include "io/results.h"

#include "core/atomic_file.h"
#include "core/error.h"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace ss::io {

BodySnapshot BodySnapshot::of(const World& w) {
  BodySnapshot s;
  const BodyArrays& B = w.bodies;
  s.n = B.size();
  for (std::size_t i = 0; i < s.n; ++i) {
    for (int k = 0; k < 3; ++k) {
      s.position.push_back(B.x[i][k]);
      s.velocity.push_back(B.v[i][k]);
      s.angular_velocity.push_back(B.w[i][k]);
    }
    s.quaternion.push_back(B.q[i].w());
    s.quaternion.push_back(B.q[i].x());
    s.quaternion.push_back(B.q[i].y());
    s.quaternion.push_back(B.q[i].z());
    s.alive.push_back(B.alive[i]);
  }
  return s;
}

void reference_spheres(const World& w, std::vector<double>& xyz, std::vector<std::int32_t>& body) {
  std::vector<Vec3> pts;
  std::vector<int> of;
  w.live_reference_points(pts, of);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    xyz.insert(xyz.end(), {pts[i].x(), pts[i].y(), pts[i].z()});
    body.push_back(static_cast<std::int32_t>(of[i]));
  }
}

namespace {
void write_snapshot(H5Writer& w, const std::string& g, const BodySnapshot& s) {
  w.dataset(g + "/position", {s.n, 3}, s.position.data());
  w.dataset(g + "/quaternion", {s.n, 4}, s.quaternion.data());
  w.dataset(g + "/velocity", {s.n, 3}, s.velocity.data());
  w.dataset(g + "/angular_velocity", {s.n, 3}, s.angular_velocity.data());
  w.dataset(g + "/alive", {s.n}, s.alive.data());
}
std::string join(const std::string& root, const std::string& p) {
  return root == "/" ? "/" + p : root + "/" + p;
}
}  // namespace

void write_trial(H5Writer& w, const std::string& root, const TrialRecord& r) {
  const std::string run = join(root, "run");
  w.group(run);
  w.attr(run, "code_version", r.code_version);
  w.attr(run, "library_versions", r.library_versions);
  w.attr(run, "case_toml", r.case_toml);
  w.attr(run, "case_source", r.case_source);
  w.attr(run, "shape", r.shape);
  w.attr(run, "device", r.device);
  w.attr(run, "label", r.label);
  w.attr(run, "seed", r.seed);
  w.attr(run, "threads", r.threads);
  w.attr(run, "thread_policy", r.thread_policy);
  w.attr(run, "status", r.status);
  w.attr(run, "failure", r.failure);
  w.attr(run, "start_time", r.start_time);
  w.attr(run, "end_time", r.end_time);
  w.attr(run, "wall_time_s", r.wall_time_s);
  w.attr(run, "sim_time_s", r.sim_time);
  w.attr(run, "steps", r.steps);
  w.attr(run, "neighbour_rebuilds", r.rebuilds);
  for (const auto& [name, value] : r.kernel_counters) w.attr(run, name, value);
  w.attr(run, "dt", r.dt);
  w.attr(run, "dt_cr", r.dt_cr);
  w.attr(run, "dt_stable", r.dt_stable);
  w.attr(run, "dt_over_dtcr", r.dt / r.dt_cr);
  w.attr(run, "scale", r.scale);
  w.attr(run, "n_generated", r.n_generated);
  w.attr(run, "n_left", r.n_left);
  w.attr(run, "n_sunk", r.n_sunk);
  w.attr(run, "particle_mass", r.mass);
  w.attr(run, "particle_volume", r.volume);
  w.attr(run, "particle_inertia", r.inertia);
  w.attr(run, "pipeline", r.pipeline);
  w.attr(run, "warnings", r.warnings);
  std::string names;
  for (const auto& n : r.stage_names) names += (names.empty() ? "" : "\n") + n;
  w.attr(run, "stage_names", names);
  w.attr(run, "stage_end_time", r.stage_end_time);

  write_snapshot(w, join(root, "bodies/initial"), r.initial);
  write_snapshot(w, join(root, "bodies/final"), r.final_state);
  w.dataset(join(root, "spheres/final"), {r.sphere_body.size(), 3}, r.spheres.data());
  w.dataset(join(root, "spheres/body"), {r.sphere_body.size()}, r.sphere_body.data());

  if (r.has_aor) {
    const std::string m = join(root, "measure/aor");
    w.group(m);
    w.attr(m, "theta_deg", r.aor.theta_deg);
    w.attr(m, "theta_body_deg", r.aor_body.theta_deg);
    w.attr(m, "theta_top_deg", r.aor_top.theta_deg);
    w.attr(m, "apex", std::vector<double>{r.aor.apex.x(), r.aor.apex.y(), r.aor.apex.z()});
    w.attr(m, "apex_body", static_cast<std::int64_t>(r.aor.apex_body));
    w.attr(m, "apex_height", r.aor.z_apex_height);
    w.attr(m, "horizontal_distance", r.aor.horizontal_distance);
    w.attr(m, "bodies_counted", static_cast<std::int64_t>(r.aor.bodies_counted));
    if (!r.aor.theta_i_deg.empty()) {
      w.dataset(m + "/theta_i_deg", {r.aor.theta_i_deg.size()}, r.aor.theta_i_deg.data());
      w.dataset(m + "/theta_i_body_deg", {r.aor_body.theta_i_deg.size()},
                r.aor_body.theta_i_deg.data());
      w.dataset(m + "/theta_i_top_deg", {r.aor_top.theta_i_deg.size()}, r.aor_top.theta_i_deg.data());
    }
  }
  const std::string s = join(root, "series");
  const std::size_t n = r.series.time.size();
  w.dataset(s + "/time", {n}, r.series.time.data());
  w.dataset(s + "/kinetic_energy", {n}, r.series.kinetic_energy.data());
  w.dataset(s + "/contacts", {n}, r.series.contacts.data());
  w.dataset(s + "/bodies", {n}, r.series.bodies.data());
  w.dataset(s + "/stage", {n}, r.series.stage.data());
  const std::size_t nw = r.wall_names.size();
  if (nw > 0 && r.series.wall_force.size() == n * nw * 3) {
    w.dataset(s + "/wall_force", {n, nw, 3}, r.series.wall_force.data());
    std::string walls;
    for (const auto& wn : r.wall_names) walls += (walls.empty() ? "" : "\n") + wn;
    w.attr(s + "/wall_force", "walls", walls);
    w.attr(s + "/wall_force", "units", std::string("N, force of the particles on each wall"));
  }
  for (std::size_t k = 0; k < r.frame_files.size(); ++k) {
    char g[32];
    std::snprintf(g, sizeof g, "frames/%05zu", k);
    w.copy_from(r.frame_files[k], "/", join(root, g));
  }
  if (!r.frame_files.empty())
    w.attr(join(root, "frames"), "count", static_cast<std::int64_t>(r.frame_files.size()));

  // Where the time went, per stage (docs/output.md).
  if (!r.profile.empty()) {
    const std::string pr = join(root, "profile");
    const std::size_t ns = r.profile.size();
    std::string stages;
    for (const auto& sp : r.profile) stages += (stages.empty() ? "" : "\n") + sp.name;
    w.group(pr);
    w.attr(pr, "stages", stages);
    auto col = [&](const char* name, auto get) {
      std::vector<double> v;
      for (const auto& sp : r.profile) v.push_back(get(sp));
      w.dataset(pr + "/" + name, {ns}, v.data());
    };
    col("steps", [](const StageProfile& sp) { return static_cast<double>(sp.p.steps); });
    col("rebuilds", [](const StageProfile& sp) { return static_cast<double>(sp.p.rebuilds); });
    col("wall_s", [](const StageProfile& sp) { return sp.wall_s; });
    col("broad_s", [](const StageProfile& sp) { return sp.p.broad_s; });
    col("rebuild_s", [](const StageProfile& sp) { return sp.p.rebuild_s; });
    col("contacts_s", [](const StageProfile& sp) { return sp.p.contacts_s; });
    col("bodies_s", [](const StageProfile& sp) { return sp.p.bodies_s; });
    col("post_s", [](const StageProfile& sp) { return sp.p.post_s; });
    col("mean_bodies", [](const StageProfile& sp) { return sp.mean_bodies; });
    col("mean_contacts", [](const StageProfile& sp) { return sp.mean_contacts; });
    col("asleep_body_steps", [](const StageProfile& sp) { return static_cast<double>(sp.p.asleep_body_steps); });
    for (std::size_t c = 0; c < Simulation::cell_count(); ++c) {
      bool used = false;
      for (const auto& sp : r.profile) used = used || (c < sp.p.cell_rows.size() && sp.p.cell_rows[c] > 0);
      if (!used) continue;
      const std::string k = pr + "/kernels/" + Simulation::cell_name(c);
      std::vector<double> cpu, rows;
      for (const auto& sp : r.profile) {
        cpu.push_back(sp.p.cell_cpu_s[c]);
        rows.push_back(static_cast<double>(sp.p.cell_rows[c]));
      }
      w.dataset(k + "/cpu_s", {ns}, cpu.data());
      w.dataset(k + "/rows", {ns}, rows.data());
    }
  }
}

std::string format_profile(const TrialRecord& r) {
  std::ostringstream o;
  char buf[256];
  o << "profile (wall seconds per phase of the step; kernels: CPU seconds summed over threads)\n";
  std::snprintf(buf, sizeof buf, "  %-28s %9s %8s %7s %9s %8s %8s %8s %8s %8s %8s\n", "stage", "steps",
                "rebuilds", "bodies", "contacts", "wall", "broad", "(rebuild)", "contacts", "bodies",
                "other");
  o << buf;
  StepProfile total;
  double wall = 0;
  for (const auto& sp : r.profile) {
    const double other = sp.wall_s - sp.p.broad_s - sp.p.contacts_s - sp.p.bodies_s;
    std::snprintf(buf, sizeof buf,
                  "  %-28.28s %9lld %8lld %7.0f %9.0f %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f\n",
                  sp.name.c_str(), static_cast<long long>(sp.p.steps),
                  static_cast<long long>(sp.p.rebuilds), sp.mean_bodies, sp.mean_contacts, sp.wall_s,
                  sp.p.broad_s, sp.p.rebuild_s, sp.p.contacts_s, sp.p.bodies_s, other);
    o << buf;
    wall += sp.wall_s;
    if (total.cell_cpu_s.empty()) {
      total.cell_cpu_s.assign(sp.p.cell_cpu_s.size(), 0.0);
      total.cell_rows.assign(sp.p.cell_rows.size(), 0);
    }
    for (std::size_t c = 0; c < sp.p.cell_cpu_s.size(); ++c) {
      total.cell_cpu_s[c] += sp.p.cell_cpu_s[c];
      total.cell_rows[c] += sp.p.cell_rows[c];
    }
  }
  o << "  kernel family (narrow phase + law)       CPU s    rows       ns/row\n";
  for (std::size_t c = 0; c < total.cell_rows.size(); ++c) {
    if (total.cell_rows[c] == 0) continue;
    std::snprintf(buf, sizeof buf, "  %-36s %9.2f %9.3g %10.1f\n", Simulation::cell_name(c).c_str(),
                  total.cell_cpu_s[c], static_cast<double>(total.cell_rows[c]),
                  1e9 * total.cell_cpu_s[c] / static_cast<double>(total.cell_rows[c]));
    o << buf;
  }
  std::snprintf(buf, sizeof buf, "  stages %.2f s of the trial's %.2f s wall time\n", wall, r.wall_time_s);
  o << buf;
  // With deactivation: the share of live body-steps that slept, per stage.
  bool slept = false;
  for (const auto& sp : r.profile) slept = slept || sp.p.asleep_body_steps > 0;
  if (slept) {
    o << "  bodies asleep (share of the stage's body-steps, from its mean live count):";
    for (const auto& sp : r.profile) {
      const double live = sp.mean_bodies * static_cast<double>(sp.p.steps);
      std::snprintf(buf, sizeof buf, " %s %.1f %%;", sp.name.c_str(),
                    live > 0 ? 100.0 * static_cast<double>(sp.p.asleep_body_steps) / live : 0.0);
      o << buf;
    }
    o << "\n";
  }
  return o.str();
}

void export_spheres_csv(const std::string& h5_path, const std::string& csv_path) {
  H5Reader in(h5_path);
  std::vector<std::string> roots;
  if (in.exists("/run")) {
    roots.push_back("");
  } else if (in.exists("/trials")) {
    for (const auto& c : in.children("/trials")) roots.push_back("/trials/" + c);
  } else {
    throw RuntimeError(h5_path + ": not a shapestudy result (no /run and no /trials)");
  }
  std::ostringstream out;
  out << "# reference sphere centres (m) of every particle left, from " << h5_path << "\n";
  out << "trial,body,x,y,z\n";
  out << std::setprecision(9);
  for (std::size_t t = 0; t < roots.size(); ++t) {
    std::vector<std::size_t> dx, db;
    const auto xyz = in.read_doubles(roots[t] + "/spheres/final", &dx);
    const auto body = in.read_ints(roots[t] + "/spheres/body", &db);
    // The layout is checked before a value is read: rows of three, one body per row.
    if (dx.size() != 2 || dx[1] != 3 || db.size() != 1 || db[0] != dx[0] || xyz.size() != 3 * dx[0])
      throw RuntimeError(h5_path + ": " + (roots[t].empty() ? "/" : roots[t]) +
                         "spheres/final must be N x 3 and spheres/body N long; the file holds "
                         "other shapes, it is not a shapestudy result");
    for (std::size_t i = 0; i < body.size(); ++i)
      out << t << "," << body[i] << "," << xyz[3 * i] << "," << xyz[3 * i + 1] << ","
          << xyz[3 * i + 2] << "\n";
  }
  write_file_atomic(csv_path, out.str());
}

}  // namespace ss::io
