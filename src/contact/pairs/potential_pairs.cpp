// Batch kernels of the potential element: potential-potential, sphere-potential (canonical order:
// a = the sphere element, b = the potential element) and potential against each wall kind. Each
// candidate keeps a warm start in ContactSet::kernel_state: pairs (kPairState doubles) store x*
// in the body frame of b's body and the dual weight w (0: none), then the certificate of a pair
// last proven apart (pairs::PairApartCert, named by the fingerprints of its two geometries); walls (8 doubles) store q* in the
// particle's body frame with a validity flag, and the particle's deepest point (body frame) with
// its multiplier.
#include "contact/pair_table.h"
#include "contact/pairs/potential_contact.h"

#include <algorithm>
#include <atomic>

namespace ss {

namespace {

/// Kernel state of a pair candidate: x* in b's body frame (3) and w; then the kept certificate of
/// a pair proven apart: the fingerprints of the two geometries it was proven for (0: none kept),
/// the point in a's and b's body frames and the gradients there (body frames), and the values
/// (pairs::PairApartCert). The fingerprints come first, next to the warm start: a row that keeps
/// none is read and written there only.
constexpr int kPairState = 20;
constexpr int kCertFingerprints = 4;
constexpr int kCertFrom = 6;

/// The certificate of row state st.
inline pairs::PairApartCert cert_of(const double* st) {
  const double* c0 = st + kCertFrom;
  pairs::PairApartCert c;
  c.yA = Vec3(c0[0], c0[1], c0[2]);
  c.gA = Vec3(c0[3], c0[4], c0[5]);
  c.yB = Vec3(c0[6], c0[7], c0[8]);
  c.gB = Vec3(c0[9], c0[10], c0[11]);
  c.fA = c0[12];
  c.fB = c0[13];
  return c;
}

/// The warm start's point in the world (b at xb, Rb), and back: the one expression of each, so
/// that a pair kept apart without a solve stores what its solve would have.
inline Vec3 warm_to_world(const Vec3& xb, const Mat3& Rb, const double* st) {
  return xb + Rb * Vec3(st[0], st[1], st[2]);
}
inline Vec3 warm_to_body(const Vec3& xb, const Mat3& Rb, const Vec3& x) { return Rb.transpose() * (x - xb); }

/// Kernel state of a wall candidate: q* (3, body frame), its flag, the deepest point (3, body
/// frame) and its multiplier mu (0: none).
constexpr int kWallState = 8;

/// Process-wide totals; each call (a range of candidates) adds its own sum once.
std::atomic<std::uint64_t> g_solves{0}, g_fallbacks{0}, g_nonconverged{0}, g_iterations{0},
    g_fast{0}, g_wall_fallbacks{0}, g_kept_apart{0};

void add(const pairs::PotentialStats& s) {
  g_solves.fetch_add(s.solves, std::memory_order_relaxed);
  g_fallbacks.fetch_add(s.fallbacks, std::memory_order_relaxed);
  g_nonconverged.fetch_add(s.nonconverged, std::memory_order_relaxed);
  g_iterations.fetch_add(s.iterations, std::memory_order_relaxed);
  g_fast.fetch_add(s.fast, std::memory_order_relaxed);
  g_wall_fallbacks.fetch_add(s.wall_fallbacks, std::memory_order_relaxed);
  g_kept_apart.fetch_add(s.kept_apart, std::memory_order_relaxed);
}

const PotentialGeometry& body_geometry(const NarrowInput& in, std::uint32_t body) {
  return in.templates[in.body_tmpl[body]].geometry.as<PotentialGeometry>();
}

/// A body's potential geometry, the last template's kept (a scene has few, and its rows meet
/// them in long runs).
struct GeometryOf {
  const NarrowInput& in;
  std::uint16_t tmpl = 0;
  const PotentialGeometry* g = nullptr;
  const PotentialGeometry* operator()(std::uint32_t body) {
    const std::uint16_t t = in.body_tmpl[body];
    if (!g || t != tmpl) {
      g = &body_geometry(in, body);
      tmpl = t;
    }
    return g;
  }
};

template <bool kSphereA>
void batch_pair(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  pairs::PotentialStats total;
  // The candidates whose bounding spheres overlap are solved pairs::kPairLanes at a time
  // (pairs::potential_pairs: their KKT Newton, and the geometry of most contacts, in vector
  // lanes). Both bodies go in unposed: the lanes pose their planes, and a body is posed whole
  // only for the pairs finished one at a time. A sphere A is posed as a potential, once per run
  // of rows (candidates come grouped by a, the broad phase's order), in a ring of kG + 1: a
  // group refers to at most kG of them, and the last one stays for the next group.
  // Two queues, by whether the pair touched at the last step: a group of lanes costs what its
  // slowest lane does, and a group of pairs that stay apart ends at its first test (most do:
  // their warm start proves them apart) when no lane in it is touching. Each pair's result is
  // its own, so the order the groups run in changes nothing.
  constexpr int kG = pairs::kPairLanes;
  struct Queue {
    pairs::WorldPotential As[kG + 1], Bs[kG];
    const pairs::WorldPotential* Aw[kG];
    pairs::PotentialPose Ap[kG], Bp[kG];
    ContactGeom* gp[kG];
    pairs::PairWarm warm[kG];
    bool touch[kG];
    std::size_t row[kG];
    int m = 0, cur = -1;  // cur: the ring slot of the last sphere A posed
    std::uint32_t posed_a = ~0u;
  };
  Queue queues[2];
  GeometryOf geom_a{in}, geom_b{in};
  std::uint32_t last_a = ~0u;
  pairs::PotentialPose pose_a;
  auto flush = [&](Queue& q) {
    if constexpr (kSphereA)
      pairs::potential_pairs(q.Aw, q.Bp, q.Bs, q.m, q.gp, q.warm, q.touch, total);
    else
      pairs::potential_pairs(q.Ap, q.As, q.Bp, q.Bs, q.m, q.gp, q.warm, q.touch, total);
    for (int j = 0; j < q.m; ++j) {
      const std::size_t i = q.row[j];
      s.touching[i] = q.touch[j];
      if (ks >= 4) {
        const std::uint32_t body_b = in.elem_body[s.b[i]];
        const Mat3& Rb = in.body_R[body_b];
        const Vec3 loc = warm_to_body(in.body_x[body_b], Rb, q.warm[j].x);
        double* st = &s.kernel_state[i * ks];
        st[0] = loc.x();
        st[1] = loc.y();
        st[2] = loc.z();
        st[3] = q.warm[j].w;
        if (ks >= kPairState) {
          // A pair proven apart by its certificate keeps it, in the bodies' frames (a sphere A
          // keeps none: its side has no Hessian bound here).
          const pairs::PairWarm& wm = q.warm[j];
          st[kCertFingerprints] = 0;
          if (!kSphereA && wm.certified) {
            const Mat3& Ra = *q.Ap[j].R;
            const Vec3 ya = Ra.transpose() * (wm.x - q.Ap[j].x), ga = Ra.transpose() * wm.gA;
            const Vec3 gb = Rb.transpose() * wm.gB;
            const double v[14] = {ya.x(), ya.y(), ya.z(), ga.x(),  ga.y(),  ga.z(),  loc.x(),
                                  loc.y(), loc.z(), gb.x(), gb.y(), gb.z(), wm.fA, wm.fB};
            std::copy(v, v + 14, st + kCertFrom);
            st[kCertFingerprints] = q.Ap[j].g->fingerprint;
            st[kCertFingerprints + 1] = q.Bp[j].g->fingerprint;
          }
        }
      }
    }
    q.m = 0;
  };
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t a = s.a[i], b = s.b[i];
    const std::uint32_t body_b = in.elem_body[b];
    // Cheap bounding-sphere rejection before any pose is built.
    const double rs = in.elem_radius[a] + in.elem_radius[b];
    if ((in.elem_pos[a] - in.elem_pos[b]).squaredNorm() >= rs * rs) {
      s.touching[i] = 0;
      if (ks >= 4) s.kernel_state[i * ks + 3] = 0;
      if (ks >= kPairState) s.kernel_state[i * ks + kCertFingerprints] = 0;
      continue;
    }
    if constexpr (!kSphereA) {
      // A pair proven apart whose certificate still holds at the bodies' poses now, by the
      // bound pair_apart_kept proves: its solve would prove it apart at its first test and change
      // nothing but its warm start's round trip through the world and the counters, so that is
      // what is done, without posing either body. The same bits as the solve.
      double* st = ks >= kPairState ? &s.kernel_state[i * ks] : nullptr;
      const std::uint32_t body_a = in.elem_body[a];
      const PotentialGeometry* ga = st && st[kCertFingerprints] != 0 && st[3] > 0 ? geom_a(body_a) : nullptr;
      const PotentialGeometry* gb = ga ? geom_b(body_b) : nullptr;
      // (A fingerprint is never 0, so a row that keeps none matches no geometry.)
      if (ga && st[kCertFingerprints] == ga->fingerprint && st[kCertFingerprints + 1] == gb->fingerprint) {
        const double w = st[3];
        const double m = 2.0 * ((1.0 - w) * ga->k + w * gb->k);  // kkt_newton's, to the bit
        const double L = std::max(ga->bound_radius, gb->bound_radius);
        const Vec3& xb = in.body_x[body_b];
        const Mat3& Rb = in.body_R[body_b];
        const Vec3 x = warm_to_world(xb, Rb, st);
        const Vec3 loc = warm_to_body(xb, Rb, x);
        if (pairs::pair_apart_kept(cert_of(st), x, loc, w, L, m, ga->hessian_bound, gb->hessian_bound,
                                   in.body_x[body_a], in.body_R[body_a], Rb)) {
          st[0] = loc.x();
          st[1] = loc.y();
          st[2] = loc.z();
          st[3] = pairs::kept_weight(w);
          s.touching[i] = 0;
          ++total.solves;
          ++total.fast;
          ++total.iterations;
          ++total.kept_apart;
          continue;
        }
      }
    }
    Queue& q = queues[s.touching[i] ? 1 : 0];
    const int m = q.m;
    if constexpr (kSphereA) {
      if (a != q.posed_a) {
        q.cur = (q.cur + 1) % (kG + 1);
        pairs::pose_sphere_potential(in.elem_pos[a], in.elem_radius[a], q.As[q.cur]);
        q.posed_a = a;
      }
      q.Aw[m] = &q.As[q.cur];
    } else {
      if (a != last_a) {  // rows come grouped by a
        const std::uint32_t body_a = in.elem_body[a];
        pose_a = {geom_a(body_a), in.body_x[body_a], &in.body_R[body_a]};
        last_a = a;
      }
      q.Ap[m] = pose_a;
    }
    q.Bp[m] = {geom_b(body_b), in.body_x[body_b], &in.body_R[body_b]};
    q.warm[m] = pairs::PairWarm{};
    const double* st = ks >= 4 ? &s.kernel_state[i * ks] : nullptr;
    if (st && st[3] > 0) {
      q.warm[m].x = warm_to_world(in.body_x[body_b], in.body_R[body_b], st);
      q.warm[m].w = st[3];
    }
    q.gp[m] = &s.geom[i];
    q.row[m] = i;
    if (++q.m == kG) flush(q);
  }
  for (Queue& q : queues)
    if (q.m > 0) flush(q);
  add(total);
}

void batch_wall(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end) {
  const auto ks = static_cast<std::size_t>(s.kernel_stride);
  pairs::PotentialStats total;
  // The candidates within reach of their wall go to pairs::potential_walls kPairLanes at a time
  // (a cylinder shell's wall minima in vector lanes). Rows come grouped by particle: one pose
  // per run, in a ring of kG + 1 (a group refers to at most kG, and the last stays for the next).
  constexpr int kG = pairs::kPairLanes;
  pairs::WorldPotential As[kG + 1];
  const pairs::WorldPotential* Ap[kG];
  const Wall* Wp[kG];
  ContactGeom* gp[kG];
  pairs::WallWarm warm[kG];
  bool touch[kG];
  std::size_t row[kG];
  int m = 0, cur = -1;
  std::uint32_t posed_a = ~0u;
  auto flush = [&] {
    pairs::PotentialStats ps;
    pairs::potential_walls(Ap, Wp, m, gp, warm, touch, ps);
    for (int j = 0; j < m; ++j) {
      const std::size_t i = row[j];
      s.touching[i] = touch[j];
      if (ks >= kWallState) {
        const std::uint32_t body = in.elem_body[s.a[i]];
        const Mat3& R = in.body_R[body];
        const Vec3 x = in.body_x[body];
        const Vec3 lq = R.transpose() * (warm[j].q - x), lp = R.transpose() * (warm[j].p - x);
        double* st = &s.kernel_state[i * ks];
        st[0] = lq.x();
        st[1] = lq.y();
        st[2] = lq.z();
        st[3] = warm[j].valid ? 1.0 : 0.0;
        st[4] = lp.x();
        st[5] = lp.y();
        st[6] = lp.z();
        st[7] = warm[j].mu;
      }
    }
    ps.wall_fallbacks = ps.fallbacks;  // a wall's support-point fallback (line root)
    ps.fallbacks = 0;
    total += ps;
    m = 0;
  };
  for (std::size_t i = begin; i < end; ++i) {
    const std::uint32_t a = s.a[i];
    const Wall& w = in.walls[s.b[i]];
    if (!wall_within(w, in.elem_pos[a], in.elem_radius[a])) {
      s.touching[i] = 0;
      if (ks >= kWallState) {
        s.kernel_state[i * ks + 3] = 0;
        s.kernel_state[i * ks + 7] = 0;
      }
      continue;
    }
    const std::uint32_t body = in.elem_body[a];
    const Mat3& R = in.body_R[body];
    const Vec3 x = in.body_x[body];
    if (a != posed_a) {
      cur = (cur + 1) % (kG + 1);
      pairs::pose_potential(body_geometry(in, body), x, R, As[cur]);
      posed_a = a;
    }
    const double* st = ks >= kWallState ? &s.kernel_state[i * ks] : nullptr;
    warm[m] = pairs::WallWarm{};
    if (st && st[3] > 0) {
      warm[m].q = x + R * Vec3(st[0], st[1], st[2]);
      warm[m].valid = true;
    }
    if (st && st[7] > 0) {
      warm[m].p = x + R * Vec3(st[4], st[5], st[6]);
      warm[m].mu = st[7];
    }
    Ap[m] = &As[cur];
    Wp[m] = &w;
    gp[m] = &s.geom[i];
    row[m] = i;
    if (++m == kG) flush();
  }
  if (m > 0) flush();
  add(total);
}

}  // namespace

