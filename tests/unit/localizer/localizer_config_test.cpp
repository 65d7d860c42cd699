#include <string>

#include <gtest/gtest.h>

#include "localizer.hpp"

namespace coop::localizer {
namespace {

LocalizerConfig valid() {
  LocalizerConfig c;
  c.ugv_ids = {1, 2, 3, 4};
  return c;
}

/// The constructor throws std::invalid_argument whose message names `field`.
void expect_refused(const LocalizerConfig& c, const std::string& field) {
  try {
    Localizer loc(c);
    ADD_FAILURE() << "accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("LocalizerConfig." + field + ":"), std::string::npos)
        << e.what();
  }
}

TEST(LocalizerConfig, DefaultsWithATeamAreValid) {
  Localizer loc(valid());
  EXPECT_EQ(loc.config().ugv_ids.size(), 4u);
}

TEST(LocalizerConfig, TeamMustBeNonEmptyUniqueAndBounded) {
  LocalizerConfig c = valid();
  c.ugv_ids.clear();
  expect_refused(c, "ugv_ids");
  c.ugv_ids = {1, 2, 1};
  expect_refused(c, "ugv_ids");
  c.ugv_ids.resize(65);
  for (std::uint32_t i = 0; i < 65; ++i) {
    c.ugv_ids[i] = i;
  }
  expect_refused(c, "ugv_ids");
}

TEST(LocalizerConfig, CameraRotationMustBeARotation) {
  LocalizerConfig c = valid();
  c.R_BC = Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal();  // a reflection
  expect_refused(c, "R_BC");
  c.R_BC = 1.1 * Eigen::Matrix3d::Identity();
  expect_refused(c, "R_BC");
}

TEST(LocalizerConfig, NonFiniteAndOutOfRangeValuesNameTheirField) {
  LocalizerConfig c = valid();
  c.pixel_sigma_px = std::nan("");
  expect_refused(c, "pixel_sigma_px");
  c = valid();
  c.gate_chi2 = -1.0;
  expect_refused(c, "gate_chi2");
  c = valid();
  c.lost_after_s = 0.0;
  expect_refused(c, "lost_after_s");
  c = valid();
  c.t_BC_m = Eigen::Vector3d(0.0, 0.0, std::numeric_limits<double>::infinity());
  expect_refused(c, "t_BC_m");
  c = valid();
  c.max_candidates = 0;
  expect_refused(c, "max_candidates");
}

TEST(LocalizerConfig, DependentBoundsAreChecked) {
  LocalizerConfig c = valid();
  c.identity_min_window_s = c.identity_window_s + 0.1;
  expect_refused(c, "identity_min_window_s");
  c = valid();
  c.integrity_reject = c.identity_accept;
  expect_refused(c, "integrity_reject");
  c = valid();
  c.identity_min_samples = c.history_frames + 1;
  expect_refused(c, "identity_min_samples");
}

}  // namespace
}  // namespace coop::localizer
