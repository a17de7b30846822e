// A scene described entirely by the case file's [scene] table: walls with motion programs,
// explicitly placed bodies (position, orientation, velocity, angular velocity), random generation
// in a region, stages with durations or rest conditions, an optional sink and an optional AOR
// measure. For small test scenes and studies outside the two devices.
#include "contact/mesh_wall.h"
#include "core/error.h"
#include "scene/devices.h"
#include "shapes/mesh_io.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

namespace ss {

namespace {

bool in_rect(double, double, const double*) { return true; }
bool in_circle(double x, double y, const double* c) {
  return (x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) <= c[2] * c[2];
}

// The lowest point of a wall (world z), for the until_clear rule.
double lowest_z(const Wall& w) {
  const double s = std::sqrt(std::max(0.0, 1.0 - w.normal.z() * w.normal.z()));
  switch (w.kind) {
    case kWallPanel:
      return w.origin.z() - std::abs(w.u.z()) * w.half_u - std::abs(w.v.z()) * w.half_v;
    case kWallDisk: return w.origin.z() - w.radius * s;
    case kWallCylinder:
      return w.origin.z() + std::min(w.axial_min * w.normal.z(), w.axial_max * w.normal.z()) - w.radius * s;
    case kWallMesh: return w.origin.z() + w.mesh->lo.z();
    default: return w.origin.z();
  }
}

Vec3 any_perpendicular(const Vec3& n) {
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  return (a - n * n.dot(a)).normalized();
}

class CustomScene final : public DeviceScene {
 public:
  std::string name() const override { return "custom"; }

