#include "shapes/levelset/levelset_shape.h"

#include "core/error.h"
#include "shapes/levelset/levelset_vdb.h"
#include "shapes/mesh_io.h"
#include "shapes/reference_particle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

namespace ss {

namespace {

/// Raw moments int H, int x H, int x x^T H about the box centre `mid`.
struct Moments {
  double V = 0;
  Vec3 S1 = Vec3::Zero();
  Mat3 S2 = Mat3::Zero();
};

Moments moments(const DenseLevelSet& g, int stride, const Vec3& mid) {
  const double h = g.h * stride, eps = 1.5 * h, w = h * h * h;
  Moments m;
  for (int k = 0; k < g.nz; k += stride)
    for (int j = 0; j < g.ny; j += stride)
      for (int i = 0; i < g.nx; i += stride) {
        const double s = -static_cast<double>(g.at(i, j, k));  // > 0 inside
        if (s <= -eps) continue;
        const double H = s >= eps ? 1.0 : 0.5 * (1 + s / eps + std::sin(kPi * s / eps) / kPi);
        const Vec3 x = g.origin + g.h * Vec3(i, j, k) - mid;
        m.V += H * w;
        m.S1 += H * w * x;
        m.S2 += H * w * (x * x.transpose());
      }
  return m;
}

SolidProperties solid_of(const Moments& m, const Vec3& mid) {
  SolidProperties p;
  p.volume = m.V;
  const Vec3 c = m.S1 / m.V;
  const Mat3 Sc = m.S2 - m.V * c * c.transpose();
  p.inertia = Sc.trace() * Mat3::Identity() - Sc;
  p.centroid = c + mid;
  return p;
}

Vec3 box_mid(const DenseLevelSet& g) {
  return g.origin + 0.5 * g.h * Vec3(g.nx - 1, g.ny - 1, g.nz - 1);
}

}  // namespace

SolidProperties levelset_solid(const DenseLevelSet& g, int stride) {
  const Vec3 mid = box_mid(g);
  return solid_of(moments(g, stride, mid), mid);
}

LevelSetMass levelset_mass(const DenseLevelSet& g) {
  // The smoothed-Heaviside sum has a second-order bias (measured: the error falls by 4.0 to 4.3
  // per halving of h), so the moments are Richardson-extrapolated from spacings h and 2 h:
  // Q = (4 Q(h) - Q(2 h)) / 3. The stated error is the size of that correction,
  // |Q(h) - Q(2 h)| / 3 (about the error of Q(h), a conservative bound for the extrapolation).
  const Vec3 mid = box_mid(g);
  const Moments f = moments(g, 1, mid), c = moments(g, 2, mid);
  Moments x;
  x.V = (4 * f.V - c.V) / 3;
  x.S1 = (4 * f.S1 - c.S1) / 3;
  x.S2 = (4 * f.S2 - c.S2) / 3;
  LevelSetMass m;
  m.solid = solid_of(x, mid);
  const SolidProperties sf = solid_of(f, mid), sc = solid_of(c, mid);
  const double dv = std::abs(sc.volume - sf.volume) / sf.volume;
  const double di = (sc.inertia - sf.inertia).cwiseAbs().maxCoeff() / (sf.inertia.trace() / 3.0);
  m.rel_error = std::max(dv, di) / 3.0;
  return m;
}

DistanceBound make_distance_bound(const DenseLevelSet& g, const Vec3& centre, double half, double s,
                                  double cap) {
  DistanceBound b;
  if (!(s > 0) || !(half > 0) || !(cap > 0) || g.nx < 2 || g.ny < 2 || g.nz < 2) return b;
  const int n = static_cast<int>(std::ceil(2 * half / s)) + 1;
  b.s = s;
  b.inv_s = 1 / s;
  b.nx = b.ny = b.nz = n;
  b.origin = centre - Vec3::Constant(0.5 * s * (n - 1));
  // Distances beyond `cap` are stored as cap (still a lower bound); only nearer cells are visited.
  // The distances are found in double, then stored as bytes in units of cap / 255, rounded down.
  std::vector<double> D(static_cast<std::size_t>(n) * n * n, cap);
  auto idx = [n](int i, int j, int k) {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(n) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(n) * static_cast<std::size_t>(k));
  };
  const double h = g.h;
  auto negative_corner = [&g](int i, int j, int k, bool& all_negative) {
    bool any = false;
    all_negative = true;
    for (int c = 0; c < 8; ++c) {
      const bool neg = g.at(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)) < 0;
      any = any || neg;
      all_negative = all_negative && neg;
    }
    return any;
  };
  // Cells of S on its boundary (a corner >= 0, or the grid's edge): the nearest point of S from
  // a lattice node outside S lies in one of them. Each updates the lattice nodes within cap.
  for (int k = 0; k + 1 < g.nz; ++k)
    for (int j = 0; j + 1 < g.ny; ++j)
      for (int i = 0; i + 1 < g.nx; ++i) {
        bool all_neg = false;
        if (!negative_corner(i, j, k, all_neg)) continue;
        const bool edge = i == 0 || j == 0 || k == 0 || i + 2 == g.nx || j + 2 == g.ny || k + 2 == g.nz;
        if (all_neg && !edge) continue;
        const Vec3 lo = g.origin + h * Vec3(i, j, k), hi = lo + Vec3::Constant(h);
        int a0[3], a1[3];
        for (int ax = 0; ax < 3; ++ax) {
          a0[ax] = std::max(0, static_cast<int>(std::floor((lo[ax] - cap - b.origin[ax]) * b.inv_s)));
          a1[ax] = std::min(n - 1, static_cast<int>(std::ceil((hi[ax] + cap - b.origin[ax]) * b.inv_s)));
        }
        for (int kk = a0[2]; kk <= a1[2]; ++kk)
          for (int jj = a0[1]; jj <= a1[1]; ++jj)
            for (int ii = a0[0]; ii <= a1[0]; ++ii) {
              const Vec3 p = b.origin + s * Vec3(ii, jj, kk);
              const Vec3 d = (lo - p).cwiseMax(p - hi).cwiseMax(Vec3::Zero());
              double& Dp = D[idx(ii, jj, kk)];
              Dp = std::min(Dp, d.norm());
            }
      }
  // Lattice nodes inside S.
  for (int kk = 0; kk < n; ++kk)
    for (int jj = 0; jj < n; ++jj)
      for (int ii = 0; ii < n; ++ii) {
        const Vec3 u = (b.origin + s * Vec3(ii, jj, kk) - g.origin) * g.inv_h;
        if (!(u.x() >= 0 && u.y() >= 0 && u.z() >= 0 && u.x() < g.nx - 1 && u.y() < g.ny - 1 && u.z() < g.nz - 1))
          continue;
        bool all_neg = false;
        if (negative_corner(static_cast<int>(u.x()), static_cast<int>(u.y()), static_cast<int>(u.z()), all_neg))
          D[idx(ii, jj, kk)] = 0;
      }
  b.unit = cap / 255;
  b.D.resize(D.size());
  for (std::size_t i = 0; i < D.size(); ++i) {
    // floor(D / unit), one less where unit times it would round above D.
    double q = std::floor(std::min(D[i], cap) / b.unit);
    while (q > 0 && q * b.unit > D[i]) q -= 1;
    b.D[i] = static_cast<std::uint8_t>(std::clamp(q, 0.0, 255.0));
  }
  return b;
}

