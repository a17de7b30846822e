#include "io/frames.h"

#include "core/atomic_file.h"
#include "core/error.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace ss::io {

std::vector<double> FrameSummary::flat() const {
  return {time, static_cast<double>(step), stage, static_cast<double>(bodies),
          static_cast<double>(elements), static_cast<double>(contacts),
          static_cast<double>(wall_vertices), static_cast<double>(wall_triangles)};
}

FrameSummary FrameSummary::from_flat(const double* v) {
  FrameSummary f;
  f.time = v[0];
  f.step = static_cast<std::int64_t>(v[1]);
  f.stage = v[2];
  f.bodies = static_cast<std::int64_t>(v[3]);
  f.elements = static_cast<std::int64_t>(v[4]);
  f.contacts = static_cast<std::int64_t>(v[5]);
  f.wall_vertices = static_cast<std::int64_t>(v[6]);
  f.wall_triangles = static_cast<std::int64_t>(v[7]);
  return f;
}

void wall_triangles(const Wall& wl, std::vector<double>& v, std::vector<std::int64_t>& t) {
  auto vertex = [&](const Vec3& p) {
    v.insert(v.end(), {p.x(), p.y(), p.z()});
    return static_cast<std::int64_t>(v.size() / 3 - 1);
  };
  constexpr int kSegments = 32;
  switch (wl.kind) {
    case kWallPanel: {
      const Vec3 a = wl.half_u * wl.u, b = wl.half_v * wl.v;
      const auto i0 = vertex(wl.origin - a - b), i1 = vertex(wl.origin + a - b);
      const auto i2 = vertex(wl.origin + a + b), i3 = vertex(wl.origin - a + b);
      t.insert(t.end(), {i0, i1, i2, i0, i2, i3});
      break;
    }
    case kWallDisk: {
      const auto c = vertex(wl.origin);
      const auto first = static_cast<std::int64_t>(v.size() / 3);
      for (int k = 0; k < kSegments; ++k) {
        const double a = 2 * kPi * k / kSegments;
        vertex(wl.origin + wl.radius * (std::cos(a) * wl.u + std::sin(a) * wl.v));
      }
      for (int k = 0; k < kSegments; ++k)
        t.insert(t.end(), {c, first + k, first + (k + 1) % kSegments});
      break;
    }
    case kWallMesh: {
      const auto first = static_cast<std::int64_t>(v.size() / 3);
      for (const Vec3& p : wl.mesh->v) vertex(wl.origin + p);
      for (const auto& T : wl.mesh->tri) t.insert(t.end(), {first + T[0], first + T[1], first + T[2]});
      break;
    }
    case kWallCylinder:
    default: {
      const auto first = static_cast<std::int64_t>(v.size() / 3);
      for (int k = 0; k < kSegments; ++k) {
        const double a = 2 * kPi * k / kSegments;
        const Vec3 r = wl.radius * (std::cos(a) * wl.u + std::sin(a) * wl.v);
        vertex(wl.origin + wl.axial_min * wl.normal + r);
        vertex(wl.origin + wl.axial_max * wl.normal + r);
      }
      for (int k = 0; k < kSegments; ++k) {
        const std::int64_t a0 = first + 2 * k, a1 = a0 + 1;
        const std::int64_t b0 = first + 2 * ((k + 1) % kSegments), b1 = b0 + 1;
        t.insert(t.end(), {a0, b0, b1, a0, b1, a1});
      }
      break;
    }
  }
}

