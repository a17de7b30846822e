// The contact law's sub-model lists: every combination of the allowed names selects a law, its
// history is the sum of the chosen sub-models' sizes (tangential spring 3, EPSD rolling 3), the
// couple array exists exactly with a rolling model, and an unknown name is refused with the
// allowed ones.
#include "contact/law/law.h"
#include "core/error.h"

#include <gtest/gtest.h>

#include <cmath>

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

// The normal model answers the energy, the damping relation and the time step's stiffness.
TEST(SubModels, NormalModelsAnswerTheirOwnQuestions) {
  PairParams p;
  p.kn = 6e4;
  p.e_star = 1e8;
  LawChoice lin, hz;
  hz.normal = "hertz";
  const double d = 1e-5, r = 2e-3, f = 0.1;
  EXPECT_DOUBLE_EQ(elastic_energy(lin, p, d, r), 0.5 * 6e4 * d * d);
  EXPECT_DOUBLE_EQ(elastic_energy(hz, p, d, r), 8.0 / 15.0 * 1e8 * std::sqrt(r) * std::pow(d, 2.5));
  EXPECT_EQ(elastic_energy(lin, p, -d, r), 0.0);
  EXPECT_DOUBLE_EQ(step_stiffness(lin, p, r, f), 6e4);
  // Hertz: the overlap that carries f, then the tangent stiffness 2 E* sqrt(R delta) there; the
  // force of that overlap must be f again.
  const double k = step_stiffness(hz, p, r, f);
  const double delta = k * k / (4.0 * 1e8 * 1e8 * r);
  EXPECT_NEAR(4.0 / 3.0 * 1e8 * std::sqrt(r) * std::pow(delta, 1.5), f, 1e-12);
  EXPECT_EQ(critical_stiffness(lin, 6e4, 9e4), 6e4);
  EXPECT_EQ(critical_stiffness(hz, 6e4, 9e4), 9e4);
  EXPECT_DOUBLE_EQ(damping_ratio_for(lin, 0.8), damping_ratio_no_attraction(0.8));
  EXPECT_DOUBLE_EQ(damping_ratio_for(hz, 0.8), damping_ratio(0.8));
  EXPECT_NE(damping_ratio_for(lin, 0.8), damping_ratio_for(hz, 0.8));
}

TEST(SubModels, OnlyARollingSpringHasARotationalStiffness) {
  PairParams p;
  p.mu_r = 0.1;
  LawChoice c;
  for (const auto& r : rolling_models()) {
    c.rolling = r;
    EXPECT_EQ(has_rolling_spring(c), r == "epsd") << r;
    EXPECT_DOUBLE_EQ(rotational_stiffness(c, p, 6e4, 2e-3), r == "epsd" ? 2.25 * 6e4 * 0.01 * 4e-6 : 0.0) << r;
  }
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