std::vector<Vec3> levelset_surface_nodes(const DenseLevelSet& g, const Vec3& c, int n) {
  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(n));
  const double diag = g.h * Vec3(g.nx, g.ny, g.nz).norm();
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / n, rho = std::sqrt(std::max(0.0, 1 - z * z));
    const Vec3 u(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
    // March inward from outside the box; the outermost sign change, then bisection.
    const double step = 0.5 * g.h;
    double t1 = diag, t0 = t1;
    bool found = false;
    while (t1 > 0) {
      t0 = t1;
      t1 -= step;
      if (g.sample(c + std::max(t1, 0.0) * u).phi <= 0) {
        found = true;
        break;
      }
    }
    if (!found) throw RuntimeError("level set: a ray from the centroid found no surface");
    t1 = std::max(t1, 0.0);
    for (int it = 0; it < 50; ++it) {
      const double tm = 0.5 * (t0 + t1);
      (g.sample(c + tm * u).phi > 0 ? t0 : t1) = tm;
    }
    out.push_back(c + 0.5 * (t0 + t1) * u);
  }
  return out;
}

namespace {

/// Nodes grouped by the cells of a coarse grid over their bounding box, one cluster per cell.
void make_clusters(LevelSetGeometry& g, double extent, int n) {
  // About 8 nodes per cluster (a surface crosses about 3 m^2 of the m^3 cells).
  const int m = std::clamp(static_cast<int>(std::lround(std::sqrt(n / 25.0))), 1, 32);
  const double cell = 2 * extent / m;
  std::map<std::tuple<int, int, int>, std::vector<Vec3>> bins;
  for (const Vec3& p : g.nodes) {
    auto idx = [&](double v) { return std::clamp(static_cast<int>(std::floor((v + extent) / cell)), 0, m - 1); };
    bins[{idx(p.x()), idx(p.y()), idx(p.z())}].push_back(p);
  }
  g.nodes.clear();
  g.clusters.clear();
  for (auto& [key, pts] : bins) {
    NodeCluster cl;
    cl.begin = static_cast<std::uint32_t>(g.nodes.size());
    for (const Vec3& p : pts) cl.centre += p;
    cl.centre /= static_cast<double>(pts.size());
    for (const Vec3& p : pts) {
      cl.radius = std::max(cl.radius, (p - cl.centre).norm());
      g.nodes.push_back(p);
    }
    cl.end = static_cast<std::uint32_t>(g.nodes.size());
    g.clusters.push_back(cl);
  }
}

/// Mean nearest-neighbour distance of the nodes (at most 4000 sampled nodes, against all nodes of
/// the clusters that can hold a nearer one).
double mean_node_spacing(const LevelSetGeometry& g) {
  const std::size_t n = g.nodes.size();
  if (n < 2) return g.bound_radius;
  const std::size_t stride = std::max<std::size_t>(1, n / 4000);
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; i += stride) {
    double best = 1e300;
    for (const NodeCluster& cl : g.clusters) {
      const double dc = (g.nodes[i] - cl.centre).norm() - cl.radius;
      if (dc * std::abs(dc) >= best) continue;
      for (std::uint32_t j = cl.begin; j < cl.end; ++j)
        if (j != i) best = std::min(best, (g.nodes[i] - g.nodes[j]).squaredNorm());
    }
    sum += std::sqrt(best);
    ++count;
  }
  return sum / static_cast<double>(count);
}

}  // namespace

