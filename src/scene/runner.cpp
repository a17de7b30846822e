#include "scene/runner.h"

#include "contact/pair_table.h"
#include "core/config.h"
#include "core/error.h"
#include "core/version.h"
#include "io/checkpoint.h"
#include "io/frames.h"
#include "io/libversions.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <unistd.h>

namespace ss {

std::string now_iso8601() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

Trial::Trial(const CaseSetup& c) : c_(c) {
  device_ = make_device(c_.device);
  if (!device_) throw RuntimeError("unknown device " + c_.device);
  Config cfg = c_.cfg;
  device_->configure(cfg, c_.scale, c_.tmpl);
  const std::uint16_t t = world_.add_template(c_.tmpl);
  Rng rng(c_.seed);
  device_->build(world_, t, c_.particles, rng);
  generated_ = static_cast<std::int64_t>(world_.bodies.size());
  world_.dt = c_.dt;
  PhysicsOptions phys = c_.phys;
  stages_ = device_->stages();
  for (const auto& s : stages_) phys.moving_walls = phys.moving_walls || !s.motions.empty();
  sim_ = std::make_unique<Simulation>(world_, phys);
  const auto every = std::max<std::int64_t>(1, std::llround(c_.rest.check_interval / c_.dt));
  std::ostringstream sink;
  sink << "sinks: remove particles that left the device (every " << every << " steps)";
  sim_->add_stage(sink.str(), [this, every] {
    if (world_.step % every) return;
    bool any = false;
    for (std::uint32_t b = 0; b < world_.bodies.size(); ++b)
      if (world_.bodies.alive[b] && device_->should_sink(world_, b)) {
        st_.energy_removed += body_energy(b);
        world_.kill_body(b);
        any = true;
      }
    if (any) sim_->broad_phase().invalidate();
  });
  initial_ = io::BodySnapshot::of(world_);
  st_.stage_end_time.assign(stages_.size(), -1.0);
  min_element_radius_ = 1e300;
  for (const auto& e : c_.tmpl.elements) min_element_radius_ = std::min(min_element_radius_, e.radius);
  check_initial_state();
  reset_kernel_counters();
}

double Trial::body_energy(std::uint32_t b) const {
  const BodyArrays& B = world_.bodies;
  return 0.5 * B.mass[b] * B.v[b].squaredNorm() + 0.5 * B.L[b].dot(B.w[b]) -
         B.mass[b] * c_.phys.gravity.dot(B.x[b]);
}

double Trial::mechanical_energy() const {
  double e = 0;
  for (std::uint32_t b = 0; b < world_.bodies.size(); ++b)
    if (world_.bodies.alive[b]) e += body_energy(b);
  return e;
}

void Trial::check_initial_state() {
  // Elastic energy at the start (generated particles may touch a wall by the lattice jitter,
  // placed ones may overlap a little).
  sim_->refresh_forces();
  double elastic = 0, worst = 0;
  std::size_t worst_row = 0;
  bool worst_wall = false;
  const std::size_t placed = device_->placed_count();
  auto scan = [&](const ContactSet& s, const PairParams& p, bool wall) {
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!s.touching[i]) continue;
      const ContactGeom& g = s.geom[i];
      elastic += elastic_energy(c_.phys.law, p, g.overlap, g.r_eff);
      const bool is_placed = world_.elems.body[s.a[i]] < placed ||
                             (!wall && world_.elems.body[s.b[i]] < placed);
      if (!is_placed) continue;
      const double f = g.r_eff > 0 ? g.overlap / g.r_eff : 0.0;
      if (f > worst) {
        worst = f;
        worst_row = i;
        worst_wall = wall;
      }
    }
  };
  scan(world_.pp, c_.phys.particle_particle, false);
  scan(world_.pw, c_.phys.particle_wall, true);
  // The energy budget: what the start holds; the scale: the start plus what gravity can give
  // over the height of the scene.
  st_.energy_start = mechanical_energy() + elastic;
  double zmin = 1e300, zmax = -1e300, m = 0;
  for (std::uint32_t b = 0; b < world_.bodies.size(); ++b) {
    zmin = std::min(zmin, world_.bodies.x[b].z());
    zmax = std::max(zmax, world_.bodies.x[b].z());
    m += world_.bodies.mass[b];
  }
  for (const Wall& wl : world_.walls) {
    const Vec3 p = wall_closest_point(wl, Vec3(0, 0, -1e6));
    zmin = std::min(zmin, p.z());
  }
  const double height = std::max(0.0, zmax - zmin) + 2 * c_.tmpl.bound_radius;
  double ke = 0;
  for (std::uint32_t b = 0; b < world_.bodies.size(); ++b)
    ke += 0.5 * world_.bodies.mass[b] * world_.bodies.v[b].squaredNorm() +
          0.5 * world_.bodies.L[b].dot(world_.bodies.w[b]);
  st_.energy_scale = ke + elastic + m * c_.phys.gravity.norm() * height;

  if (c_.device != "custom") return;
  // Placed bodies: a deep overlap at the start is refused (it would launch them), and so is a
  // speed the time step cannot follow.
  if (worst > RunLimits::kMaxInitialOverlap) {
    const ContactSet& s = worst_wall ? world_.pw : world_.pp;
    const std::uint32_t ba = world_.elems.body[s.a[worst_row]];
    std::ostringstream m2;
    m2 << "body " << ba << " overlaps "
       << (worst_wall ? "wall '" + world_.walls[s.b[worst_row]].name + "'"
                      : "body " + std::to_string(world_.elems.body[s.b[worst_row]]))
       << " by " << s.geom[worst_row].overlap * 1e3 << " mm at the start, "
       << 100 * worst << " % of the contact radius (at most "
       << 100 * RunLimits::kMaxInitialOverlap << " % is accepted): place the bodies apart";
    throw ConfigError(c_.case_source, "scene.bodies", "", m2.str());
  }
  for (std::uint32_t b = 0; b < world_.bodies.size(); ++b) {
    const double sp = world_.bodies.v[b].norm() + world_.bodies.w[b].norm() * c_.tmpl.lever_arm;
    if (sp * c_.dt > RunLimits::kMaxStepFraction * min_element_radius_) {
      std::ostringstream m2;
      m2 << "body " << b << " moves " << sp * c_.dt * 1e3 << " mm in one time step of " << c_.dt
         << " s (speed " << sp << " m/s), more than " << RunLimits::kMaxStepFraction
         << " of the smallest element radius (" << min_element_radius_ * 1e3
         << " mm): it could pass through a wall; lower its velocity or time.dt_fraction";
      throw ConfigError(c_.case_source, "scene.bodies[" + std::to_string(b) + "].velocity", "",
                        m2.str());
    }
  }
}

