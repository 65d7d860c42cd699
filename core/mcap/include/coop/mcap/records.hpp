/// @file
/// MCAP records as plain structs (https://mcap.dev/spec, major version 0), shared by the writer
/// and the reader. Times are nanoseconds since the Unix epoch (wall clock).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>

namespace coop::mcap {

/// I/O failure, a file that is not MCAP at all, or misuse of the writer.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// File magic: 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n'; at the start and at the end of a file.
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// Record opcodes.
enum class Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// Record length written in the header of a chunk that is still being appended to. It is
/// larger than any file, so readers treat the chunk as incomplete, and it is 2^53 - 1, the
/// largest integer JavaScript readers accept without rejecting the record outright. The writer
/// replaces it with the real length when the chunk is closed.
inline constexpr std::uint64_t kOpenChunkLength = (std::uint64_t{1} << 53) - 1;

struct Header {
  std::string profile;  ///< "" (no well-known profile)
  std::string library;  ///< free-form writer name and version
};

struct Schema {
  std::uint16_t id = 0;  ///< never 0
  std::string name;      ///< omgidl: fully scoped type name, e.g. "coop::Imu"
  std::string encoding;  ///< "omgidl", "jsonschema", ...
  std::string data;      ///< schema text (raw bytes)
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0 = no schema
  std::string topic;
  std::string message_encoding;  ///< "cdr", "json", ...
  std::map<std::string, std::string> metadata;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

/// The Statistics record of the summary, or the same figures counted by a scan.
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;  ///< earliest log time, ns (0 without messages)
  std::uint64_t message_end_time = 0;    ///< latest log time, ns (0 without messages)
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;  ///< channels with messages
};

/// Location of a chunk and of its message indexes (summary section).
struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;  ///< file offset of the chunk's opcode
  std::uint64_t chunk_length = 0;        ///< whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

}  // namespace coop::mcap
