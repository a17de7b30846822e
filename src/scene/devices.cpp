#include "scene/devices.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ss {

std::vector<Vec3> lattice_sites(std::int64_t n, double rb, double gap, double z0, double xmin,
                                double xmax, double ymin, double ymax,
                                bool (*inside)(double, double, const double*), const double* arg) {
  const double a = 2.0 * rb * (1.0 + gap);
  std::vector<Vec3> layer;
  for (double y = ymin + rb; y <= ymax - rb + 1e-12; y += a)
    for (double x = xmin + rb; x <= xmax - rb + 1e-12; x += a)
      if (inside(x, y, arg)) layer.emplace_back(x, y, 0.0);
  if (layer.empty()) {
    std::ostringstream s;
    s << "the generation region (" << (xmax - xmin) * 1e3 << " x " << (ymax - ymin) * 1e3
      << " mm) holds no particle of bounding diameter " << 2e3 * rb
      << " mm: use more particles or --no-scale";
    throw RuntimeError(s.str());
  }
  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(n));
  double z = z0 + rb * (1.0 + gap);
  while (static_cast<std::int64_t>(out.size()) < n) {
    for (const Vec3& p : layer) {
      if (static_cast<std::int64_t>(out.size()) >= n) break;
      out.emplace_back(p.x(), p.y(), z);
    }
    z += a;
  }
  return out;
}

namespace {

Wall panel(const std::string& name, const Vec3& centre, const Vec3& normal, const Vec3& u,
           double half_u, double half_v) {
  Wall w;
  w.name = name;
  w.kind = kWallPanel;
  w.origin = centre;
  w.normal = normal.normalized();
  w.u = u.normalized();
  w.v = w.normal.cross(w.u);
  w.half_u = half_u;
  w.half_v = half_v;
  return w;
}

bool in_rect(double, double, const double*) { return true; }
bool in_circle(double x, double y, const double* r) { return x * x + y * y <= r[0] * r[0]; }

// Places bodies at the sites with a random jitter inside the lattice slack and random orientation.
void place(World& w, std::uint16_t tmpl, const std::vector<Vec3>& sites, double rb, double gap,
           Rng& rng) {
  const double jitter = rb * gap * 0.9;
  for (const Vec3& s : sites) {
    const Vec3 d(rng.uniform(-jitter, jitter), rng.uniform(-jitter, jitter),
                 rng.uniform(-jitter, jitter));
    w.add_body(tmpl, s + d, rng.rotation());
  }
}


constexpr double kGap = 0.05;  // lattice slack: 5 % of the bounding diameter

// ------------------------------------------------------------------------------- Device I
class DeviceI final : public DeviceScene {
 public:
  std::string name() const override { return "I"; }

  void configure(Config& cfg, double scale, const ShapeTemplate& t) override {
    L_ = scale * cfg.number("device.length", Bounds::positive(), "m");
    D_ = scale * cfg.number("device.depth", Bounds::positive(), "m");
    H1_ = scale * cfg.number("device.lower_height", Bounds::positive(), "m");
    H2_ = scale * cfg.number("device.upper_height", Bounds::positive(), "m");
    ext_ = scale * cfg.number("device.floor_extension", Bounds::nonneg(), "m");
    plate_speed_ = cfg.number("device.plate_speed", Bounds::positive(), "m/s");
    panel_speed_ = cfg.number("device.panel_speed", Bounds::positive(), "m/s");
    clearance_ = cfg.number("device.panel_clearance", 0.005, Bounds::nonneg(), "m");
    rb_ = t.bound_radius;
    for (const auto& e : t.elements) rmax_ = std::max(rmax_, e.radius);
    if (L_ < 2.2 * rb_ || D_ < 2.2 * rb_) {
      std::ostringstream s;
      s << "the box (" << L_ * 1e3 << " x " << D_ * 1e3 << " mm after scaling by " << scale
        << ") is narrower than one particle (" << 2e3 * rb_ << " mm): use more particles";
      cfg.fail("device.length", std::to_string(L_), s.str());
    }
  }