FrameSummary write_frame(const std::string& path, const World& w, int stage, bool with_contacts) {
  FrameSummary f;
  f.time = w.time;
  f.step = w.step;
  f.stage = stage;
  H5Writer h(path);
  h.group("/");
  h.attr("/", "time", w.time);
  h.attr("/", "step", w.step);
  h.attr("/", "stage", static_cast<std::int64_t>(stage));
  h.attr("/", "representation", w.templates.empty() ? std::string() : w.templates[0].representation);

  const BodyArrays& B = w.bodies;
  const std::size_t n = B.size();
  std::vector<double> x, q, v, om;
  std::vector<std::int32_t> alive, tmpl;
  for (std::size_t i = 0; i < n; ++i) {
    x.insert(x.end(), {B.x[i].x(), B.x[i].y(), B.x[i].z()});
    q.insert(q.end(), {B.q[i].w(), B.q[i].x(), B.q[i].y(), B.q[i].z()});
    v.insert(v.end(), {B.v[i].x(), B.v[i].y(), B.v[i].z()});
    om.insert(om.end(), {B.w[i].x(), B.w[i].y(), B.w[i].z()});
    alive.push_back(B.alive[i]);
    tmpl.push_back(B.tmpl[i]);
  }
  h.dataset("/bodies/position", {n, 3}, x.data());
  h.dataset("/bodies/quaternion", {n, 4}, q.data());
  h.dataset("/bodies/velocity", {n, 3}, v.data());
  h.dataset("/bodies/angular_velocity", {n, 3}, om.data());
  h.dataset("/bodies/alive", {n}, alive.data());
  h.dataset("/bodies/template", {n}, tmpl.data());
  f.bodies = static_cast<std::int64_t>(n);

  const ElementArrays& E = w.elems;
  std::vector<double> ep, er;
  std::vector<std::int32_t> eb, ek;
  for (std::size_t e = 0; e < E.size(); ++e) {
    if (!E.alive[e]) continue;
    ep.insert(ep.end(), {E.pos[e].x(), E.pos[e].y(), E.pos[e].z()});
    er.push_back(E.radius[e]);
    eb.push_back(static_cast<std::int32_t>(E.body[e]));
    ek.push_back(E.kind[e]);
  }
  const std::size_t m = er.size();
  h.dataset("/elements/position", {m, 3}, ep.data());
  h.dataset("/elements/radius", {m}, er.data());
  h.dataset("/elements/body", {m}, eb.data());
  h.dataset("/elements/kind", {m}, ek.data());
  f.elements = static_cast<std::int64_t>(m);

  if (with_contacts) {
    std::vector<double> pt, fn, ft, ov, line;
    std::vector<std::int32_t> ba, bb;
    auto add = [&](const ContactSet& s, bool wall) {
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (!s.touching[i]) continue;
        const ContactGeom& g = s.geom[i];
        const Vec3 F = s.force[i];
        const Vec3 N = g.normal * g.normal.dot(F), T = F - N;
        pt.insert(pt.end(), {g.point.x(), g.point.y(), g.point.z()});
        fn.insert(fn.end(), {N.x(), N.y(), N.z()});
        ft.insert(ft.end(), {T.x(), T.y(), T.z()});
        ov.push_back(g.overlap);
        ba.push_back(static_cast<std::int32_t>(E.body[s.a[i]]));
        bb.push_back(wall ? -1 - static_cast<std::int32_t>(s.b[i]) : static_cast<std::int32_t>(E.body[s.b[i]]));
        const Vec3 p0 = E.pos[s.a[i]], p1 = wall ? g.point : E.pos[s.b[i]];
        line.insert(line.end(), {p0.x(), p0.y(), p0.z(), p1.x(), p1.y(), p1.z()});
      }
    };
    add(w.pp, false);
    add(w.pw, true);
    const std::size_t c = ov.size();
    h.dataset("/contacts/point", {c, 3}, pt.data());
    h.dataset("/contacts/normal_force", {c, 3}, fn.data());
    h.dataset("/contacts/tangential_force", {c, 3}, ft.data());
    h.dataset("/contacts/overlap", {c}, ov.data());
    h.dataset("/contacts/body_a", {c}, ba.data());
    h.dataset("/contacts/body_b", {c}, bb.data());
    h.dataset("/contacts/line", {2 * c, 3}, line.data());
    std::vector<double> fnm, ftm;
    for (std::size_t k = 0; k < c; ++k) {
      fnm.push_back(Vec3(fn[3 * k], fn[3 * k + 1], fn[3 * k + 2]).norm());
      ftm.push_back(Vec3(ft[3 * k], ft[3 * k + 1], ft[3 * k + 2]).norm());
    }
    h.dataset("/contacts/normal_force_magnitude", {c}, fnm.data());
    h.dataset("/contacts/tangential_force_magnitude", {c}, ftm.data());
    f.contacts = static_cast<std::int64_t>(c);
  } else {
    f.contacts = -1;
  }

  std::vector<double> wv;
  std::vector<std::int64_t> wt, wid;
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    const std::size_t before = wt.size();
    wall_triangles(w.walls[k], wv, wt);
    wid.insert(wid.end(), (wt.size() - before) / 3, static_cast<std::int64_t>(k));
  }
  h.dataset("/walls/vertices", {wv.size() / 3, 3}, wv.data());
  h.dataset("/walls/triangles", {wt.size() / 3, 3}, wt.data());
  h.dataset("/walls/wall", {wid.size()}, wid.data());
  f.wall_vertices = static_cast<std::int64_t>(wv.size() / 3);
  f.wall_triangles = static_cast<std::int64_t>(wt.size() / 3);
  h.commit();
  return f;
}

