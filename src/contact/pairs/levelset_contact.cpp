#include "contact/pairs/levelset_contact.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <vector>

namespace ss::pairs {

namespace {

/// A patch with beta below this is flat (a face lying on the other surface: its depths are a
/// linear function of the position), and is shared among the quadrants of its tangent plane.
constexpr double kFlatBeta = 0.1;
/// ... and has at least this many nodes (a few nodes always fit a plane).
constexpr double kFlatNodes = 12;
/// A quadrant of a flat patch with a smaller share of its force joins the largest one.
constexpr double kQuadrantShare = 0.02;

/// The conservative aggregation of a patch's node depths d_i into one overlap Delta
/// (docs/models.md): with S_p = sum_i d_i^p,
///   Delta = (S4 / S3) (1 + kappa (S2 S4 / S3^2 - 1)),  kappa = 15 / 4,
/// 1-homogeneous and C1 in the depths (nodes enter at d = 0 without a jump), equal to d when all
/// depths are equal (a flat face lying flat) and to the largest depth for depths spread
/// uniformly from 0 to it (the nodes of a spherical cap, or of a tilted face touching along a
/// strip). The patch's contact is the gradient of U = k Delta^2 / 2: force k Delta sum w_i n_i,
/// w_i = d Delta / d d_i, at sum w_i m_i / sum w_i.
struct PatchSum {
  static constexpr double kKappa = 15.0 / 4.0;
  double S2 = 0, S3 = 0, S4 = 0;
  double N = 0, Sd = 0, Sdd = 0, dmax = 0;
  Vec3 Sm = Vec3::Zero(), Sdm = Vec3::Zero(), Sdn = Vec3::Zero();
  Mat3 Smm = Mat3::Zero();
  double D = 0, a2 = 0, a3 = 0, a4 = 0, beta = 0;  // Delta, d Delta / d S_p, blend
  Vec3 F = Vec3::Zero(), P = Vec3::Zero();
  double W = 0;
  void add(double d, const Vec3& n, const Vec3& m) {
    const double d2 = d * d;
    S2 += d2;
    S3 += d2 * d;
    S4 += d2 * d2;
    N += 1;
    Sd += d;
    Sdd += d2;
    dmax = std::max(dmax, d);
    Sm += m;
    Sdm += d * m;
    Sdn += d * n;
    Smm += m * m.transpose();
  }
  void prepare() {
    if (!(S3 > 0)) return;
    const double A = S4 / S3, q = S2 * S4 / (S3 * S3), H = 1 + kKappa * (q - 1);
    D = A * H;
    a4 = H / S3 + A * kKappa * S2 / (S3 * S3);
    a3 = -H * S4 / (S3 * S3) - 2 * A * kKappa * S2 * S4 / (S3 * S3 * S3);
    a2 = A * kKappa * S4 / (S3 * S3);
    // How far the depths are from a linear function of the position in the tangent plane
    // (1 - R^2 of the least-squares plane): 0 for a flat face (lying flat or tilted), about 1
    // for a cap.
    const Vec3 nrm = Sdn.norm() > 0 ? Vec3(Sdn.normalized()) : Vec3::UnitZ();
    const Vec3 mb = Sm / N;
    const double db = Sd / N, vd = Sdd / N - db * db;
    double r2 = 1;
    if (vd > 1e-12 * db * db) {
      const Mat3 Pt = Mat3::Identity() - nrm * nrm.transpose();
      const Mat3 C = Pt * (Smm / N - mb * mb.transpose()) * Pt;
      const Vec3 b = Pt * (Sdm / N - db * mb);
      const Mat3 Cr = C + (1e-9 * C.trace() + 1e-300) * (nrm * nrm.transpose());
      Eigen::LDLT<Mat3> ldlt(Cr);
      r2 = std::clamp(b.dot(ldlt.solve(b)) / vd, 0.0, 1.0);
    }
    const double u = std::clamp(15.0 * (q - 1.0), 0.0, 1.0);
    // A few nodes always fit a plane: a patch of 4 nodes or fewer (a small cap) is taken as
    // curved, one of kFlatNodes or more by its shape, with a smooth step between.
    const double un = std::clamp((N - 4.0) / (kFlatNodes - 4.0), 0.0, 1.0);
    beta = 1 - (1 - (1 - r2) * u * u * (3 - 2 * u)) * un * un * (3 - 2 * un);
  }
  void accumulate(double d, const Vec3& n, const Vec3& m) {
    const double w = d * (2 * a2 + d * (3 * a3 + 4 * a4 * d));
    F += w * n;
    P += w * m;
    W += w;
  }
  bool finish(ContactGeom& g, double r_eff, const Vec3& fallback) const {
    const double fn = F.norm(), on = Sdn.norm();
    if (!(D > 0) || !(Sd > 0)) return false;
    const bool cons = W > 0 && fn > 0;
    const double b = cons ? beta : 1.0;
    const Vec3 nc = cons ? Vec3(F / fn) : Vec3::Zero(), no = on > 0 ? Vec3(Sdn / on) : fallback;
    const Vec3 nn = (1 - b) * nc + b * no;
    g.normal = nn.norm() > 0 ? Vec3(nn.normalized()) : fallback;
    g.overlap = std::min(D, dmax) * ((1 - b) * (cons ? fn : 0.0) + b);
    g.point = (1 - b) * (cons ? Vec3(P / W) : Vec3::Zero()) + b * (Sdm / Sd);
    g.r_eff = r_eff;
    return g.overlap > 0;
  }
};

/// One penetrating node: normal (B to A), middle point, depth.
struct Hit {
  Vec3 n, m;
  double d;
  std::uint32_t unit;  ///< the node's cluster (offset by the first body's cluster count)
};

/// The penetrating nodes of one candidate, grouped into patches at the end (make_patches).
/// A per-thread buffer: the kernels run candidates in parallel, one candidate per call.
struct Hits {
  std::vector<Hit> v;
  void add(const Vec3& n, const Vec3& m, double d, std::uint32_t unit) {
    v.push_back({n, m, d, unit});
  }
};

Hits& thread_hits() {
  thread_local Hits h;
  h.v.clear();
  return h;
}

/// Groups the hits into patches (levelset_contact.h) and fills out; false when there is none.
///
/// A patch is a connected region of penetrating nodes: the hits' clusters ("units") are linked
/// when their hit spheres (centroid and radius of the hits' middle points) lie within `gap` of
/// each other and their mean normals agree (dot > 0.5); the components of that graph are the
/// patches (a flat face in contact is one patch, separate lobe contacts are separate patches).
/// Cost O(hits + units^2). Patches beyond kLevelSetSlots join the kept patch with the nearest
/// centroid (counted); kept patches are ordered deepest first. Each patch is aggregated by
/// PatchSum.
bool make_patches(Hits& hits, double gap, double r_eff, const Vec3& fallback,
                  const Vec3& ref_dir, LevelSetContacts& out, LevelSetStats& st) {
  out.n = 0;
  const std::vector<Hit>& v = hits.v;
  const std::size_t nh = v.size();
  if (nh == 0) return false;
  struct Unit {
    Vec3 c = Vec3::Zero(), n = Vec3::Zero();
    double r = 0, dmax = 0;
    int count = 0, parent = 0;
  };
  thread_local std::vector<int> unit_of;  // unit id -> compact index, -1 when unused
  thread_local std::vector<Unit> units;
  thread_local std::vector<int> hit_unit;
  units.clear();
  hit_unit.resize(nh);
  for (std::size_t i = 0; i < nh; ++i) {
    const std::uint32_t u = v[i].unit;
    if (u >= unit_of.size()) unit_of.resize(u + 1, -1);
    if (unit_of[u] < 0) {
      unit_of[u] = static_cast<int>(units.size());
      units.push_back(Unit{});
      units.back().parent = unit_of[u];
    }
    Unit& U = units[static_cast<std::size_t>(unit_of[u])];
    hit_unit[i] = unit_of[u];
    U.c += v[i].m;
    U.n += v[i].n;
    U.dmax = std::max(U.dmax, v[i].d);
    ++U.count;
  }
  for (Unit& U : units) U.c /= U.count;
  for (std::size_t i = 0; i < nh; ++i) {
    Unit& U = units[static_cast<std::size_t>(hit_unit[i])];
    U.r = std::max(U.r, (v[i].m - U.c).norm());
  }
  for (std::size_t i = 0; i < nh; ++i) unit_of[v[i].unit] = -1;  // reset for the next call
  auto root = [&](int a) {
    while (units[static_cast<std::size_t>(a)].parent != a)
      a = units[static_cast<std::size_t>(a)].parent = units[static_cast<std::size_t>(units[static_cast<std::size_t>(a)].parent)].parent;
    return a;
  };
  const std::size_t nu = units.size();
  for (std::size_t a = 0; a < nu; ++a)
    for (std::size_t b = a + 1; b < nu; ++b) {
      const Unit &A = units[a], &B = units[b];
      if ((A.c - B.c).norm() > A.r + B.r + gap) continue;
      if (A.n.dot(B.n) <= 0.5 * A.n.norm() * B.n.norm()) continue;
      const int ra = root(static_cast<int>(a)), rb = root(static_cast<int>(b));
      if (ra != rb) units[static_cast<std::size_t>(std::max(ra, rb))].parent = std::min(ra, rb);
    }
  // Components, deepest first (ties: the lower unit index, i.e. hit order): patch index per root.
  thread_local std::vector<int> comp_of;  // root -> component
  thread_local std::vector<double> comp_depth;
  thread_local std::vector<Vec3> comp_c;
  thread_local std::vector<int> comp_count;
  comp_of.assign(nu, -1);
  comp_depth.clear();
  comp_c.clear();
  comp_count.clear();
  for (std::size_t a = 0; a < nu; ++a) {
    const int r = root(static_cast<int>(a));
    if (comp_of[static_cast<std::size_t>(r)] < 0) {
      comp_of[static_cast<std::size_t>(r)] = static_cast<int>(comp_depth.size());
      comp_depth.push_back(0);
      comp_c.push_back(Vec3::Zero());
      comp_count.push_back(0);
    }
    const int k = comp_of[static_cast<std::size_t>(r)];
    comp_depth[static_cast<std::size_t>(k)] = std::max(comp_depth[static_cast<std::size_t>(k)], units[a].dmax);
    comp_c[static_cast<std::size_t>(k)] += units[a].c * units[a].count;
    comp_count[static_cast<std::size_t>(k)] += units[a].count;
  }
  const std::size_t nc = comp_depth.size();
  thread_local std::vector<int> order, slot_of_comp;
  order.resize(nc);
  for (std::size_t k = 0; k < nc; ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    const double dx = comp_depth[static_cast<std::size_t>(x)], dy = comp_depth[static_cast<std::size_t>(y)];
    return dx != dy ? dx > dy : x < y;
  });
  const std::size_t kept = std::min(nc, static_cast<std::size_t>(kLevelSetSlots));
  slot_of_comp.assign(nc, -1);
  for (std::size_t j = 0; j < kept; ++j) slot_of_comp[static_cast<std::size_t>(order[j])] = static_cast<int>(j);
  for (std::size_t j = kept; j < nc; ++j) {  // merge the extra ones into the nearest kept patch
    const std::size_t k = static_cast<std::size_t>(order[j]);
    const Vec3 ck = comp_c[k] / comp_count[k];
    int best = 0;
    double bd = 1e300;
    for (std::size_t i = 0; i < kept; ++i) {
      const std::size_t ki = static_cast<std::size_t>(order[i]);
      const double d2 = (comp_c[ki] / comp_count[ki] - ck).squaredNorm();
      if (d2 < bd) {
        bd = d2;
        best = static_cast<int>(i);
      }
    }
    slot_of_comp[k] = best;
    ++st.patch_merges;
  }
  PatchSum ps[kLevelSetSlots];
  thread_local std::vector<int> patch_of;
  patch_of.resize(nh);
  for (std::size_t i = 0; i < nh; ++i) {
    const int r = root(hit_unit[i]);
    patch_of[i] = slot_of_comp[static_cast<std::size_t>(comp_of[static_cast<std::size_t>(r)])];
    ps[patch_of[i]].add(v[i].d, v[i].n, v[i].m);
  }
  for (std::size_t k = 0; k < kept; ++k) ps[k].prepare();
  for (std::size_t i = 0; i < nh; ++i) ps[patch_of[i]].accumulate(v[i].d, v[i].n, v[i].m);
  if (kept == 1 && ps[0].N >= kFlatNodes && ps[0].beta < kFlatBeta && ps[0].W > 0 &&
      ps[0].F.norm() > 0) {
    // One flat patch (a face lying on the other surface): its contact is shared among the
    // quadrants of its tangent plane about the centroid of its nodes (axes fixed to body a), so
    // that the face stands on up to four contacts, each with its own tangential spring: it
    // resists twisting about its normal and rocking, as a clump's lobes do.
    const PatchSum& p = ps[0];
    const Vec3 n = p.F.normalized(), c = p.Sm / p.N;
    Vec3 e1 = ref_dir - n * n.dot(ref_dir);
    if (e1.norm() < 0.3) e1 = n.unitOrthogonal();
    e1.normalize();
    const Vec3 e2 = n.cross(e1);
    Vec3 Pq[4] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    double Wq[4] = {0, 0, 0, 0};
    double extent = 0;
    for (std::size_t i = 0; i < nh; ++i) {
      const double d = v[i].d;
      const double w = d * (2 * p.a2 + d * (3 * p.a3 + 4 * p.a4 * d));
      const Vec3 t = v[i].m - c;
      const int q = (t.dot(e1) > 0 ? 1 : 0) + (t.dot(e2) > 0 ? 2 : 0);
      Pq[q] += w * v[i].m;
      Wq[q] += w;
      extent = std::max(extent, t.norm());
    }
    // A quadrant whose share is not clearly positive, or whose point lies beyond the patch's
    // nodes, joins the largest one.
    int big = 0;
    for (int q = 1; q < 4; ++q)
      if (Wq[q] > Wq[big]) big = q;
    for (int q = 0; q < 4; ++q)
      if (q != big && (!(Wq[q] > kQuadrantShare * p.W) || (Pq[q] / Wq[q] - c).norm() > extent)) {
        Pq[big] += Pq[q];
        Wq[big] += Wq[q];
        Wq[q] = 0;
      }
    // The quadrants share the patch's own contact (as if unsplit: overlap, normal, point) in
    // proportion to their weights, their points shifted so that the shares' mean is the patch's
    // point: the total force and torque are the patch's, also where a patch starts or stops being
    // split.
    ContactGeom whole;
    if (!p.finish(whole, r_eff, fallback)) return false;
    double Wk = 0;
    for (int q = 0; q < 4; ++q) Wk += Wq[q];
    const Vec3 shift = whole.point - p.P / p.W;
    for (int q = 0; q < 4; ++q) {
      if (!(Wq[q] > 0)) continue;
      ContactGeom& g = out.c[out.n++];
      g.normal = whole.normal;
      g.overlap = whole.overlap * Wq[q] / Wk;
      g.point = Pq[q] / Wq[q] + shift;
      g.r_eff = r_eff;
    }
    // Deepest first (the slot assignment does not depend on the order).
    return out.n > 0;
  }
  for (std::size_t k = 0; k < kept; ++k)
    if (ps[k].finish(out.c[out.n], r_eff, fallback)) ++out.n;
  return out.n > 0;
}

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  const double n = v.norm();
  return n > 0 ? Vec3(v / n) : fallback;
}

