// Crash safety of coop_mcap: a file cut at any byte, or left by a writer that never closed it,
// still reads as a prefix of the messages, with the skipped tail reported.
#include <gtest/gtest.h>

#include "mcap_test_util.hpp"

namespace coop::mcap::testing {
namespace {

WriterOptions tiny_chunks() {
  WriterOptions o;
  o.chunk_size_bytes = 600;
  o.sync_on_close = false;
  return o;
}

/// Reads `bytes` and checks the invariants of a prefix: no exception, no error, messages equal
/// to the first n expected ones, the skipped tail accounted for. Returns n.
std::size_t check_prefix(const std::vector<std::uint8_t>& bytes, const Expected& e,
                         const std::string& what) {
  std::vector<Message> got;
  ScanReport report;
  EXPECT_NO_THROW({
    Reader r = Reader::from_bytes(bytes);
    got = r.read_messages(&report);
  }) << what;
  EXPECT_TRUE(report.ok()) << what << ": " << ::testing::PrintToString(report.errors);
  EXPECT_LE(got.size(), e.messages.size()) << what;
  for (std::size_t i = 0; i < got.size() && i < e.messages.size(); ++i) {
    if (!same_message(got[i], e.messages[i])) {
      ADD_FAILURE() << what << ": message " << i << " differs";
      break;
    }
  }
  if (report.truncated) {
    EXPECT_EQ(report.tail_offset + report.skipped_bytes, bytes.size()) << what;
    EXPECT_FALSE(report.warnings.empty()) << what;
  }
  return got.size();
}

TEST(McapTruncation, FileCutAtEveryByteReadsAsAPrefix) {
  TempDir dir;
  const std::string path = dir.file("small.mcap");
  Expected e;
  {
    Writer w(path, tiny_chunks());
    e = write_random(w, 11, 40, 3);
    w.add_metadata("coop_run", {{"k", "v"}});
  }
  const std::vector<std::uint8_t> full = read_bytes(path);
  ASSERT_GT(full.size(), 1000u);
  std::size_t previous = 0;
  for (std::size_t k = 0; k < full.size(); ++k) {
    const std::vector<std::uint8_t> cut(full.begin(), full.begin() + static_cast<long>(k));
    const std::string what = "cut at " + std::to_string(k) + " of " + std::to_string(full.size());
    Reader r = Reader::from_bytes(cut);
    EXPECT_FALSE(r.has_footer()) << what;
    const std::size_t n = check_prefix(cut, e, what);
    EXPECT_GE(n, previous) << what << ": fewer messages than a shorter cut";
    previous = n;
    const ScanReport report = Reader::from_bytes(cut).scan({});
    EXPECT_TRUE(report.truncated) << what;
    EXPECT_FALSE(report.finished) << what;
    if (HasFailure()) {
      break;
    }
  }
  EXPECT_EQ(previous, e.messages.size()) << "a cut inside the summary keeps every message";
  EXPECT_EQ(check_prefix(full, e, "whole file"), e.messages.size());
}

TEST(McapTruncation, WriterThatNeverClosedLeavesEveryWrittenMessageReadable) {
  TempDir dir;
  const std::string path = dir.file("open.mcap");
  Writer w(path, tiny_chunks());
  Expected e = write_random(w, 12, 0, 3);
  std::mt19937 rng(12);
  for (int i = 0; i < 60; ++i) {
    Message m;
    m.channel_id = static_cast<std::uint16_t>(i % 3);
    m.topic = e.topics[m.channel_id];
    m.sequence = static_cast<std::uint32_t>(i);
    m.log_time_ns = 1000 + static_cast<std::uint64_t>(i);
    m.publish_time_ns = m.log_time_ns;
    m.data.assign(static_cast<std::size_t>(rng() % 90), static_cast<std::uint8_t>(i));
    w.write(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data);
    e.messages.push_back(m);
    // What a kill right now would leave on disk: every message written so far.
    const std::vector<std::uint8_t> on_disk = read_bytes(path);
    ASSERT_EQ(on_disk.size(), w.bytes_written());
    ScanReport report;
    const auto got = Reader::from_bytes(on_disk).read_messages(&report);
    ASSERT_EQ(got.size(), e.messages.size()) << "after message " << i;
    EXPECT_TRUE(same_message(got.back(), m));
    EXPECT_TRUE(report.truncated);
    EXPECT_EQ(report.skipped_bytes, 0u);
    EXPECT_TRUE(report.ok()) << ::testing::PrintToString(report.errors);
  }
  const std::vector<std::uint8_t> killed = read_bytes(path);
  ScanReport report;
  Reader::from_bytes(killed).read_messages(&report);
  EXPECT_GT(report.recovered_messages, 0u) << "the last chunk was still open";
  EXPECT_NE(::testing::PrintToString(report.warnings).find("chunk still open"), std::string::npos)
      << ::testing::PrintToString(report.warnings);
  // The same state cut at every byte: still a prefix, never an exception.
  std::size_t previous = 0;
  for (std::size_t k = 0; k <= killed.size(); ++k) {
    const std::vector<std::uint8_t> cut(killed.begin(), killed.begin() + static_cast<long>(k));
    const std::size_t n = check_prefix(cut, e, "open file cut at " + std::to_string(k));
    EXPECT_GE(n, previous);
    previous = n;
    if (HasFailure()) {
      break;
    }
  }
  EXPECT_EQ(previous, e.messages.size());
  w.close();
  ScanReport closed;
  EXPECT_EQ(Reader::open(path).read_messages(&closed).size(), e.messages.size());
  EXPECT_TRUE(closed.finished);
  EXPECT_TRUE(closed.ok()) << ::testing::PrintToString(closed.errors);
}

TEST(McapTruncation, EmptyAndMagicOnlyFilesAreUnfinishedNotErrors) {
  for (std::size_t n = 0; n <= kMagic.size(); ++n) {
    std::vector<std::uint8_t> bytes(kMagic.begin(), kMagic.begin() + static_cast<long>(n));
    Reader r = Reader::from_bytes(bytes);
    const ScanReport report = r.scan({});
    EXPECT_TRUE(report.truncated);
    EXPECT_TRUE(report.ok());
    EXPECT_EQ(report.statistics.message_count, 0u);
  }
}

TEST(McapTruncation, CutInsideTheSummaryReportsACompleteDataSection) {
  TempDir dir;
  const std::string path = dir.file("s.mcap");
  {
    Writer w(path, tiny_chunks());
    write_random(w, 13, 30, 2);
  }
  std::vector<std::uint8_t> bytes = read_bytes(path);
  bytes.resize(bytes.size() - 50);
  const ScanReport report = Reader::from_bytes(bytes).scan({});
  EXPECT_TRUE(report.truncated);
  EXPECT_EQ(report.statistics.message_count, 30u);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("while writing the summary"), std::string::npos)
      << report.warnings[0];
}

}  // namespace
}  // namespace coop::mcap::testing