ShapeTemplate levelset_template(const LevelSetSpec& sp, double rho, double iso_tol,
                                const std::vector<Vec3>& ref_input) {
  const double h = sp.h;
  if (!(h > 0)) throw RuntimeError("level set: the voxel size must be positive");
  if (sp.band_in < 3 * h * (1 - 1e-9) || sp.band_out < 3 * h * (1 - 1e-9))
    throw RuntimeError("level set: the narrow band must be at least 3 voxels on each side "
                       "(the mass integration's error estimate samples 3 h)");
  if (sp.band_in < sp.max_overlap + std::sqrt(3.0) * h) {
    std::ostringstream s;
    s << "level set: the band (" << sp.band_in * 1e3 << " mm inside) is not deep enough for the "
      << "largest expected overlap " << sp.max_overlap * 1e3 << " mm plus one cell diagonal ("
      << std::sqrt(3.0) * h * 1e3 << " mm): increase shape.levelset.band_width";
    throw RuntimeError(s.str());
  }
  if (sp.nodes < 4) throw RuntimeError("level set: at least 4 surface nodes");
  VdbLevelSet v;
  double curv = sp.curvature_radius;
  std::string source;
  if (sp.mesh_path.empty()) {
    if (sp.centres.empty() || sp.centres.size() != sp.radii.size())
      throw RuntimeError("level set: give one radius per sphere centre");
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (std::size_t i = 0; i < sp.centres.size(); ++i) {
      lo = lo.cwiseMin(sp.centres[i] - Vec3::Constant(sp.radii[i]));
      hi = hi.cwiseMax(sp.centres[i] + Vec3::Constant(sp.radii[i]));
    }
    const auto C = sp.centres;
    const auto Rr = sp.radii;
    v = vdb_from_function(
        [&C, &Rr](const Vec3& x) {
          double d = 1e300;
          for (std::size_t i = 0; i < C.size(); ++i) d = std::min(d, (x - C[i]).norm() - Rr[i]);
          return d;
        },
        lo, hi, h, sp.band_in, sp.band_out);
    if (!(curv > 0)) curv = *std::min_element(sp.radii.begin(), sp.radii.end());
    source = "union of " + std::to_string(sp.centres.size()) + " spheres";
  } else {
    Mesh m = read_mesh(sp.mesh_path, MeshNeeds{.closed = true});
    for (Vec3& p : m.vertices) p *= sp.mesh_scale;
    v = vdb_from_mesh(m.vertices, m.triangles, h, sp.band_in, sp.band_out);
    source = "mesh " + sp.mesh_path + " (" + std::to_string(m.triangles.size()) + " triangles)";
  }
  auto g = std::make_shared<LevelSetGeometry>();
  g->grid = std::move(v.dense);
  g->vdb_grid = v.grid;
  g->vdb_active_voxels = v.active_voxels;
  g->vdb_bytes = v.bytes;
  g->band_inside = sp.band_in;
  g->band_outside = sp.band_out;
  const LevelSetMass m = levelset_mass(g->grid);
  if (!(m.solid.volume > 0)) throw RuntimeError("level set: the grid encloses no volume");
  ShapeTemplate t;
  t.representation = "levelset";
  const Mat3 R = set_principal_frame(t, m.solid, rho, iso_tol);
  const Vec3 cm = m.solid.centroid;
  g->rot = R;
  g->off = cm;
  if (!(curv > 0)) curv = std::cbrt(3 * m.solid.volume / (4 * kPi));
  g->curvature_radius = curv;
  // Nodes in the body frame.
  for (const Vec3& p : levelset_surface_nodes(g->grid, cm, sp.nodes))
    g->nodes.push_back(R.transpose() * (p - cm));
  // Bounding radius: the nodes and every voxel corner inside the body.
  double br = 0;
  for (const Vec3& p : g->nodes) br = std::max(br, p.norm());
  const DenseLevelSet& d = g->grid;
  for (int k = 0; k < d.nz; ++k)
    for (int j = 0; j < d.ny; ++j)
      for (int i = 0; i < d.nx; ++i)
        if (d.at(i, j, k) <= 0)
          br = std::max(br, (d.origin + h * Vec3(i, j, k) - cm).norm() + std::sqrt(3.0) * 0.5 * h);
  g->bound_radius = br * 1.001;
  make_clusters(*g, g->bound_radius, sp.nodes);
  g->node_spacing = mean_node_spacing(*g);
  g->finish_arrays();
  // The culling bound: about 16 lattice spacings per bounding radius (at least a voxel), over
  // the cube that holds every cluster centre which passes the bounding-sphere test.
  {
    double rmax = 0;
    for (const NodeCluster& cl : g->clusters) rmax = std::max(rmax, cl.radius);
    const double s = std::max(h, g->bound_radius / 16);
    // Distances are kept up to rmax + 2 s: a larger one culls no more clusters.
    g->bound = make_distance_bound(g->grid, cm, g->bound_radius + rmax + s, s, rmax + 2 * s);
  }
  t.mass_rel_tolerance = std::max(m.rel_error, 1e-12);
  std::ostringstream how;
  how << "grid integration of {phi <= 0} (" << source << ", smoothed Heaviside at h and 2 h, Richardson, voxel "
      << h * 1e3 << " mm; estimated error |Q(h) - Q(2h)|/3 = " << m.rel_error << ")";
  t.mass_method = how.str();
  t.elements.push_back(ElementDef{kElemLevelSet, Vec3::Zero(), g->bound_radius});
  t.bound_radius = g->bound_radius;
  t.lever_arm = g->bound_radius;
  for (const Vec3& p : ref_input) t.reference_points.push_back(R.transpose() * (p - cm));
  t.geometry = std::move(g);
  t.details = describe_levelset(t);
  if (!t.details.empty() && t.details.back() == '\n') t.details.pop_back();
  const std::string prefix = "levelset    ";
  if (t.details.rfind(prefix, 0) == 0) t.details = t.details.substr(prefix.size());
  return t;
}

