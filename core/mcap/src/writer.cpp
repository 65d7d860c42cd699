#include "coop/mcap/writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "bytes.hpp"

namespace coop::mcap {

namespace {

using detail::Out;

// Chunk prefix: opcode, record length, start time, end time, uncompressed size, CRC,
// compression (empty string), records length.
constexpr std::size_t kChunkPrefix = 1 + 8 + 8 + 8 + 8 + 4 + 4 + 8;
constexpr std::uint64_t kChunkFields = kChunkPrefix - 9;

std::string errno_text(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

void write_all(int fd, const std::uint8_t* data, std::size_t size, const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      throw Error(errno_text("cannot write", path));
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void pwrite_all(int fd, const std::uint8_t* data, std::size_t size, std::uint64_t offset,
                const std::string& path) {
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, data, size, static_cast<off_t>(offset));
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      throw Error(errno_text("cannot write", path));
    }
    data += n;
    size -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
}

void encode_schema(std::vector<std::uint8_t>& buf, const Schema& s) {
  Out out(buf);
  const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kSchema));
  out.u16(s.id).str(s.name).str(s.encoding).str(s.data).end_record(at);
}

void encode_channel(std::vector<std::uint8_t>& buf, const Channel& c) {
  Out out(buf);
  const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kChannel));
  out.u16(c.id).u16(c.schema_id).str(c.topic).str(c.message_encoding).str_map(c.metadata);
  out.end_record(at);
}

std::vector<std::uint8_t> chunk_prefix(std::uint64_t record_length, std::uint64_t start,
                                       std::uint64_t end, std::uint64_t records,
                                       std::uint32_t crc) {
  std::vector<std::uint8_t> buf;
  buf.reserve(kChunkPrefix);
  Out(buf)
      .u8(static_cast<std::uint8_t>(Op::kChunk))
      .u64(record_length)
      .u64(start)
      .u64(end)
      .u64(records)
      .u32(crc)
      .u32(0)
      .u64(records);
  return buf;
}

}  // namespace

Writer::Writer(const std::string& path, WriterOptions options)
    : path_(path), options_(std::move(options)) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw Error(errno_text("cannot create", path));
  }
  std::vector<std::uint8_t> buf(kMagic.begin(), kMagic.end());
  Out out(buf);
  const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kHeader));
  out.str(options_.profile).str(options_.library).end_record(at);
  try {
    append_data(buf);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
    if (fd_ >= 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
}

void Writer::require_open() const {
  if (fd_ < 0) {
    throw Error("MCAP writer for '" + path_ + "' is closed");
  }
  if (failed_) {
    throw Error("MCAP writer for '" + path_ + "' failed earlier");
  }
}

void Writer::append(const std::vector<std::uint8_t>& bytes) {
  try {
    write_all(fd_, bytes.data(), bytes.size(), path_);
  } catch (...) {
    failed_ = true;
    throw;
  }
  pos_ += bytes.size();
}

void Writer::append_data(const std::vector<std::uint8_t>& bytes) {
  append(bytes);
  if (chunk_open_) {
    chunk_crc_ = detail::crc32_update(chunk_crc_, bytes.data(), bytes.size());
    chunk_records_ += bytes.size();
  } else {
    data_crc_ = detail::crc32_update(data_crc_, bytes.data(), bytes.size());
  }
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  require_open();
  if (schemas_.size() >= 0xFFFF) {
    throw Error("too many schemas");
  }
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  scratch_.clear();
  encode_schema(scratch_, s);
  append_data(scratch_);
  schemas_[s.id] = s;
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return s.id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  require_open();
  if (schema_id != 0 && schemas_.count(schema_id) == 0) {
    throw Error("channel '" + topic + "': unknown schema id " + std::to_string(schema_id));
  }
  if (channels_.size() >= 0xFFFF) {
    throw Error("too many channels");
  }
  Channel c{static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding,
            metadata};
  scratch_.clear();
  encode_channel(scratch_, c);
  append_data(scratch_);
  channels_[c.id] = c;
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return c.id;
}

void Writer::open_chunk() {
  // Placeholder lengths until close_chunk(); not part of the data CRC yet.
  const std::vector<std::uint8_t> prefix =
      chunk_prefix(kOpenChunkLength, 0, 0, kOpenChunkLength, 0);
  chunk_start_ = pos_;
  append(prefix);
  chunk_open_ = true;
  chunk_records_ = 0;
  chunk_crc_ = 0;
  chunk_messages_ = 0;
  chunk_entries_.clear();
}

void Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                   std::uint64_t publish_time_ns, const std::uint8_t* data, std::size_t size) {
  require_open();
  if (channels_.count(channel_id) == 0) {
    throw Error("message on unknown channel id " + std::to_string(channel_id));
  }
  if (options_.chunk_size_bytes > 0 && !chunk_open_) {
    open_chunk();
  }
  scratch_.clear();
  Out out(scratch_);
  const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kMessage));
  out.u16(channel_id).u32(sequence).u64(log_time_ns).u64(publish_time_ns).bytes(data, size);
  out.end_record(at);
  const std::uint64_t offset_in_chunk = chunk_records_;
  append_data(scratch_);

  if (stats_.message_count == 0) {
    stats_.message_start_time = log_time_ns;
    stats_.message_end_time = log_time_ns;
  }
  stats_.message_start_time = std::min(stats_.message_start_time, log_time_ns);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time_ns);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];

  if (!chunk_open_) {
    return;
  }
  if (chunk_messages_ == 0) {
    chunk_first_log_ = chunk_min_log_ = chunk_max_log_ = log_time_ns;
  }
  chunk_min_log_ = std::min(chunk_min_log_, log_time_ns);
  chunk_max_log_ = std::max(chunk_max_log_, log_time_ns);
  ++chunk_messages_;
  chunk_entries_[channel_id].emplace_back(log_time_ns, offset_in_chunk);
  const bool full = chunk_records_ >= options_.chunk_size_bytes;
  const bool old = options_.chunk_duration_ns > 0 &&
                   chunk_max_log_ - chunk_min_log_ >= options_.chunk_duration_ns;
  if (full || old) {
    close_chunk();
  }
}