  void build(World& w, std::uint16_t tmpl, std::int64_t n, Rng& rng) const override {
    const auto sites = lattice_sites(n, rb_, kGap, H1_, 0.0, L_, 0.0, D_, &in_rect, nullptr);
    const double top = std::max(H1_ + H2_, sites.back().z() + 2 * rb_);
    const Vec3 X = Vec3::UnitX(), Y = Vec3::UnitY(), Z = Vec3::UnitZ();
    const double fl = L_ + ext_;
    w.walls.push_back(panel("floor", Vec3(0.5 * fl, 0.5 * D_, 0), Z, X, 0.5 * fl, 0.5 * D_));
    w.walls.push_back(panel("back wall", Vec3(0, 0.5 * D_, 0.5 * top), X, Y, 0.5 * D_, 0.5 * top));
    w.walls.push_back(panel("side wall y=0", Vec3(0.5 * L_, 0, 0.5 * top), Y, Z, 0.5 * top, 0.5 * L_));
    w.walls.push_back(panel("side wall y=D", Vec3(0.5 * L_, D_, 0.5 * top), -Y, X, 0.5 * L_, 0.5 * top));
    w.walls.push_back(panel("front panel", Vec3(L_, 0.5 * D_, 0.5 * H1_), -X, Y, 0.5 * D_, 0.5 * H1_));
    w.walls.push_back(panel("upper front wall", Vec3(L_, 0.5 * D_, 0.5 * (H1_ + top)), -X, Y,
                            0.5 * D_, 0.5 * (top - H1_)));
    w.walls.push_back(panel("plate", Vec3(0.5 * L_, 0.5 * D_, H1_), Z, X, 0.5 * L_, 0.5 * D_));
    place(w, tmpl, sites, rb_, kGap, rng);
  }

  std::vector<StageDef> stages() const override {
    return {
        {"settle in the upper box", {}},
        {"remove the plate", {{kPlate, Vec3(0, plate_speed_, 0), D_ + 2 * rb_, false}}},
        {"lift the front panel", {{kPanel, Vec3(0, 0, panel_speed_), 0.0, true}}},
    };
  }

  bool cleared(const World& w, const StageMotion& m) const override {
    const Wall& p = w.walls[m.wall];
    const double bottom = p.origin.z() - p.half_v;
    double top = 0;
    for (std::size_t e = 0; e < w.elems.size(); ++e) {
      if (!w.elems.alive[e]) continue;
      const Vec3& x = w.elems.pos[e];
      if (x.x() <= L_ + w.elems.radius[e]) top = std::max(top, x.z() + w.elems.radius[e]);
    }
    return bottom > top + clearance_;
  }

  bool should_sink(const World& w, std::uint32_t b) const override {
    const Vec3& x = w.bodies.x[b];
    return x.x() > L_ + ext_ + rb_ || x.z() < -2.0 * rb_;
  }

  // DESIGN section 6: the fill must exceed 0.9 L for the final slope to run from the back wall
  // to the toe.
  std::string check_after_stage(int k, const World& w) const override {
    // At the end, every particle must have left the upper box (an arch there never fell).
    if (k == 2) {
      std::size_t above = 0;
      for (std::uint32_t b = 0; b < w.bodies.size(); ++b)
        if (w.bodies.alive[b] && w.bodies.x[b].z() > H1_ + rb_) ++above;
      if (above > 0) {
        std::ostringstream m;
        m << "the upper box jammed: " << above << " particles never fell below the plate level ("
          << H1_ * 1e3 << " mm); the fill did not happen as the procedure assumes, so no AOR is "
             "measured";
        throw UnstableError(m.str());
      }
    }
    if (k != 1) return "";
    double top = 0;
    for (std::size_t e = 0; e < w.elems.size(); ++e)
      if (w.elems.alive[e] && w.elems.pos[e].x() <= L_)
        top = std::max(top, w.elems.pos[e].z() + w.elems.radius[e]);
    if (top >= 0.9 * L_) return "";
    std::ostringstream s;
    s << "fill height " << top * 1e3 << " mm is below 0.9 x the box length (" << 0.9e3 * L_
      << " mm): the final slope may not reach the back wall\n";
    return s.str();
  }

