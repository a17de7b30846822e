#include "solver/world.h"

#include "core/error.h"

#include <limits>

namespace ss {

std::uint16_t World::add_template(ShapeTemplate t) {
  if (templates.size() >= 65535) throw RuntimeError("too many shape templates");
  templates.push_back(std::move(t));
  return static_cast<std::uint16_t>(templates.size() - 1);
}

std::uint32_t World::add_body(std::uint16_t tmpl, const Vec3& x, const Quat& q, const Vec3& v,
                              const Vec3& w) {
  const ShapeTemplate& t = templates.at(tmpl);
  auto& B = bodies;
  const auto id = static_cast<std::uint32_t>(B.size());
  B.x.push_back(x);
  B.q.push_back(q.normalized());
  B.R.push_back(Mat3::Constant(std::numeric_limits<double>::quiet_NaN()));  // update_elements
  B.v.push_back(v);
  B.L.push_back(Vec3::Zero());
  B.w.push_back(Vec3::Zero());
  B.f.push_back(Vec3::Zero());
  B.t.push_back(Vec3::Zero());
  B.mass.push_back(t.mass);
  B.inv_mass.push_back(1.0 / t.mass);
  B.inv_inertia.push_back(t.inertia.cwiseInverse());
  B.isotropic.push_back(t.isotropic ? 1 : 0);
  B.alive.push_back(1);
  B.tmpl.push_back(tmpl);
  B.elem_begin.push_back(static_cast<std::uint32_t>(elems.size()));
  B.elem_count.push_back(static_cast<std::uint32_t>(t.elements.size()));
  for (const ElementDef& e : t.elements) {
    elems.pos.push_back(x);
    elems.local.push_back(e.local);
    elems.radius.push_back(e.radius);
    elems.body.push_back(id);
    elems.kind.push_back(e.kind);
    elems.alive.push_back(1);
  }
  set_angular_velocity(id, w);
  update_elements(id);
  return id;
}

void World::set_angular_velocity(std::uint32_t b, const Vec3& w) {
  const Mat3 R = bodies.q[b].toRotationMatrix();
  const Vec3 I = bodies.inv_inertia[b].cwiseInverse();
  bodies.L[b] = R * I.cwiseProduct(R.transpose() * w);
  bodies.w[b] = w;
}

void World::kill_body(std::uint32_t b) {
  if (!bodies.alive[b]) return;
  ++pose_epoch;
  bodies.alive[b] = 0;
  bodies.v[b].setZero();
  bodies.L[b].setZero();
  bodies.w[b].setZero();
  for (std::uint32_t k = 0; k < bodies.elem_count[b]; ++k) elems.alive[bodies.elem_begin[b] + k] = 0;
  ++sunk;
}

void World::update_elements(std::uint32_t b) {
  ++pose_epoch;
  const Mat3 R = bodies.q[b].toRotationMatrix();
  if (keeps_rotation(bodies, elems.local, elems.kind, b)) bodies.R[b] = R;
  const std::uint32_t e0 = bodies.elem_begin[b], n = bodies.elem_count[b];
  for (std::uint32_t k = 0; k < n; ++k) elems.pos[e0 + k] = bodies.x[b] + R * elems.local[e0 + k];
}

std::size_t World::alive_count() const {
  std::size_t n = 0;
  for (auto a : bodies.alive) n += a;
  return n;
}

void World::reference_points(std::uint32_t b, std::vector<Vec3>& out) const {
  const Mat3 R = bodies.q[b].toRotationMatrix();
  for (const Vec3& p : templates[bodies.tmpl[b]].reference_points) out.push_back(bodies.x[b] + R * p);
}

void World::live_reference_points(std::vector<Vec3>& pts, std::vector<int>& body) const {
  for (std::uint32_t b = 0; b < bodies.size(); ++b) {
    if (!bodies.alive[b]) continue;
    const std::size_t before = pts.size();
    reference_points(b, pts);
    body.insert(body.end(), pts.size() - before, static_cast<int>(b));
  }
}

double World::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (!bodies.alive[i]) continue;
    e += 0.5 * bodies.mass[i] * bodies.v[i].squaredNorm() + 0.5 * bodies.L[i].dot(bodies.w[i]);
  }
  return e;
}

}  // namespace ss