void Trial::check_physics() {
  const double ke = world_.kinetic_energy();
  if (!std::isfinite(ke))
    throw UnstableError("the kinetic energy is not finite at t = " + fmt_number(world_.time) +
                        " s: the run is unstable (time step, overlap or stiffness)");
  // Energy from nowhere: what the bodies hold now (and took with them when they sank) can
  // exceed the start plus the walls' work only by integration error.
  const double now = mechanical_energy() + st_.energy_removed;
  const double supplied = st_.energy_start + sim_->wall_work();
  const double tol = RunLimits::kEnergyTolerance * (st_.energy_scale + std::abs(sim_->wall_work())) + 1e-15;
  if (now > supplied + tol) {
    std::ostringstream m;
    m << "energy from nowhere at t = " << world_.time << " s: the bodies hold " << now
      << " J (kinetic " << ke << " J) against " << supplied
      << " J supplied by the start, gravity and the walls: the run is unstable (a time step "
         "above the stable one, or a contact stiffer than the time step assumes)";
    throw UnstableError(m.str());
  }
  // Overlaps far beyond what the contact law is meant for.
  double worst = 0;
  auto scan = [&](const ContactSet& s) {
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.touching[i] && s.geom[i].r_eff > 0)
        worst = std::max(worst, s.geom[i].overlap / s.geom[i].r_eff);
  };
  scan(world_.pp);
  scan(world_.pw);
  if (worst > c_.max_overlap_fraction) {
    std::ostringstream m;
    m << "an overlap reached " << 100 * worst << " % of its contact radius at t = " << world_.time
      << " s (solver.max_overlap_fraction = " << c_.max_overlap_fraction
      << "): the contacts are too soft for the loads, or the run is unstable";
    throw UnstableError(m.str());
  }
}

