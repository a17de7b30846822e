#include "solver/simulation.h"

#include "contact/pair_table.h"
#include "core/config.h"
#include "core/error.h"
#include "solver/integrator.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <cmath>
#include <set>
#include <sstream>

namespace ss {

Simulation::Simulation(World& w, const PhysicsOptions& opt)
    : w_(w), opt_(opt), bp_(opt.skin), sleep_(opt.sleep) {
  prof_.cell_cpu_s.assign(cell_count(), 0.0);
  prof_.cell_rows.assign(cell_count(), 0);
  if (!(opt.skin > 0)) throw RuntimeError("the Verlet skin must be positive");
  law_ = select_law(opt.law);
  const int stride = opt.law.history_size();
  w_.pp.stride = stride;
  w_.pw.stride = stride;
  // Only a law with rolling resistance has the per-contact couple array.
  w_.pp.has_couple = w_.pw.has_couple = opt.law.has_couple();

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
                   " doubles/contact; " + law_path_name(LawPath::automatic) + ")");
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
  if (opt_.sleep.on) {
    std::ostringstream s;
    s << "deactivation: a body sleeps once it and every body it touches stay slower than "
      << opt_.sleep.speed * 1e3 << " mm/s for " << opt_.sleep.steps
      << " steps and no wall it touches moves (not integrated; contacts between sleepers, and "
         "with walls at rest, not computed); it wakes when a body it touches moves faster, a "
         "wall it touches moves, a body it touches is removed or a wall's velocity changes";
    names_.push_back(s.str());
  }
}