ShapeTemplate build_levelset(Config& cfg) { return prepare_levelset(cfg)(); }

std::function<ShapeTemplate()> prepare_levelset(Config& cfg) {
  const ReferenceSpec ref_spec = read_reference_spec(cfg);
  const std::string P = "shape.levelset.";
  const std::string src = cfg.choice(P + "source", "reference", {"reference", "mesh"});
  // Below d/250 the dense grid of one template passes a few hundred megabytes.
  const double frac = cfg.number(P + "voxel_fraction", 0.02, Bounds::closed(0.004, 0.5),
                                 "(voxel size / volume-equivalent diameter)");
  const double band = cfg.number(P + "band_width", 4.0, Bounds::closed(3, 1000), "voxels");
  const double band_ext = cfg.number(P + "exterior_band_width", 0.0, Bounds::closed(0, 1000),
                                     "voxels (0: band_width)");
  const auto nodes = cfg.integer(P + "node_count", 2000, 4, 100000);
  const double max_ov = cfg.number(P + "max_overlap_fraction", 0.02, Bounds::closed(0, 1),
                                   "(of the volume-equivalent diameter)");
  const double iso_tol = cfg.number(P + "isotropic_tolerance", 1e-3, Bounds::closed(0, 1));
  const double curv = cfg.number(P + "curvature_radius", 0.0, Bounds::closed(0, 1e3),
                                 "m (0: the smallest sphere radius / equivalent radius)");
  std::string mesh_path;
  double mesh_scale = 1.0;
  if (src == "mesh") {
    mesh_path = cfg.text(P + "mesh_file", "");
    mesh_scale = cfg.number(P + "mesh_scale", 1.0, Bounds::closed(1e-9, 1e9), "m per mesh unit");
    if (mesh_path.empty()) cfg.fail(P + "mesh_file", "\"\"", "a mesh file (OBJ, OFF or STL)");
  } else {
    cfg.mark_known(P + "mesh_file");
    cfg.mark_known(P + "mesh_scale");
  }
  const std::string where_mesh = cfg.where(P + "mesh_file"), where_band = cfg.where(P + "band_width");
  return [=]() -> ShapeTemplate {
    const ReferenceParticle ref = reference_particle(ref_spec);
    LevelSetSpec sp;
    double d_eq = std::cbrt(6 * ref.solid.volume / kPi);
    std::vector<Vec3> ref_input;
    if (src == "mesh") {
      sp.mesh_path = mesh_path;
      sp.mesh_scale = mesh_scale;
      // Particle size of the mesh: volume by the divergence theorem.
      Mesh m;
      try {
        m = read_mesh(sp.mesh_path, MeshNeeds{.closed = true});
      } catch (const RuntimeError& e) {
        throw ConfigError(where_mesh, P + "mesh_file", "\"" + sp.mesh_path + "\"", e.what());
      }
      const double vol = std::abs(m.signed_volume()) * std::pow(sp.mesh_scale, 3);
      if (!(vol > 0))
        throw ConfigError(where_mesh, P + "mesh_file", "\"" + sp.mesh_path + "\"",
                          "a closed mesh that encloses a volume");
      d_eq = std::cbrt(6 * vol / kPi);
      for (const Vec3& c : ref.centres) ref_input.push_back(c - ref.solid.centroid);
    } else {
      sp.centres = ref.centres;
      sp.radii = ref.radii;
      ref_input = ref.centres;
    }
    sp.h = frac * d_eq;
    sp.band_in = band * sp.h;
    sp.band_out = (band_ext > 0 ? band_ext : band) * sp.h;
    sp.nodes = static_cast<int>(nodes);
    sp.max_overlap = max_ov * d_eq;
    sp.curvature_radius = curv;
    ShapeTemplate t;
    try {
      t = levelset_template(sp, ref.density, iso_tol, ref_input);
    } catch (const RuntimeError& e) {
      if (src == "mesh") throw ConfigError(where_mesh, P + "mesh_file", "", e.what());
      throw ConfigError(where_band, P + "band_width", "", e.what());
    }
    record_reference(t, ref, false);
    return t;
  };
}

std::string describe_levelset(const ShapeTemplate& t) {
  const auto& g = t.geometry.as<LevelSetGeometry>();
  const DenseLevelSet& d = g.grid;
  std::ostringstream s;
  s << "levelset    grid " << d.nx << " x " << d.ny << " x " << d.nz << " voxels of " << d.h * 1e3
    << " mm, band " << g.band_inside * 1e3 << " mm inside / " << g.band_outside * 1e3
    << " mm outside; OpenVDB FloatGrid " << g.vdb_active_voxels << " active voxels, "
    << static_cast<double>(g.vdb_bytes) / 1024.0 << " KiB; dense sampling copy " << static_cast<double>(d.bytes()) / 1024.0 << " KiB; "
    << g.nodes.size() << " surface nodes in " << g.clusters.size()
    << " clusters; contact curvature radius " << g.curvature_radius * 1e3
    << " mm (per template, shared by all particles)\n";
  return s.str();
}

}  // namespace ss