bool Trial::at_rest() const {
  const std::size_t n = world_.alive_count();
  if (n == 0) return true;
  const double mean_ke = world_.kinetic_energy() / static_cast<double>(n);
  return mean_ke < 0.5 * c_.tmpl.mass * c_.rest.speed * c_.rest.speed;
}

double Trial::wall_now() const {
  return run_wall0_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - run_t0_).count();
}

void Trial::begin_stage(const StageDef& s) {
  st_.stage_begun = true;
  st_.prof_begin = sim_->profile().flat();
  st_.stage_wall_begin = wall_now();
  st_.stage_start = world_.time;
  st_.motions_end = s.motions.empty() ? world_.time : -1.0;
  st_.motion_start.clear();
  st_.motion_active.clear();
  for (const auto& m : s.motions) {
    world_.walls[m.wall].velocity = m.velocity;
    st_.motion_start.push_back(world_.walls[m.wall].origin);
    st_.motion_active.push_back(1);
  }
}

namespace {
// The run state in checkpoint order, written once for both directions (BinWriter and BinReader
// share the io() names), so writing and reading cannot drift apart.
template <class IO, class State, class Wall, class Start>
void transfer(IO& io, State& st, Wall& wall_time, Start& start_time) {
  io.io(st.stage);
  io.io(st.stage_begun);
  io.io(st.stage_start);
  io.io(st.motions_end);
  io.io(st.motion_start);
  io.io(st.motion_active);
  io.io(st.next_check);
  io.io(st.next_series);
  io.io(st.stage_end_time);
  io.io(st.series.time);
  io.io(st.series.kinetic_energy);
  io.io(st.series.contacts);
  io.io(st.series.bodies);
  io.io(st.series.stage);
  io.io(st.series.wall_force);
  io.io(st.warnings);
  io.io(st.prof_begin);
  io.io(st.stage_prof);
  io.io(st.stage_wall);
  io.io(st.stage_wall_begin);
  io.io(st.energy_start);
  io.io(st.energy_scale);
  io.io(st.energy_removed);
  io.io(st.wall_work);
  io.io(st.next_frame);
  io.io(st.frames);
  io.io(wall_time);
  io.io(start_time);
}

// The deactivation state in checkpoint order, written once for both directions likewise.
template <class IO, class State>
void transfer_sleep(IO& io, State& s) {
  io.io(s.asleep);
  io.io(s.rest);
  io.io(s.wall_velocity);
  for (auto& f : s.rows) {
    io.io(f.a);
    io.io(f.b);
    io.io(f.k);
    io.io(f.touching);
    io.io(f.force);
    io.io(f.couple);
    io.io(f.geom);
  }
}
}  // namespace

void Trial::checkpoint(const std::string& path) {
  st_.wall_work = sim_->wall_work();
  io::BinWriter out(path);
  out.str(c_.cfg.resolved_toml());
  io::write_world_state(out, world_, sim_->broad_phase());
  transfer(out, st_, wall_time_, start_time_);
  out.vec(sim_->profile().flat());
  if (sim_->sleep().on()) {
    const Sleep::State s = sim_->sleep().state(world_);
    transfer_sleep(out, s);
  }
  out.commit();
}