/// A's nodes as B sees them, made once per pair and direction: x_grid(B) = M x_body(A) + u, B's
/// centre pb in A's body frame, the normal for a zero gradient and the sign of the normals.
struct NodeMap {
  Mat3 M;
  Vec3 u, pb, fallback;
  double sign;
  NodeMap(const PosedLevelSet& A, const PosedLevelSet& B, double sign_)
      : M(B.G * A.R), u(B.G * A.x + B.t), pb(A.R.transpose() * (B.x - A.x)),
        fallback(unit_or(sign_ * (A.x - B.x), Vec3::UnitZ())), sign(sign_) {}
};

/// Node i of A in B's grid, the test of both node loops: a hit when phi_B < 0.
inline void test_node(const PosedLevelSet& A, const PosedLevelSet& B, const NodeMap& m, std::uint32_t i,
                      Hits& acc, std::uint32_t unit, LevelSetStats& st) {
  const LevelSetGeometry& ga = *A.g;
  const LevelSetGeometry& gb = *B.g;
  const double sign = m.sign;
  const Vec3& fallback = m.fallback;
  const Vec3 q = m.M * ga.nodes[i] + m.u;
  if (!gb.grid.maybe_negative(q)) return;  // every corner of its cell >= 0: not inside
  // One sample: the gradient only for a node inside (the same values as a second sample).
  const LevelSetSample s = gb.grid.sample(q, false, true);
  ++st.node_samples;
  if (!(s.phi < 0)) return;
  double d = -s.phi;
  if (s.saturated) {
    ++st.band_limited;
    d = std::min(d, gb.band_inside);
  }
  const Vec3 n = unit_or(B.G.transpose() * s.grad, sign * fallback);  // out of B, world
  const Vec3 x = A.x + A.R * ga.nodes[i];
  acc.add(sign * n, x + n * (0.5 * d), d, unit);
}

