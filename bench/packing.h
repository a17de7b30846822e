// The benchmark scene: a cubic lattice of n^3 particles with random orientations, spaced so that
// neighbouring members overlap slightly as in a settled pile; no gravity.
#pragma once

#include "core/rng.h"
#include "scene/case.h"
#include "solver/simulation.h"

#include <memory>
#include <string>
#include <vector>

namespace ss::bench {

struct Packing {
  World w;
  std::unique_ptr<Simulation> sim;
  explicit Packing(int n, const std::string& tangential = "spring", const std::string& shape = "clump",
                   const std::vector<std::string>& sets = {}) {
    CaseOverrides o;
    o.shape = shape;
    o.sets = sets;
    o.sets.push_back("contact.tangential=\"" + tangential + "\"");
    CaseSetup c = resolve_case(o);
    const auto t = w.add_template(c.tmpl);
    Rng rng(7);
    const double a = 1.55 * c.tmpl.bound_radius;  // closer than 2 bounding radii: interpenetrating shells
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) w.add_body(t, Vec3(i * a, j * a, k * a), rng.rotation());
    w.dt = c.dt;
    PhysicsOptions p = c.phys;
    p.gravity.setZero();
    sim = std::make_unique<Simulation>(w, p);
    sim->refresh_forces();
  }
};

}  // namespace ss::bench
