#include "io/checkpoint.h"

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
void read_set(BinReader& in, ContactSet& s, const World& w, bool wall_set) {
  auto a = in.vec<std::uint32_t>();
  auto b = in.vec<std::uint32_t>();
  auto hist = in.vec<double>();
  auto couple = in.vec<Vec3>();
  const int stride = in.pod<int>();
  if (stride != s.stride) throw RuntimeError("checkpoint history layout differs from this case's law");
  auto kstate = in.vec<double>();
  const int kstride = in.pod<int>();
  if (kstride != s.kernel_stride)
    throw RuntimeError("checkpoint kernel state layout differs from this case's pair kernels");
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
  if (in.pod<std::uint64_t>() != kMagic) throw RuntimeError("not a shapestudy checkpoint");
  BodyArrays& B = w.bodies;
  if (in.pod<std::uint64_t>() != B.size())
    throw RuntimeError("checkpoint body count differs from the case");
  B.x = in.vec<Vec3>();
  B.q = in.vec<Quat>();
  B.v = in.vec<Vec3>();
  B.L = in.vec<Vec3>();
  B.w = in.vec<Vec3>();
  B.alive = in.vec<std::uint8_t>();
  w.elems.pos = in.vec<Vec3>();
  w.elems.alive = in.vec<std::uint8_t>();
  if (in.pod<std::uint64_t>() != w.walls.size())
    throw RuntimeError("checkpoint wall count differs from the case");
  for (Wall& wl : w.walls) {
    wl.origin = in.pod<Vec3>();
    wl.velocity = in.pod<Vec3>();
  }
  read_set(in, w.pp, w, false);
  read_set(in, w.pw, w, true);
  w.time = in.pod<double>();
  w.dt = in.pod<double>();
  w.step = in.pod<std::int64_t>();
  w.sunk = in.pod<std::int64_t>();
  auto er = in.vec<Vec3>();
  auto wr = in.vec<Vec3>();
  const auto nreb = in.pod<std::int64_t>();
  bp.restore(std::move(er), std::move(wr), nreb);
}

}  // namespace ss::io
