#include "coop/runtime/marks.hpp"

#include <thread>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

using namespace std::chrono_literals;

TEST(MarkTable, ReachedOnlyWhenEveryRelevantMarkIsReached) {
  MarkTable t;
  const std::vector<Mark> marks = {{"a", "sim", 3}, {"b", "ugv_1", 2}};
  EXPECT_FALSE(t.reached(marks, {}));
  t.note("a", "sim", 3);
  EXPECT_FALSE(t.reached(marks, {}));
  t.note("b", "ugv_1", 5);
  EXPECT_TRUE(t.reached(marks, {}));
}

TEST(MarkTable, KeepsTheHighestSequence) {
  MarkTable t;
  t.note("a", "s", 9);
  t.note("a", "s", 4);
  EXPECT_EQ(t.highest("a", "s"), 9u);
  EXPECT_EQ(t.highest("a", "other"), 0u);
}

TEST(MarkTable, IrrelevantMarksAreIgnored) {
  MarkTable t;
  const std::vector<Mark> marks = {{"mine", "x", 1}, {"not_mine", "x", 100}};
  t.note("mine", "x", 1);
  EXPECT_TRUE(t.reached(marks, [](const Mark& m) { return m.topic == "mine"; }));
}

TEST(MarkTable, WaitReturnsWhenAnotherThreadDelivers) {
  MarkTable t;
  StopFlag stop;
  std::thread producer([&] {
    std::this_thread::sleep_for(10ms);
    t.note("a", "s", 1);
  });
  EXPECT_TRUE(t.wait({{"a", "s", 1}}, {}, std::chrono::steady_clock::now() + 5s, stop));
  producer.join();
}

TEST(MarkTable, WaitTimesOutListingWhatIsMissing) {
  MarkTable t;
  StopFlag stop;
  t.note("a", "s", 1);
  std::vector<Mark> missing;
  EXPECT_FALSE(t.wait({{"a", "s", 1}, {"b", "s", 2}}, {}, std::chrono::steady_clock::now() + 30ms,
                      stop, &missing));
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_EQ(missing[0].topic, "b");
}

TEST(MarkTable, StopInterruptsTheWait) {
  MarkTable t;
  StopFlag stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(10ms);
    stop.request();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(t.wait({{"a", "s", 1}}, {}, t0 + 10s, stop));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  stopper.join();
}

}  // namespace
}  // namespace coop::runtime