/// Nodes of A inside B. `sign` +1: the contact normal (B to A) is B's outward normal; -1: the
/// roles are swapped (A is the candidate's b), so the normal is flipped.
void nodes_inside(const PosedLevelSet& A, const PosedLevelSet& B, const NodeMap& m, Hits& acc,
                  std::uint32_t unit0, LevelSetStats& st) {
  const LevelSetGeometry& ga = *A.g;
  const LevelSetGeometry& gb = *B.g;
  const double RB = gb.bound_radius, RB2 = RB * RB;
  // B's centre in A's body frame (m.pb): the bounding-sphere tests of A's clusters and nodes run
  // there, over the coordinate arrays without a branch, and keep the indices that pass.
  const double bx = m.pb.x(), by = m.pb.y(), bz = m.pb.z();
  const std::size_t ncl = ga.clusters.size();
  thread_local std::vector<std::uint32_t> near_cl, near_nd;
  near_cl.resize(ncl);
  std::size_t nnear = 0;
  {
    const double *cx = ga.cl_x.data(), *cy = ga.cl_y.data(), *cz = ga.cl_z.data(), *cr = ga.cl_r.data();
    std::uint32_t* out = near_cl.data();
    for (std::size_t ci = 0; ci < ncl; ++ci) {
      const double dx = cx[ci] - bx, dy = cy[ci] - by, dz = cz[ci] - bz, reach = RB + cr[ci];
      out[nnear] = static_cast<std::uint32_t>(ci);
      nnear += dx * dx + dy * dy + dz * dz <= reach * reach ? 1 : 0;
    }
  }
  for (std::size_t c = 0; c < nnear; ++c) {
    const std::uint32_t ci = near_cl[c];
    const NodeCluster& cl = ga.clusters[ci];
    const Vec3 qc = m.M * cl.centre + m.u;
    // No node of the cluster reaches the cells where phi_B can be negative (exact: no result
    // changes), also where the cluster lies beyond B's stored band.
    if (gb.bound.lower(qc) > cl.radius) continue;
    near_nd.resize(cl.end - cl.begin);
    std::size_t nn = 0;
    {
      const double *px = ga.nd_x.data(), *py = ga.nd_y.data(), *pz = ga.nd_z.data();
      std::uint32_t* out = near_nd.data();
      for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
        const double dx = px[i] - bx, dy = py[i] - by, dz = pz[i] - bz;
        out[nn] = i;
        nn += dx * dx + dy * dy + dz * dz <= RB2 ? 1 : 0;
      }
    }
    for (std::size_t k = 0; k < nn; ++k) {
      test_node(A, B, m, near_nd[k], acc, unit0 + static_cast<std::uint32_t>(ci), st);
    }
  }
}

