// The benchmark scene: a cubic lattice of n^3 particles with random orientations, spaced so that
// neighbouring members overlap slightly as in a settled pile; no gravity. The bodies are numbered
// row by row (k fastest), or with `morton` along the Z-order curve of their lattice cells (the
// order a space-filling-curve sort of the bodies would give; bench/size_scaling.py --order), or
// with `pencil` P > 0 in columns of P x P cells (k fastest within a column).
#pragma once

#include "core/rng.h"
#include "scene/case.h"
#include "solver/simulation.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ss::bench {

struct Packing {
  World w;
  std::unique_ptr<Simulation> sim;
  explicit Packing(int n, const std::string& tangential = "spring", const std::string& shape = "clump",
                   const std::vector<std::string>& sets = {}, bool morton = false, int pencil = 0) {
    if (morton && pencil > 0) throw std::invalid_argument("Packing: the Z-order or columns, not both");
    CaseOverrides o;
    o.shape = shape;
    o.sets = sets;
    o.sets.push_back("contact.tangential=\"" + tangential + "\"");
    CaseSetup c = resolve_case(o);
    const auto t = w.add_template(c.tmpl);
    Rng rng(7);
    const double a = 1.55 * c.tmpl.bound_radius;  // closer than 2 bounding radii: interpenetrating shells
    std::vector<std::array<int, 3>> cells;
    cells.reserve(static_cast<std::size_t>(n) * n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) cells.push_back({i, j, k});
    if (morton) {
      // Bits of i, j, k interleaved (k lowest, as in the row order); n < 2^20.
      auto code = [](const std::array<int, 3>& cell) {
        std::uint64_t m = 0;
        for (int bit = 0; bit < 20; ++bit)
          for (int d = 0; d < 3; ++d)
            m |= static_cast<std::uint64_t>((cell[static_cast<std::size_t>(2 - d)] >> bit) & 1) << (3 * bit + d);
        return m;
      };
      std::sort(cells.begin(), cells.end(), [&](const auto& x, const auto& y) { return code(x) < code(y); });
    }
    if (pencil > 0) {
      auto key = [&](const std::array<int, 3>& cell) {
        return std::array<int, 5>{cell[0] / pencil, cell[1] / pencil, cell[0] % pencil, cell[1] % pencil, cell[2]};
      };
      std::sort(cells.begin(), cells.end(), [&](const auto& x, const auto& y) { return key(x) < key(y); });
    }
    for (const auto& ijk : cells) w.add_body(t, Vec3(ijk[0] * a, ijk[1] * a, ijk[2] * a), rng.rotation());
    w.dt = c.dt;
    PhysicsOptions p = c.phys;
    p.gravity.setZero();
    sim = std::make_unique<Simulation>(w, p);
    sim->refresh_forces();
  }
};

}  // namespace ss::bench
