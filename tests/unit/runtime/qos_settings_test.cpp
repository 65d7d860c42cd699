#include "coop/runtime/qos_settings.hpp"

#include <string>

#include <gtest/gtest.h>

namespace coop::runtime {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_qos_settings(text);
  } catch (const QosSettingsError& e) {
    return e.what();
  }
  return "";
}

TEST(QosSettings, EmptyTextMeansTheXmlProfilesUnchanged) {
  const QosSettings s = parse_qos_settings("");
  EXPECT_TRUE(s.empty());
  EXPECT_EQ(format_qos_settings(s), "");
  EXPECT_EQ(describe_qos_settings(s), "XML profiles unchanged");
}

TEST(QosSettings, ParsesEveryKey) {
  const QosSettings s = parse_qos_settings(
      "reliability=reliable, depth=8,deadline_scale=2.5,lease_ms=500,transport=udp");
  EXPECT_EQ(s.reliable, std::optional<bool>(true));
  EXPECT_EQ(s.depth, std::optional<int>(8));
  EXPECT_EQ(s.deadline_scale, std::optional<double>(2.5));
  EXPECT_FALSE(s.deadline_ms.has_value());
  EXPECT_EQ(s.lease_ms, std::optional<double>(500.0));
  EXPECT_EQ(s.transport, "udp");
  EXPECT_EQ(parse_qos_settings("reliability=best_effort").reliable, std::optional<bool>(false));
  EXPECT_EQ(parse_qos_settings("deadline_ms=40").deadline_ms, std::optional<double>(40.0));
}

TEST(QosSettings, FormatRoundTrips) {
  for (const char* text :
       {"reliability=reliable,depth=8,deadline_scale=2,lease_ms=500,transport=udp",
        "preset=reliable_streams,lease_ms=1000", "reliability=best_effort,deadline_ms=0.1",
        "deadline_scale=0"}) {
    const QosSettings s = parse_qos_settings(text);
    EXPECT_EQ(format_qos_settings(s), text);
    EXPECT_EQ(parse_qos_settings(format_qos_settings(s)), s);
  }
}

TEST(QosSettings, UnknownKeyIsNamedWithTheValidOnes) {
  const std::string e = error_of("reliability=reliable,relability=reliable");
  EXPECT_NE(e.find("unknown key 'relability'"), std::string::npos) << e;
  EXPECT_NE(e.find("lease_ms"), std::string::npos) << e;
}

TEST(QosSettings, BadValuesNameTheirKey) {
  EXPECT_EQ(error_of("reliability=sometimes").rfind("reliability:", 0), 0u);
  EXPECT_EQ(error_of("depth=0").rfind("depth:", 0), 0u);
  EXPECT_EQ(error_of("depth=2.5").rfind("depth:", 0), 0u);
  EXPECT_EQ(error_of("depth=300").rfind("depth:", 0), 0u);
  EXPECT_EQ(error_of("deadline_scale=-1").rfind("deadline_scale:", 0), 0u);
  EXPECT_EQ(error_of("deadline_scale=x").rfind("deadline_scale:", 0), 0u);
  EXPECT_EQ(error_of("lease_ms=5").rfind("lease_ms:", 0), 0u);
  EXPECT_EQ(error_of("lease_ms=nan").rfind("lease_ms:", 0), 0u);
  EXPECT_EQ(error_of("transport=tcp").rfind("transport:", 0), 0u);
  EXPECT_EQ(error_of("preset=fastest").rfind("preset:", 0), 0u);
  EXPECT_NE(error_of("depth=8,depth=4").find("given twice"), std::string::npos);
  EXPECT_NE(error_of("deadline_scale=2,deadline_ms=10").find("not both"), std::string::npos);
  EXPECT_NE(error_of("reliable").find("not key=value"), std::string::npos);
  EXPECT_NE(error_of("depth=1,,lease_ms=100").find("empty item"), std::string::npos);
}

TEST(QosSettings, PresetIsExpandedUnderExplicitKeys) {
  const QosSettings r = resolve_qos_settings(parse_qos_settings("preset=reliable_streams"));
  EXPECT_EQ(r.reliable, std::optional<bool>(true));
  EXPECT_EQ(r.depth, std::optional<int>(8));
  EXPECT_TRUE(r.preset.empty());
  const QosSettings o = resolve_qos_settings(parse_qos_settings("preset=reliable_streams,depth=2"));
  EXPECT_EQ(o.depth, std::optional<int>(2));
  EXPECT_EQ(o.reliable, std::optional<bool>(true));
  // An explicit deadline form replaces the preset's other form.
  const QosSettings d = resolve_qos_settings(parse_qos_settings("preset=relaxed,deadline_ms=80"));
  EXPECT_FALSE(d.deadline_scale.has_value());
  EXPECT_EQ(d.deadline_ms, std::optional<double>(80.0));
  EXPECT_EQ(d.lease_ms, std::optional<double>(1000.0));
  EXPECT_TRUE(resolve_qos_settings(parse_qos_settings("preset=defaults")).empty());
}

TEST(QosSettings, EveryPresetResolves) {
  for (const auto& name : qos_preset_names()) {
    QosSettings s;
    s.preset = name;
    EXPECT_NO_THROW(resolve_qos_settings(s)) << name;
  }
  EXPECT_FALSE(qos_preset("no_such").has_value());
}

TEST(QosSettings, TransportsMapToTheParticipantProfiles) {
  EXPECT_EQ(transport_profile("shm_udp"), "coop_local");
  EXPECT_EQ(transport_profile("udp"), "coop_udp_local");
  EXPECT_EQ(transport_profile("shm"), "coop_shm_only");
  EXPECT_EQ(transport_profile("tcp"), "");
}

TEST(QosSettings, DescriptionSaysWhatChanges) {
  const std::string d =
      describe_qos_settings(parse_qos_settings("reliability=reliable,depth=8,lease_ms=500"));
  EXPECT_EQ(d,
            "periodic streams reliable keep-last 8, presence (and lockstep command) lease 500 ms");
}

TEST(QosSettings, DeadlineRule) {
  EXPECT_DOUBLE_EQ(effective_deadline_s(0.05, {}), 0.05);
  EXPECT_DOUBLE_EQ(effective_deadline_s(0.05, parse_qos_settings("deadline_scale=2")), 0.1);
  EXPECT_DOUBLE_EQ(effective_deadline_s(0.05, parse_qos_settings("deadline_scale=0")), 0.0);
  EXPECT_DOUBLE_EQ(effective_deadline_s(0.05, parse_qos_settings("deadline_ms=20")), 0.02);
  // Topics without a deadline keep none.
  EXPECT_DOUBLE_EQ(effective_deadline_s(0.0, parse_qos_settings("deadline_ms=20")), 0.0);
  EXPECT_DOUBLE_EQ(effective_deadline_s(0.0, parse_qos_settings("deadline_scale=3")), 0.0);
}

}  // namespace
}  // namespace coop::runtime