/// nodes_inside over the listed nodes only (ascending indices): the same node test, so the same
/// hits in the same order when the list holds every node that can be inside (NODE LISTS).
void nodes_inside_listed(const PosedLevelSet& A, const PosedLevelSet& B, const NodeMap& m, Hits& acc,
                         std::uint32_t unit0, LevelSetStats& st, const std::vector<std::uint16_t>& list) {
  const LevelSetGeometry& ga = *A.g;
  const double RB = B.g->bound_radius, RB2 = RB * RB;
  const double bx = m.pb.x(), by = m.pb.y(), bz = m.pb.z();
  const double *px = ga.nd_x.data(), *py = ga.nd_y.data(), *pz = ga.nd_z.data();
  for (const std::uint32_t i : list) {
    const double dx = px[i] - bx, dy = py[i] - by, dz = pz[i] - bz;
    if (!(dx * dx + dy * dy + dz * dz <= RB2)) continue;
    test_node(A, B, m, i, acc, unit0 + ga.node_cluster[i], st);
  }
}

/// The nodes of A that can come inside B within a relative motion of delta (NODE LISTS), in
/// ascending order; false when there are more than `cap`.
bool make_node_list(const PosedLevelSet& A, const PosedLevelSet& B, const NodeMap& m, double delta,
                    std::vector<std::uint16_t>& list, std::size_t cap) {
  const LevelSetGeometry& ga = *A.g;
  const LevelSetGeometry& gb = *B.g;
  const Mat3& M = m.M;
  const Vec3 &u = m.u, &pb = m.pb;
  const double RBd = gb.bound_radius + delta, RBd2 = RBd * RBd;
  const double tight = gb.grid.lipschitz >= 0 ? 1.001 * gb.grid.lipschitz * delta : -1.0;
  list.clear();
  for (std::size_t ci = 0; ci < ga.clusters.size(); ++ci) {
    const NodeCluster& cl = ga.clusters[ci];
    const double reach = RBd + cl.radius;
    if ((cl.centre - pb).squaredNorm() > reach * reach) continue;
    if (gb.bound.lower(M * cl.centre + u) > cl.radius + delta) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      if ((ga.nodes[i] - pb).squaredNorm() > RBd2) continue;
      const Vec3 q = M * ga.nodes[i] + u;
      if (gb.bound.lower(q) > delta) continue;
      // No cell within delta (a little more, for the rounding) has a negative corner (the
      // lattice is coarser than the grid).
      if (!gb.grid.maybe_negative_near(q, 1.001 * delta)) continue;
      // phi here exceeds what it can lose over a motion of delta: it stays positive at every
      // point within delta that lies in the box, and beyond the box the sample is +background.
      if (tight > 0 && gb.grid.in_box(q) && gb.grid.sample(q, false).phi > tight) continue;
      if (list.size() == cap) return false;
      list.push_back(static_cast<std::uint16_t>(i));
    }
  }
  return true;
}

