#include "coop/mcap/reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <set>
#include <utility>

#include "bytes.hpp"

namespace coop::mcap {

namespace {

using detail::In;

constexpr std::uint64_t kRecordHeader = 1 + 8;
constexpr std::uint64_t kFooterAndMagic = kRecordHeader + 8 + 8 + 4 + 8;
constexpr std::uint64_t kDataEndLength = kRecordHeader + 4;
constexpr std::uint64_t kMessagePrefix = 2 + 4 + 8 + 8;

std::string at(std::uint64_t offset) { return " at offset " + std::to_string(offset); }

bool parse_schema(In in, Schema& s) {
  s.id = in.u16();
  s.name = in.str();
  s.encoding = in.str();
  const std::uint32_t n = in.u32();
  const std::uint8_t* p = in.take(n);
  if (p != nullptr) {
    s.data.assign(reinterpret_cast<const char*>(p), n);
  }
  return in.ok();
}

bool parse_channel(In in, Channel& c) {
  c.id = in.u16();
  c.schema_id = in.u16();
  c.topic = in.str();
  c.message_encoding = in.str();
  c.metadata = in.str_map();
  return in.ok();
}

bool parse_statistics(In in, Statistics& s) {
  s.message_count = in.u64();
  s.schema_count = in.u16();
  s.channel_count = in.u32();
  s.attachment_count = in.u32();
  s.metadata_count = in.u32();
  s.chunk_count = in.u32();
  s.message_start_time = in.u64();
  s.message_end_time = in.u64();
  s.channel_message_counts = in.u16_u64_map();
  return in.ok();
}

bool parse_chunk_index(In in, ChunkIndex& c) {
  c.message_start_time = in.u64();
  c.message_end_time = in.u64();
  c.chunk_start_offset = in.u64();
  c.chunk_length = in.u64();
  c.message_index_offsets = in.u16_u64_map();
  c.message_index_length = in.u64();
  c.compression = in.str();
  c.compressed_size = in.u64();
  c.uncompressed_size = in.u64();
  return in.ok();
}

bool parse_metadata(In in, Metadata& m) {
  m.name = in.str();
  m.entries = in.str_map();
  return in.ok();
}

bool same(const Schema& a, const Schema& b) {
  return a.id == b.id && a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}

bool same(const Channel& a, const Channel& b) {
  return a.id == b.id && a.schema_id == b.schema_id && a.topic == b.topic &&
         a.message_encoding == b.message_encoding && a.metadata == b.metadata;
}

}  // namespace

Reader Reader::open(const std::string& path, ReadOptions options) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw Error("cannot open '" + path + "': " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    throw Error("cannot stat '" + path + "': " + std::strerror(e));
  }
  Reader r;
  r.options_ = options;
  r.size_ = static_cast<std::uint64_t>(st.st_size);
  if (r.size_ > 0) {
    void* map = ::mmap(nullptr, r.size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (map == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      throw Error("cannot map '" + path + "': " + std::strerror(e));
    }
    r.map_ = map;
    r.data_ = static_cast<const std::uint8_t*>(map);
  }
  ::close(fd);
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(r.size_, kMagic.size()));
  if (n > 0 && std::memcmp(r.data_, kMagic.data(), n) != 0) {
    throw Error("'" + path + "' is not an MCAP file (bad magic)");
  }
  r.read_header();
  r.read_summary();
  return r;
}

Reader Reader::from_bytes(std::vector<std::uint8_t> bytes, ReadOptions options) {
  Reader r;
  r.options_ = options;
  r.owned_ = std::move(bytes);
  r.data_ = r.owned_.data();
  r.size_ = r.owned_.size();
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(r.size_, kMagic.size()));
  if (n > 0 && std::memcmp(r.data_, kMagic.data(), n) != 0) {
    throw Error("not an MCAP file (bad magic)");
  }
  r.read_header();
  r.read_summary();
  return r;
}

