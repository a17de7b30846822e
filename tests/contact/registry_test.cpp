// The registry: one descriptor per representation (src/contact/register_all.cpp) fills the pair
// table; element kinds claim their rows, and two kinds with one value, or a value beyond the
// table, are refused when the table is filled.
#include "contact/pair_table.h"
#include "contact/registry.h"
#include "shapes/hull/hull_geometry.h"
#include "shapes/levelset/levelset_geometry.h"
#include "shapes/potential/potential_geometry.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

namespace ss {
namespace {

TEST(Registry, EveryRepresentationHasABuilderAndKernels) {
  std::set<std::string> names;
  for (const auto& r : representations()) {
    EXPECT_TRUE(names.insert(r.name).second) << "two representations named " << r.name;
    EXPECT_NE(r.prepare, nullptr) << r.name;
    EXPECT_NE(r.register_pairs, nullptr) << r.name;
    EXPECT_EQ(find_representation(r.name), &r);
  }
  EXPECT_EQ(find_representation("polyhedron"), nullptr);
  EXPECT_EQ(representation_names().size(), representations().size());
}

TEST(Registry, ElementKindsHoldTheirOwnRowsWithSelfAndWallCells) {
  const PairTable& t = pair_table();
  const std::pair<ElemKind, const char*> kinds[] = {
      {kElemSphere, "sphere"}, {kElemPotential, "potential"}, {kElemLevelSet, "levelset"}, {kElemHull, "hull"}};
  for (const auto& [k, name] : kinds) {
    ASSERT_NE(t.elem_name[k], nullptr) << name;
    EXPECT_STREQ(t.elem_name[k], name);
    EXPECT_NE(t.pp[k][k], nullptr) << name << " against itself";
    // Every kind meets the sphere element (clump members) and every wall kind.
    const int lo = std::min<int>(k, kElemSphere), hi = std::max<int>(k, kElemSphere);
    EXPECT_NE(t.pp[lo][hi], nullptr) << name << " against a sphere";
    for (int w = 0; w < kNumWallKinds; ++w)
      EXPECT_NE(t.pw[k][w], nullptr) << name << " against " << wall_kind_name(static_cast<WallKind>(w));
  }
}

TEST(Registry, AKindValueTakenTwiceOrBeyondTheTableIsRefused) {
  PairTable t;
  t.add_element_kind(kElemPotential, "potential");
  t.add_element_kind(kElemPotential, "potential");  // the same kind again: its own row
  try {
    t.add_element_kind(kElemPotential, "polyhedron");
    FAIL() << "two kinds on one value accepted";
  } catch (const std::logic_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("potential"), std::string::npos) << m;
    EXPECT_NE(m.find("polyhedron"), std::string::npos) << m;
  }
  EXPECT_THROW(t.add_element_kind(static_cast<ElemKind>(kMaxElemKinds), "ninth"), std::logic_error);
}

}  // namespace
}  // namespace ss
