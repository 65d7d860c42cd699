#include "team_monitor.hpp"

#include <gtest/gtest.h>

namespace coop::monitor {
namespace {

StatusSample sample(const std::string& agent, std::uint64_t seq, std::int64_t latency_ns = 50000) {
  StatusSample s;
  s.agent = agent;
  s.role = "heartbeat";
  s.state = "running";
  s.seq = seq;
  s.sent_ns = 1'000'000'000;
  s.received_ns = s.sent_ns + latency_ns;
  return s;
}

TEST(TeamMonitor, FirstSampleOfAnAgentIsNew) {
  TeamMonitor m("monitor");
  EXPECT_TRUE(m.on_status(sample("a", 1)));
  EXPECT_FALSE(m.on_status(sample("a", 2)));
  EXPECT_TRUE(m.on_status(sample("b", 1)));
}

TEST(TeamMonitor, IgnoresItsOwnStatus) {
  TeamMonitor m("monitor");
  EXPECT_FALSE(m.on_status(sample("monitor", 1)));
  EXPECT_TRUE(m.agents().empty());
}

TEST(TeamMonitor, ReportShowsRateLossAndLatency) {
  TeamMonitor m("monitor");
  for (std::uint64_t seq : {1, 2, 4, 5}) {
    m.on_status(sample("hb", seq, 80'000));
  }
  const auto lines = m.report(2.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("2.0 Hz"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("lost 1"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("p50    80.0 us"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("alive"), std::string::npos);
  // The next window starts empty.
  EXPECT_NE(m.report(1.0)[0].find("0.0 Hz"), std::string::npos);
}

TEST(TeamMonitor, ReportShowsTheAgentsCountersWhenAnyIsSet) {
  TeamMonitor m("monitor");
  m.on_status(sample("hb", 1));
  EXPECT_EQ(m.report(1.0)[0].find("overruns"), std::string::npos) << "all zero: not shown";
  StatusSample s = sample("hb", 2);
  s.overruns = 3;
  s.catch_ups = 7;
  s.rejected = 1;
  m.on_status(s);
  EXPECT_NE(m.report(1.0)[0].find("overruns 3 catch-ups 7 rejected 1 stale 0"), std::string::npos)
      << m.report(1.0)[0];
}

TEST(TeamMonitor, ReportFlagsAnAgentsQosMismatches) {
  TeamMonitor m("monitor");
  m.on_status(sample("ugv_3", 1));
  EXPECT_EQ(m.report(1.0)[0].find("MISMATCH"), std::string::npos) << "none: not shown";
  StatusSample s = sample("ugv_3", 2);
  s.qos_mismatches = 2;
  m.on_status(s);
  EXPECT_NE(m.report(1.0)[0].find("QoS MISMATCH x2 (its log names both ends)"), std::string::npos)
      << m.report(1.0)[0];
  EXPECT_EQ(m.report(1.0)[0].find("overruns"), std::string::npos) << "its other counters are 0";
}

TEST(TeamMonitor, LivelinessLossShownUntilTheAgentSpeaksAgain) {
  TeamMonitor m("monitor");
  m.on_status(sample("hb", 1));
  EXPECT_TRUE(m.on_liveliness_lost("hb"));
  EXPECT_FALSE(m.on_liveliness_lost("unknown"));
  EXPECT_NE(m.report(1.0)[0].find("NOT ALIVE"), std::string::npos);
  m.on_status(sample("hb", 2));
  EXPECT_EQ(m.report(1.0)[0].find("NOT ALIVE"), std::string::npos);
}

TEST(TeamMonitor, CountsAgentsWithEnoughSamples) {
  TeamMonitor m("monitor");
  for (std::uint64_t i = 1; i <= 5; ++i) {
    m.on_status(sample("a", i));
  }
  m.on_status(sample("b", 1));
  EXPECT_EQ(m.agents_with_samples(5), 1u);
  EXPECT_EQ(m.agents_with_samples(1), 2u);
}

}  // namespace
}  // namespace coop::monitor
