#include "contact/law/law.h"

#include "contact/law/submodels.h"
#include "core/error.h"

#include <cmath>

namespace ss {

double damping_ratio(double e) {
  if (!(e > 0 && e <= 1)) throw RuntimeError("restitution must be in (0, 1]");
  if (e == 1.0) return 0.0;
  const double l = std::log(e);
  return -l / std::sqrt(kPi * kPi + l * l);
}

namespace {

template <class N, class D, class T>
void run_law(const LawInput& in, const PairParams& p, ContactSet& s, bool wall_set) {
  const auto n_c = static_cast<std::ptrdiff_t>(s.size());
  const int stride = s.stride;
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < n_c; ++i) {
    double* h = stride ? &s.hist[static_cast<std::size_t>(i) * stride] : nullptr;
    if (!s.touching[i]) {
      s.force[i].setZero();
      for (int k = 0; k < stride; ++k) h[k] = 0.0;  // history ends with the contact
      continue;
    }
    const ContactGeom& g = s.geom[i];
    const std::uint32_t ba = in.elem_body[s.a[i]];
    Vec3 vrel = in.body_v[ba] + in.body_w[ba].cross(g.point - in.body_x[ba]);
    double m_eff = in.body_mass[ba];
    if (wall_set) {
      vrel -= in.walls[s.b[i]].velocity;
    } else {
      const std::uint32_t bb = in.elem_body[s.b[i]];
      vrel -= in.body_v[bb] + in.body_w[bb].cross(g.point - in.body_x[bb]);
      const double mb = in.body_mass[bb];
      m_eff = m_eff * mb / (m_eff + mb);
    }
    const double vn = vrel.dot(g.normal);
    double fe = 0, k = 0;
    N::elastic(p, g.overlap, g.r_eff, fe, k);
    const double c = D::coefficient(p, k, m_eff, N::damping_scale);
    // No attractive force at the end of unloading.
    const double fn = std::max(0.0, fe - c * vn);
    const Vec3 vt = vrel - vn * g.normal;
    const double kt = N::tangential_stiffness(p, k, g.overlap, g.r_eff);
    const Vec3 ft = T::force(p, g.normal, vt, fn, kt, in.dt, h);
    s.force[i] = fn * g.normal + ft;
  }
}

template <class N, class D>
LawFn pick_t(const LawChoice& c) {
  if (c.tangential == "none") return &run_law<N, D, law::TangentialNone>;
  if (c.tangential == "spring") return &run_law<N, D, law::TangentialSpring>;
  throw RuntimeError("unknown tangential model '" + c.tangential + "'");
}
template <class N>
LawFn pick_d(const LawChoice& c) {
  if (c.damping == "none") return pick_t<N, law::DampingNone>(c);
  if (c.damping == "viscous") return pick_t<N, law::DampingViscous>(c);
  throw RuntimeError("unknown damping model '" + c.damping + "'");
}

}  // namespace

LawFn select_law(const LawChoice& c) {
  if (c.rolling != "none") throw RuntimeError("unknown rolling model '" + c.rolling + "'");
  if (c.normal == "linear") return pick_d<law::NormalLinear>(c);
  if (c.normal == "hertz") return pick_d<law::NormalHertz>(c);
  throw RuntimeError("unknown normal model '" + c.normal + "'");
}

int LawChoice::history_size() const {
  int h = 0;
  if (tangential == "spring") h += law::TangentialSpring::history;
  return h;
}

std::string LawChoice::describe() const {
  return "normal=" + normal + " damping=" + damping + " tangential=" + tangential +
         " rolling=" + rolling;
}

const std::vector<std::string>& normal_models() {
  static const std::vector<std::string> v = {"linear", "hertz"};
  return v;
}
const std::vector<std::string>& damping_models() {
  static const std::vector<std::string> v = {"none", "viscous"};
  return v;
}
const std::vector<std::string>& tangential_models() {
  static const std::vector<std::string> v = {"none", "spring"};
  return v;
}
const std::vector<std::string>& rolling_models() {
  static const std::vector<std::string> v = {"none"};
  return v;
}

}  // namespace ss