/// The margin level of a direction's list (NODE LISTS): delta = h / 2^(level + 1), with the
/// number of steps the list has been used since it was made, in the last index word.
constexpr int kListLevels = 7;       // h / 2 to h / 128
constexpr int kListLevelNew = 1;     // a new list: h / 4
constexpr double kListAgeLong = 32;  // a list still valid after this many uses: made again, half delta
constexpr double kListAgeShort = 4;  // one the motion left after fewer uses: made again, twice delta
constexpr double kListAgeCap = 1 << 20;
/// delta / h per level (powers of two: the products are exact).
constexpr double kListMargin[kListLevels] = {1.0 / 2, 1.0 / 4, 1.0 / 8, 1.0 / 16, 1.0 / 32, 1.0 / 64, 1.0 / 128};

/// nodes_inside through the direction's kept list (h0: its first row, with the 16-double header;
/// h1: the second row), made again when the motion since it was made reaches the margin.
void nodes_inside_kept(const PosedLevelSet& A, const PosedLevelSet& B, double sign, Hits& acc,
                       std::uint32_t unit0, LevelSetStats& st, double* h0, double* h1) {
  const LevelSetGeometry& ga = *A.g;
  const NodeMap m(A, B, sign);
  const Mat3& M = m.M;
  const Vec3 &u = m.u, &pb = m.pb;
  // Word w of the indices: 16 in the first row after the header, then the second row; the last
  // word holds the margin level and the list's age (level + 8 age), not indices.
  auto word = [&](std::size_t w) -> double& { return w < kLevelSetListState - 16 ? h0[16 + w] : h1[w - (kLevelSetListState - 16)]; };
  double& meta = h1[kLevelSetListState - 1];
  // A list is used only when its header is one this code wrote (a length within the capacity,
  // or -1: too long, and a level in range) and the motion since is within its margin.
  const double code = h0[15];
  // (Integer arithmetic on the exact integer: no libm call in this per-pair path.)
  const bool meta_int = meta >= 0 && meta < 8 * (kListAgeCap + 1) &&
                        static_cast<double>(static_cast<std::int64_t>(meta)) == meta;
  const std::int64_t mi = meta_int ? static_cast<std::int64_t>(meta) : 0;
  const bool meta_ok = meta_int && (mi & 7) < kListLevels;
  const int level = meta_ok ? static_cast<int>(mi & 7) : kListLevelNew;
  const double age = meta_ok ? static_cast<double>(mi >> 3) : 0.0;
  const double delta = B.g->grid.h * kListMargin[level];
  const bool written = meta_ok && (code == -1.0 || (code >= 1.0 && code <= kLevelSetListNodes + 1.0 &&
                                                     code == std::floor(code)));
  bool valid = written;
  if (valid) {
    double dm = 0;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        const double e = M(r, c) - h0[3 * r + c];
        dm += e * e;
      }
    const double moved = std::sqrt(dm) * ga.bound_radius + (u - Vec3(h0[9], h0[10], h0[11])).norm();
    const double shifted = (pb - Vec3(h0[12], h0[13], h0[14])).norm();
    valid = std::max(moved, shifted) < 0.999 * delta;  // the factor covers the rounding; NaN: false
  }
  thread_local std::vector<std::uint16_t> list;
  if (valid && code > 0) {
    list.resize(static_cast<std::size_t>(code) - 1);
    for (std::size_t j = 0; j < list.size() && valid; j += 3) {
      const double dv = word(j / 3);
      valid = dv >= 0 && dv < 281474976710656.0;  // 2^48: three 16-bit indices
      const auto v = valid ? static_cast<std::uint64_t>(dv) : 0;
      for (std::size_t l = 0; l < 3 && j + l < list.size(); ++l) {
        list[j + l] = static_cast<std::uint16_t>(v >> (16 * l));
        valid = valid && list[j + l] < ga.nodes.size();
      }
    }
  }
  // The margin follows the pair's motion: a list the motion left soon is made again with twice
  // the margin, one still valid after kListAgeLong uses is made again with half (fewer nodes to
  // test per step). Any margin gives the same result; this only trades the nodes tested per step
  // against how often lists are made.
  const bool tighten = valid && age >= kListAgeLong && level < kListLevels - 1;
  if (valid && !tighten) {
    meta = level + 8 * std::min(age + 1, kListAgeCap);
  } else {
    ++st.list_builds;
    int lv = written ? level : kListLevelNew;
    if (tighten) lv = level + 1;
    else if (written && age < kListAgeShort) lv = std::max(lv - 1, 0);
    const double dl = B.g->grid.h * kListMargin[lv];
    const bool fits = ga.nodes.size() <= 65536 && make_node_list(A, B, m, dl, list, kLevelSetListNodes);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) h0[3 * r + c] = M(r, c);
    for (int k = 0; k < 3; ++k) {
      h0[9 + k] = u[k];
      h0[12 + k] = pb[k];
    }
    h0[15] = fits ? static_cast<double>(list.size() + 1) : -1.0;
    if (fits)
      for (std::size_t j = 0; j < list.size(); j += 3) {
        std::uint64_t v = 0;
        for (std::size_t l = 0; l < 3 && j + l < list.size(); ++l) v |= std::uint64_t{list[j + l]} << (16 * l);
        word(j / 3) = static_cast<double>(v);
      }
    meta = lv;
  }
  if (h0[15] < 0)
    nodes_inside(A, B, m, acc, unit0, st);  // too many nodes near: the full test
  else
    nodes_inside_listed(A, B, m, acc, unit0, st, list);
}

}  // namespace

