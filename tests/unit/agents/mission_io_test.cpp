// The mission translators and the revision gate that orders several coop/mission writers.
#include <gtest/gtest.h>

#include "mission_io.hpp"

namespace coop::controller {
namespace {

TEST(RevisionGate, TakesOnlyRevisionsNewerThanEverySeenBefore) {
  RevisionGate g;
  EXPECT_FALSE(g.any());
  EXPECT_TRUE(g.newer(1));
  EXPECT_TRUE(g.newer(3));
  // A late joiner may receive the store's revision 1 after coopctl's revision 3.
  EXPECT_FALSE(g.newer(1));
  EXPECT_FALSE(g.newer(3)) << "the same revision re-published by the mission store";
  EXPECT_TRUE(g.newer(4));
  EXPECT_EQ(g.last(), 4u);
}

TEST(RevisionGate, RevisionZeroIsAcceptedFirst) {
  RevisionGate g;
  EXPECT_TRUE(g.newer(0));
  EXPECT_FALSE(g.newer(0));
  EXPECT_TRUE(g.newer(1));
}

TEST(MissionIo, SchemesByTheirCommandLineNames) {
  EXPECT_EQ(parse_scheme("1"), control::Scheme::kScheme1);
  EXPECT_EQ(parse_scheme("2"), control::Scheme::kScheme2);
  EXPECT_EQ(parse_scheme("2a"), control::Scheme::kScheme2Adaptive);
  EXPECT_FALSE(parse_scheme("3").has_value());
  EXPECT_FALSE(parse_scheme("").has_value());
}

TEST(MissionIo, IdlRoundTripKeepsEveryField) {
  control::Mission m;
  m.sigma_star = {0.1, -0.2};
  m.gamma_star = 0.04;
  m.formation_enabled = false;
  m.formation_radius_m = 0.7;
  m.v_nav_m_s = {0.05, -0.01};
  m.k_p_1_s = {1.0, 2.0, 3.0};
  m.k_s_1_s = 0.5;
  m.scheme = control::Scheme::kScheme2Adaptive;
  m.w_A = {1.0, 2.0, 4.0};
  m.w_G = 3.0;
  m.k_oa_s_m = 2.5;
  coop::MissionSettings msg;
  mission_to_idl(m, msg);
  const control::Mission back = mission_from_idl(msg);
  EXPECT_EQ(back.sigma_star, m.sigma_star);
  EXPECT_EQ(back.gamma_star, m.gamma_star);
  EXPECT_EQ(back.formation_enabled, m.formation_enabled);
  EXPECT_EQ(back.formation_radius_m, m.formation_radius_m);
  EXPECT_EQ(back.v_nav_m_s, m.v_nav_m_s);
  EXPECT_EQ(back.k_p_1_s, m.k_p_1_s);
  EXPECT_EQ(back.k_s_1_s, m.k_s_1_s);
  EXPECT_EQ(back.scheme, m.scheme);
  EXPECT_EQ(back.w_A, m.w_A);
  EXPECT_EQ(back.w_G, m.w_G);
  EXPECT_EQ(back.k_oa_s_m, m.k_oa_s_m);
}

TEST(RevisionGate, ARevisionSeenButNotAcceptedDoesNotShutOutLowerOnes) {
  // A receiver that refuses a mission does not accept() its revision.
  RevisionGate g;
  g.accept(1);
  EXPECT_TRUE(g.is_newer(1000));  // refused: not accepted
  EXPECT_TRUE(g.is_newer(2));
  g.accept(2);
  EXPECT_FALSE(g.is_newer(2));
  EXPECT_EQ(g.last(), 2u);
}

TEST(MissionIo, AnUnknownSchemeStaysUnknownSoTheMissionIsRefused) {
  coop::MissionSettings msg;
  control::Mission defaults;
  mission_to_idl(defaults, msg);
  msg.scheme(static_cast<coop::Scheme>(7));
  const control::Mission m = mission_from_idl(msg);
  ASSERT_TRUE(control::check_mission(m).has_value());
  EXPECT_STREQ(control::check_mission(m)->parameter, "mission.scheme");
}

}  // namespace
}  // namespace coop::controller
