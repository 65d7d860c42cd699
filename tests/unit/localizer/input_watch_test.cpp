#include "input_watch.hpp"

#include <gtest/gtest.h>

namespace coop::localizer {
namespace {

using Changes = std::vector<std::pair<std::string, bool>>;

TEST(InputWatch, AStreamGoesStaleAfterTheTimeoutAndFreshWhenItReturns) {
  InputWatch w(0.5);
  w.expect("imu");
  w.seen("imu", 10.0);
  EXPECT_EQ(w.update(10.2), Changes{});
  EXPECT_EQ(w.update(10.6), (Changes{{"imu", true}}));
  EXPECT_EQ(w.update(10.7), Changes{}) << "reported once";
  EXPECT_EQ(w.stale(), std::vector<std::string>{"imu"});
  w.seen("imu", 10.8);
  EXPECT_EQ(w.update(10.8), (Changes{{"imu", false}}));
  EXPECT_TRUE(w.stale().empty());
}

TEST(InputWatch, AStreamNeverHeardOfIsStaleOneTimeoutAfterStart) {
  InputWatch w(0.5);
  w.expect("odometry 3");
  EXPECT_EQ(w.update(100.0), Changes{});
  EXPECT_EQ(w.update(100.6), (Changes{{"odometry 3", true}}));
}

TEST(InputWatch, EachKindOfRejectionIsReportedOnce) {
  InputWatch w(0.5);
  EXPECT_TRUE(w.first_rejection("imu: non-finite"));
  EXPECT_FALSE(w.first_rejection("imu: non-finite"));
  EXPECT_TRUE(w.first_rejection("imu: out of range"));
}

}  // namespace
}  // namespace coop::localizer