pairs::PotentialStats potential_counters() {
  pairs::PotentialStats s;
  s.solves = g_solves.load();
  s.fallbacks = g_fallbacks.load();
  s.nonconverged = g_nonconverged.load();
  s.iterations = g_iterations.load();
  s.fast = g_fast.load();
  s.wall_fallbacks = g_wall_fallbacks.load();
  s.kept_apart = g_kept_apart.load();
  return s;
}

void reset_potential_counters() {
  g_solves = 0;
  g_fallbacks = 0;
  g_nonconverged = 0;
  g_iterations = 0;
  g_fast = 0;
  g_wall_fallbacks = 0;
  g_kept_apart = 0;
}

void register_potential_pairs(PairTable& t) {
  t.add_element_kind(kElemPotential, "potential");
  t.pp[kElemPotential][kElemPotential] = &batch_pair<false>;
  t.pp_name[kElemPotential][kElemPotential] = "potential-potential";
  t.pp_state[kElemPotential][kElemPotential] = kPairState;
  t.pp[kElemSphere][kElemPotential] = &batch_pair<true>;
  t.pp_name[kElemSphere][kElemPotential] = "sphere-potential";
  t.pp_state[kElemSphere][kElemPotential] = 4;  // a sphere A keeps no certificate
  // 256 rows a chunk: each call ends its two queues with groups part full, so fewer and longer
  // calls fill more lanes (64 rows took 0.231 ms a settled 500-particle step, 256 rows 0.219);
  // at about 0.1 us per candidate a chunk is still some tens of microseconds of work.
  t.pp_chunk[kElemPotential][kElemPotential] = t.pp_chunk[kElemSphere][kElemPotential] = 256;
  for (int wk = 0; wk < kNumWallKinds; ++wk) {
    t.pw[kElemPotential][wk] = &batch_wall;
    t.pw_state[kElemPotential][wk] = kWallState;
    t.pw_chunk[kElemPotential][wk] = 64;
  }
  t.pw_name[kElemPotential][kWallPanel] = "potential-panel";
  t.pw_name[kElemPotential][kWallDisk] = "potential-disk";
  t.pw_name[kElemPotential][kWallCylinder] = "potential-cylinder";
  t.pw_name[kElemPotential][kWallMesh] = "potential-mesh";
  KernelCounters c;
  c.family = "potential";
  c.names = {"solves", "fast", "fallbacks", "wall_fallbacks", "nonconverged", "iterations", "kept_apart"};
  c.warn_if_nonzero = {false, false, true, true, true, false, false};
  c.read = [] {
    const pairs::PotentialStats s = potential_counters();
    return std::vector<std::uint64_t>{s.solves,       s.fast,       s.fallbacks, s.wall_fallbacks,
                                      s.nonconverged, s.iterations, s.kept_apart};
  };
  c.reset = &reset_potential_counters;
  t.counters.push_back(c);
}

}  // namespace ss