  void configure(Config& cfg, double /*scale*/, const ShapeTemplate& t) override {
    rb_ = t.bound_radius;
    walls_.clear();
    const std::size_t nw = cfg.table_array_size("scene.walls");
    for (std::size_t i = 0; i < nw; ++i) {
      const std::string k = "scene.walls[" + std::to_string(i) + "]";
      Wall w;
      w.name = cfg.text(k + ".name", "wall " + std::to_string(i));
      const std::string kind = cfg.choice(k + ".kind", "panel", {"panel", "disk", "cylinder", "mesh"});
      auto unit = [&](const std::string& key, const Vec3& def) {
        const Vec3 v = cfg.vec3(key, def);
        if (v.norm() < 1e-12) cfg.fail(key, "[0, 0, 0]", "must be a non-zero direction");
        return Vec3(v.normalized());
      };
      if (kind == "panel") {
        w.kind = kWallPanel;
        w.origin = cfg.vec3(k + ".centre", Vec3::Zero());
        w.normal = unit(k + ".normal", Vec3::UnitZ());
        w.u = unit(k + ".u", any_perpendicular(w.normal));
        if (std::abs(w.u.dot(w.normal)) > 1e-9) cfg.fail(k + ".u", "", "must be perpendicular to normal");
        w.v = w.normal.cross(w.u);
        const auto half = cfg.number_list(k + ".half_size", Bounds::positive());
        if (half.size() != 2) cfg.fail(k + ".half_size", "", "expected [half along u, half along v] in m");
        w.half_u = half[0];
        w.half_v = half[1];
      } else if (kind == "disk") {
        w.kind = kWallDisk;
        w.origin = cfg.vec3(k + ".centre", Vec3::Zero());
        w.normal = unit(k + ".normal", Vec3::UnitZ());
        w.u = any_perpendicular(w.normal);
        w.v = w.normal.cross(w.u);
        w.radius = cfg.number(k + ".radius", Bounds::positive(), "m");
      } else if (kind == "mesh") {
        // A triangle mesh from a file (STL, ASCII or binary, OBJ, OFF), in mesh units scaled by
        // `scale` to metres and placed at `origin`; a relative path is taken from the case file's
        // folder.
        w.kind = kWallMesh;
        w.origin = cfg.vec3(k + ".origin", Vec3::Zero());
        std::string file = cfg.text(k + ".file", "");
        if (file.empty()) cfg.fail(k + ".file", "\"\"", "the mesh file (.stl, .obj or .off)");
        const std::filesystem::path src(cfg.source());
        if (std::filesystem::path(file).is_relative() && std::filesystem::is_regular_file(src))
          file = (src.parent_path() / file).string();
        const double scale = cfg.number(k + ".scale", 1.0, Bounds::positive(), "m per mesh unit");
        const bool closed = cfg.boolean(k + ".closed", false);
        try {
          MeshNeeds needs;
          needs.closed = closed;
          const Mesh m = read_mesh(file, needs);
          const Vec3 ext = scale * (m.hi() - m.lo());
          // Units: a mesh in millimetres read as metres (or the reverse) is caught here, against
          // the particle's size, rather than as a wall the particles never meet.
          const double lo_ext = 0.5 * rb_, hi_ext = 1e4 * rb_;
          if (!(ext.maxCoeff() >= lo_ext && ext.maxCoeff() <= hi_ext))
            cfg.fail(k + ".scale", fmt_number(scale),
                     "a scale that makes the mesh between " + fmt_number(lo_ext) + " and " +
                         fmt_number(hi_ext) + " m across (0.5 to 1e4 particle radii; it is " +
                         fmt_number(ext.maxCoeff()) + " m: if its units are mm, scale = 0.001)");
          w.mesh = make_mesh_wall(m, scale, file);
        } catch (const RuntimeError& e) {
          cfg.fail(k + ".file", "\"" + file + "\"", e.what());
        }
        w.normal = Vec3::UnitZ();
        w.u = Vec3::UnitX();
        w.v = Vec3::UnitY();
      } else {
        w.kind = kWallCylinder;
        w.origin = cfg.vec3(k + ".origin", Vec3::Zero());
        w.normal = unit(k + ".axis", Vec3::UnitZ());
        w.u = any_perpendicular(w.normal);
        w.v = w.normal.cross(w.u);
        w.radius = cfg.number(k + ".radius", Bounds::positive(), "m");
        w.axial_min = cfg.number(k + ".axial_min", Bounds::any(), "m");
        w.axial_max = cfg.number(k + ".axial_max", Bounds::any(), "m");
        if (!(w.axial_max > w.axial_min))
          cfg.fail(k + ".axial_max", std::to_string(w.axial_max), "must exceed axial_min");
      }
      for (const auto& o : walls_)
        if (o.name == w.name) cfg.fail(k + ".name", "\"" + w.name + "\"", "wall names must be unique");
      walls_.push_back(w);
    }

    bodies_.clear();
    const std::size_t nb = cfg.table_array_size("scene.bodies");
    for (std::size_t i = 0; i < nb; ++i) {
      const std::string k = "scene.bodies[" + std::to_string(i) + "]";
      Placed b;
      if (!cfg.has(k + ".position")) cfg.fail(k + ".position", "", "is required ([x, y, z] in m)");
      b.x = cfg.vec3(k + ".position", Vec3::Zero());
      const auto q = cfg.number_list(k + ".orientation", Bounds::any());
      if (!q.empty()) {
        if (q.size() != 4) cfg.fail(k + ".orientation", "", "expected a quaternion [w, x, y, z]");
        b.q = Quat(q[0], q[1], q[2], q[3]);
        if (b.q.norm() < 1e-12) cfg.fail(k + ".orientation", "", "must not be zero");
        b.q.normalize();
      }
      b.v = cfg.vec3(k + ".velocity", Vec3::Zero());
      b.w = cfg.vec3(k + ".angular_velocity", Vec3::Zero());
      bodies_.push_back(b);
    }

    gen_count_ = cfg.integer("scene.generate.count", 0, 0, 10000000);
    region_ = cfg.choice("scene.generate.region", "box", {"box", "cylinder"});
    if (region_ == "box") {
      gmin_ = cfg.vec3("scene.generate.min", Vec3::Zero());
      gmax_ = cfg.vec3("scene.generate.max", Vec3::Zero());
      if (gen_count_ > 0 && !((gmax_ - gmin_).minCoeff() > 0))
        cfg.fail("scene.generate.max", "", "must exceed scene.generate.min in x, y and z");
    } else {
      gcentre_ = cfg.vec3("scene.generate.centre", Vec3::Zero());
      gradius_ = cfg.number("scene.generate.radius", 0.0, Bounds::nonneg(), "m");
      if (gen_count_ > 0 && gradius_ <= rb_)
        cfg.fail("scene.generate.radius", std::to_string(gradius_), "must exceed the particle's bounding radius");
    }

    stages_.clear();
    const std::size_t ns = cfg.table_array_size("scene.stages");
    for (std::size_t i = 0; i < ns; ++i) {
      const std::string k = "scene.stages[" + std::to_string(i) + "]";
      StageDef s;
      s.name = cfg.text(k + ".name", "stage " + std::to_string(i + 1));
      s.duration = cfg.number(k + ".duration", -1.0, Bounds::closed(-1e300, 1e6),
                              "s (negative: until rest)");
      const std::size_t nm = cfg.table_array_size(k + ".motions");
      for (std::size_t j = 0; j < nm; ++j) {
        const std::string m = k + ".motions[" + std::to_string(j) + "]";
        const std::string wall = cfg.text(m + ".wall", "");
        std::size_t idx = walls_.size();
        std::string names;
        for (std::size_t w = 0; w < walls_.size(); ++w) {
          if (walls_[w].name == wall) idx = w;
          names += (names.empty() ? "" : ", ") + walls_[w].name;
        }
        if (idx == walls_.size()) cfg.fail(m + ".wall", "\"" + wall + "\"", "walls of this scene: " + names);
        StageMotion mo;
        mo.wall = idx;
        mo.velocity = cfg.vec3(m + ".velocity", Vec3::Zero());
        if (!(mo.velocity.norm() >= 1e-9))
          cfg.fail(m + ".velocity", "", "a motion needs a velocity of at least 1e-9 m/s");
        // Either a distance, or (a gate lifted off a pile) until the wall's lowest point is
        // `clearance` above the top of every element whose centre lies within clear_region
        // ([x_min, x_max, y_min, y_max], widened by the element's radius).
        mo.until_clear = cfg.boolean(m + ".until_clear", false);
        if (mo.until_clear) {
          if (cfg.has(m + ".distance"))
            cfg.fail(m + ".distance", "", "not used with until_clear = true (the motion ends when the wall clears clear_region)");
          const auto r = cfg.number_list(m + ".clear_region", Bounds::any());
          if (r.size() != 4 || !(r[1] > r[0]) || !(r[3] > r[2]))
            cfg.fail(m + ".clear_region", "", "expected [x_min, x_max, y_min, y_max] in m with x_max > x_min and y_max > y_min");
          for (int c = 0; c < 4; ++c) mo.clear_region[c] = r[c];
          mo.clearance = cfg.number(m + ".clearance", Bounds::nonneg(), "m");
        } else {
          for (const char* key : {".clear_region", ".clearance"})
            if (cfg.has(m + key)) cfg.fail(m + key, "", "only used with until_clear = true");
          mo.distance = cfg.number(m + ".distance", Bounds::open_closed(0, 1e3), "m");
        }
        s.motions.push_back(mo);
      }
      stages_.push_back(s);
    }
    if (stages_.empty()) {
      StageDef s;
      s.name = "run";
      s.duration = cfg.number("scene.duration", Bounds::positive(), "s (the scene has no [[scene.stages]])");
      stages_.push_back(s);
    } else if (cfg.has("scene.duration")) {
      cfg.fail("scene.duration", "", "not used when [[scene.stages]] are given (give each a duration)");
    }
    // No sink unless asked (no number is recorded then, so the resolved case reads back).
    sink_z_ = -std::numeric_limits<double>::infinity();
    if (cfg.has("scene.sink_below")) sink_z_ = cfg.number("scene.sink_below", Bounds::any(), "m");
    else cfg.mark_known("scene.sink_below");

    empty_above_ = std::numeric_limits<double>::infinity();
    if (cfg.has("scene.empty_above")) empty_above_ = cfg.number("scene.empty_above", Bounds::any(), "m");
    else cfg.mark_known("scene.empty_above");

    aor_ = cfg.choice("scene.measure", "none", {"none", "I", "II"});
    if (aor_ == "I") {
      g1_.x_back = cfg.number("scene.aor.x_back", Bounds::any(), "m");
      g1_.x_front = cfg.number("scene.aor.x_front", Bounds::any(), "m");
      g1_.y_min = cfg.number("scene.aor.y_min", Bounds::any(), "m");
      g1_.y_max = cfg.number("scene.aor.y_max", Bounds::any(), "m");
      g1_.floor_z = cfg.number("scene.aor.floor_z", 0.0, Bounds::any(), "m");
      if (!(g1_.x_front > g1_.x_back))
        cfg.fail("scene.aor.x_front", fmt_number(g1_.x_front) + " m",
                 "must exceed scene.aor.x_back (" + fmt_number(g1_.x_back) +
                     " m): the toe is in front of the back wall");
      if (!(g1_.y_max > g1_.y_min))
        cfg.fail("scene.aor.y_max", fmt_number(g1_.y_max) + " m",
                 "must exceed scene.aor.y_min (" + fmt_number(g1_.y_min) + " m)");
    } else if (aor_ == "II") {
      g2_.axis_x = cfg.number("scene.aor.axis_x", 0.0, Bounds::any(), "m");
      g2_.axis_y = cfg.number("scene.aor.axis_y", 0.0, Bounds::any(), "m");
      g2_.radius = cfg.number("scene.aor.radius", Bounds::positive(), "m");
      g2_.plate_z = cfg.number("scene.aor.plate_z", 0.0, Bounds::any(), "m");
    }
    if (bodies_.empty() && gen_count_ == 0)
      cfg.fail("scene.bodies", "", "a custom scene needs [[scene.bodies]] or scene.generate.count > 0");
  }