namespace {

std::string item(const std::string& h5, const std::string& path, std::int64_t rows, int cols,
                 const char* type, int precision) {
  std::ostringstream s;
  s << "<DataItem Format=\"HDF\" NumberType=\"" << type << "\" Precision=\"" << precision
    << "\" Dimensions=\"" << rows;
  if (cols > 1) s << " " << cols;
  s << "\">" << h5 << ":" << path << "</DataItem>";
  return s.str();
}

std::string attribute(const std::string& name, const char* center, const char* kind,
                      const std::string& data) {
  return "<Attribute Name=\"" + name + "\" Center=\"" + center + "\" AttributeType=\"" + kind +
         "\">" + data + "</Attribute>";
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

}  // namespace

void write_xdmf(const std::string& xdmf_path, const std::string& h5_file, const std::string& root,
                const std::vector<FrameSummary>& frames) {
  const std::string h5 = xml_escape(h5_file);
  const std::string base = (root == "/" ? "" : root) + "/frames/";
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n<Domain>\n"
    << "<Grid Name=\"frames\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const FrameSummary& f = frames[k];
    char id[32];
    std::snprintf(id, sizeof id, "%05zu", k);
    const std::string g = base + id;
    x << "<Grid Name=\"frame " << id << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "<Time Value=\"" << f.time << "\"/>\n";
    // Element spheres: points with a radius (Glyph them in ParaView with scale by radius).
    x << "<Grid Name=\"elements\" GridType=\"Uniform\">\n"
      << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << f.elements
      << "\" NodesPerElement=\"1\"/>\n"
      << "<Geometry GeometryType=\"XYZ\">" << item(h5, g + "/elements/position", f.elements, 3, "Float", 8)
      << "</Geometry>\n"
      << attribute("radius", "Node", "Scalar", item(h5, g + "/elements/radius", f.elements, 1, "Float", 8)) << "\n"
      << attribute("body", "Node", "Scalar", item(h5, g + "/elements/body", f.elements, 1, "Int", 4)) << "\n"
      << attribute("kind", "Node", "Scalar", item(h5, g + "/elements/kind", f.elements, 1, "Int", 4)) << "\n"
      << "</Grid>\n";
    if (f.contacts > 0) {
      x << "<Grid Name=\"contacts\" GridType=\"Uniform\">\n"
        << "<Topology TopologyType=\"Polyline\" NumberOfElements=\"" << f.contacts
        << "\" NodesPerElement=\"2\"/>\n"
        << "<Geometry GeometryType=\"XYZ\">" << item(h5, g + "/contacts/line", 2 * f.contacts, 3, "Float", 8)
        << "</Geometry>\n"
        << attribute("normal force", "Cell", "Scalar",
                     item(h5, g + "/contacts/normal_force_magnitude", f.contacts, 1, "Float", 8)) << "\n"
        << attribute("tangential force", "Cell", "Scalar",
                     item(h5, g + "/contacts/tangential_force_magnitude", f.contacts, 1, "Float", 8)) << "\n"
        << attribute("overlap", "Cell", "Scalar", item(h5, g + "/contacts/overlap", f.contacts, 1, "Float", 8)) << "\n"
        << attribute("force vector", "Cell", "Vector", item(h5, g + "/contacts/normal_force", f.contacts, 3, "Float", 8)) << "\n"
        << "</Grid>\n";
    }
    if (f.wall_triangles > 0) {
      x << "<Grid Name=\"walls\" GridType=\"Uniform\">\n"
        << "<Topology TopologyType=\"Triangle\" NumberOfElements=\"" << f.wall_triangles << "\">"
        << item(h5, g + "/walls/triangles", f.wall_triangles, 3, "Int", 8) << "</Topology>\n"
        << "<Geometry GeometryType=\"XYZ\">" << item(h5, g + "/walls/vertices", f.wall_vertices, 3, "Float", 8)
        << "</Geometry>\n"
        << attribute("wall", "Cell", "Scalar", item(h5, g + "/walls/wall", f.wall_triangles, 1, "Int", 8)) << "\n"
        << "</Grid>\n";
    }
    x << "</Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  write_file_atomic(xdmf_path, x.str());
}

bool write_xdmf_of_result(const std::string& result_path, const std::string& root,
                          const std::string& xdmf_path) {
  H5Reader in(result_path);
  const std::string base = (root == "/" ? "" : root) + "/frames";
  if (!in.exists(base)) return false;
  std::vector<FrameSummary> frames;
  for (const auto& k : in.children(base)) {
    const std::string g = base + "/" + k;
    FrameSummary f;
    f.time = in.attr_double(g, "time");
    f.step = in.attr_int(g, "step");
    f.stage = in.attr_double(g, "stage");
    f.bodies = static_cast<std::int64_t>(in.dims(g + "/bodies/position")[0]);
    f.elements = static_cast<std::int64_t>(in.dims(g + "/elements/radius")[0]);
    f.contacts = in.exists(g + "/contacts") ? static_cast<std::int64_t>(in.dims(g + "/contacts/overlap")[0]) : -1;
    f.wall_vertices = static_cast<std::int64_t>(in.dims(g + "/walls/vertices")[0]);
    f.wall_triangles = static_cast<std::int64_t>(in.dims(g + "/walls/triangles")[0]);
    frames.push_back(f);
  }
  const std::string h5_name = std::filesystem::path(result_path).filename().string();
  write_xdmf(xdmf_path, h5_name, root, frames);
  return true;
}

}  // namespace ss::io