PosedLevelSet posed_levelset(const LevelSetGeometry& g, const Vec3& x, const Mat3& R) {
  PosedLevelSet p;
  p.g = &g;
  p.x = x;
  p.R = R;
  // x_grid = rot x_body + off, x_body = R^T (x - xc).
  p.G = g.rot * R.transpose();
  p.t = g.off - p.G * x;
  return p;
}

bool levelset_levelset(const PosedLevelSet& A, const PosedLevelSet& B, LevelSetContacts& out,
                       LevelSetStats& st, const LevelSetLists* lists) {
  ++st.contacts;
  Hits& acc = thread_hits();
  const auto nca = static_cast<std::uint32_t>(A.g->clusters.size());
  if (lists) {
    nodes_inside_kept(A, B, 1.0, acc, 0, st, lists->row[0], lists->row[1]);
    nodes_inside_kept(B, A, -1.0, acc, nca, st, lists->row[2], lists->row[3]);
  } else {
    nodes_inside(A, B, NodeMap(A, B, 1.0), acc, 0, st);
    nodes_inside(B, A, NodeMap(B, A, -1.0), acc, nca, st);
  }
  const double ra = A.g->curvature_radius, rb = B.g->curvature_radius;
  return make_patches(acc, levelset_link_gap(*A.g, *B.g), ra * rb / (ra + rb),
                      unit_or(A.x - B.x, Vec3::UnitZ()), A.R.col(0), out, st);
}

