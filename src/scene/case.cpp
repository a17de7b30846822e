#include "scene/case.h"

#include "core/error.h"
#include "scene/devices.h"
#include "shapes/registry.h"

#include <cmath>
#include <sstream>

namespace ss {

Config load_case_config(const CaseOverrides& o) {
  Config cfg;
  if (!o.case_path.empty()) {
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

PairParams read_pair(Config& cfg, const std::string& table, double kt_over_kn, double e_star,
                     double g_star, const std::string& normal, const std::string& rolling,
                     double eta_r) {
  PairParams p;
  // Rolling friction only means something with a rolling model: refuse it otherwise, rather than
  // ignore it silently.
  if (rolling == "none" && cfg.has(table + ".rolling_friction"))
    cfg.fail(table + ".rolling_friction", "", "contact.rolling is \"none\": set contact.rolling = "
             "\"constant_torque\" or \"epsd\" to use a rolling friction");
  if (rolling != "none") p.mu_r = cfg.number(table + ".rolling_friction", Bounds::closed(0, 10), "");
  p.eta_r = eta_r;
  p.kn = cfg.number(table + ".kn", Bounds::positive(), "N/m");
  const double phi = cfg.number(table + ".friction_deg", Bounds::closed(0, 89.9), "degrees");
  p.mu = std::tan(deg2rad(phi));
  p.restitution = cfg.number(table + ".restitution", Bounds::open_closed(0, 1), "");
  // Linear: the damping ratio that gives exactly e with the force-free end of contact; Hertz: the
  // classic relation (Tsuji's dashpot; restitution then approximate, see docs/models.md).
  p.zeta = normal == "linear" ? damping_ratio_no_attraction(p.restitution)
                              : damping_ratio(p.restitution);
  p.kt_over_kn = kt_over_kn;
  p.e_star = e_star;
  p.g_star = g_star;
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

  // Every representation's section is read (so typos in any of them are caught); the chosen one
  // builds the template.
  for (const auto& r : representations()) {
    if (c.shape == r.name) {
      c.tmpl = r.build(cfg);
    } else {
      Config scratch = cfg;  // validate the other sections without recording them
      (void)r.build(scratch);
      cfg.mark_known(std::string("shape.") + r.name);
    }
  }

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
  if (law.rolling == "none" && cfg.has("contact.rolling_damping"))
    cfg.fail("contact.rolling_damping", "", "contact.rolling is \"none\"; only epsd uses it");
  if (law.rolling == "constant_torque" && cfg.has("contact.rolling_damping"))
    cfg.fail("contact.rolling_damping", "", "only contact.rolling = \"epsd\" has rolling damping");
  // Ai et al. (2011) use eta_r = 0.3 for the EPSD model.
  const double eta_r = law.rolling == "epsd"
                           ? cfg.number("contact.rolling_damping", 0.3, Bounds::closed(0, 1), "")
                           : 0.0;
  c.phys.particle_particle = read_pair(cfg, "contact.particle_particle", kt_over_kn, e_star, g_star,
                                       law.normal, law.rolling, eta_r);
  c.phys.particle_wall = read_pair(cfg, "contact.particle_wall", kt_over_kn, e_star, g_star,
                                   law.normal, law.rolling, eta_r);

  c.phys.gravity = cfg.vec3("gravity.g", Vec3(0, 0, -9.81));
  double rmax = 0;
  for (const auto& e : c.tmpl.elements) rmax = std::max(rmax, e.radius);
  c.phys.skin = rmax * cfg.number("solver.skin_fraction", 0.25, Bounds::open_closed(0, 2), "");
  c.phys.global_damping = cfg.number("solver.global_damping", 0.0, Bounds::closed(0, 0.99), "");

  // Time step.
  const double fref = cfg.number("time.reference_force", 0.1, Bounds::positive(), "N");
  c.ts = estimate_time_step({c.tmpl}, law, c.phys.particle_particle, c.phys.particle_wall, fref);
  const double dt = cfg.number("time.dt", 0.0, Bounds::nonneg(), "s");
  const double frac = cfg.number("time.dt_fraction", 0.2, Bounds::positive(), "");
  c.dt = dt > 0 ? dt : frac * c.ts.dt_cr;
  if (c.dt > c.ts.dt_stable && !o.force) {
    std::ostringstream s;
    s << "the time step " << c.dt << " s is above the stable step " << c.ts.dt_stable
      << " s (sqrt(m_eff / k_max), m_eff = " << c.ts.m_eff << " kg, " << c.ts.how
      << "); choose time.dt <= " << c.ts.dt_stable << " or time.dt_fraction <= "
      << c.ts.dt_stable / c.ts.dt_cr << ", or pass --force to run anyway";
    cfg.fail(dt > 0 ? "time.dt" : "time.dt_fraction", std::to_string(dt > 0 ? dt : frac), s.str());
  }

  c.rest.speed = cfg.number("rest.speed", Bounds::positive(), "m/s");
  c.rest.check_interval = cfg.number("rest.check_interval", 0.01, Bounds::positive(), "s");
  c.settle_min_time = cfg.number("stages.settle_min_time", 0.1, Bounds::nonneg(), "s");
  c.settle_max_time = cfg.number("stages.settle_max_time", 4.0, Bounds::positive(), "s");
  c.series_interval = cfg.number("output.series_interval", 0.01, Bounds::positive(), "s");
  c.checkpoint_interval = cfg.number("output.checkpoint_interval", 0.0, Bounds::nonneg(), "s");

  // Device keys are read (and checked) here too, so `info` and the run fail alike.
  auto dev = make_device(c.device);
  dev->configure(cfg, c.scale, c.tmpl);
  if (custom) c.particles = dev->particle_count();

  cfg.check_unknown_keys();
  return c;
}

}  // namespace ss
