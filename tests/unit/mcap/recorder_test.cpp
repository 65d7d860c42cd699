// The recorder's MCAP layout (schemas, channels, metadata) and its thread safety, without DDS.
#include "recorder.hpp"

#include <thread>

#include <gtest/gtest.h>

#include "mcap_test_util.hpp"

namespace coop::recorder {
namespace {

using mcap::testing::TempDir;

const std::map<std::string, std::string> kIdl = {
    {"common.idl", "module coop { struct Header { double t; }; };\n"},
    {"sensors.idl", "#include \"common.idl\"\nmodule coop { struct Imu { Header h; }; };\n"},
    {"status.idl", "#include \"common.idl\"\nmodule coop { struct TeamEvent { Header h; }; };\n"},
};

std::vector<TopicSpec> specs() {
  return {{"coop/uav/imu", "coop::Imu", "sensors.idl", "stream", 200.0, false},
          {"coop/uav/imu2", "coop::Imu", "sensors.idl", "stream", 200.0, false},
          {"coop/events", "coop::TeamEvent", "status.idl", "event", 0.0, false}};
}

TEST(Recorder, OneOmgIdlSchemaPerTypeAndOneCdrChannelPerTopic) {
  TempDir dir;
  RecorderOptions options;
  options.run_metadata = {{"domain", "7"}};
  {
    Recorder r(dir.file("r.mcap"), specs(), kIdl, options);
    r.close();
  }
  mcap::Reader reader = mcap::Reader::open(dir.file("r.mcap"));
  const mcap::ScanReport report = reader.scan({});
  EXPECT_TRUE(report.ok());
  ASSERT_EQ(reader.schemas().size(), 2u);
  const mcap::Schema& imu = reader.schemas().at(1);
  EXPECT_EQ(imu.name, "coop::Imu");
  EXPECT_EQ(imu.encoding, "omgidl");
  EXPECT_NE(imu.data.find("struct Header"), std::string::npos) << "include not inlined";
  EXPECT_NE(imu.data.find("struct Imu"), std::string::npos);
  ASSERT_EQ(reader.channels().size(), 3u);
  const mcap::Channel* events = reader.find_channel("coop/events");
  ASSERT_NE(events, nullptr);
  EXPECT_EQ(events->message_encoding, "cdr");
  EXPECT_EQ(reader.schemas().at(events->schema_id).name, "coop::TeamEvent");
  EXPECT_EQ(events->metadata.at("qos"), "event");
  EXPECT_EQ(reader.channels().at(0).schema_id, reader.channels().at(1).schema_id);
  ASSERT_EQ(reader.metadata().size(), 1u);
  EXPECT_EQ(reader.metadata()[0].name, "coop_recording");
  EXPECT_EQ(reader.metadata()[0].entries.at("domain"), "7");
}

TEST(Recorder, ConcurrentWritersLoseNothingAndKeepEachThreadsOrder) {
  TempDir dir;
  constexpr int kThreads = 4;
  constexpr int kPerThread = 2000;
  RecorderOptions options;
  options.writer.chunk_size_bytes = 8192;
  options.writer.sync_on_close = false;
  Recorder r(dir.file("mt.mcap"), specs(), kIdl, options);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&r, t] {
      for (int i = 1; i <= kPerThread; ++i) {
        const std::uint8_t payload[6] = {0, 1, 0, 0, static_cast<std::uint8_t>(t), 7};
        r.record(static_cast<std::size_t>(t % 3), static_cast<std::uint32_t>(i),
                 static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(i), payload, 6);
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  EXPECT_EQ(r.messages(), static_cast<std::uint64_t>(kThreads * kPerThread));
  EXPECT_TRUE(r.error().empty());
  r.close();
  std::vector<std::uint32_t> last(kThreads, 0);
  mcap::ScanReport report;
  const auto messages = mcap::Reader::open(dir.file("mt.mcap")).read_messages(&report);
  ASSERT_EQ(messages.size(), static_cast<std::size_t>(kThreads * kPerThread));
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  for (const mcap::Message& m : messages) {
    const int t = m.data[4];
    ASSERT_EQ(m.sequence, last[static_cast<std::size_t>(t)] + 1) << "thread " << t;
    last[static_cast<std::size_t>(t)] = m.sequence;
  }
}

TEST(Recorder, MissingIdlFileIsRefusedAtConstruction) {
  TempDir dir;
  auto files = kIdl;
  files.erase("common.idl");
  EXPECT_THROW(Recorder(dir.file("x.mcap"), specs(), files), mcap::Error);
}

TEST(Recorder, WriteFailureIsKeptNotThrown) {
  TempDir dir;
  Recorder r(dir.file("c.mcap"), specs(), kIdl);
  r.close();
  const std::uint8_t b = 0;
  EXPECT_NO_THROW(r.record(0, 1, 1, 1, &b, 1));
  EXPECT_EQ(r.messages(), 0u);
}

}  // namespace
}  // namespace coop::recorder