  AorMeasure measure(const World& w) const override {
    measure::DeviceIGeometry g{0.0, L_, 0.0, D_, 0.0};
    return measure_world(w, [&](const std::vector<Vec3>& c, const std::vector<int>& b) {
      return measure::aor_device_I(c, b, g);
    });
  }

  std::vector<std::string> describe() const override {
    std::ostringstream s;
    s << "box " << L_ * 1e3 << " x " << D_ * 1e3 << " mm (x, y), lower height " << H1_ * 1e3
      << " mm, upper height " << H2_ * 1e3 << " mm, floor extension " << ext_ * 1e3
      << " mm; plate out at " << plate_speed_ << " m/s along +y; panel up at " << panel_speed_ * 1e3
      << " mm/s until " << clearance_ * 1e3 << " mm above the pile";
    return {s.str()};
  }

 private:
  static constexpr std::size_t kPanel = 4, kPlate = 6;
  double L_ = 0, D_ = 0, H1_ = 0, H2_ = 0, ext_ = 0, plate_speed_ = 0, panel_speed_ = 0;
  double clearance_ = 0, rb_ = 0, rmax_ = 0;
};

// ------------------------------------------------------------------------------ Device II
class DeviceII final : public DeviceScene {
 public:
  std::string name() const override { return "II"; }

  void configure(Config& cfg, double scale, const ShapeTemplate& t) override {
    Rp_ = 0.5 * scale * cfg.number("device.plate_diameter", Bounds::positive(), "m");
    top_ = scale * cfg.number("device.wall_top", Bounds::positive(), "m");
    below_ = scale * cfg.number("device.wall_below", 0.03, Bounds::nonneg(), "m");
    Rh_ = 0.5 * scale * cfg.number("device.hopper_diameter", Bounds::positive(), "m");
    gap_ = scale * cfg.number("device.hopper_gap", 0.01, Bounds::nonneg(), "m");
    hopper_speed_ = cfg.number("device.hopper_plate_speed", Bounds::positive(), "m/s");
    wall_speed_ = cfg.number("device.wall_speed", Bounds::positive(), "m/s");
    clearance_ = cfg.number("device.wall_clearance", 0.015, Bounds::nonneg(), "m");
    rb_ = t.bound_radius;
    if (Rh_ < 1.1 * rb_) {
      std::ostringstream s;
      s << "the hopper (radius " << Rh_ * 1e3 << " mm after scaling by " << scale
        << ") is narrower than one particle: use more particles";
      cfg.fail("device.hopper_diameter", std::to_string(2 * Rh_), s.str());
    }
    if (Rh_ > Rp_) cfg.fail("device.hopper_diameter", std::to_string(2 * Rh_), "must not exceed plate_diameter");
  }

  void build(World& w, std::uint16_t tmpl, std::int64_t n, Rng& rng) const override {
    const double zh = top_ + gap_;
    const double r_in = Rh_ - rb_ * 1.001;
    const auto sites = lattice_sites(n, rb_, kGap, zh, -Rh_, Rh_, -Rh_, Rh_, &in_circle, &r_in);
    const double column_top = sites.back().z() + 2 * rb_;
    Wall plate;
    plate.name = "bottom plate";
    plate.kind = kWallDisk;
    plate.origin = Vec3::Zero();
    plate.normal = Vec3::UnitZ();
    plate.radius = Rp_;
    w.walls.push_back(plate);
    Wall cyl;
    cyl.name = "cylinder wall";
    cyl.kind = kWallCylinder;
    cyl.origin = Vec3::Zero();
    cyl.normal = Vec3::UnitZ();
    cyl.u = Vec3::UnitX();
    cyl.radius = Rp_;
    cyl.axial_min = -below_;
    cyl.axial_max = top_;
    w.walls.push_back(cyl);
    Wall hop = cyl;
    hop.name = "hopper";
    hop.radius = Rh_;
    hop.axial_min = zh;
    hop.axial_max = column_top;
    w.walls.push_back(hop);
    w.walls.push_back(panel("hopper plate", Vec3(0, 0, zh), Vec3::UnitZ(), Vec3::UnitX(),
                            1.2 * Rh_, 1.2 * Rh_));
    place(w, tmpl, sites, rb_, kGap, rng);
  }

