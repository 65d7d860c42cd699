// `coopctl topic info`'s graph: endpoints grouped and described per topic, and every writer ->
// reader pair that cannot match named with its reason.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "topic_graph.hpp"

namespace coop::coopctl {
namespace {

runtime::EndpointQos presence(double lease_s) {
  runtime::EndpointQos q;
  q.liveliness = 2;
  q.lease_s = lease_s;
  return q;
}

GraphEndpoint end(const std::string& topic, bool writer, const std::string& who,
                  runtime::EndpointQos qos, const std::string& type = "coop::ObstacleAvoidance") {
  return GraphEndpoint{topic, type, writer, who, qos};
}

TEST(TopicGraph, ListsWritersThenReadersPerTopicAndNamesEachMismatch) {
  const std::vector<GraphEndpoint> all = {
      end("coop/ugv/oa", false, "'controller'", presence(0.25)),
      end("coop/ugv/oa", true, "'ugv_2'", presence(0.25)),
      end("coop/ugv/oa", true, "'ugv_1'", presence(0.5)),
      end("coop/ugv/oa", false, "'recorder'", runtime::EndpointQos{}),
      end("coop/sim/clock", true, "'sim'", runtime::EndpointQos{}, "coop::SimClock"),
  };
  const TopicGraph g = topic_graph(all, "");
  EXPECT_EQ(g.topics, 2u);
  EXPECT_EQ(g.endpoints, 5u);
  EXPECT_EQ(g.mismatches, 1u);
  const std::vector<std::string> want = {
      "coop/sim/clock (coop::SimClock): 1 writer(s), 0 reader(s)",
      "  writer 'sim': best effort, volatile, shared, liveliness automatic, no deadline",
      "coop/ugv/oa (coop::ObstacleAvoidance): 2 writer(s), 2 reader(s)",
      "  writer 'ugv_1': best effort, volatile, shared, liveliness manual by topic 500 ms, no "
      "deadline",
      "  writer 'ugv_2': best effort, volatile, shared, liveliness manual by topic 250 ms, no "
      "deadline",
      "  reader 'controller': best effort, volatile, shared, liveliness manual by topic 250 ms, no "
      "deadline",
      "  reader 'recorder': best effort, volatile, shared, liveliness automatic, no deadline",
      "  MISMATCH writer 'ugv_1' -> reader 'controller': liveliness lease: the reader requests "
      "250 ms, the writer offers 500 ms",
  };
  EXPECT_EQ(g.lines, want);
}

TEST(TopicGraph, OneTopicOnlyAndAnotherTypeIsAMismatch) {
  const std::vector<GraphEndpoint> all = {
      end("coop/uav/altimeter", false, "'localizer'", runtime::EndpointQos{}, "coop::Altimeter"),
      end("coop/uav/altimeter", true, "'tool'", runtime::EndpointQos{}, "coop::Imu"),
      end("coop/ugv/oa", true, "'ugv_1'", presence(0.25)),
  };
  const TopicGraph g = topic_graph(all, "coop/uav/altimeter");
  EXPECT_EQ(g.topics, 1u);
  EXPECT_EQ(g.mismatches, 1u);
  ASSERT_EQ(g.lines.size(), 4u);
  EXPECT_EQ(g.lines[0],
            "coop/uav/altimeter (coop::Altimeter, coop::Imu): 1 writer(s), 1 reader(s)");
  EXPECT_NE(g.lines[1].find("writer 'tool' [coop::Imu]"), std::string::npos) << g.lines[1];
  EXPECT_EQ(g.lines[3],
            "  MISMATCH writer 'tool' -> reader 'localizer': types: the writer's coop::Imu, the "
            "reader's coop::Altimeter");
  EXPECT_EQ(topic_graph(all, "coop/none").topics, 0u);
}

}  // namespace
}  // namespace coop::coopctl