void Writer::close_chunk_if_older(std::uint64_t now_ns) {
  if (chunk_open_ && chunk_messages_ > 0 && options_.chunk_duration_ns > 0 &&
      now_ns >= chunk_first_log_ && now_ns - chunk_first_log_ >= options_.chunk_duration_ns) {
    close_chunk();
  }
}

void Writer::close_chunk() {
  require_open();
  if (!chunk_open_) {
    return;
  }
  const std::uint64_t start = chunk_messages_ > 0 ? chunk_min_log_ : 0;
  const std::uint64_t end = chunk_messages_ > 0 ? chunk_max_log_ : 0;
  const std::vector<std::uint8_t> prefix =
      chunk_prefix(kChunkFields + chunk_records_, start, end, chunk_records_, chunk_crc_);
  // One pwrite: the lengths and the CRC become valid together.
  try {
    pwrite_all(fd_, prefix.data() + 1, prefix.size() - 1, chunk_start_ + 1, path_);
  } catch (...) {
    failed_ = true;
    throw;
  }
  data_crc_ = detail::crc32_update(data_crc_, prefix.data(), prefix.size());
  data_crc_ = static_cast<std::uint32_t>(
      crc32_combine(data_crc_, chunk_crc_, static_cast<z_off_t>(chunk_records_)));
  chunk_open_ = false;

  ChunkIndex index;
  index.message_start_time = start;
  index.message_end_time = end;
  index.chunk_start_offset = chunk_start_;
  index.chunk_length = kChunkPrefix + chunk_records_;
  index.compression = "";
  index.compressed_size = chunk_records_;
  index.uncompressed_size = chunk_records_;
  const std::uint64_t indexes_start = pos_;
  for (auto& [channel, entries] : chunk_entries_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    scratch_.clear();
    Out out(scratch_);
    const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kMessageIndex));
    out.u16(channel);
    const std::size_t array = out.begin_u32();
    for (const auto& [log_time, offset] : entries) {
      out.u64(log_time).u64(offset);
    }
    out.end_u32(array).end_record(at);
    index.message_index_offsets[channel] = pos_;
    append_data(scratch_);
  }
  index.message_index_length = pos_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_entries_.clear();
}