  std::vector<StageDef> stages() const override {
    return {
        {"settle in the hopper", {}},
        {"open the hopper", {{kHopperPlate, Vec3(hopper_speed_, 0, 0), 2.4 * Rh_ + 2 * rb_, false}}},
        {"lower the cylinder wall", {{kWall, Vec3(0, 0, -wall_speed_), top_ + clearance_, false}}},
    };
  }

  bool cleared(const World&, const StageMotion&) const override { return false; }

  std::string check_after_stage(int k, const World& w) const override {
    // At the end, every particle must have left the hopper. (After 'open the hopper' some may
    // still be in its outlet when the heap reaches it; they flow out when the wall goes down.
    // Those still there at the end are held by an arch: the hopper jammed.)
    if (k != 2) return "";
    const double zh = top_ + gap_;
    std::size_t above = 0;
    for (std::uint32_t b = 0; b < w.bodies.size(); ++b)
      if (w.bodies.alive[b] && w.bodies.x[b].z() > zh + rb_) ++above;
    if (above > 0) {
      std::ostringstream m;
      m << "the hopper jammed: " << above << " particles never left it (above its outlet at "
        << zh * 1e3 << " mm at the end), so the cylinder was not filled as the procedure assumes "
           "and no AOR is measured (a reduced run may need more particles, or a wider "
           "device.hopper_diameter)";
      throw UnstableError(m.str());
    }
    return "";
  }

  bool should_sink(const World& w, std::uint32_t b) const override {
    return w.bodies.x[b].z() < -(clearance_ + 2.0 * rb_) - below_;
  }

  AorMeasure measure(const World& w) const override {
    measure::DeviceIIGeometry g{0.0, 0.0, Rp_, 0.0};
    return measure_world(w, [&](const std::vector<Vec3>& c, const std::vector<int>& b) {
      return measure::aor_device_II(c, b, g);
    });
  }

  std::vector<std::string> describe() const override {
    std::ostringstream s;
    s << "plate diameter " << 2e3 * Rp_ << " mm, wall top " << top_ * 1e3 << " mm (reaches "
      << below_ * 1e3 << " mm below the plate), hopper diameter " << 2e3 * Rh_ << " mm, "
      << gap_ * 1e3 << " mm above the wall; hopper plate out at " << hopper_speed_
      << " m/s; wall down at " << wall_speed_ * 1e3 << " mm/s until " << clearance_ * 1e3
      << " mm below the plate";
    return {s.str()};
  }

 private:
  static constexpr std::size_t kWall = 1, kHopperPlate = 3;
  double Rp_ = 0, top_ = 0, below_ = 0, Rh_ = 0, gap_ = 0, hopper_speed_ = 0, wall_speed_ = 0;
  double clearance_ = 0, rb_ = 0;
};

}  // namespace

std::unique_ptr<DeviceScene> make_custom_scene();  // custom_scene.cpp

std::unique_ptr<DeviceScene> make_device(const std::string& name) {
  if (name == "I") return std::make_unique<DeviceI>();
  if (name == "II") return std::make_unique<DeviceII>();
  if (name == "custom") return make_custom_scene();
  return nullptr;
}

}  // namespace ss
