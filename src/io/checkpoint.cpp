#include "io/checkpoint.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace ss::io {

namespace {
constexpr std::uint64_t kMagic = 0x3130545043535353ULL;  // "SSSCPT01"

void write_set(BinWriter& out, const ContactSet& s) {
  out.vec(s.a);
  out.vec(s.b);
  out.vec(s.hist);
  out.vec(s.couple);
  out.pod(s.stride);
  out.vec(s.kernel_state);
  out.pod(s.kernel_stride);
}
bool finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}
template <class V>
bool finite(const std::vector<V>& v) {
  for (const auto& x : v)
    if (!x.allFinite()) return false;
  return true;
}

void read_set(BinReader& in, ContactSet& s, const World& w, bool wall_set) {
  const char* name = wall_set ? "wall contacts" : "particle contacts";
  auto a = in.vec<std::uint32_t>();
  auto b = in.vec<std::uint32_t>();
  auto hist = in.vec<double>();
  auto couple = in.vec<Vec3>();
  const int stride = in.pod<int>();
  if (stride != s.stride) in.bad(std::string("has a history layout that differs from this case's law (") + name + ")");
  auto kstate = in.vec<double>();
  const int kstride = in.pod<int>();
  if (kstride != s.kernel_stride)
    in.bad(std::string("has a kernel state layout that differs from this case's pair kernels (") + name + ")");
  // Every index and size checked before anything uses them.
  const std::size_t n = a.size();
  const std::size_t nb_max = wall_set ? w.walls.size() : w.elems.size();
  if (b.size() != n || hist.size() != n * static_cast<std::size_t>(stride) ||
      kstate.size() != n * static_cast<std::size_t>(kstride) || (!couple.empty() && couple.size() != n))
    in.bad(std::string("is inconsistent: the ") + name + " arrays differ in length");
  for (std::size_t i = 0; i < n; ++i)
    if (a[i] >= w.elems.size() || b[i] >= nb_max || (!wall_set && a[i] == b[i]))
      in.bad(std::string("is inconsistent: ") + name + " row " + std::to_string(i) +
             " refers to an element or wall that does not exist");
  if (!finite(hist) || !finite(kstate) || !finite(couple))
    in.bad(std::string("holds non-finite contact history (") + name + ")");
  s.kernel_state = std::move(kstate);
  s.a = a;
  s.b = b;
  s.hist = std::move(hist);
  s.couple = std::move(couple);
  std::vector<std::uint8_t> kb;
  if (wall_set) {
    for (const auto& wl : w.walls) kb.push_back(wl.kind);
  } else {
    kb = w.elems.kind;
  }
  // Same keys on both sides: carries the history over and rebuilds batches and gather lists.
  merge_candidates(s, std::move(a), std::move(b), w.elems.kind, kb, w.elems.body, w.bodies.size(),
                   wall_set);
}
}  // namespace

void write_world_state(BinWriter& out, const World& w, const BroadPhase& bp) {
  out.pod(kMagic);
  const BodyArrays& B = w.bodies;
  out.pod<std::uint64_t>(B.size());
  out.vec(B.x);
  out.vec(B.q);
  out.vec(B.v);
  out.vec(B.L);
  out.vec(B.w);
  out.vec(B.alive);
  out.vec(w.elems.pos);
  out.vec(w.elems.alive);
  out.pod<std::uint64_t>(w.walls.size());
  for (const Wall& wl : w.walls) {
    out.pod(wl.origin);
    out.pod(wl.velocity);
  }
  write_set(out, w.pp);
  write_set(out, w.pw);
  out.pod(w.time);
  out.pod(w.dt);
  out.pod(w.step);
  out.pod(w.sunk);
  out.vec(bp.elem_ref());
  out.vec(bp.wall_ref());
  out.pod(bp.rebuilds());
}

