// `coopctl bench` smoke run (label bench): a few pings per implementation at 100 Hz, in this
// test's own loopback-only network namespace (isolated.sh), and as many samples through the
// 4-hop chain of the bare probe and of coop. Checks that every implementation and every chain
// measured something and that the JSON carries the ratios; asserts no speed. Skipped when
// ddsperf (Debian package cyclonedds-tools) is missing or no namespace could be made.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "support/process.hpp"

namespace coop::testing {
namespace {

using namespace std::chrono_literals;

bool in_path(const std::string& exe) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    if (access((d + "/" + exe).c_str(), X_OK) == 0) return true;
  }
  return false;
}

TEST(Bench, SmokeRunMeasuresEveryImplementationAndChain) {
  if (!in_path("ddsperf")) {
    GTEST_SKIP() << "ddsperf not installed (Debian package cyclonedds-tools)";
  }
  const std::string json = "/tmp/coop-bench-smoke-" + std::to_string(getpid()) + ".json";
  Process bench(
      {bin("agents/coopctl/coopctl"), "bench", "--rate", "100", "--samples", "50", "--json", json});
  const auto rc = bench.wait(120s);
  ASSERT_TRUE(rc.has_value()) << "coopctl bench did not finish";
  const std::string text = bench.stdout_text() + bench.stderr_text();
  if (*rc == 1 && text.find("refusing to run") != std::string::npos) {
    GTEST_SKIP() << "not isolated (needs root for a network namespace): " << text;
  }
  ASSERT_EQ(*rc, 0) << text;
  std::printf("%s", bench.stdout_text().c_str());

  std::ifstream in(json);
  const std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  google::protobuf::Struct report;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(body, &report).ok()) << body;
  std::set<std::string> measured;
  for (const auto& v : report.fields().at("results").list_value().values()) {
    const auto& r = v.struct_value().fields();
    const std::string id = r.at("impl").string_value() + "/" + r.at("qos").string_value();
    EXPECT_TRUE(r.at("ok").bool_value()) << id << ": " << r.at("note").string_value();
    if (!r.at("ok").bool_value()) continue;
    measured.insert(id);
    const auto& d = r.at("one_way_us").struct_value().fields();
    EXPECT_GT(d.at("count").number_value(), 0.0) << id;
    EXPECT_LE(d.at("p50").number_value(), d.at("p99").number_value()) << id;
    EXPECT_LE(d.at("p99").number_value(), d.at("max").number_value()) << id;
    if (r.at("impl").string_value() == "coop") {
      EXPECT_GT(r.at("ratio_to_bare_p50").number_value(), 0.0) << id;
    }
  }
  for (const char* id : {"ddsperf/best_effort", "ddsperf/reliable", "fastdds_bare/best_effort",
                         "fastdds_bare/reliable", "coop/best_effort", "coop/reliable"}) {
    EXPECT_EQ(measured.count(id), 1u) << id << " not measured";
  }

  // The chain: source -> 3 relay processes -> sink, one way from the source's stamp.
  ASSERT_EQ(report.fields().count("chain"), 1u) << body;
  std::set<std::string> chained;
  for (const auto& v : report.fields().at("chain").list_value().values()) {
    const auto& r = v.struct_value().fields();
    const std::string id = r.at("impl").string_value() + "/" + r.at("qos").string_value();
    EXPECT_TRUE(r.at("ok").bool_value()) << "chain " << id << ": " << r.at("note").string_value();
    if (!r.at("ok").bool_value()) continue;
    chained.insert(id);
    EXPECT_EQ(r.at("hops").number_value(), 4.0) << id;
    EXPECT_GT(r.at("received").number_value(), 0.0) << id;
    EXPECT_LE(r.at("received").number_value(), r.at("sent").number_value()) << id;
    const auto& d = r.at("one_way_us").struct_value().fields();
    EXPECT_EQ(d.at("count").number_value(), r.at("received").number_value()) << id;
    // A stamp lost on the way (0, or another clock's) reads as ~0 or as the uptime.
    EXPECT_GT(d.at("min").number_value(), 0.0) << id;
    EXPECT_LT(d.at("max").number_value(), 1e6) << id;
    EXPECT_LE(d.at("p50").number_value(), d.at("p99").number_value()) << id;
    EXPECT_LE(d.at("p99").number_value(), d.at("max").number_value()) << id;
    if (r.at("impl").string_value() == "coop") {
      EXPECT_GT(r.at("ratio_to_bare_p50").number_value(), 0.0) << id;
    }
  }
  for (const char* id :
       {"fastdds_bare/best_effort", "fastdds_bare/reliable", "coop/best_effort", "coop/reliable"}) {
    EXPECT_EQ(chained.count(id), 1u) << "chain " << id << " not measured";
  }
  EXPECT_NE(bench.stdout_text().find("chain (4 hops)"), std::string::npos);
  std::remove(json.c_str());
}

}  // namespace
}  // namespace coop::testing
