// The contact law's sub-model lists: every combination of the allowed names selects a law, its
// history is the sum of the chosen sub-models' sizes (tangential spring 3, EPSD rolling 3), the
// couple array exists exactly with a rolling model, and an unknown name is refused with the
// allowed ones.
#include "contact/law/law.h"
#include "core/error.h"

#include <gtest/gtest.h>

namespace ss {
namespace {

TEST(SubModels, EveryCombinationSelectsALawWithItsHistory) {
  int combos = 0;
  for (const auto& n : normal_models())
    for (const auto& d : damping_models())
      for (const auto& t : tangential_models())
        for (const auto& r : rolling_models()) {
          LawChoice c;
          c.normal = n;
          c.damping = d;
          c.tangential = t;
          c.rolling = r;
          EXPECT_NE(select_law(c), nullptr) << c.describe();
          EXPECT_EQ(c.history_size(), (t == "spring" ? 3 : 0) + (r == "epsd" ? 3 : 0)) << c.describe();
          EXPECT_EQ(c.has_couple(), r != "none") << c.describe();
          ++combos;
        }
  EXPECT_EQ(combos, 2 * 2 * 2 * static_cast<int>(rolling_models().size()));
  EXPECT_EQ(sub_models("tangential").size(), tangential_models().size());
}

TEST(SubModels, UnknownNameListsTheAllowedOnes) {
  LawChoice c;
  c.normal = "hooke";
  try {
    (void)select_law(c);
    FAIL() << "accepted";
  } catch (const RuntimeError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'hooke'"), std::string::npos) << m;
    EXPECT_NE(m.find("linear, hertz"), std::string::npos) << m;
  }
  EXPECT_THROW((void)sub_models("adhesion"), RuntimeError);
}

}  // namespace
}  // namespace ss
