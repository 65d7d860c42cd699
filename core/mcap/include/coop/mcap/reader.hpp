/// @file
/// MCAP reader for complete and for unfinished files.
///
/// A complete file (footer and trailing magic present) has its summary read and checked (summary
/// CRC, DataEnd before it) when opened; scan() then walks the data section, checks every chunk
/// CRC and the data-section CRC, and cross-checks the messages against the summary (statistics,
/// chunk indexes). A file without a footer - a writer killed or a copy cut short - is scanned
/// record by record from the start; the scan stops at the first incomplete record, recovering
/// the complete messages of a chunk that was still open, and reports the skipped tail in a
/// warning. Malformed content never throws: it is reported in errors().
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coop/mcap/records.hpp"

namespace coop::mcap {

struct ReadOptions {
  bool validate_crcs = true;  ///< chunk, data-section and summary CRCs (non-zero ones)
};

/// One message as found in the file; data points into the reader's buffer (valid during scan).
struct MessageView {
  const Channel* channel = nullptr;  ///< never null: messages on unknown channels are errors
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::uint64_t offset = 0;  ///< file offset of the record (inside its chunk for chunked ones)
};

/// An owned copy of a message.
struct Message {
  std::uint16_t channel_id = 0;
  std::string topic;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;
  std::uint64_t publish_time_ns = 0;
  std::vector<std::uint8_t> data;
};

/// Outcome of a scan of the data section.
struct ScanReport {
  Statistics statistics;  ///< counted from the records found
  /// False when the file does not end with DataEnd, summary, footer and magic as written by a
  /// writer that finished.
  bool finished = false;
  /// The scan stopped at an incomplete record at tail_offset; skipped_bytes were not read.
  bool truncated = false;
  std::uint64_t tail_offset = 0;
  std::uint64_t skipped_bytes = 0;
  /// Messages recovered from a chunk whose end is missing (a chunk still open when the writer
  /// stopped, or a file cut inside a chunk).
  std::uint64_t recovered_messages = 0;
  std::vector<std::string> warnings;  ///< e.g. the skipped tail; the caller logs these
  std::vector<std::string> errors;    ///< CRC mismatches, malformed records, summary mismatches
  bool ok() const { return errors.empty(); }
};

class Reader {
 public:
  using MessageCallback = std::function<void(const MessageView&)>;

  /// Maps the file read-only. Throws Error if it cannot be read or does not start with (a
  /// prefix of) the MCAP magic.
  static Reader open(const std::string& path, ReadOptions options = {});
  /// Reads from memory (the bytes are moved into the reader).
  static Reader from_bytes(std::vector<std::uint8_t> bytes, ReadOptions options = {});

  ~Reader();
  Reader(Reader&&) noexcept;
  Reader& operator=(Reader&&) noexcept;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  std::uint64_t size() const { return size_; }
  const Header& header() const { return header_; }
  /// Footer and trailing magic present (the writer finished).
  bool has_footer() const { return has_footer_; }
  /// Summary section present and valid (CRC, DataEnd before it).
  bool has_summary() const { return summary_valid_; }
  /// The summary's Statistics record, when there is a valid one.
  const std::optional<Statistics>& summary_statistics() const { return summary_stats_; }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }

  /// Schemas and channels known so far: from the summary after open(), completed by scan().
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  const std::vector<Metadata>& metadata() const { return metadata_; }
  /// The channel with this topic, or nullptr.
  const Channel* find_channel(const std::string& topic) const;

  /// Walks the data section in file order, calling on_message for every message (may be empty).
  /// Never throws for malformed content; exceptions thrown by on_message propagate.
  ScanReport scan(const MessageCallback& on_message);
  /// scan() collecting owned copies of every message.
  std::vector<Message> read_messages(ScanReport* report = nullptr);

 private:
  Reader() = default;
  void read_header();
  void read_summary();
  void problem(std::vector<std::string>& out, std::string text);

  std::vector<std::uint8_t> owned_;
  void* map_ = nullptr;
  const std::uint8_t* data_ = nullptr;
  std::uint64_t size_ = 0;
  ReadOptions options_;

  Header header_;
  bool header_complete_ = false;
  std::uint64_t data_start_ = 0;  ///< first record after the Header
  bool has_footer_ = false;
  bool summary_valid_ = false;
  std::uint64_t footer_offset_ = 0;
  std::uint64_t summary_start_ = 0;
  std::optional<Statistics> summary_stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Metadata> metadata_;
  std::vector<std::string> open_warnings_;
  std::vector<std::string> open_errors_;
};

}  // namespace coop::mcap