void read_world_state(BinReader& in, World& w, BroadPhase& bp) {
  if (in.pod<std::uint64_t>() != kMagic) in.bad("is not a shapestudy checkpoint");
  BodyArrays& B = w.bodies;
  const std::size_t nb = B.size(), ne = w.elems.size();
  if (in.pod<std::uint64_t>() != nb) in.bad("has another body count than the case");
  auto x = in.vec<Vec3>();
  auto q = in.vec<Quat>();
  auto v = in.vec<Vec3>();
  auto L = in.vec<Vec3>();
  auto wv = in.vec<Vec3>();
  auto alive = in.vec<std::uint8_t>();
  auto pos = in.vec<Vec3>();
  auto ealive = in.vec<std::uint8_t>();
  if (x.size() != nb || q.size() != nb || v.size() != nb || L.size() != nb || wv.size() != nb ||
      alive.size() != nb || pos.size() != ne || ealive.size() != ne)
    in.bad("is inconsistent: the body or element arrays differ in length from the case");
  if (!finite(x) || !finite(v) || !finite(L) || !finite(wv) || !finite(pos))
    in.bad("holds non-finite positions or velocities");
  for (std::size_t i = 0; i < nb; ++i) {
    if (!q[i].coeffs().allFinite() || std::abs(q[i].norm() - 1.0) > 1e-6)
      in.bad("holds an orientation of body " + std::to_string(i) + " that is not a unit quaternion");
    if (alive[i] > 1) in.bad("holds a bad alive flag");
    // Element positions follow from the pose: a body moved without its elements (or the
    // reverse) is refused.
    const Mat3 R = q[i].toRotationMatrix();
    for (std::uint32_t k = 0; k < B.elem_count[i]; ++k) {
      const std::uint32_t e = B.elem_begin[i] + k;
      if (ealive[e] != alive[i]) in.bad("is inconsistent: element and body alive flags differ");
      const Vec3 expect = x[i] + R * w.elems.local[e];
      if ((pos[e] - expect).norm() > 1e-9 * (1.0 + expect.norm()))
        in.bad("is inconsistent: body " + std::to_string(i) + "'s elements are not where its pose puts them");
    }
  }
  B.x = std::move(x);
  B.q = std::move(q);
  for (std::size_t i = 0; i < nb; ++i)
    if (keeps_rotation(B, w.elems.local, w.elems.kind, i)) B.R[i] = B.q[i].toRotationMatrix();
  B.v = std::move(v);
  B.L = std::move(L);
  B.w = std::move(wv);
  B.alive = std::move(alive);
  w.elems.pos = std::move(pos);
  w.elems.alive = std::move(ealive);
  ++w.pose_epoch;
  if (in.pod<std::uint64_t>() != w.walls.size()) in.bad("has another wall count than the case");
  for (Wall& wl : w.walls) {
    wl.origin = in.pod<Vec3>();
    wl.velocity = in.pod<Vec3>();
    if (!wl.origin.allFinite() || !wl.velocity.allFinite()) in.bad("holds a non-finite wall state");
  }
  read_set(in, w.pp, w, false);
  read_set(in, w.pw, w, true);
  const double time = in.pod<double>();
  const double dt = in.pod<double>();
  const auto step = in.pod<std::int64_t>();
  const auto sunk = in.pod<std::int64_t>();
  if (!(std::isfinite(time) && time >= 0) || step < 0 || sunk < 0 ||
      sunk > static_cast<std::int64_t>(nb))
    in.bad("holds a bad time, step or sink count");
  if (dt != w.dt) {
    // Round-trip digits: the two may differ only in their last bits (the case's step is computed
    // from its materials and shape, and a build for another CPU may fuse multiply-adds).
    auto exact = [](double step_s) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", step_s);
      return std::string(buf);
    };
    in.bad("was made with another time step (" + exact(dt) + " s) than the case gives (" + exact(w.dt) +
           " s): a checkpoint resumes only at its own step. The case's step changes with the case, and "
           "in its last bits with another version or a build for another CPU; make the checkpoint "
           "anew with this build, or set time.dt to its step (--set time.dt=" + exact(dt) + ")");
  }
  w.time = time;
  w.step = step;
  w.sunk = sunk;
  auto er = in.vec<Vec3>();
  auto wr = in.vec<Vec3>();
  const auto nreb = in.pod<std::int64_t>();
  if (er.size() != ne || wr.size() != w.walls.size() || !finite(er) || !finite(wr) || nreb < 0)
    in.bad("holds a broad-phase state that does not fit the case");
  bp.restore(std::move(er), std::move(wr), nreb);
}

}  // namespace ss::io