void Trial::resume(const std::string& path) {
  io::BinReader in(path);
  (void)in.str();  // the case, read by the caller to build this trial
  io::read_world_state(in, world_, sim_->broad_phase());
  transfer(in, st_, wall_time_, start_time_);
  sim_->restore_profile(StepProfile::from_flat(in.vec<double>()));
  sim_->set_wall_work(st_.wall_work);
  if (sim_->sleep().on()) {
    if (in.at_end())
      in.bad("holds no deactivation state, but the case has solver.deactivation = true");
    Sleep::State s;
    transfer_sleep(in, s);
    for (int k = 0; k < 2; ++k) {
      const Sleep::FrozenRows& f = s.rows[k];
      const ContactSet& S = k ? world_.pw : world_.pp;
      const std::size_t n = f.size();
      bool rows_ok = f.b.size() == n && f.k.size() == n && f.touching.size() == n &&
                     f.force.size() == n && f.geom.size() == n &&
                     f.couple.size() == (S.has_couple ? n : 0);
      for (std::size_t r = 0; rows_ok && r < n; ++r)
        rows_ok = f.touching[r] <= 1 && f.force[r].allFinite() && f.geom[r].normal.allFinite() &&
                  f.geom[r].point.allFinite() && std::isfinite(f.geom[r].overlap) &&
                  std::isfinite(f.geom[r].r_eff) && (f.couple.empty() || f.couple[r].allFinite());
      if (!rows_ok) in.bad("holds frozen contact rows that are damaged");
    }
    const std::size_t nb = world_.bodies.size();
    bool ok = s.asleep.size() == nb && s.rest.size() == nb && s.wall_velocity.size() == world_.walls.size();
    for (std::size_t i = 0; ok && i < nb; ++i)
      ok = s.asleep[i] <= world_.bodies.alive[i] && s.rest[i] >= 0 &&
           s.rest[i] <= c_.phys.sleep.steps;
    for (const Vec3& v : s.wall_velocity) ok = ok && v.allFinite();
    if (!ok) in.bad("holds a deactivation state that does not fit the case");
    if (!sim_->sleep().restore(world_, std::move(s)))
      in.bad("holds frozen contact rows that are not among its contact candidates");
  }
  if (!in.at_end()) in.bad("has extra data after the run state");
  // The run state must fit the case: stage index, per-motion arrays, series of equal length.
  const auto& se = st_.series;
  const std::size_t ns = se.time.size();
  const bool series_ok = se.kinetic_energy.size() == ns && se.contacts.size() == ns &&
                         se.bodies.size() == ns && se.stage.size() == ns &&
                         se.wall_force.size() == ns * 3 * world_.walls.size();
  const bool stage_ok = st_.stage >= 0 && st_.stage <= static_cast<int>(stages_.size()) &&
                        st_.stage_end_time.size() == stages_.size();
  bool motion_ok = st_.motion_start.size() == st_.motion_active.size();
  if (stage_ok && st_.stage < static_cast<int>(stages_.size()) && st_.stage_begun)
    motion_ok = motion_ok &&
                st_.motion_start.size() == stages_[static_cast<std::size_t>(st_.stage)].motions.size();
  const std::size_t width = sim_->profile().flat().size();
  const bool prof_ok = st_.stage_prof.size() == st_.stage_wall.size() * width &&
                       (st_.prof_begin.empty() || st_.prof_begin.size() == width);
  if (!series_ok || !stage_ok || !motion_ok || !prof_ok)
    in.bad("holds a run state that does not fit the case (stages, motions or series)");
  if (!std::isfinite(st_.energy_start) || !std::isfinite(st_.wall_work) || !std::isfinite(wall_time_))
    in.bad("holds a non-finite run state");
}

