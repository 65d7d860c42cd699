// Writer -> reader round trips, summary contents and CRC checks of coop_mcap.
#include <gtest/gtest.h>

#include "mcap_test_util.hpp"

namespace coop::mcap::testing {
namespace {

WriterOptions small_chunks() {
  WriterOptions o;
  o.chunk_size_bytes = 4096;
  o.sync_on_close = false;
  return o;
}

TEST(McapRoundTrip, ManyMessagesOnSeveralChannelsComeBackInOrder) {
  TempDir dir;
  const std::string path = dir.file("rt.mcap");
  Expected e;
  {
    Writer w(path, small_chunks());
    e = write_random(w, 42, 3000);
    w.close();
  }
  Reader r = Reader::open(path);
  EXPECT_TRUE(r.has_footer());
  EXPECT_TRUE(r.has_summary());
  ScanReport report;
  const std::vector<Message> got = r.read_messages(&report);
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  EXPECT_TRUE(report.finished);
  EXPECT_FALSE(report.truncated);
  EXPECT_TRUE(report.warnings.empty()) << ::testing::PrintToString(report.warnings);
  ASSERT_EQ(got.size(), e.messages.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_TRUE(same_message(got[i], e.messages[i])) << "message " << i;
  }
  ASSERT_EQ(r.channels().size(), e.topics.size());
  for (const auto& [id, c] : r.channels()) {
    EXPECT_EQ(c.topic, e.topics[id]);
  }
  EXPECT_EQ(r.channels().at(0).metadata.at("qos"), "stream");
  EXPECT_EQ(r.channels().at(4).message_encoding, "json");
  EXPECT_EQ(r.schemas().at(1).name, "coop::Imu");
  EXPECT_EQ(r.schemas().at(1).encoding, "omgidl");
  EXPECT_EQ(r.schemas().at(3).encoding, "jsonschema");
  EXPECT_GT(r.chunk_indexes().size(), 10u);
}

TEST(McapRoundTrip, HeaderCarriesProfileAndLibrary) {
  TempDir dir;
  WriterOptions o;
  o.library = "coop test";
  Writer(dir.file("h.mcap"), o).close();
  Reader r = Reader::open(dir.file("h.mcap"));
  EXPECT_EQ(r.header().profile, "");
  EXPECT_EQ(r.header().library, "coop test");
  const ScanReport report = r.scan({});
  EXPECT_TRUE(report.finished);
  EXPECT_TRUE(report.ok());
  EXPECT_EQ(report.statistics.message_count, 0u);
}

TEST(McapRoundTrip, UnchunkedMessagesRoundTrip) {
  TempDir dir;
  WriterOptions o = small_chunks();
  o.chunk_size_bytes = 0;
  Expected e;
  {
    Writer w(dir.file("flat.mcap"), o);
    e = write_random(w, 7, 500);
  }
  Reader r = Reader::open(dir.file("flat.mcap"));
  ScanReport report;
  const auto got = r.read_messages(&report);
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  EXPECT_TRUE(report.finished);
  ASSERT_EQ(got.size(), e.messages.size());
  EXPECT_TRUE(same_message(got.back(), e.messages.back()));
  EXPECT_TRUE(r.chunk_indexes().empty());
}

TEST(McapRoundTrip, ChunksCloseOnLogTimeSpan) {
  TempDir dir;
  WriterOptions o = small_chunks();
  o.chunk_size_bytes = 1 << 30;
  o.chunk_duration_ns = 100'000'000;  // 100 ms; write_random steps up to 5 ms
  {
    Writer w(dir.file("span.mcap"), o);
    write_random(w, 3, 2000);
  }
  Reader r = Reader::open(dir.file("span.mcap"));
  ASSERT_FALSE(r.chunk_indexes().empty());
  for (const ChunkIndex& c : r.chunk_indexes()) {
    EXPECT_LE(c.message_end_time - c.message_start_time, 100'000'000u + 5'000'000u);
  }
}

TEST(McapSummary, StatisticsMatchWhatWasWritten) {
  TempDir dir;
  Expected e;
  Statistics written;
  {
    Writer w(dir.file("stats.mcap"), small_chunks());
    e = write_random(w, 99, 1234);
    w.add_metadata("coop_run", {{"scenario", "unit"}, {"seed", "99"}});
    written = w.statistics();
  }
  Reader r = Reader::open(dir.file("stats.mcap"));
  ASSERT_TRUE(r.summary_statistics().has_value());
  const Statistics& s = *r.summary_statistics();
  EXPECT_EQ(s.message_count, 1234u);
  EXPECT_EQ(s.schema_count, 3u);
  EXPECT_EQ(s.channel_count, e.topics.size());
  EXPECT_EQ(s.metadata_count, 1u);
  EXPECT_EQ(s.attachment_count, 0u);
  EXPECT_EQ(s.chunk_count, r.chunk_indexes().size());
  EXPECT_EQ(s.message_start_time, e.messages.front().log_time_ns);
  EXPECT_EQ(s.message_end_time, e.messages.back().log_time_ns);
  std::map<std::uint16_t, std::uint64_t> counts;
  for (const Message& m : e.messages) {
    ++counts[m.channel_id];
  }
  EXPECT_EQ(s.channel_message_counts, counts);
  EXPECT_EQ(s.channel_message_counts, written.channel_message_counts);

  const ScanReport report = r.scan({});
  EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  EXPECT_EQ(report.statistics.channel_message_counts, counts);
  ASSERT_EQ(r.metadata().size(), 1u);
  EXPECT_EQ(r.metadata()[0].name, "coop_run");
  EXPECT_EQ(r.metadata()[0].entries.at("seed"), "99");
  std::uint64_t indexed_start = UINT64_MAX;
  for (const ChunkIndex& c : r.chunk_indexes()) {
    indexed_start = std::min(indexed_start, c.message_start_time);
    EXPECT_EQ(c.compression, "");
    EXPECT_EQ(c.compressed_size, c.uncompressed_size);
    EXPECT_FALSE(c.message_index_offsets.empty());
  }
  EXPECT_EQ(indexed_start, s.message_start_time);
}

TEST(McapCrc, FlippedPayloadByteIsReportedAsChunkAndDataCrcMismatch) {
  TempDir dir;
  const std::string path = dir.file("crc.mcap");
  {
    Writer w(path, small_chunks());
    write_random(w, 5, 400);
  }
  std::vector<std::uint8_t> bytes = read_bytes(path);
  Reader clean = Reader::from_bytes(bytes);
  ASSERT_FALSE(clean.chunk_indexes().empty());
  const ChunkIndex c = clean.chunk_indexes()[1];
  bytes[c.chunk_start_offset + c.chunk_length - 3] ^= 0x40;  // inside the chunk's last message

  Reader bad = Reader::from_bytes(bytes);
  const ScanReport report = bad.scan({});
  EXPECT_FALSE(report.ok());
  const std::string all = ::testing::PrintToString(report.errors);
  EXPECT_NE(all.find("CRC mismatch; its messages are skipped"), std::string::npos) << all;
  EXPECT_NE(all.find("data section CRC mismatch"), std::string::npos) << all;

  ReadOptions no_crc;
  no_crc.validate_crcs = false;
  const ScanReport unchecked = Reader::from_bytes(bytes, no_crc).scan({});
  EXPECT_TRUE(unchecked.ok()) << ::testing::PrintToString(unchecked.errors);
  EXPECT_EQ(unchecked.statistics.message_count, 400u);
}

TEST(McapCrc, FlippedSummaryByteIsReportedAndSummaryIgnored) {
  TempDir dir;
  const std::string path = dir.file("sum.mcap");
  {
    Writer w(path, small_chunks());
    write_random(w, 6, 100);
  }
  std::vector<std::uint8_t> bytes = read_bytes(path);
  Reader clean = Reader::from_bytes(bytes);
  ASSERT_TRUE(clean.has_summary());
  // The channel topics are in the summary; flip a byte of the last 100 before the footer.
  bytes[bytes.size() - 37 - 100] ^= 0x01;
  Reader bad = Reader::from_bytes(bytes);
  EXPECT_FALSE(bad.has_summary());
  const ScanReport report = bad.scan({});
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.errors[0].find("summary CRC mismatch"), std::string::npos) << report.errors[0];
  EXPECT_EQ(report.statistics.message_count, 100u);  // the data section is still read
}

TEST(McapReader, RejectsAFileThatIsNotMcap) {
  EXPECT_THROW(Reader::from_bytes({'P', 'K', 3, 4, 0, 0, 0, 0, 0, 0}), Error);
  TempDir dir;
  EXPECT_THROW(Reader::open(dir.file("missing.mcap")), Error);
}

TEST(McapWriter, RefusesMessagesOnUnknownChannelsAndUseAfterClose) {
  TempDir dir;
  Writer w(dir.file("w.mcap"));
  const std::uint8_t b = 1;
  EXPECT_THROW(w.write(3, 1, 1, 1, &b, 1), Error);
  EXPECT_THROW(w.add_channel(9, "t", "cdr"), Error);
  w.close();
  EXPECT_TRUE(w.closed());
  EXPECT_THROW(w.add_schema("a", "b", "c"), Error);
  EXPECT_NO_THROW(w.close());
}

TEST(McapWriter, CannotCreateInAMissingDirectory) {
  EXPECT_THROW(Writer("/nonexistent-dir/x.mcap"), Error);
}

}  // namespace
}  // namespace coop::mcap::testing