  std::size_t placed_count() const override { return bodies_.size(); }

  std::int64_t particle_count() const override {
    return static_cast<std::int64_t>(bodies_.size()) + gen_count_;
  }

  void build(World& w, std::uint16_t tmpl, std::int64_t, Rng& rng) const override {
    for (const Wall& wl : walls_) w.walls.push_back(wl);
    for (const Placed& b : bodies_) w.add_body(tmpl, b.x, b.q, b.v, b.w);
    if (gen_count_ == 0) return;
    constexpr double gap = 0.05;
    std::vector<Vec3> sites;
    if (region_ == "box") {
      sites = lattice_sites(gen_count_, rb_, gap, gmin_.z(), gmin_.x(), gmax_.x(),
                            gmin_.y(), gmax_.y(), &in_rect, nullptr);
    } else {
      const double c[3] = {gcentre_.x(), gcentre_.y(), gradius_ - rb_};
      sites = lattice_sites(gen_count_, rb_, gap, gcentre_.z(),
                            gcentre_.x() - gradius_, gcentre_.x() + gradius_,
                            gcentre_.y() - gradius_, gcentre_.y() + gradius_, &in_circle, c);
    }
    const double jitter = rb_ * gap * 0.9;
    for (const Vec3& s : sites) {
      const Vec3 d(rng.uniform(-jitter, jitter), rng.uniform(-jitter, jitter),
                   rng.uniform(-jitter, jitter));
      w.add_body(tmpl, s + d, rng.rotation());
    }
  }