void Writer::add_metadata(const std::string& name,
                          const std::map<std::string, std::string>& entries) {
  require_open();
  close_chunk();
  scratch_.clear();
  Out out(scratch_);
  const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kMetadata));
  out.str(name).str_map(entries).end_record(at);
  metadata_index_.emplace_back(pos_, scratch_.size());
  metadata_names_.push_back(name);
  append_data(scratch_);
  ++stats_.metadata_count;
}

void Writer::close() {
  if (fd_ < 0) {
    return;
  }
  if (failed_) {
    ::close(fd_);
    fd_ = -1;
    throw Error("MCAP writer for '" + path_ + "' failed earlier; file left without a summary");
  }
  close_chunk();

  std::vector<std::uint8_t> buf;
  Out data_end(buf);
  const std::size_t de = data_end.begin_record(static_cast<std::uint8_t>(Op::kDataEnd));
  data_end.u32(data_crc_).end_record(de);
  append(buf);

  // Summary: groups by opcode, then one Summary Offset per group, then the footer.
  const std::uint64_t summary_start = pos_;
  std::vector<std::uint8_t> summary;
  struct Group {
    Op op;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  const auto group = [&](Op op, const auto& emit) {
    const std::size_t before = summary.size();
    emit();
    if (summary.size() > before) {
      groups.push_back({op, summary_start + before, summary.size() - before});
    }
  };
  group(Op::kSchema, [&] {
    for (const auto& [id, s] : schemas_) {
      encode_schema(summary, s);
    }
  });
  group(Op::kChannel, [&] {
    for (const auto& [id, c] : channels_) {
      encode_channel(summary, c);
    }
  });
  group(Op::kStatistics, [&] {
    Out out(summary);
    const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kStatistics));
    out.u64(stats_.message_count)
        .u16(stats_.schema_count)
        .u32(stats_.channel_count)
        .u32(stats_.attachment_count)
        .u32(stats_.metadata_count)
        .u32(stats_.chunk_count)
        .u64(stats_.message_start_time)
        .u64(stats_.message_end_time);
    const std::size_t counts = out.begin_u32();
    for (const auto& [channel, n] : stats_.channel_message_counts) {
      out.u16(channel).u64(n);
    }
    out.end_u32(counts).end_record(at);
  });
  group(Op::kMetadataIndex, [&] {
    Out out(summary);
    for (std::size_t i = 0; i < metadata_index_.size(); ++i) {
      const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kMetadataIndex));
      out.u64(metadata_index_[i].first).u64(metadata_index_[i].second).str(metadata_names_[i]);
      out.end_record(at);
    }
  });
  group(Op::kChunkIndex, [&] {
    Out out(summary);
    for (const ChunkIndex& c : chunk_indexes_) {
      const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kChunkIndex));
      out.u64(c.message_start_time)
          .u64(c.message_end_time)
          .u64(c.chunk_start_offset)
          .u64(c.chunk_length);
      const std::size_t offsets = out.begin_u32();
      for (const auto& [channel, offset] : c.message_index_offsets) {
        out.u16(channel).u64(offset);
      }
      out.end_u32(offsets)
          .u64(c.message_index_length)
          .str(c.compression)
          .u64(c.compressed_size)
          .u64(c.uncompressed_size)
          .end_record(at);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  Out out(summary);
  for (const Group& g : groups) {
    const std::size_t at = out.begin_record(static_cast<std::uint8_t>(Op::kSummaryOffset));
    out.u8(static_cast<std::uint8_t>(g.op)).u64(g.start).u64(g.length).end_record(at);
  }
  out.u8(static_cast<std::uint8_t>(Op::kFooter)).u64(20).u64(summary_start);
  out.u64(summary_offset_start);
  // The summary CRC covers the summary, the summary offsets and the footer up to this field.
  out.u32(detail::crc32_of(summary.data(), summary.size()));
  out.bytes(kMagic.data(), kMagic.size());
  append(summary);

  if (options_.sync_on_close) {
    ::fsync(fd_);
  }
  const int rc = ::close(fd_);
  fd_ = -1;
  if (rc != 0) {
    throw Error(errno_text("cannot close", path_));
  }
}

}  // namespace coop::mcap
