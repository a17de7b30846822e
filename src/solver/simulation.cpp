#include "solver/simulation.h"

#include "contact/pair_table.h"
#include "core/error.h"
#include "solver/integrator.h"

#include <algorithm>
#include <chrono>
#include <exception>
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

  // The pipeline as it runs: two parallel regions per step (contacts, bodies); each stage below
  // is there only when the scene asks for it. The names are what `info` prints.
  if (opt_.moving_walls) names_.push_back("walls: kinematic motion");
  {
    std::ostringstream s;
    s << "broad phase: cell grid, Verlet skin " << opt_.skin * 1e3 << " mm";
    names_.push_back(s.str());
  }
  names_.push_back("contacts (one parallel pass over chunks of candidates): narrow phase " + narrow +
                   "; contact law " + opt_.law.describe() + " (history " + std::to_string(stride) +
                   " doubles/contact)");
  std::string body = "bodies (one parallel pass): gather contact forces";
  body_opt_.gravity = opt_.gravity;
  body_opt_.global_damping = opt_.global_damping;
  if (opt_.gravity.squaredNorm() > 0) {
    std::ostringstream s;
    s << "; gravity g = (" << opt_.gravity.x() << ", " << opt_.gravity.y() << ", "
      << opt_.gravity.z() << ") m/s^2 at the centre of mass";
    body += s.str();
  }
  if (opt_.global_damping > 0) {
    std::ostringstream s;
    s << "; global damping: Cundall local, alpha = " << opt_.global_damping;
    body += s.str();
  }
  {
    std::size_t iso = 0, gen = 0;
    for (const auto& t : w_.templates) (t.isotropic ? iso : gen)++;
    std::string rot;
    if (iso) rot += "isotropic fast path";
    if (gen) rot += std::string(rot.empty() ? "" : " + ") + "DLM splitting (anisotropic)";
    body += "; integrate: leapfrog, rotation " + rot;
  }
  names_.push_back(body);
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

void Simulation::plan_chunks() {
  const PairTable& tab = pair_table();
  chunks_.clear();
  auto add = [&](ContactSet& set, bool wall, const ContactSet::Batch& b) {
    const BatchKernel k = wall ? tab.pw[b.kind_a][b.kind_b] : tab.pp[b.kind_a][b.kind_b];
    const auto rows = static_cast<std::size_t>(wall ? tab.pw_chunk_rows(b.kind_a, b.kind_b)
                                                    : tab.pp_chunk_rows(b.kind_a, b.kind_b));
    for (std::size_t i = b.begin; i < b.end; i += rows)
      chunks_.push_back({&set, k, wall, i, std::min(b.end, i + rows)});
  };
  for (const auto& b : w_.pp.batches) add(w_.pp, false, b);
  for (const auto& b : w_.pw.batches) add(w_.pw, true, b);
}

void Simulation::contact_phase() {
  plan_chunks();
  const NarrowInput in = narrow_input(w_);
  const LawInput law_in = law_input(w_);
  const auto n = static_cast<std::ptrdiff_t>(chunks_.size());
  // Exceptions cannot leave an OpenMP region: the first one is kept and thrown after it.
  std::exception_ptr error;
#pragma omp parallel for schedule(dynamic, 1) if (n >= kMinParallelChunks)
  for (std::ptrdiff_t c = 0; c < n; ++c) {
    const Chunk& k = chunks_[static_cast<std::size_t>(c)];
    try {
      k.kernel(in, *k.set, k.begin, k.end);
      law_(law_in, k.wall ? opt_.particle_wall : opt_.particle_particle, *k.set, k.wall, k.begin,
           k.end);
    } catch (...) {
#pragma omp critical(ss_contact_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

void Simulation::step() {
  using clock = std::chrono::steady_clock;
  clock::time_point t0;
  if (gov_) {
    gov_->begin_step();
    t0 = clock::now();
  }
  if (opt_.moving_walls)
    for (Wall& wl : w_.walls) wl.origin += wl.velocity * w_.dt;
  const bool rebuild = bp_.needs_rebuild(w_);
  if (rebuild) bp_.rebuild(w_);
  contact_phase();
  const double disp2 = step_bodies(w_, body_opt_, &bp_.elem_ref());
  bp_.note_displacement(disp2, w_.pose_epoch);
  if (gov_) gov_->end_step(std::chrono::duration<double>(clock::now() - t0).count(), !rebuild);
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
  std::vector<std::string> out = names_;
  for (const auto& s : post_) out.push_back(s.name);
  return out;
}

}  // namespace ss