Reader::~Reader() {
  if (map_ != nullptr) {
    ::munmap(map_, size_);
  }
}

Reader::Reader(Reader&& o) noexcept { *this = std::move(o); }

Reader& Reader::operator=(Reader&& o) noexcept {
  if (this != &o) {
    if (map_ != nullptr) {
      ::munmap(map_, size_);
    }
    owned_ = std::move(o.owned_);
    map_ = std::exchange(o.map_, nullptr);
    data_ = map_ != nullptr ? static_cast<const std::uint8_t*>(map_) : owned_.data();
    size_ = std::exchange(o.size_, 0);
    o.data_ = nullptr;
    options_ = o.options_;
    header_ = std::move(o.header_);
    header_complete_ = o.header_complete_;
    data_start_ = o.data_start_;
    has_footer_ = o.has_footer_;
    summary_valid_ = o.summary_valid_;
    footer_offset_ = o.footer_offset_;
    summary_start_ = o.summary_start_;
    summary_stats_ = std::move(o.summary_stats_);
    chunk_indexes_ = std::move(o.chunk_indexes_);
    schemas_ = std::move(o.schemas_);
    channels_ = std::move(o.channels_);
    metadata_ = std::move(o.metadata_);
    open_warnings_ = std::move(o.open_warnings_);
    open_errors_ = std::move(o.open_errors_);
  }
  return *this;
}

void Reader::problem(std::vector<std::string>& out, std::string text) {
  out.push_back(std::move(text));
}

const Channel* Reader::find_channel(const std::string& topic) const {
  for (const auto& [id, c] : channels_) {
    if (c.topic == topic) {
      return &c;
    }
  }
  return nullptr;
}

void Reader::read_header() {
  const std::uint64_t pos = kMagic.size();
  if (size_ < pos + kRecordHeader) {
    return;
  }
  In in(data_ + pos, static_cast<std::size_t>(size_ - pos));
  const std::uint8_t op = in.u8();
  const std::uint64_t len = in.u64();
  if (op != static_cast<std::uint8_t>(Op::kHeader)) {
    problem(open_errors_, "first record is not a Header" + at(pos));
    return;
  }
  if (len > in.remaining()) {
    return;
  }
  In body(in.here(), static_cast<std::size_t>(len));
  header_.profile = body.str();
  header_.library = body.str();
  header_complete_ = body.ok();
  data_start_ = pos + kRecordHeader + len;
}