bool sphere_levelset(const Vec3& c, double r, const PosedLevelSet& B, LevelSetContacts& out,
                     LevelSetStats& st) {
  ++st.contacts;
  out.n = 0;
  ContactGeom& g = out.c[0];
  const LevelSetGeometry& gb = *B.g;
  const double rb = gb.curvature_radius, reff = r * rb / (r + rb);
  const LevelSetSample s = B.sample(c);
  ++st.node_samples;
  if (!s.saturated) {
    const double d = r - s.phi;
    if (!(d > 0)) return false;
    g.normal = unit_or(s.grad, unit_or(c - B.x, Vec3::UnitZ()));
    g.overlap = d;
    g.point = c - g.normal * (r - 0.5 * d);
    g.r_eff = reff;
    out.n = 1;
    return true;
  }
  if (s.phi > 0 && gb.band_outside - 2 * gb.grid.h >= r) return false;  // farther than r
  // The centre is outside the stored band: B's nodes against the analytic sphere.
  ++st.sphere_fallbacks;
  Hits& acc = thread_hits();
  for (std::size_t ci = 0; ci < gb.clusters.size(); ++ci) {
    const NodeCluster& cl = gb.clusters[ci];
    const Vec3 cw = B.x + B.R * cl.centre;
    if ((cw - c).norm() > r + cl.radius) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      const Vec3 p = B.x + B.R * gb.nodes[i];
      const double dist = (p - c).norm();
      if (dist >= r) continue;
      const Vec3 n = unit_or(p - c, Vec3::UnitZ());  // out of the sphere (A)
      const double d = r - dist;
      acc.add(-n, p + n * (0.5 * d), d, static_cast<std::uint32_t>(ci));
    }
  }
  return make_patches(acc, levelset_link_gap(gb, gb), reff, unit_or(c - B.x, Vec3::UnitZ()),
                      B.R.col(0), out, st);
}

namespace {

/// A wall point q reaching into the body between its nodes (an edge or rim): sampled in the
/// body's grid, overlap -phi_A(q), normal -grad phi_A (like a sphere at a plate edge).
bool sample_contact(const PosedLevelSet& A, const Vec3& q, LevelSetContacts& out, LevelSetStats& st) {
  const LevelSetGeometry& ga = *A.g;
  const LevelSetSample s = A.sample(q);
  ++st.node_samples;
  if (!(s.phi < 0)) return false;
  double d = -s.phi;
  if (s.saturated) {
    ++st.band_limited;
    d = std::min(d, ga.band_inside);
  }
  ContactGeom& g = out.c[0];
  g.normal = -unit_or(s.grad, unit_or(q - A.x, Vec3::UnitZ()));
  g.overlap = d;
  g.point = q - g.normal * (0.5 * d);
  g.r_eff = ga.curvature_radius;
  out.n = 1;
  return true;
}

/// Level set against a mesh wall (two-sided), the rules of the analytic walls:
/// - the mesh point nearest the centre on the surface's boundary (the centre beyond an edge of a
///   plate, pouring over a rim): the wall meets the body at that point, sampled in the body's
///   grid (overlap -phi, normal -grad phi), as at an analytic panel's edge;
/// - otherwise a node lies beyond the surface when the segment from the body's centre to it
///   crosses a triangle; its overlap is its distance to the mesh and its normal points from it
///   to its closest point there. The nodes make patches as on any wall.
bool levelset_mesh(const PosedLevelSet& A, const Wall& w, LevelSetContacts& out, LevelSetStats& st) {
  const LevelSetGeometry& ga = *A.g;
  const MeshWall& m = *w.mesh;
  const Vec3 c = A.x - w.origin;  // wall frame
  bool boundary = false;
  const Vec3 qc = mesh_closest_point(m, c, &boundary) + w.origin;
  if (boundary) return sample_contact(A, qc, out, st);
  Hits& acc = thread_hits();
  Vec3 deepest_n = Vec3::Zero();
  double deepest = 0;
  for (std::size_t ci = 0; ci < ga.clusters.size(); ++ci) {
    const NodeCluster& cl = ga.clusters[ci];
    // skipped when clear of the mesh and on the centre's side (a cluster wholly beyond the
    // surface is farther than its radius from it, and all its nodes count)
    const Vec3 cc = c + A.R * cl.centre;
    if (!mesh_within(m, cc, cl.radius) && !mesh_segment_crosses(m, c, cc)) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      const Vec3 p = c + A.R * ga.nodes[i];
      ++st.node_samples;
      if (!mesh_segment_crosses(m, c, p)) continue;
      const Vec3 q = mesh_closest_point(m, p);
      const double d = (q - p).norm();
      if (!(d > 0)) continue;
      const Vec3 n = (q - p) / d;
      if (d > deepest) {
        deepest = d;
        deepest_n = n;
      }
      acc.add(n, p + n * (0.5 * d) + w.origin, d, static_cast<std::uint32_t>(ci));
    }
  }
  if (!(deepest > 0)) return false;
  return make_patches(acc, levelset_link_gap(ga, ga), ga.curvature_radius, deepest_n, A.R.col(0), out, st);
}

}  // namespace

