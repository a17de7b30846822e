#include "shapes/mesh_io.h"

#include "core/error.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

namespace ss {

namespace {

/// Largest mesh read (vertices or triangles): far above any particle or device wall.
constexpr std::size_t kMaxElements = 20'000'000;

[[noreturn]] void fail(const std::string& name, std::size_t line, const std::string& what) {
  throw RuntimeError(name + (line ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

/// Splits a line into whitespace-separated tokens.
std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    std::size_t j = i;
    while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

bool to_double(std::string_view t, double& v) {
  if (t.empty()) return false;
  if (t.front() == '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size() && std::isfinite(v);
}

bool to_long(std::string_view t, long long& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  return !t.empty() && r.ec == std::errc() && r.ptr == t.data() + t.size();
}

Vec3 read_vertex(const std::vector<std::string_view>& tok, std::size_t first, const std::string& name,
                 std::size_t line) {
  if (tok.size() < first + 3) fail(name, line, "a vertex needs three coordinates");
  Vec3 p;
  for (int k = 0; k < 3; ++k)
    if (!to_double(tok[first + static_cast<std::size_t>(k)], p[k]))
      fail(name, line, "vertex coordinate '" + std::string(tok[first + static_cast<std::size_t>(k)]) +
                           "' is not a finite number");
  return p;
}

/// Lines of a text, with their numbers; '#' starts a comment (OBJ, OFF).
struct Lines {
  const std::string& text;
  std::size_t pos = 0, number = 0;
  bool next(std::string_view& line, bool strip_comments) {
    while (pos < text.size()) {
      const std::size_t e = std::min(text.find('\n', pos), text.size());
      line = std::string_view(text).substr(pos, e - pos);
      pos = e + 1;
      ++number;
      if (strip_comments) {
        const auto h = line.find('#');
        if (h != std::string_view::npos) line = line.substr(0, h);
      }
      if (!tokens(line).empty()) return true;
    }
    return false;
  }
};

struct Builder {
  Mesh m;
  std::vector<std::size_t> tri_line;  ///< source line (or STL triangle number) of each triangle
  void polygon(const std::vector<int>& poly, std::size_t line, const std::string& name) {
    if (poly.size() < 3) fail(name, line, "a face needs at least 3 vertices");
    for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
      if (m.triangles.size() >= kMaxElements) fail(name, line, "more than 2e7 triangles");
      m.triangles.push_back({poly[0], poly[i], poly[i + 1]});
      tri_line.push_back(line);
    }
  }
};

void parse_obj(const std::string& text, const std::string& name, Builder& b) {
  Lines in{text};
  std::string_view line;
  while (in.next(line, true)) {
    const auto tok = tokens(line);
    if (tok[0] == "v") {
      if (b.m.vertices.size() >= kMaxElements) fail(name, in.number, "more than 2e7 vertices");
      b.m.vertices.push_back(read_vertex(tok, 1, name, in.number));
    } else if (tok[0] == "f") {
      std::vector<int> poly;
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::string_view t = tok[k].substr(0, tok[k].find('/'));
        long long idx = 0;
        if (!to_long(t, idx) || idx == 0)
          fail(name, in.number, "face index '" + std::string(tok[k]) + "' is not a vertex number "
               "(1-based, or negative from the end)");
        const long long n = static_cast<long long>(b.m.vertices.size());
        const long long i0 = idx > 0 ? idx - 1 : n + idx;
        if (i0 < 0 || i0 >= n)
          fail(name, in.number, "face index " + std::to_string(idx) + " refers to a vertex that "
               "is not defined (" + std::to_string(n) + " vertices so far)");
        poly.push_back(static_cast<int>(i0));
      }
      b.polygon(poly, in.number, name);
    }
    // Other records (vn, vt, g, o, s, usemtl, mtllib, l, ...) carry nothing a solid needs.
  }
}

void parse_off(const std::string& text, const std::string& name, Builder& b) {
  Lines in{text};
  std::string_view line;
  if (!in.next(line, true) || tokens(line)[0].substr(0, 3) != "OFF")
    fail(name, in.number, "not an OFF file (the first line must start with OFF)");
  auto tok = tokens(line);
  std::vector<std::string_view> counts(tok.begin() + 1, tok.end());
  if (tok[0].size() > 3) counts.insert(counts.begin(), tok[0].substr(3));  // "OFF8 12 0"
  if (counts.size() < 2) {
    if (!in.next(line, true)) fail(name, in.number, "missing the vertex and face counts");
    counts = tokens(line);
  }
  long long nv = 0, nf = 0;
  if (counts.size() < 2 || !to_long(counts[0], nv) || !to_long(counts[1], nf) || nv <= 0 || nf <= 0)
    fail(name, in.number, "the counts line must give positive vertex and face counts");
  // A count cannot exceed what the rest of the file can hold (a line per entry).
  const auto left = static_cast<long long>(text.size() - std::min(text.size(), in.pos)) / 2 + 1;
  if (nv > left || nf > left || nv > static_cast<long long>(kMaxElements) ||
      nf > static_cast<long long>(kMaxElements))
    fail(name, in.number, "counts " + std::to_string(nv) + " vertices, " + std::to_string(nf) +
                              " faces are more than the file holds");
  for (long long i = 0; i < nv; ++i) {
    if (!in.next(line, true)) fail(name, in.number, "the file ends before vertex " + std::to_string(i + 1));
    b.m.vertices.push_back(read_vertex(tokens(line), 0, name, in.number));
  }
  for (long long i = 0; i < nf; ++i) {
    if (!in.next(line, true)) fail(name, in.number, "the file ends before face " + std::to_string(i + 1));
    tok = tokens(line);
    long long n = 0;
    if (!to_long(tok[0], n) || n < 3 || static_cast<std::size_t>(n) + 1 > tok.size())
      fail(name, in.number, "a face line is: count (>= 3) then that many vertex indices");
    std::vector<int> poly;
    for (long long k = 1; k <= n; ++k) {
      long long idx = 0;
      if (!to_long(tok[static_cast<std::size_t>(k)], idx))
        fail(name, in.number, "face index '" + std::string(tok[static_cast<std::size_t>(k)]) + "' is not an integer");
      if (idx < 0 || idx >= nv)
        fail(name, in.number, "face index " + std::to_string(idx) + " is outside the " +
                                  std::to_string(nv) + " vertices (0-based)");
      poly.push_back(static_cast<int>(idx));
    }
    b.polygon(poly, in.number, name);
  }
}

int merged_vertex(std::map<std::tuple<double, double, double>, int>& index, Mesh& m, const Vec3& p) {
  const auto key = std::make_tuple(p.x(), p.y(), p.z());
  auto it = index.find(key);
  if (it != index.end()) return it->second;
  const int id = static_cast<int>(m.vertices.size());
  m.vertices.push_back(p);
  index.emplace(key, id);
  return id;
}

bool is_binary_stl(const std::string& bytes) {
  if (bytes.size() < 84) return false;
  std::uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  return bytes.size() == 84 + 50 * static_cast<std::uint64_t>(n);
}

void parse_stl(const std::string& bytes, const std::string& name, Builder& b) {
  std::map<std::tuple<double, double, double>, int> index;
  if (is_binary_stl(bytes)) {
    std::uint32_t n = 0;
    std::memcpy(&n, bytes.data() + 80, 4);
    if (n == 0) fail(name, 0, "binary STL with no triangles");
    if (n > kMaxElements) fail(name, 0, "more than 2e7 triangles");
    for (std::uint32_t t = 0; t < n; ++t) {
      const char* rec = bytes.data() + 84 + 50 * static_cast<std::size_t>(t);
      std::vector<int> tri;
      for (int c = 0; c < 3; ++c) {
        float xyz[3];
        std::memcpy(xyz, rec + 12 + 12 * c, 12);
        const Vec3 p(xyz[0], xyz[1], xyz[2]);
        if (!p.allFinite())
          fail(name, 0, "triangle " + std::to_string(t + 1) + " has a non-finite corner");
        tri.push_back(merged_vertex(index, b.m, p));
      }
      b.polygon(tri, t + 1, name);
    }
    return;
  }
  Lines in{bytes};
  std::string_view line;
  std::vector<int> tri;
  bool solid = false;
  while (in.next(line, false)) {
    const auto tok = tokens(line);
    if (tok[0] == "solid") solid = true;
    if (tok[0] == "vertex") {
      tri.push_back(merged_vertex(index, b.m, read_vertex(tok, 1, name, in.number)));
      if (tri.size() > 3) fail(name, in.number, "a facet with more than three vertices");
    } else if (tok[0] == "endloop") {
      if (tri.size() != 3) fail(name, in.number, "a facet needs exactly three vertices");
      b.polygon(tri, in.number, name);
      tri.clear();
    } else if (tok[0] != "solid" && tok[0] != "endsolid" && tok[0] != "facet" &&
               tok[0] != "outer" && tok[0] != "endfacet") {
      std::string m(1, '\'');  // built by appending: GCC 12 warns wrongly (-Wrestrict) on a + b + c
      m.append(tok[0]);
      m.append("' is not an STL keyword (a binary STL whose size does not match its triangle count?)");
      fail(name, in.number, m);
    }
  }
  if (!solid) fail(name, 0, "not an STL file (no 'solid' line, and not a binary STL)");
}

void check(Builder& b, const std::string& name, const std::string& ext, const MeshNeeds& needs) {
  Mesh& m = b.m;
  if (m.vertices.empty() || m.triangles.empty()) fail(name, 0, "the mesh has no triangles");
  const double diag = (m.hi() - m.lo()).norm();
  if (!(diag > 0)) fail(name, 0, "all vertices coincide");
  const char* where = ext == "stl" ? "triangle " : "line ";
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& f = m.triangles[t];
    const Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || n.norm() <= 1e-12 * diag * diag)
      fail(name, 0, std::string("the triangle of ") + where + std::to_string(b.tri_line[t]) +
                        " is degenerate (zero area): remove it or repair the mesh");
  }
  if (needs.closed) {
    // Every directed edge once, and its reverse once: closed and consistently oriented.
    std::map<std::pair<int, int>, int> edges;
    for (const auto& f : m.triangles)
      for (int e = 0; e < 3; ++e) ++edges[{f[e], f[(e + 1) % 3]}];
    std::size_t open = 0, bad = 0;
    std::pair<int, int> example{-1, -1};
    for (const auto& [e, n] : edges) {
      const auto r = edges.find({e.second, e.first});
      if (n > 1) {
        ++bad;
        example = e;
      } else if (r == edges.end()) {
        ++open;
        if (example.first < 0) example = e;
      }
    }
    if (open || bad)
      fail(name, 0, "the mesh is not a closed, consistently oriented surface: " +
                        std::to_string(open) + " edges border a hole, " + std::to_string(bad) +
                        " run twice the same way (e.g. the edge between vertices " +
                        std::to_string(example.first + 1) + " and " + std::to_string(example.second + 1) +
                        ")");
  }
}

}  // namespace

double Mesh::signed_volume() const {
  double v = 0;
  for (const auto& f : triangles)
    v += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]])) / 6.0;
  return v;
}

Vec3 Mesh::lo() const {
  Vec3 l = Vec3::Constant(1e300);
  for (const Vec3& p : vertices) l = l.cwiseMin(p);
  return l;
}

Vec3 Mesh::hi() const {
  Vec3 h = Vec3::Constant(-1e300);
  for (const Vec3& p : vertices) h = h.cwiseMax(p);
  return h;
}

Mesh parse_mesh(const std::string& bytes, const std::string& name, const std::string& ext,
                const MeshNeeds& needs) {
  Builder b;
  if (ext == "obj") {
    parse_obj(bytes, name, b);
  } else if (ext == "off") {
    parse_off(bytes, name, b);
  } else if (ext == "stl") {
    parse_stl(bytes, name, b);
  } else {
    fail(name, 0, "unknown mesh format '" + ext + "' (obj, off, stl)");
  }
  check(b, name, ext, needs);
  return std::move(b.m);
}

Mesh read_mesh(const std::string& path, const MeshNeeds& needs) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw RuntimeError("cannot open mesh file " + path);
  std::ostringstream s;
  s << f.rdbuf();
  const auto dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return parse_mesh(s.str(), path, ext, needs);
}

}  // namespace ss