void Reader::read_summary() {
  if (size_ < kMagic.size() + kFooterAndMagic ||
      std::memcmp(data_ + size_ - kMagic.size(), kMagic.data(), kMagic.size()) != 0) {
    return;
  }
  const std::uint64_t footer = size_ - kFooterAndMagic;
  In in(data_ + footer, kFooterAndMagic - kMagic.size());
  if (in.u8() != static_cast<std::uint8_t>(Op::kFooter) || in.u64() != 20) {
    return;
  }
  has_footer_ = true;
  footer_offset_ = footer;
  const std::uint64_t summary_start = in.u64();
  const std::uint64_t summary_offset_start = in.u64();
  const std::uint32_t summary_crc = in.u32();
  if (summary_start == 0) {
    return;
  }
  if (summary_start < kMagic.size() + kDataEndLength || summary_start > footer ||
      (summary_offset_start != 0 &&
       (summary_offset_start < summary_start || summary_offset_start > footer))) {
    problem(open_errors_,
            "footer points outside the file (summary start " + std::to_string(summary_start) + ")");
    return;
  }
  if (options_.validate_crcs && summary_crc != 0) {
    const std::uint32_t crc = detail::crc32_of(
        data_ + summary_start, static_cast<std::size_t>(footer + 1 + 8 + 8 + 8 - summary_start));
    if (crc != summary_crc) {
      problem(open_errors_, "summary CRC mismatch (stored " + std::to_string(summary_crc) +
                                ", computed " + std::to_string(crc) + "); summary ignored");
      return;
    }
  }
  const std::uint64_t data_end = summary_start - kDataEndLength;
  In de(data_ + data_end, kDataEndLength);
  if (de.u8() != static_cast<std::uint8_t>(Op::kDataEnd) || de.u64() != 4) {
    problem(open_errors_, "no DataEnd record before the summary" + at(data_end));
    return;
  }
  const std::uint64_t summary_end = summary_offset_start != 0 ? summary_offset_start : footer;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::optional<Statistics> stats;
  std::vector<ChunkIndex> chunks;
  std::uint64_t pos = summary_start;
  while (pos < summary_end) {
    In rec(data_ + pos, static_cast<std::size_t>(summary_end - pos));
    const auto op = static_cast<Op>(rec.u8());
    const std::uint64_t len = rec.u64();
    if (!rec.ok() || len > rec.remaining()) {
      problem(open_errors_, "truncated summary record" + at(pos) + "; summary ignored");
      return;
    }
    const In body(rec.here(), static_cast<std::size_t>(len));
    bool ok = true;
    switch (op) {
      case Op::kSchema: {
        Schema s;
        ok = parse_schema(body, s);
        schemas[s.id] = s;
        break;
      }
      case Op::kChannel: {
        Channel c;
        ok = parse_channel(body, c);
        channels[c.id] = c;
        break;
      }
      case Op::kStatistics: {
        Statistics s;
        ok = parse_statistics(body, s) && !stats.has_value();
        stats = s;
        break;
      }
      case Op::kChunkIndex: {
        ChunkIndex c;
        ok = parse_chunk_index(body, c);
        chunks.push_back(c);
        break;
      }
      case Op::kAttachmentIndex:
      case Op::kMetadataIndex:
        break;
      case Op::kHeader:
      case Op::kFooter:
      case Op::kMessage:
      case Op::kChunk:
      case Op::kMessageIndex:
      case Op::kAttachment:
      case Op::kMetadata:
      case Op::kSummaryOffset:
      case Op::kDataEnd:
        ok = false;
        break;
      default:
        break;  // unknown opcodes are skipped
    }
    if (!ok) {
      problem(open_errors_, "malformed or misplaced summary record (opcode " +
                                std::to_string(static_cast<int>(op)) + ")" + at(pos) +
                                "; summary ignored");
      return;
    }
    pos += kRecordHeader + len;
  }
  for (pos = summary_end; pos < footer;) {
    In rec(data_ + pos, static_cast<std::size_t>(footer - pos));
    const auto op = static_cast<Op>(rec.u8());
    const std::uint64_t len = rec.u64();
    In body(rec.here(), static_cast<std::size_t>(std::min<std::uint64_t>(len, rec.remaining())));
    const std::uint8_t group_op = body.u8();
    const std::uint64_t group_start = body.u64();
    const std::uint64_t group_length = body.u64();
    const bool ok = rec.ok() && len <= rec.remaining() && op == Op::kSummaryOffset && body.ok() &&
                    group_start >= summary_start && group_length <= summary_end - summary_start &&
                    group_start <= summary_end - group_length &&
                    (group_length == 0 || data_[group_start] == group_op);
    if (!ok) {
      problem(open_errors_, "malformed summary offset" + at(pos) + "; summary ignored");
      return;
    }
    pos += kRecordHeader + len;
  }
  schemas_ = std::move(schemas);
  channels_ = std::move(channels);
  summary_stats_ = std::move(stats);
  chunk_indexes_ = std::move(chunks);
  summary_start_ = summary_start;
  summary_valid_ = true;
}

