/// @file
/// Whether a writer's offered QoS satisfies a reader's requested QoS (DDS 1.4, 2.2.3:
/// requested/offered), and in words why not: the DDS-free rules behind the "QoS MISMATCH" lines
/// that name both endpoints (coop/dds/peer_directory.hpp) and behind `coopctl scale`'s expected
/// match counts.
#pragma once

#include <string>
#include <vector>

namespace coop::runtime {

/// The QoS of an endpoint that decides whether a writer and a reader match, as builtin discovery
/// announces it.
struct EndpointQos {
  bool reliable = false;
  int durability = 0;        ///< 0 volatile, 1 transient local, 2 transient, 3 persistent
  bool exclusive = false;    ///< ownership kind
  int liveliness = 0;        ///< 0 automatic, 1 manual by participant, 2 manual by topic
  double lease_s = -1.0;     ///< liveliness lease; < 0 = infinite
  double deadline_s = -1.0;  ///< < 0 = infinite
};

/// Every policy on which `writer` fails `reader`, each as one phrase naming what the reader
/// requests and what the writer offers, e.g. "liveliness lease: the reader requests 250 ms, the
/// writer offers 500 ms". Empty when they match: reliability and durability at least as strong,
/// the same ownership kind, liveliness kind at least as strong with a lease no longer, deadline
/// period no longer.
std::vector<std::string> qos_conflicts(const EndpointQos& writer, const EndpointQos& reader);

/// qos_conflicts(writer, reader).empty().
bool compatible(const EndpointQos& writer, const EndpointQos& reader);

/// A period for those phrases: "250 ms", "1.5 s", "infinite" (negative).
std::string period_text(double seconds);

/// The matching QoS in one phrase, e.g. "best effort, volatile, shared, liveliness manual by
/// topic 250 ms, no deadline".
std::string describe(const EndpointQos& q);

}  // namespace coop::runtime