std::vector<std::string> Trial::frame_files() const {
  std::vector<std::string> out;
  for (std::int64_t k = 0; k < st_.frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame-%05lld.h5", static_cast<long long>(k));
    out.push_back(frames_dir_ + name);
  }
  return out;
}

void Trial::write_frame() {
  char name[32];
  std::snprintf(name, sizeof name, "/frame-%05lld.h5", static_cast<long long>(st_.frames));
  io::write_frame(frames_dir_ + name, world_, std::min(st_.stage, static_cast<int>(stages_.size()) - 1),
                  c_.frame_contacts);
  ++st_.frames;
  st_.next_frame += c_.frame_interval;
}

bool Trial::run(const RunControl& rc) {
  threads_ = rc.threads;
  frames_dir_ = c_.frame_interval > 0 ? rc.frames_dir : "";
  if (!frames_dir_.empty()) std::filesystem::create_directories(frames_dir_);
  gov_ = std::make_unique<ThreadGovernor>(rc.threads, rc.adaptive_threads);
  sim_->set_governor(gov_.get());
  struct Detach {
    Simulation& s;
    ~Detach() { s.set_governor(nullptr); }
  } detach{*sim_};
  if (!rc.resume_path.empty()) resume(rc.resume_path);
  if (start_time_.empty()) start_time_ = now_iso8601();
  if (!frames_dir_.empty() && st_.frames == 0) write_frame();  // the start
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const double wall0 = wall_time_;
  run_t0_ = t0;
  run_wall0_ = wall0;
  auto last_ckpt = t0;
  auto last_progress = t0;
  std::int64_t steps_at_progress = world_.step;
  const bool tty = rc.progress && isatty(2);

  while (st_.stage < static_cast<int>(stages_.size())) {
    const StageDef& s = stages_[static_cast<std::size_t>(st_.stage)];
    auto end_stage = [&] {
      for (const auto& m : s.motions) world_.walls[m.wall].velocity.setZero();
      st_.warnings += device_->check_after_stage(st_.stage, world_);
      st_.stage_end_time[static_cast<std::size_t>(st_.stage)] = world_.time;
      const std::vector<double> d =
          (sim_->profile() - StepProfile::from_flat(st_.prof_begin)).flat();
      st_.stage_prof.insert(st_.stage_prof.end(), d.begin(), d.end());
      st_.stage_wall.push_back(wall_now() - st_.stage_wall_begin);
      ++st_.stage;
      st_.stage_begun = false;
    };
    if (!st_.stage_begun) begin_stage(s);
    sim_->step();
    if (sim_->max_speed() * world_.dt > RunLimits::kMaxStepFraction * min_element_radius_) {
      std::ostringstream m;
      m << "a body moved " << sim_->max_speed() * world_.dt * 1e3 << " mm in one step at t = "
        << world_.time << " s (speed " << sim_->max_speed() << " m/s), more than "
        << RunLimits::kMaxStepFraction << " of the smallest element radius ("
        << min_element_radius_ * 1e3 << " mm): it can pass through a wall or a particle; the run "
           "is unstable, or needs a smaller time.dt_fraction";
      throw UnstableError(m.str());
    }
    // Motions by distance stop exactly at their target.
    for (std::size_t k = 0; k < s.motions.size(); ++k) {
      if (!st_.motion_active[k] || s.motions[k].until_clear) continue;
      Wall& w = world_.walls[s.motions[k].wall];
      const Vec3 d = w.origin - st_.motion_start[k];
      if (d.norm() >= s.motions[k].distance) {
        w.origin = st_.motion_start[k] + s.motions[k].velocity.normalized() * s.motions[k].distance;
        w.velocity.setZero();
        st_.motion_active[k] = 0;
      }
    }
    // A stage with a duration ends on time, whatever moves.
    if (s.duration >= 0 && world_.time - st_.stage_start >= s.duration - 0.5 * world_.dt) end_stage();
    if (world_.time + 0.5 * world_.dt >= st_.next_series) {
      st_.series.sample(world_.time, world_.kinetic_energy(),
                        static_cast<double>(world_.pp.touching_count() + world_.pw.touching_count()),
                        static_cast<double>(world_.alive_count()), st_.stage);
      for (const Wall& wl : world_.walls)
        st_.series.wall_force.insert(st_.series.wall_force.end(), {wl.force.x(), wl.force.y(), wl.force.z()});
      st_.next_series += c_.series_interval;
    }
    if (!frames_dir_.empty() && world_.time + 0.5 * world_.dt >= st_.next_frame) write_frame();
    if (world_.time + 0.5 * world_.dt >= st_.next_check) {
      st_.next_check += c_.rest.check_interval;
      for (std::size_t k = 0; k < s.motions.size(); ++k)
        if (st_.motion_active[k] && s.motions[k].until_clear && device_->cleared(world_, s.motions[k])) {
          world_.walls[s.motions[k].wall].velocity.setZero();
          st_.motion_active[k] = 0;
        }
      bool moving = false;
      for (auto a : st_.motion_active) moving = moving || a;
      if (!moving && st_.motions_end < 0) st_.motions_end = world_.time;
      check_physics();
      if (!moving && s.duration < 0) {
        const double since = world_.time - st_.motions_end;
        const double in_stage = world_.time - st_.stage_start;
        const bool rest = in_stage >= c_.settle_min_time && since >= 0.5 * c_.settle_min_time && at_rest();
        if (rest || since >= c_.settle_max_time) {
          if (!rest) {
            std::ostringstream w;
            w << "stage '" << s.name << "' ended after settle_max_time = " << c_.settle_max_time
              << " s without reaching rest (mean KE per body "
              << world_.kinetic_energy() / std::max<double>(1.0, static_cast<double>(world_.alive_count()))
              << " J)\n";
            st_.warnings += w.str();
          }
          end_stage();
        }
      }
      const auto now = clock::now();
      if (tty && std::chrono::duration<double>(now - last_progress).count() > 0.5) {
        const double sps = static_cast<double>(world_.step - steps_at_progress) /
                           std::chrono::duration<double>(now - last_progress).count();
        double eta = -1;
        for (std::size_t k = 0; k < s.motions.size(); ++k)
          if (st_.motion_active[k] && !s.motions[k].until_clear) {
            const double left = s.motions[k].distance -
                                (world_.walls[s.motions[k].wall].origin - st_.motion_start[k]).norm();
            eta = std::max(eta, left / s.motions[k].velocity.norm() / world_.dt / sps);
          }
        std::fprintf(stderr, "\r[%d/%zu %s] t = %.3f s, %.0f steps/s, %zu bodies%s        ",
                     std::min(st_.stage + 1, static_cast<int>(stages_.size())), stages_.size(),
                     s.name.c_str(), world_.time, sps, world_.alive_count(),
                     eta >= 0 ? (", stage motion ETA " + std::to_string(static_cast<int>(eta)) + " s").c_str() : "");
        last_progress = now;
        steps_at_progress = world_.step;
      }
      if (!rc.checkpoint_path.empty() && c_.checkpoint_interval > 0 &&
          std::chrono::duration<double>(now - last_ckpt).count() >= c_.checkpoint_interval) {
        wall_time_ = wall0 + std::chrono::duration<double>(now - t0).count();
        checkpoint(rc.checkpoint_path);
        last_ckpt = now;
      }
    }
    if (rc.stop_after_steps >= 0 && world_.step >= rc.stop_after_steps &&
        st_.stage < static_cast<int>(stages_.size())) {
      wall_time_ = wall0 + std::chrono::duration<double>(clock::now() - t0).count();
      if (!rc.checkpoint_path.empty()) checkpoint(rc.checkpoint_path);
      return false;
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  // The end state is always a frame.
  if (!frames_dir_.empty() && st_.next_frame - c_.frame_interval < world_.time - 0.5 * world_.dt)
    write_frame();
  wall_time_ = wall0 + std::chrono::duration<double>(clock::now() - t0).count();
  end_time_ = now_iso8601();
  done_ = true;
  return true;
}

io::TrialRecord Trial::record() const {
  io::TrialRecord r;
  r.code_version = code_version();
  r.library_versions = library_versions();
  r.case_toml = c_.cfg.resolved_toml();
  r.case_source = c_.case_source;
  r.shape = c_.shape;
  r.device = c_.device;
  r.label = c_.label;
  r.seed = static_cast<std::int64_t>(c_.seed);
  r.threads = threads_;
  r.thread_policy = gov_ ? gov_->summary() : "not run";
  if (!failure_.empty()) {
    r.status = "failed";
    r.failure = failure_;
  }
  r.start_time = start_time_;
  r.end_time = end_time_;
  r.wall_time_s = wall_time_;
  r.sim_time = world_.time;
  r.steps = world_.step;
  r.rebuilds = sim_->broad_phase().rebuilds();
  r.dt = world_.dt;
  r.dt_cr = c_.ts.dt_cr;
  r.dt_stable = c_.ts.dt_stable;
  r.scale = c_.scale;
  r.n_generated = generated_;
  r.n_left = static_cast<std::int64_t>(world_.alive_count());
  r.n_sunk = world_.sunk;
  r.mass = c_.tmpl.mass;
  r.volume = c_.tmpl.volume;
  r.inertia = {c_.tmpl.inertia.x(), c_.tmpl.inertia.y(), c_.tmpl.inertia.z()};
  for (const auto& s : sim_->stages()) r.pipeline += s + "\n";
  r.warnings = st_.warnings;
  r.kernel_counters = read_kernel_counters(&r.warnings);
  for (const auto& s : stages_) r.stage_names.push_back(s.name);
  r.stage_end_time = st_.stage_end_time;
  r.initial = initial_;
  r.final_state = io::BodySnapshot::of(world_);
  io::reference_spheres(world_, r.spheres, r.sphere_body);
  if (done_ && failure_.empty() && device_->has_measure()) {
    try {
      const AorMeasure m = device_->measure(world_);
      r.aor = m.ref;
      r.aor_body = m.body;
      r.aor_top = m.top;
      r.has_aor = true;
    } catch (const std::exception& e) {
      r.warnings += std::string("no AOR: ") + e.what() + "\n";
    }
  }
  r.series = st_.series;
  for (const Wall& wl : world_.walls) r.wall_names.push_back(wl.name);
  r.frame_files = frame_files();
  const std::size_t width = sim_->profile().flat().size();
  for (std::size_t k = 0; k < st_.stage_wall.size() && (k + 1) * width <= st_.stage_prof.size(); ++k) {
    io::StageProfile sp;
    sp.name = k < stages_.size() ? stages_[k].name : "stage " + std::to_string(k);
    sp.p = StepProfile::from_flat(std::vector<double>(
        st_.stage_prof.begin() + static_cast<std::ptrdiff_t>(k * width),
        st_.stage_prof.begin() + static_cast<std::ptrdiff_t>((k + 1) * width)));
    sp.wall_s = st_.stage_wall[k];
    double nb = 0, nc = 0, ns = 0;
    for (std::size_t i = 0; i < st_.series.time.size(); ++i)
      if (static_cast<std::size_t>(st_.series.stage[i]) == k) {
        nb += st_.series.bodies[i];
        nc += st_.series.contacts[i];
        ++ns;
      }
    if (ns > 0) {
      sp.mean_bodies = nb / ns;
      sp.mean_contacts = nc / ns;
    }
    r.profile.push_back(sp);
  }
  return r;
}

}  // namespace ss
