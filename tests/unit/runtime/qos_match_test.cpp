// The requested/offered rules of coop/runtime/qos_match.hpp and the words of each conflict.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "coop/runtime/qos_match.hpp"

namespace coop::runtime {
namespace {

EndpointQos presence() {
  EndpointQos q;
  q.liveliness = 2;
  q.lease_s = 0.25;
  return q;
}

TEST(QosMatch, EqualEndsMatchAndStrongerOffersServeWeakerRequests) {
  EXPECT_TRUE(qos_conflicts(presence(), presence()).empty());
  EXPECT_TRUE(compatible(presence(), presence()));
  EndpointQos strong = presence();
  strong.reliable = true;
  strong.durability = 1;
  strong.lease_s = 0.1;
  strong.deadline_s = 0.05;
  EndpointQos weak;  // best effort, volatile, automatic, infinite lease and deadline
  EXPECT_TRUE(compatible(strong, weak));
  EXPECT_FALSE(compatible(weak, strong));
}

TEST(QosMatch, EachConflictNamesThePolicyTheRequestAndTheOffer) {
  EndpointQos writer;  // best effort, volatile, shared, automatic, infinite
  EndpointQos reader;
  reader.reliable = true;
  reader.durability = 1;
  reader.exclusive = true;
  reader.liveliness = 2;
  reader.lease_s = 0.25;
  reader.deadline_s = 1.5;
  const std::vector<std::string> c = qos_conflicts(writer, reader);
  const std::vector<std::string> want = {
      "reliability: the reader requests reliable, the writer offers best effort",
      "durability: the reader requests transient local, the writer offers volatile",
      "ownership: the reader requests exclusive, the writer offers shared",
      "liveliness kind: the reader requests manual by topic, the writer offers automatic",
      "liveliness lease: the reader requests 250 ms, the writer offers infinite",
      "deadline: the reader requests 1.5 s, the writer offers infinite"};
  EXPECT_EQ(c, want);
  EXPECT_FALSE(compatible(writer, reader));
}

TEST(QosMatch, ALongerLeaseOrDeadlineThanRequestedFails) {
  EndpointQos w = presence();
  w.lease_s = 0.5;
  EXPECT_EQ(qos_conflicts(w, presence()),
            std::vector<std::string>{
                "liveliness lease: the reader requests 250 ms, the writer offers 500 ms"});
  EndpointQos r;
  r.deadline_s = 0.05;
  EndpointQos slow;
  slow.deadline_s = 0.1;
  EXPECT_EQ(
      qos_conflicts(slow, r),
      std::vector<std::string>{"deadline: the reader requests 50 ms, the writer offers 100 ms"});
  slow.deadline_s = 0.05;
  EXPECT_TRUE(compatible(slow, r));
  // Ownership must be equal both ways.
  EndpointQos exclusive;
  exclusive.exclusive = true;
  EXPECT_FALSE(compatible(exclusive, EndpointQos{}));
}

TEST(QosMatch, DescribeSaysEveryMatchingPolicy) {
  EXPECT_EQ(describe(presence()),
            "best effort, volatile, shared, liveliness manual by topic 250 ms, no deadline");
  EndpointQos q;
  q.reliable = true;
  q.durability = 1;
  q.exclusive = true;
  q.deadline_s = 0.05;
  EXPECT_EQ(describe(q),
            "reliable, transient local, exclusive, liveliness automatic, deadline 50 ms");
}

TEST(QosMatch, PeriodText) {
  EXPECT_EQ(period_text(-1.0), "infinite");
  EXPECT_EQ(period_text(0.25), "250 ms");
  EXPECT_EQ(period_text(2.0), "2 s");
}

}  // namespace
}  // namespace coop::runtime