NarrowInput narrow_input(const World& w) {
  NarrowInput in;
  in.elem_pos = w.elems.pos.data();
  in.elem_radius = w.elems.radius.data();
  in.elem_body = w.elems.body.data();
  in.body_x = w.bodies.x.data();
  in.body_q = w.bodies.q.data();
  in.body_R = w.bodies.R.data();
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

std::size_t Simulation::cell_count() {
  return std::size_t{kMaxElemKinds} * kMaxElemKinds + std::size_t{kMaxElemKinds} * kNumWallKinds;
}

std::string Simulation::cell_name(std::size_t cell) {
  const PairTable& tab = pair_table();
  const char* n = nullptr;
  if (cell < kMaxElemKinds * kMaxElemKinds) {
    n = tab.pp_name[cell / kMaxElemKinds][cell % kMaxElemKinds];
  } else {
    const std::size_t c = cell - kMaxElemKinds * kMaxElemKinds;
    n = tab.pw_name[c / kNumWallKinds][c % kNumWallKinds];
  }
  return n ? n : "cell" + std::to_string(cell);
}

namespace {
std::uint16_t cell_of(bool wall, int a, int b) {
  return static_cast<std::uint16_t>(wall ? kMaxElemKinds * kMaxElemKinds + a * kNumWallKinds + b
                                         : a * kMaxElemKinds + b);
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

StepProfile StepProfile::operator-(const StepProfile& o) const {
  StepProfile d = *this;
  d.steps -= o.steps;
  d.rebuilds -= o.rebuilds;
  d.broad_s -= o.broad_s;
  d.rebuild_s -= o.rebuild_s;
  d.contacts_s -= o.contacts_s;
  d.bodies_s -= o.bodies_s;
  d.post_s -= o.post_s;
  d.asleep_body_steps -= o.asleep_body_steps;
  for (std::size_t k = 0; k < d.cell_cpu_s.size() && k < o.cell_cpu_s.size(); ++k) {
    d.cell_cpu_s[k] -= o.cell_cpu_s[k];
    d.cell_rows[k] -= o.cell_rows[k];
  }
  return d;
}

std::vector<double> StepProfile::flat() const {
  std::vector<double> v = {static_cast<double>(steps), static_cast<double>(rebuilds), broad_s,
                           rebuild_s, contacts_s, bodies_s, post_s};
  v.insert(v.end(), cell_cpu_s.begin(), cell_cpu_s.end());
  for (auto r : cell_rows) v.push_back(static_cast<double>(r));
  v.push_back(static_cast<double>(asleep_body_steps));
  return v;
}

StepProfile StepProfile::from_flat(const std::vector<double>& v) {
  StepProfile p;
  const std::size_t nc = Simulation::cell_count();
  if (v.size() != 7 + 2 * nc && v.size() != 8 + 2 * nc)
    throw RuntimeError("step profile of the wrong size in a checkpoint");
  // Counts and times are finite and not negative (a damaged checkpoint must not reach a cast).
  for (double x : v)
    if (!(x >= 0 && x < 4.6e18)) throw RuntimeError("step profile out of range in a checkpoint");
  p.steps = static_cast<std::int64_t>(v[0]);
  p.rebuilds = static_cast<std::int64_t>(v[1]);
  p.broad_s = v[2];
  p.rebuild_s = v[3];
  p.contacts_s = v[4];
  p.bodies_s = v[5];
  p.post_s = v[6];
  p.cell_cpu_s.assign(v.begin() + 7, v.begin() + 7 + static_cast<std::ptrdiff_t>(nc));
  for (std::size_t k = 0; k < nc; ++k) p.cell_rows.push_back(static_cast<std::int64_t>(v[7 + nc + k]));
  if (v.size() == 8 + 2 * nc) p.asleep_body_steps = static_cast<std::int64_t>(v[7 + 2 * nc]);
  return p;
}

void Simulation::plan_partition() {
  const int parts = body_parts(w_);
  if (!part_.fits(w_, parts)) plan_body_partition(w_, parts, part_);
  body_opt_.partition = &part_;
}

void Simulation::plan_chunks() {
  const PairTable& tab = pair_table();
  chunks_.clear();
  auto add = [&](ContactSet& set, bool wall, const ContactSet::Batch& b) {
    const BatchKernel k = wall ? tab.pw[b.kind_a][b.kind_b] : tab.pp[b.kind_a][b.kind_b];
    const auto rows = static_cast<std::size_t>(wall ? tab.pw_chunk_rows(b.kind_a, b.kind_b)
                                                    : tab.pp_chunk_rows(b.kind_a, b.kind_b));
    const std::uint16_t cell = cell_of(wall, b.kind_a, b.kind_b);
    const bool parts = part_.parts > 1;
    for (std::size_t i = b.begin; i < b.end;) {
      // A chunk ends where its part does, so that no part runs another's rows (and reads and
      // writes the lines of the other core).
      const std::size_t j = parts ? part_chunk_end(w_, part_, set, i, std::min(b.end, i + rows))
                                  : std::min(b.end, i + rows);
      const std::uint16_t part = parts ? part_.owner[w_.elems.body[set.a[i]]] : 0;
      chunks_.push_back({&set, k, wall, cell, i, j, 0, part});
      i = j;
    }
  };
  for (const auto& b : w_.pp.batches) add(w_.pp, false, b);
  for (const auto& b : w_.pw.batches) add(w_.pw, true, b);
}

void Simulation::contact_phase() {
  plan_partition();
  plan_chunks();
  const NarrowInput in = narrow_input(w_);
  const LawInput law_in = law_input(w_);
  const auto n = static_cast<std::ptrdiff_t>(chunks_.size());
  const std::size_t nc = cell_count();
  const int nt = n >= kMinParallelChunks ? omp_get_max_threads() : 1;
  thread_cell_cpu_.assign(static_cast<std::size_t>(nt) * nc, 0.0);
  const auto max_threads = static_cast<std::size_t>(omp_get_max_threads());
  if (busy_.threads() < max_threads) {
    busy_.contacts_s.resize(max_threads * ThreadBusy::kStride, 0.0);
    busy_.bodies_s.resize(max_threads * ThreadBusy::kStride, 0.0);
  }
  // Exceptions cannot leave an OpenMP region: the first one is kept and thrown after it.
  std::exception_ptr error;
  auto run_chunk = [&](Chunk& k) {
    const auto t0 = std::chrono::steady_clock::now();
    k.rows_run = k.end - k.begin;
    const PairParams& pp = k.wall ? opt_.particle_wall : opt_.particle_particle;
    try {
      const std::vector<std::uint8_t>& frozen = k.set->frozen;
      if (frozen.size() != k.set->size()) {
        k.kernel(in, *k.set, k.begin, k.end);
        law_(law_in, pp, *k.set, k.wall, k.begin, k.end);
      } else {
        // Runs of rows that are not frozen (the K rows of a pair share their flag, so a run
        // never splits a pair's sub-contacts).
        std::size_t i = k.begin;
        k.rows_run = 0;
        while (i < k.end) {
          while (i < k.end && frozen[i]) ++i;
          std::size_t j = i;
          while (j < k.end && !frozen[j]) ++j;
          if (j > i) {
            k.rows_run += j - i;
            k.kernel(in, *k.set, i, j);
            law_(law_in, pp, *k.set, k.wall, i, j);
          }
          i = j;
        }
      }
    } catch (...) {
#pragma omp critical(ss_contact_error)
      if (!error) error = std::current_exception();
    }
    thread_cell_cpu_[static_cast<std::size_t>(omp_get_thread_num()) * nc + k.cell] += seconds_since(t0);
  };
  // With parts (BodyPartition, more than kOmpMinBodies bodies) each thread runs the chunks of its
  // part: the rows it reads and writes here are the ones its body pass sums, and their bodies the
  // ones it integrates. Without (a small scene, whose body pass is serial) the threads take the
  // chunks as they come, so that heavy kernels (potential, level set) still share the work.
  const bool by_part = part_.parts > 1;
#pragma omp parallel if (n >= kMinParallelChunks)
  {
    const int tid = omp_get_thread_num(), nth = omp_get_num_threads();
    if (by_part || nth == 1) {
      if (by_part) prefetch_part_contacts(w_, part_, static_cast<std::size_t>(tid));
      for (std::ptrdiff_t c = 0; c < n; ++c) {
        Chunk& k = chunks_[static_cast<std::size_t>(c)];
        if (nth == 1 || k.part % nth == tid) run_chunk(k);
      }
    } else {
#pragma omp for schedule(dynamic, 1)
      for (std::ptrdiff_t c = 0; c < n; ++c) run_chunk(chunks_[static_cast<std::size_t>(c)]);
    }
  }
  if (error) std::rethrow_exception(error);
  // Force on each wall (from the particles) and the work the moving walls do on them.
  if (!w_.walls.empty()) {
    for (Wall& wl : w_.walls) wl.force.setZero();
    const ContactSet& W = w_.pw;
    for (std::size_t i = 0; i < W.size(); ++i)
      if (W.touching[i]) w_.walls[W.b[i]].force -= W.force[i];
    for (const Wall& wl : w_.walls) wall_work_ -= wl.force.dot(wl.velocity) * w_.dt;
  }
  // Each thread's chunk times: per cell into the profile, and their sum as its working time.
  for (std::size_t t = 0; t < static_cast<std::size_t>(nt); ++t)
    for (std::size_t k = 0; k < nc; ++k) {
      prof_.cell_cpu_s[k] += thread_cell_cpu_[t * nc + k];
      busy_.contacts_s[t * ThreadBusy::kStride] += thread_cell_cpu_[t * nc + k];
    }
  for (const Chunk& k : chunks_) prof_.cell_rows[k.cell] += static_cast<std::int64_t>(k.rows_run);
}

void Simulation::step() {
  using clock = std::chrono::steady_clock;
  if (gov_) gov_->begin_step();
  const auto t0 = clock::now();
  if (sleep_.on()) sleep_.begin_step(w_);
  if (opt_.moving_walls)
    for (Wall& wl : w_.walls) wl.origin += wl.velocity * w_.dt;
  const bool rebuild = bp_.needs_rebuild(w_);
  if (rebuild) {
    const auto r0 = clock::now();
    bp_.rebuild(w_);
    if (sleep_.on()) sleep_.mark_all_rows(w_);
    prof_.rebuild_s += seconds_since(r0);
    ++prof_.rebuilds;
  }
  const auto t1 = clock::now();
  contact_phase();
  const auto t2 = clock::now();
  if (sleep_.on()) {
    body_opt_.asleep = sleep_.asleep().data();
    body_opt_.speed = sleep_.speed().data();
    prof_.asleep_body_steps += static_cast<std::int64_t>(sleep_.sleeping());
  }
  body_opt_.thread_busy_s = busy_.bodies_s.data();
  body_opt_.thread_busy_stride = ThreadBusy::kStride;
  const BodyStepResult br = step_bodies(w_, body_opt_, &bp_.elem_ref(), &bp_.elem_inv_allow2());
  if (sleep_.on() && br.finite) sleep_.end_step(w_);
  // A non-finite state stops here, before the broad phase would grid it.
  if (!br.finite) {
    w_.time += w_.dt;
    ++w_.step;
    throw UnstableError("a body's position or velocity is not finite at step " +
                        std::to_string(w_.step) + " (t = " + fmt_number(w_.time) +
                        " s): the run is unstable (time step, overlap or stiffness)");
  }
  bp_.note_displacement(br.max_ratio2, w_.pose_epoch);
  max_speed_ = br.max_speed;
  const auto t3 = clock::now();
  if (gov_) gov_->end_step(std::chrono::duration<double>(t3 - t0).count(), !rebuild);
  w_.time += w_.dt;
  ++w_.step;
  for (auto& s : post_) s.run();
  prof_.broad_s += std::chrono::duration<double>(t1 - t0).count();
  prof_.contacts_s += std::chrono::duration<double>(t2 - t1).count();
  prof_.bodies_s += std::chrono::duration<double>(t3 - t2).count();
  prof_.post_s += seconds_since(t3);
  ++prof_.steps;
}

void Simulation::refresh_forces() {
  if (bp_.needs_rebuild(w_)) {
    bp_.rebuild(w_);
    if (sleep_.on()) sleep_.mark_all_rows(w_);
  }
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