bool levelset_wall(const PosedLevelSet& A, const Wall& w, LevelSetContacts& out,
                   LevelSetStats& st) {
  ++st.contacts;
  out.n = 0;
  if (w.kind == kWallMesh) return levelset_mesh(A, w, out, st);
  const LevelSetGeometry& ga = *A.g;
  // Signed height of p above the wall on the centre's side, the normal there, and whether p
  // lies within the wall's extent.
  double side = 1;
  if (w.kind == kWallCylinder) {
    const Vec3 rel = A.x - w.origin;
    side = (rel - rel.dot(w.normal) * w.normal).norm() < w.radius ? -1.0 : 1.0;  // -1: inside
  } else {
    side = (A.x - w.origin).dot(w.normal) >= 0 ? 1.0 : -1.0;
  }
  auto height = [&](const Vec3& p, Vec3* n, bool* within) {
    const Vec3 rel = p - w.origin;
    switch (w.kind) {
      case kWallPanel: {
        if (within) *within = std::abs(rel.dot(w.u)) <= w.half_u && std::abs(rel.dot(w.v)) <= w.half_v;
        if (n) *n = side * w.normal;
        return side * rel.dot(w.normal);
      }
      case kWallDisk: {
        const double a = rel.dot(w.normal);
        if (within) *within = (rel - a * w.normal).norm() <= w.radius;
        if (n) *n = side * w.normal;
        return side * a;
      }
      case kWallCylinder:
      default: {
        const double a = rel.dot(w.normal);
        const Vec3 radial = rel - a * w.normal;
        const double rho = radial.norm();
        if (within) *within = a >= w.axial_min && a <= w.axial_max;
        if (n) *n = (side > 0 ? 1.0 : -1.0) * unit_or(radial, w.u);
        return side > 0 ? rho - w.radius : w.radius - rho;
      }
    }
  };
  bool centre_within = false;
  height(A.x, nullptr, &centre_within);
  if (!centre_within) {
    // The centre is beyond an edge or rim (e.g. pouring over the top of a cylinder wall): the
    // side is not defined by the centre, and the wall meets the body at its edge. The edge point
    // nearest the centre, q, sampled in A's grid: overlap -phi_A(q), normal -grad phi_A (like a
    // sphere at a plate edge).
    return sample_contact(A, wall_closest_point(w, A.x), out, st);
  }
  // A prefilter in the body frame over the coordinate arrays: the same height, computed another
  // way (rounding apart), rules out the clusters and nodes farther than kWallTol above the wall;
  // what it passes takes the test above, so no result changes.
  constexpr double kWallTol = 1e-9;  // m, far above the rounding of either computation
  const Vec3 dd = A.R.transpose() * (A.x - w.origin), nb = A.R.transpose() * w.normal;
  const bool cyl = w.kind != kWallPanel && w.kind != kWallDisk;  // as in height()
  const double h0 = side * dd.dot(nb);  // plane: side (x - o).n = side (R^T (x - o)).(R^T n)
  const double sgn = side > 0 ? 1.0 : -1.0;
  auto body_height = [&](double x, double y, double z) {
    if (!cyl) return h0 + side * (x * nb.x() + y * nb.y() + z * nb.z());
    const double rx = dd.x() + x, ry = dd.y() + y, rz = dd.z() + z;
    const double a = rx * nb.x() + ry * nb.y() + rz * nb.z();
    return sgn * (std::sqrt(std::max(0.0, rx * rx + ry * ry + rz * rz - a * a)) - w.radius);
  };
  const std::size_t ncl = ga.clusters.size();
  thread_local std::vector<std::uint32_t> near_cl;
  near_cl.resize(ncl);
  std::size_t nnear = 0;
  const bool pre = ga.cl_x.size() == ncl && ga.nd_x.size() == ga.nodes.size();  // arrays made
  if (pre) {
    const double *cx = ga.cl_x.data(), *cy = ga.cl_y.data(), *cz = ga.cl_z.data(), *cr = ga.cl_r.data();
    for (std::size_t ci = 0; ci < ncl; ++ci) {
      near_cl[nnear] = static_cast<std::uint32_t>(ci);
      nnear += body_height(cx[ci], cy[ci], cz[ci]) - cr[ci] <= kWallTol ? 1 : 0;
    }
  } else {
    for (std::size_t ci = 0; ci < ncl; ++ci) near_cl[nnear++] = static_cast<std::uint32_t>(ci);
  }
  Hits& acc = thread_hits();
  const double *px = ga.nd_x.data(), *py = ga.nd_y.data(), *pz = ga.nd_z.data();
  for (std::size_t c = 0; c < nnear; ++c) {
    const std::uint32_t ci = near_cl[c];
    const NodeCluster& cl = ga.clusters[ci];
    if (height(A.x + A.R * cl.centre, nullptr, nullptr) > cl.radius) continue;
    for (std::uint32_t i = cl.begin; i < cl.end; ++i) {
      if (pre && body_height(px[i], py[i], pz[i]) > kWallTol) continue;
      const Vec3 p = A.x + A.R * ga.nodes[i];
      Vec3 n;
      bool within = false;
      const double hp = height(p, &n, &within);
      ++st.node_samples;
      if (!(hp < 0) || !within) continue;
      const double d = -hp;
      acc.add(n, p + n * (0.5 * d), d, static_cast<std::uint32_t>(ci));
    }
  }
  return make_patches(acc, levelset_link_gap(ga, ga), ga.curvature_radius, side * w.normal,
                      A.R.col(0), out, st);
}

}  // namespace ss::pairs
