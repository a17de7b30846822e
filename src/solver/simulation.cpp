#include "solver/simulation.h"

#include "contact/pair_table.h"
#include "core/error.h"
#include "solver/integrator.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace ss {

Simulation::Simulation(World& w, const PhysicsOptions& opt) : w_(w), opt_(opt), bp_(opt.skin) {
  if (!(opt.skin > 0)) throw RuntimeError("the Verlet skin must be positive");
  law_ = select_law(opt.law);
  const int stride = opt.law.history_size();
  w_.pp.stride = stride;
  w_.pw.stride = stride;
  // Only a law with rolling resistance has the per-contact couple array.
  w_.pp.has_couple = w_.pw.has_couple = opt.law.rolling != "none";

  // Which pair types can occur: element kinds present among templates, wall kinds present.
  std::set<int> ek;
  for (const auto& t : w_.templates)
    for (const auto& e : t.elements) ek.insert(e.kind);
  std::set<int> wk;
  for (const auto& wl : w_.walls) wk.insert(wl.kind);
  const PairTable& tab = pair_table();
  std::string narrow;
  for (int a : ek)
    for (int b : ek) {
      if (b < a) continue;
      if (!tab.pp[a][b])
        throw RuntimeError(std::string("no contact kernel for element pair ") +
                           (tab.elem_name[a] ? tab.elem_name[a] : "?") + "-" +
                           (tab.elem_name[b] ? tab.elem_name[b] : "?"));
      narrow += std::string(narrow.empty() ? "" : ", ") + tab.pp_name[a][b];
      w_.pp.kernel_stride = std::max(w_.pp.kernel_stride, tab.pp_state[a][b]);
    }
  for (int a : ek)
    for (int b : wk) {
      if (!tab.pw[a][b])
        throw RuntimeError(std::string("no contact kernel for ") +
                           (tab.elem_name[a] ? tab.elem_name[a] : "?") + " against a " +
                           wall_kind_name(static_cast<WallKind>(b)) + " wall");
      narrow += std::string(narrow.empty() ? "" : ", ") + tab.pw_name[a][b];
      w_.pw.kernel_stride = std::max(w_.pw.kernel_stride, tab.pw_state[a][b]);
    }

  if (opt_.moving_walls) {
    stages_.push_back({"walls: kinematic motion", [this] {
                         for (Wall& wl : w_.walls) wl.origin += wl.velocity * w_.dt;
                       }});
  }
  {
    std::ostringstream s;
    s << "broad phase: cell grid, Verlet skin " << opt_.skin * 1e3 << " mm";
    stages_.push_back({s.str(), [this] {
                         if (bp_.needs_rebuild(w_)) bp_.rebuild(w_);
                       }});
  }
  stages_.push_back({"narrow phase: " + narrow, [this] { narrow_phase(); }});
  stages_.push_back({"contact law: " + opt_.law.describe() + " (history " +
                         std::to_string(stride) + " doubles/contact)",
                     [this] {
                       const LawInput in = law_input(w_);
                       law_(in, opt_.particle_particle, w_.pp, false);
                       law_(in, opt_.particle_wall, w_.pw, true);
                     }});
  stages_.push_back({"forces: gather per body", [this] { gather_contact_forces(w_); }});
  if (opt_.gravity.squaredNorm() > 0) {
    std::ostringstream s;
    s << "gravity: g = (" << opt_.gravity.x() << ", " << opt_.gravity.y() << ", "
      << opt_.gravity.z() << ") m/s^2 at the centre of mass";
    stages_.push_back({s.str(), [this] {
                         BodyArrays& B = w_.bodies;
                         const Vec3 g = opt_.gravity;
                         const auto n = static_cast<std::ptrdiff_t>(B.size());
#pragma omp parallel for schedule(static) if (n > kOmpMinItems)
                         for (std::ptrdiff_t i = 0; i < n; ++i) B.f[i] += B.mass[i] * g;
                       }});
  }
  if (opt_.global_damping > 0) {
    std::ostringstream s;
    s << "global damping: Cundall local, alpha = " << opt_.global_damping;
    stages_.push_back({s.str(), [this] {
                         BodyArrays& B = w_.bodies;
                         const double a = opt_.global_damping;
                         const auto n = static_cast<std::ptrdiff_t>(B.size());
#pragma omp parallel for schedule(static) if (n > kOmpMinItems)
                         for (std::ptrdiff_t i = 0; i < n; ++i)
                           for (int k = 0; k < 3; ++k) {
                             const double vk = B.v[i][k], wk2 = B.w[i][k];
                             if (vk != 0) B.f[i][k] -= a * std::abs(B.f[i][k]) * (vk > 0 ? 1 : -1);
                             if (wk2 != 0) B.t[i][k] -= a * std::abs(B.t[i][k]) * (wk2 > 0 ? 1 : -1);
                           }
                       }});
  }
  {
    std::size_t iso = 0, gen = 0;
    for (const auto& t : w_.templates) (t.isotropic ? iso : gen)++;
    std::string rot;
    if (iso) rot += "isotropic fast path";
    if (gen) rot += std::string(rot.empty() ? "" : " + ") + "DLM splitting (anisotropic)";
    stages_.push_back({"integrate: leapfrog; rotation " + rot, [this] { integrate_bodies(w_); }});
  }
}

NarrowInput narrow_input(const World& w) {
  NarrowInput in;
  in.elem_pos = w.elems.pos.data();
  in.elem_radius = w.elems.radius.data();
  in.elem_body = w.elems.body.data();
  in.body_x = w.bodies.x.data();
  in.body_q = w.bodies.q.data();
  in.body_tmpl = w.bodies.tmpl.data();
  in.templates = w.templates.data();
  in.walls = w.walls.data();
  return in;
}

LawInput law_input(const World& w) {
  return LawInput{w.bodies.x.data(), w.bodies.v.data(),         w.bodies.w.data(),
                  w.bodies.mass.data(), w.bodies.inv_inertia.data(), w.elems.body.data(),
                  w.walls.data(),       w.dt};
}

void Simulation::narrow_phase() {
  const PairTable& tab = pair_table();
  const NarrowInput in = narrow_input(w_);
  for (const auto& b : w_.pp.batches) tab.pp[b.kind_a][b.kind_b](in, w_.pp, b.begin, b.end);
  for (const auto& b : w_.pw.batches) tab.pw[b.kind_a][b.kind_b](in, w_.pw, b.begin, b.end);
}

void Simulation::step() {
  for (auto& s : stages_) s.run();
  w_.time += w_.dt;
  ++w_.step;
  for (auto& s : post_) s.run();
}

void Simulation::refresh_forces() {
  if (bp_.needs_rebuild(w_)) bp_.rebuild(w_);
  narrow_phase();
}

void Simulation::add_stage(std::string name, std::function<void()> fn) {
  post_.push_back({std::move(name), std::move(fn)});
}

std::vector<std::string> Simulation::stages() const {
  std::vector<std::string> out;
  for (const auto& s : stages_) out.push_back(s.name);
  for (const auto& s : post_) out.push_back(s.name);
  return out;
}

}  // namespace ss
