/// @file
/// Crash-safe MCAP writer. Every record reaches the kernel (one write(2)) before the call that
/// produced it returns, so a process killed at any moment leaves a file whose prefix is valid.
/// Messages go into uncompressed chunks that are written in place as they grow: the chunk's
/// header carries placeholder lengths (kOpenChunkLength) until the chunk is closed, when the
/// header is patched and the chunk's message indexes follow. A clean close() adds DataEnd (with
/// the data-section CRC), the summary (schemas, channels, statistics, chunk and metadata indexes,
/// summary offsets) and the footer (with the summary CRC).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "coop/mcap/records.hpp"

namespace coop::mcap {

struct WriterOptions {
  std::string profile;                  ///< Header profile ("" = none)
  std::string library = "coop_mcap 1";  ///< Header library
  /// A chunk is closed once its records reach this size (0 = write messages outside chunks;
  /// such files have no chunk index, so indexed readers find no messages in them).
  std::uint64_t chunk_size_bytes = 1 << 20;
  /// A chunk is also closed once its messages span this much log time (0 = no limit).
  std::uint64_t chunk_duration_ns = 1'000'000'000;
  /// fsync(2) the file at close (a kill never loses written data; a power cut could).
  bool sync_on_close = true;
};

/// Writes one MCAP file. Not thread-safe: callers serialize access (e.g. with a mutex).
class Writer {
 public:
  /// Creates (truncates) `path` and writes the magic and the Header. Throws Error.
  explicit Writer(const std::string& path, WriterOptions options = {});
  /// Closes the file like close(); errors are swallowed (call close() to see them).
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Registers and writes a Schema record; returns its id (1, 2, ...).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  /// Registers and writes a Channel record; returns its id (0, 1, ...). schema_id 0 = none.
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Writes one message. Throws Error for an unknown channel or an I/O failure.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size);
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
             std::uint64_t publish_time_ns, const std::vector<std::uint8_t>& data) {
    write(channel_id, sequence, log_time_ns, publish_time_ns, data.data(), data.size());
  }
  /// Writes a Metadata record (outside chunks: an open chunk is closed first).
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& entries);

  /// Closes the open chunk, if any, now.
  void close_chunk();
  /// Closes the open chunk if its first message was logged chunk_duration_ns or more before
  /// `now_ns` (lets idle recordings finish their chunks for readers that skip open ones).
  void close_chunk_if_older(std::uint64_t now_ns);

  /// Finishes the file: DataEnd, summary, footer, magic. Idempotent. Throws Error.
  void close();

  bool closed() const { return fd_ < 0; }
  const std::string& path() const { return path_; }
  /// Bytes written so far (the file size while nothing is patched).
  std::uint64_t bytes_written() const { return pos_; }
  /// Running statistics (what the summary will say).
  const Statistics& statistics() const { return stats_; }

 private:
  void append(const std::vector<std::uint8_t>& bytes);
  void append_data(const std::vector<std::uint8_t>& bytes);
  void open_chunk();
  void require_open() const;

  std::string path_;
  WriterOptions options_;
  int fd_ = -1;
  bool failed_ = false;
  std::uint64_t pos_ = 0;
  std::uint32_t data_crc_ = 0;  ///< over the data section written so far, open chunk excluded

  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> metadata_index_;  ///< offset, length
  std::vector<std::string> metadata_names_;
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics stats_;

  bool chunk_open_ = false;
  std::uint64_t chunk_start_ = 0;    ///< file offset of the open chunk's opcode
  std::uint64_t chunk_records_ = 0;  ///< bytes of records in the open chunk
  std::uint32_t chunk_crc_ = 0;      ///< CRC of those records
  std::uint64_t chunk_first_log_ = 0;
  std::uint64_t chunk_min_log_ = 0;
  std::uint64_t chunk_max_log_ = 0;
  std::uint64_t chunk_messages_ = 0;
  /// Per channel: (log time, offset inside the chunk's records) of each message.
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_entries_;

  std::vector<std::uint8_t> scratch_;
};

}  // namespace coop::mcap