ScanReport Reader::scan(const MessageCallback& on_message) {
  ScanReport r;
  r.warnings = open_warnings_;
  r.errors = open_errors_;
  Statistics& st = r.statistics;
  metadata_.clear();
  std::set<std::uint16_t> schema_ids;
  std::set<std::uint16_t> channel_ids;
  std::map<std::uint64_t, std::uint64_t> chunks_found;  // offset -> record length
  bool unknown_channel_reported = false;

  const auto add_schema = [&](const Schema& s, std::uint64_t pos) {
    if (s.id == 0) {
      return;  // invalid by the spec; ignored
    }
    const auto it = schemas_.find(s.id);
    if (it != schemas_.end() && !same(it->second, s)) {
      r.errors.push_back("schema " + std::to_string(s.id) + " redefined differently" + at(pos));
    }
    schemas_[s.id] = s;
    schema_ids.insert(s.id);
  };
  const auto add_channel = [&](const Channel& c, std::uint64_t pos) {
    const auto it = channels_.find(c.id);
    if (it != channels_.end() && !same(it->second, c)) {
      r.errors.push_back("channel " + std::to_string(c.id) + " redefined differently" + at(pos));
    }
    channels_[c.id] = c;
    channel_ids.insert(c.id);
  };
  const auto message = [&](In in, std::uint64_t len, std::uint64_t pos) {
    if (len < kMessagePrefix) {
      r.errors.push_back("message record too short" + at(pos));
      return;
    }
    const std::uint16_t channel_id = in.u16();
    MessageView m;
    m.sequence = in.u32();
    m.log_time_ns = in.u64();
    m.publish_time_ns = in.u64();
    m.size = static_cast<std::size_t>(len - kMessagePrefix);
    m.data = in.take(m.size);
    m.offset = pos;
    const auto it = channels_.find(channel_id);
    if (it == channels_.end()) {
      if (!unknown_channel_reported) {
        r.errors.push_back("message on unknown channel " + std::to_string(channel_id) + at(pos));
        unknown_channel_reported = true;
      }
      return;
    }
    m.channel = &it->second;
    if (st.message_count == 0) {
      st.message_start_time = st.message_end_time = m.log_time_ns;
    }
    st.message_start_time = std::min(st.message_start_time, m.log_time_ns);
    st.message_end_time = std::max(st.message_end_time, m.log_time_ns);
    ++st.message_count;
    ++st.channel_message_counts[channel_id];
    if (on_message) {
      on_message(m);
    }
  };
  // Parses the records inside a chunk; returns the end (absolute offset) of the last complete
  // one. With `partial`, an incomplete record ends the walk quietly (recovery).
  const auto chunk_records = [&](const std::uint8_t* begin, std::uint64_t size, std::uint64_t base,
                                 bool partial) -> std::uint64_t {
    std::uint64_t off = 0;
    while (off < size) {
      In in(begin + off, static_cast<std::size_t>(size - off));
      const auto op = static_cast<Op>(in.u8());
      const std::uint64_t len = in.u64();
      if (!in.ok() || len > in.remaining()) {
        if (!partial) {
          r.errors.push_back("truncated record inside the chunk" + at(base + off));
        }
        break;
      }
      const In body(in.here(), static_cast<std::size_t>(len));
      const std::uint64_t pos = base + off;
      if (op == Op::kMessage) {
        const std::uint64_t before = st.message_count;
        message(body, len, pos);
        if (partial) {
          r.recovered_messages += st.message_count - before;
        }
      } else if (op == Op::kSchema || op == Op::kChannel) {
        Schema s;
        Channel c;
        if (op == Op::kSchema ? !parse_schema(body, s) : !parse_channel(body, c)) {
          r.errors.push_back("malformed record inside the chunk" + at(pos));
          break;
        }
        if (op == Op::kSchema) {
          add_schema(s, pos);
        } else {
          add_channel(c, pos);
        }
      } else if (static_cast<std::uint8_t>(op) <= static_cast<std::uint8_t>(Op::kDataEnd)) {
        r.errors.push_back("record (opcode " + std::to_string(static_cast<int>(op)) +
                           ") not allowed inside a chunk" + at(pos));
        break;
      }
      off += kRecordHeader + len;
    }
    return base + off;
  };

  if (size_ < kMagic.size()) {
    r.truncated = true;
    r.tail_offset = 0;
    r.skipped_bytes = size_;
    r.warnings.push_back("unfinished MCAP file: " + std::to_string(size_) +
                         " bytes, ends inside the magic; no messages");
    return r;
  }

  std::uint64_t pos = kMagic.size();
  bool seen_header = false;
  bool data_end = false;
  bool footer_in_data = false;
  std::uint64_t data_end_pos = 0;
  while (pos < size_) {
    const std::uint64_t avail = size_ - pos;
    if (avail < kRecordHeader) {
      r.truncated = true;
      r.tail_offset = pos;
      break;
    }
    In head(data_ + pos, kRecordHeader);
    const auto op = static_cast<Op>(head.u8());
    const std::uint64_t len = head.u64();
    if (!seen_header && op != Op::kHeader) {
      r.errors.push_back("first record is not a Header" + at(pos));
      seen_header = true;
    }
    if (len > avail - kRecordHeader) {
      r.truncated = true;
      r.tail_offset = pos;
      if (op == Op::kChunk) {
        In prefix(data_ + pos + kRecordHeader, static_cast<std::size_t>(avail - kRecordHeader));
        prefix.u64();
        prefix.u64();
        prefix.u64();
        prefix.u32();
        const std::string compression = prefix.str();
        const std::uint64_t records_len = prefix.u64();
        if (prefix.ok() && compression.empty()) {
          const std::uint64_t base = pos + kRecordHeader + prefix.offset();
          const std::uint64_t before = r.recovered_messages;
          r.tail_offset =
              chunk_records(data_ + base, std::min<std::uint64_t>(records_len, size_ - base), base,
                            /*partial=*/true);
          ++st.chunk_count;
          r.warnings.push_back(
              std::string(len == kOpenChunkLength ? "chunk still open" : "incomplete chunk") +
              at(pos) + ": recovered " + std::to_string(r.recovered_messages - before) +
              " message(s) from it");
        }
      }
      break;
    }
    const In body(data_ + pos + kRecordHeader, static_cast<std::size_t>(len));
    switch (op) {
      case Op::kHeader:
        if (seen_header) {
          r.errors.push_back("second Header record" + at(pos));
        }
        seen_header = true;
        break;
      case Op::kSchema: {
        Schema s;
        if (parse_schema(body, s)) {
          add_schema(s, pos);
        } else {
          r.errors.push_back("malformed Schema record" + at(pos));
        }
        break;
      }
      case Op::kChannel: {
        Channel c;
        if (parse_channel(body, c)) {
          add_channel(c, pos);
        } else {
          r.errors.push_back("malformed Channel record" + at(pos));
        }
        break;
      }
      case Op::kMessage:
        message(body, len, pos);
        break;
      case Op::kChunk: {
        In in = body;
        in.u64();
        in.u64();
        const std::uint64_t uncompressed_size = in.u64();
        const std::uint32_t crc = in.u32();
        const std::string compression = in.str();
        const std::uint64_t records_len = in.u64();
        const std::uint64_t base = pos + kRecordHeader + in.offset();
        const std::uint8_t* records = in.take(records_len);
        ++st.chunk_count;
        chunks_found[pos] = kRecordHeader + len;
        if (records == nullptr) {
          r.errors.push_back("malformed Chunk record" + at(pos));
        } else if (!compression.empty()) {
          r.errors.push_back("chunk" + at(pos) + " is compressed with '" + compression +
                             "', which this reader does not support; its messages are skipped");
        } else if (uncompressed_size != records_len) {
          r.errors.push_back("chunk" + at(pos) + ": uncompressed size differs from its records");
        } else if (options_.validate_crcs && crc != 0 &&
                   detail::crc32_of(records, static_cast<std::size_t>(records_len)) != crc) {
          r.errors.push_back("chunk" + at(pos) + ": CRC mismatch; its messages are skipped");
        } else {
          chunk_records(records, records_len, base, /*partial=*/false);
        }
        break;
      }
      case Op::kMetadata: {
        Metadata m;
        if (parse_metadata(body, m)) {
          metadata_.push_back(std::move(m));
          ++st.metadata_count;
        } else {
          r.errors.push_back("malformed Metadata record" + at(pos));
        }
        break;
      }
      case Op::kAttachment:
        ++st.attachment_count;
        break;
      case Op::kDataEnd: {
        data_end = true;
        data_end_pos = pos;
        In in = body;
        const std::uint32_t stored = in.u32();
        if (options_.validate_crcs && stored != 0) {
          const std::uint32_t crc = detail::crc32_of(data_, static_cast<std::size_t>(pos));
          if (crc != stored) {
            r.errors.push_back("data section CRC mismatch (stored " + std::to_string(stored) +
                               ", computed " + std::to_string(crc) + ")");
          }
        }
        break;
      }
      case Op::kFooter:
        footer_in_data = true;
        break;
      default:
        break;  // message indexes and unknown records carry nothing to deliver
    }
    if (data_end || footer_in_data) {
      break;
    }
    pos += kRecordHeader + len;
  }
  st.schema_count = static_cast<std::uint16_t>(schema_ids.size());
  st.channel_count = static_cast<std::uint32_t>(channel_ids.size());

  const std::string read = "read " + std::to_string(st.message_count) + " message(s)";
  if (data_end) {
    if (has_footer_) {
      r.finished = true;
      if (summary_valid_ && summary_start_ != data_end_pos + kDataEndLength) {
        r.errors.push_back("summary does not start right after DataEnd");
      }
    } else {
      r.truncated = true;
      r.tail_offset = data_end_pos + kDataEndLength;
      r.warnings.push_back(
          "unfinished MCAP file: the writer stopped while writing the summary (no footer); " +
          read + ", the data section is complete");
    }
  } else if (footer_in_data) {
    r.finished = has_footer_;
  } else {
    if (!r.truncated) {
      r.tail_offset = size_;
    }
    r.truncated = true;
    r.warnings.push_back("unfinished MCAP file (no DataEnd, summary or footer): " + read +
                         "; skipped an incomplete tail of " +
                         std::to_string(size_ - r.tail_offset) + " byte(s)" + at(r.tail_offset));
    if (has_footer_) {
      r.errors.push_back("the file has a footer but its data section has no DataEnd");
    }
  }
  r.skipped_bytes = r.truncated ? size_ - r.tail_offset : 0;

  if (r.finished && summary_valid_) {
    if (summary_stats_) {
      const Statistics& s = *summary_stats_;
      if (s.message_count != st.message_count ||
          (!s.channel_message_counts.empty() &&
           s.channel_message_counts != st.channel_message_counts) ||
          s.chunk_count != st.chunk_count) {
        r.errors.push_back("summary statistics (" + std::to_string(s.message_count) +
                           " messages, " + std::to_string(s.chunk_count) +
                           " chunks) disagree with the data section (" +
                           std::to_string(st.message_count) + " messages, " +
                           std::to_string(st.chunk_count) + " chunks)");
      }
    }
    for (const ChunkIndex& c : chunk_indexes_) {
      const auto it = chunks_found.find(c.chunk_start_offset);
      if (it == chunks_found.end() || it->second != c.chunk_length) {
        r.errors.push_back("chunk index points to no chunk of that length" +
                           at(c.chunk_start_offset));
      }
    }
  }
  return r;
}

std::vector<Message> Reader::read_messages(ScanReport* report) {
  std::vector<Message> out;
  ScanReport r = scan([&](const MessageView& m) {
    Message copy;
    copy.channel_id = m.channel->id;
    copy.topic = m.channel->topic;
    copy.sequence = m.sequence;
    copy.log_time_ns = m.log_time_ns;
    copy.publish_time_ns = m.publish_time_ns;
    copy.data.assign(m.data, m.data + m.size);
    out.push_back(std::move(copy));
  });
  if (report != nullptr) {
    *report = std::move(r);
  }
  return out;
}

}  // namespace coop::mcap
