#include "scene/sweep.h"

#include "core/atomic_file.h"
#include "core/error.h"

#include <filesystem>

namespace ss {

SweepPlan read_sweep(const std::string& path) {
  SweepPlan p;
  p.file = path;
  p.text = read_file(path, "sweep file");
  Config cfg = Config::from_string(p.text, path);
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();

  CaseOverrides base;
  const bool has_case = cfg.has("sweep.case"), has_device = cfg.has("sweep.device");
  if (has_case == has_device)
    cfg.fail("sweep.case", "", "give exactly one of sweep.case (a case file) and sweep.device "
             "(\"I\" or \"II\", the built-in case)");
  if (has_case) {
    const std::string c = cfg.text("sweep.case", "");
    base.case_path = std::filesystem::path(c).is_absolute() ? c : (dir / c).string();
    cfg.mark_known("sweep.device");
  } else {
    base.device = cfg.choice("sweep.device", "II", {"I", "II"});
    cfg.mark_known("sweep.case");
  }
  base.shape = cfg.text("sweep.shape", "");
  base.particles = cfg.integer("sweep.particles", -1, -1, 10000000);
  if (base.particles == 0) cfg.fail("sweep.particles", "0", "a positive count (or leave it out)");
  std::vector<std::int64_t> seeds;
  if (cfg.has("sweep.seeds") && cfg.has("sweep.seeds[0]")) {
    seeds = cfg.integer_list("sweep.seeds", 0, std::int64_t{1} << 62);
    if (cfg.has("sweep.seed_start")) cfg.fail("sweep.seed_start", "", "not used with a list of seeds");
  } else {
    const auto n = cfg.integer("sweep.seeds", 1, 1, 1000000);
    const auto s0 = cfg.integer("sweep.seed_start", 1, 0, std::int64_t{1} << 62);
    for (std::int64_t k = 0; k < n; ++k) seeds.push_back(s0 + k);
  }
  if (seeds.empty()) cfg.fail("sweep.seeds", "[]", "at least one seed");
  const std::vector<std::string> common = cfg.text_list("sweep.set");
  p.out = cfg.text("sweep.out", "");
  if (p.out.empty()) cfg.fail("sweep.out", "", "is required: the merged result file (.h5)");
  p.csv = cfg.text("sweep.csv", "");
  if (p.csv.empty()) p.csv = std::filesystem::path(p.out).replace_extension(".csv").string();
  p.threads = static_cast<int>(cfg.integer("sweep.threads", 1, 1, 1024));
  p.workers = static_cast<int>(cfg.integer("sweep.workers", 0, 0, 4096));

  const std::size_t nv = cfg.table_array_size("variation");
  struct Var {
    std::string name;
    std::vector<std::string> sets;
  };
  std::vector<Var> vars;
  for (std::size_t i = 0; i < nv; ++i) {
    const std::string k = "variation[" + std::to_string(i) + "]";
    Var v;
    v.name = cfg.text(k + ".name", "");
    if (v.name.empty()) cfg.fail(k + ".name", "\"\"", "every variation needs a name");
    for (char ch : v.name)
      if (static_cast<unsigned char>(ch) < 32) cfg.fail(k + ".name", "", "printable characters only");
    for (const auto& o : vars)
      if (o.name == v.name) cfg.fail(k + ".name", "\"" + v.name + "\"", "variation names must be unique");
    v.sets = cfg.text_list(k + ".set");
    vars.push_back(v);
  }
  if (vars.empty()) vars.push_back({"base", {}});
  cfg.check_unknown_keys();

  std::int64_t idx = 0;
  for (const Var& v : vars) {
    p.variations.push_back(v.name);
    for (std::int64_t s : seeds) {
      SweepTrial t;
      t.index = idx++;
      t.variation = v.name;
      t.seed = static_cast<std::uint64_t>(s);
      t.overrides = base;
      t.overrides.seed = s;
      t.overrides.sets = common;
      t.overrides.sets.insert(t.overrides.sets.end(), v.sets.begin(), v.sets.end());
      // The variation's name is the trial's label (the comparison scripts group by it).
      std::string label;
      for (char ch : v.name) label += (ch == '"' || ch == '\\') ? '_' : ch;
      t.overrides.sets.push_back("run.label=\"" + label + "\"");
      t.sets = v.sets;
      auto& a = t.args;
      if (has_case) a.insert(a.end(), {"--case", base.case_path});
      else a.insert(a.end(), {"--device", base.device});
      if (!base.shape.empty()) a.insert(a.end(), {"--shape", base.shape});
      if (base.particles > 0) a.insert(a.end(), {"--particles", std::to_string(base.particles)});
      a.insert(a.end(), {"--seed", std::to_string(s), "--threads", std::to_string(p.threads)});
      for (const auto& st : t.overrides.sets) a.insert(a.end(), {"--set", st});
      p.trials.push_back(std::move(t));
    }
  }
  return p;
}

void check_sweep(const SweepPlan& plan) {
  std::string seen;
  for (const SweepTrial& t : plan.trials) {
    if (t.variation == seen) continue;
    seen = t.variation;
    try {
      (void)resolve_case(t.overrides);
    } catch (const ConfigError& e) {
      throw ConfigError(plan.file, "variation '" + t.variation + "'", "", e.what());
    }
  }
}

}  // namespace ss