  std::vector<StageDef> stages() const override { return stages_; }
  bool should_sink(const World& w, std::uint32_t b) const override {
    return w.bodies.x[b].z() < sink_z_;
  }
  bool cleared(const World& w, const StageMotion& m) const override {
    const double bottom = lowest_z(w.walls[m.wall]);
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t e = 0; e < w.elems.size(); ++e) {
      if (!w.elems.alive[e]) continue;
      const Vec3& x = w.elems.pos[e];
      const double r = w.elems.radius[e];
      if (x.x() >= m.clear_region[0] - r && x.x() <= m.clear_region[1] + r && x.y() >= m.clear_region[2] - r &&
          x.y() <= m.clear_region[3] + r)
        top = std::max(top, x.z() + r);
    }
    return bottom > top + m.clearance;
  }

  std::string check_after_stage(int k, const World& w) const override {
    if (k + 1 != static_cast<int>(stages_.size()) || !std::isfinite(empty_above_)) return "";
    std::size_t above = 0;
    for (std::uint32_t b = 0; b < w.bodies.size(); ++b)
      if (w.bodies.alive[b] && w.bodies.x[b].z() > empty_above_) ++above;
    if (above == 0) return "";
    std::ostringstream m;
    m << above << " bodies are still above scene.empty_above (" << empty_above_ * 1e3
      << " mm) at the end: the fill jammed, so no AOR is measured";
    throw UnstableError(m.str());
  }
  bool has_measure() const override { return aor_ != "none"; }

  AorMeasure measure(const World& w) const override {
    using P = const std::vector<Vec3>&;
    using B = const std::vector<int>&;
    if (aor_ == "I") return measure_world(w, [&](P c, B b) { return measure::aor_device_I(c, b, g1_); });
    if (aor_ == "II") return measure_world(w, [&](P c, B b) { return measure::aor_device_II(c, b, g2_); });
    throw RuntimeError("this scene has no AOR measure (scene.measure = \"none\")");
  }

  std::vector<std::string> describe() const override {
    std::ostringstream s;
    s << "custom scene: " << walls_.size() << " walls, " << bodies_.size() << " placed bodies, "
      << gen_count_ << " generated (" << region_ << "), " << stages_.size() << " stages, AOR measure "
      << aor_;
    return {s.str()};
  }

 private:
  struct Placed {
    Vec3 x = Vec3::Zero(), v = Vec3::Zero(), w = Vec3::Zero();
    Quat q = Quat::Identity();
  };
  double rb_ = 0;
  std::vector<Wall> walls_;
  std::vector<Placed> bodies_;
  std::int64_t gen_count_ = 0;
  std::string region_;
  Vec3 gmin_ = Vec3::Zero(), gmax_ = Vec3::Zero(), gcentre_ = Vec3::Zero();
  double gradius_ = 0;
  std::vector<StageDef> stages_;
  double sink_z_ = 0;
  double empty_above_ = 0;
  std::string aor_;
  measure::DeviceIGeometry g1_;
  measure::DeviceIIGeometry g2_;
};

}  // namespace

std::unique_ptr<DeviceScene> make_custom_scene() { return std::make_unique<CustomScene>(); }

}  // namespace ss
