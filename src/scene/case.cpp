#include "scene/case.h"

#include "core/error.h"
#include "scene/devices.h"
#include "contact/registry.h"

#include <cmath>
#include <sstream>

namespace ss {

Config load_case_config(const CaseOverrides& o) {
  Config cfg;
  if (!o.case_text.empty()) {
    cfg = Config::from_string(o.case_text, o.case_text_source);
  } else if (!o.case_path.empty()) {
    cfg = Config::from_file(o.case_path);
  } else {
    const std::string dev = o.device.empty() ? "II" : o.device;
    const char* text = nullptr;
    if (dev == "I") text = builtin_case_text("device1");
    if (dev == "II") text = builtin_case_text("device2");
    if (!text) throw ConfigError("--device", "", "\"" + dev + "\"", "allowed values: I, II");
    cfg = Config::from_string(text, std::string("built-in case ") +
                                        (dev == "I" ? "cases/device1.toml" : "cases/device2.toml"));
  }
  if (!o.shape.empty()) cfg.set_override("run.shape=\"" + o.shape + "\"");
  if (!o.device.empty()) cfg.set_override("run.device=\"" + o.device + "\"");
  if (o.seed >= 0) cfg.set_override("run.seed=" + std::to_string(o.seed));
  if (o.particles >= 0) cfg.set_override("run.particles=" + std::to_string(o.particles));
  if (o.no_scale) cfg.set_override("run.scale_geometry=false");
  for (const auto& s : o.sets) cfg.set_override(s);
  return cfg;
}

namespace {

/// A material pair: the material's facts every law reads (stiffness, friction, restitution),
/// then what the chosen sub-models read themselves (e.g. a rolling friction), through the law.
PairParams read_pair(Config& cfg, const std::string& table, const LawChoice& law, double kt_over_kn,
                     double e_star, double g_star) {
  PairParams p;
  p.kn = cfg.number(table + ".kn", Bounds::positive(), "N/m");
  const double phi = cfg.number(table + ".friction_deg", Bounds::closed(0, 89.9), "degrees");
  p.mu = std::tan(deg2rad(phi));
  p.restitution = cfg.number(table + ".restitution", Bounds::open_closed(0, 1), "");
  p.zeta = damping_ratio_for(law, p.restitution);
  p.kt_over_kn = kt_over_kn;
  p.e_star = e_star;
  p.g_star = g_star;
  read_submodel_params(law, cfg, table, p);
  return p;
}

}  // namespace

CaseSetup resolve_case(const CaseOverrides& o) {
  CaseSetup c;
  c.cfg = load_case_config(o);
  Config& cfg = c.cfg;
  c.case_source = cfg.source();

  c.device = cfg.choice("run.device", "II", {"I", "II", "custom"});
  const bool custom = c.device == "custom";
  c.shape = cfg.choice("run.shape", "clump", representation_names());
  c.seed = static_cast<std::uint64_t>(cfg.integer("run.seed", 1, 0, (1LL << 62)));
  c.label = cfg.text("run.label", "");
  for (char ch : c.label)
    if (static_cast<unsigned char>(ch) < 32 || ch == 127)
      cfg.fail("run.label", "", "a label of printable characters (no NUL, tab or newline): it names "
               "the case in result files and plots");
  if (c.label.size() > 200) cfg.fail("run.label", "", "at most 200 characters");
  if (c.label.empty()) c.label = c.shape;
  if (custom) {
    // A custom scene defines its own bodies; nothing is scaled.
    for (const char* k : {"run.particles", "run.scale_geometry"})
      if (cfg.has(k))
        cfg.fail(k, "", "not used with run.device = \"custom\" (the [scene] table defines the bodies)");
    c.scale = 1.0;
  } else {
    Config facts = Config::tc105();
    c.particles_full = facts.integer(c.device == "I" ? "device_I.particles" : "device_II.particles",
                                     0, 1, 1LL << 40);
    c.particles = cfg.integer("run.particles", c.particles_full, 1, 10000000);
    const bool scale = cfg.boolean("run.scale_geometry", true);
    c.scale = (scale && c.particles < c.particles_full)
                  ? std::cbrt(static_cast<double>(c.particles) / static_cast<double>(c.particles_full))
                  : 1.0;
  }

  // Every representation's table is read and checked (so a typo in any of them is caught);
  // only the chosen one builds its template.
  TemplateBuilder builder;
  for (const auto& r : representations()) {
    if (c.shape == r.name) {
      builder = r.prepare(cfg);
    } else {
      Config scratch = cfg;  // check the other tables without recording their values
      (void)r.prepare(scratch);
      cfg.mark_known_from(scratch, std::string("shape.") + r.name + ".");
    }
  }
  c.tmpl = builder();

  // Contact law.
  LawChoice& law = c.phys.law;
  law.normal = cfg.choice("contact.normal", "linear", normal_models());
  law.damping = cfg.choice("contact.damping", "viscous", damping_models());
  law.tangential = cfg.choice("contact.tangential", "spring", tangential_models());
  law.rolling = cfg.choice("contact.rolling", "none", rolling_models());
  const double kt_over_kn = cfg.number("contact.kt_over_kn", Bounds::nonneg(), "");
  const double nu = cfg.number("contact.poisson", 0.3, Bounds::closed(-0.99, 0.5), "");
  const double G = cfg.number("contact.shear_modulus", Bounds::positive(), "Pa");
  const double E = 2.0 * G * (1.0 + nu);
  const double e_star = E / (2.0 * (1.0 - nu * nu));  // identical materials
  const double g_star = G / (2.0 * (2.0 - nu));
  c.phys.particle_particle = read_pair(cfg, "contact.particle_particle", law, kt_over_kn, e_star, g_star);
  c.phys.particle_wall = read_pair(cfg, "contact.particle_wall", law, kt_over_kn, e_star, g_star);

  c.phys.gravity = cfg.vec3("gravity.g", Vec3(0, 0, -9.81));
  double rmax = 0;
  for (const auto& e : c.tmpl.elements) rmax = std::max(rmax, e.radius);
  c.phys.skin = rmax * cfg.number("solver.skin_fraction", 0.25, Bounds::open_closed(0, 2), "");
  c.phys.global_damping = cfg.number("solver.global_damping", 0.0, Bounds::closed(0, 0.99), "");
  c.max_overlap_fraction = cfg.number("solver.max_overlap_fraction", 0.25, Bounds::open_closed(0, 1),
                                      "(of the contact radius: beyond it a run stops as unstable)");

  // Time step.
  const double fref = cfg.number("time.reference_force", 0.1, Bounds::closed(1e-9, 1e9), "N");
  c.ts = estimate_time_step({c.tmpl}, law, c.phys.particle_particle, c.phys.particle_wall, fref);
  const double dt = cfg.number("time.dt", 0.0, Bounds::nonneg(), "s");
  // Below 1e-3 dt_cr a trial takes millions of times longer than the round robin's smallest
  // steps (0.01 dt_cr) and still gains nothing: such a value is a typo, refused before it hangs.
  const double frac = cfg.number("time.dt_fraction", 0.2, Bounds::closed(1e-3, 100),
                                 "(of dt_cr = sqrt(M / K_n))");
  c.dt = dt > 0 ? dt : frac * c.ts.dt_cr;
  if (dt > 0 && dt < 1e-3 * c.ts.dt_cr)
    cfg.fail("time.dt", fmt_number(dt) + " s",
             "must be at least 1e-3 dt_cr = " + fmt_number(1e-3 * c.ts.dt_cr) +
                 " s (or 0: time.dt_fraction x dt_cr)");
  if (c.dt > c.ts.dt_stable && !o.force) {
    std::ostringstream s;
    s << "the time step " << c.dt << " s is above the stable step " << c.ts.dt_stable
      << " s (sqrt(m_eff / k_max), m_eff = " << c.ts.m_eff << " kg, " << c.ts.how
      << "); choose time.dt <= " << c.ts.dt_stable << " or time.dt_fraction <= "
      << c.ts.dt_stable / c.ts.dt_cr << ", or pass --force to run anyway";
    cfg.fail(dt > 0 ? "time.dt" : "time.dt_fraction", fmt_number(dt > 0 ? dt : frac), s.str());
  }

  c.rest.speed = cfg.number("rest.speed", Bounds::closed(1e-9, 1e3), "m/s");
  // Deactivation of bodies at rest (solver/sleep.h): off unless asked for.
  c.phys.sleep.on = cfg.boolean("solver.deactivation", false);
  c.phys.sleep.speed = cfg.number("solver.sleep_speed", 1e-3, Bounds::closed(1e-9, 1e3),
                                  "m/s (fastest point of a body, |v| + |w| L)");
  const double sleep_time = cfg.number("solver.sleep_time", 0.05, Bounds::closed(c.dt, 1e4),
                                       "s (at least one time step)");
  c.phys.sleep.steps = std::max<std::int64_t>(1, std::llround(sleep_time / c.dt));
  c.settle_min_time = cfg.number("stages.settle_min_time", 0.1, Bounds::closed(0, 1e4), "s");
  c.settle_max_time = cfg.number("stages.settle_max_time", 4.0, Bounds::open_closed(0, 1e4), "s");
  if (c.settle_max_time < c.settle_min_time)
    cfg.fail("stages.settle_max_time", fmt_number(c.settle_max_time) + " s",
             "must be at least stages.settle_min_time (" + fmt_number(c.settle_min_time) + " s)");
  // Rest, the settle limits and the sinks are checked every check_interval: it must be short
  // against the stages, else a stage would overrun its limits by up to one interval.
  const double check_max = std::min(1.0, 0.25 * c.settle_max_time);
  c.rest.check_interval =
      cfg.number("rest.check_interval", std::min(0.01, check_max), Bounds::closed(c.dt, check_max),
                 "s (at least one time step, at most 1 s and settle_max_time / 4)");
  c.series_interval = cfg.number("output.series_interval", 0.01, Bounds::closed(c.dt, 1e4),
                                 "s (at least one time step)");
  c.checkpoint_interval = cfg.number("output.checkpoint_interval", 0.0, Bounds::closed(0, 1e7),
                                     "s of wall time (0: no checkpoints)");
  c.frame_interval = cfg.number("output.frame_interval", 0.0, Bounds::closed(0, 1e4),
                                "s of simulated time between frames (0: none)");
  if (c.frame_interval > 0 && c.frame_interval < c.dt)
    cfg.fail("output.frame_interval", fmt_number(c.frame_interval) + " s",
             "0 (no frames) or at least one time step (" + fmt_number(c.dt) + " s)");
  c.frame_contacts = cfg.boolean("output.frame_contacts", true);

  // Device keys are read (and checked) here too, so `info` and the run fail alike.
  auto dev = make_device(c.device);
  dev->configure(cfg, c.scale, c.tmpl);
  if (custom) c.particles = dev->particle_count();

  // The longest the stages can run (durations, motions at their speed, settling limits), in
  // steps: a value that would run for years is refused before it starts.
  const auto max_steps = cfg.integer("run.max_steps", 1000000000, 1, 1000000000000000LL);
  double t_max = 0;
  for (const StageDef& s : dev->stages()) {
    if (s.duration >= 0) {
      t_max += s.duration;
      continue;
    }
    double motion = 0;
    for (const auto& m : s.motions)
      if (!m.until_clear) motion = std::max(motion, m.distance / m.velocity.norm());
    t_max += motion + c.settle_max_time;
  }
  if (t_max / c.dt > static_cast<double>(max_steps)) {
    std::ostringstream m;
    m << "the stages may run " << t_max << " s of simulated time, " << t_max / c.dt
      << " steps of " << c.dt << " s, more than run.max_steps = " << max_steps
      << ": check the time step, the stage durations and the motion speeds (or raise run.max_steps)";
    cfg.fail(dt > 0 ? "time.dt" : "time.dt_fraction", fmt_number(dt > 0 ? dt : frac), m.str());
  }

  cfg.check_unknown_keys();
  return c;
}

}  // namespace ss
