/// @file
/// `coopctl topic info [TOPIC]`: the writers and readers that discovery reports on each topic,
/// who they are, their matching QoS, and every writer -> reader pair of a topic that cannot
/// match (QoS or type), in words. DDS-free: the command fills GraphEndpoints from the
/// participant's peer directory (coop/dds/peer_directory.hpp).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "coop/runtime/qos_match.hpp"

namespace coop::coopctl {

struct GraphEndpoint {
  std::string topic;
  std::string type;
  bool writer = false;
  std::string who;  ///< e.g. "'ugv_3' (pid 4242 on host b)"
  runtime::EndpointQos qos;
};

struct TopicGraph {
  std::vector<std::string> lines;
  std::size_t topics = 0;
  std::size_t endpoints = 0;
  std::size_t mismatches = 0;  ///< writer -> reader pairs of one topic that cannot match
};

/// Per topic (sorted; only `only_topic` when not empty): a heading with the type(s) and counts,
/// one line per endpoint (writers first), then one MISMATCH line per pair that cannot match.
TopicGraph topic_graph(std::vector<GraphEndpoint> endpoints, const std::string& only_topic);

}  // namespace coop::coopctl
