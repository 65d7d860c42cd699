// Little-endian encoding and bounds-checked decoding of MCAP fields (internal).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <zlib.h>

namespace coop::mcap::detail {

inline std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* data, std::size_t size) {
  uLong c = crc;
  while (size > 0) {
    const uInt n = size > (1u << 30) ? (1u << 30) : static_cast<uInt>(size);
    c = ::crc32(c, data, n);
    data += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(c);
}

inline std::uint32_t crc32_of(const std::uint8_t* data, std::size_t size) {
  return crc32_update(0, data, size);
}

/// Appends fields to a byte vector.
class Out {
 public:
  explicit Out(std::vector<std::uint8_t>& buf) : buf_(buf) {}
  Out& u8(std::uint8_t v) {
    buf_.push_back(v);
    return *this;
  }
  Out& u16(std::uint16_t v) { return le(v, 2); }
  Out& u32(std::uint32_t v) { return le(v, 4); }
  Out& u64(std::uint64_t v) { return le(v, 8); }
  Out& bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    buf_.insert(buf_.end(), p, p + size);
    return *this;
  }
  Out& str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    return bytes(s.data(), s.size());
  }
  Out& str_map(const std::map<std::string, std::string>& m) {
    const std::size_t at = begin_u32();
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
    return end_u32(at);
  }
  /// Starts a record: opcode and a length placeholder; returns the position for end_record().
  std::size_t begin_record(std::uint8_t op) {
    u8(op);
    const std::size_t at = buf_.size();
    u64(0);
    return at;
  }
  Out& end_record(std::size_t at) { return patch(at, buf_.size() - at - 8, 8); }
  /// A uint32 byte-length prefix to be patched by end_u32().
  std::size_t begin_u32() {
    const std::size_t at = buf_.size();
    u32(0);
    return at;
  }
  Out& end_u32(std::size_t at) { return patch(at, buf_.size() - at - 4, 4); }

 private:
  Out& le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      buf_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
    return *this;
  }
  Out& patch(std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) {
      buf_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
    }
    return *this;
  }
  std::vector<std::uint8_t>& buf_;
};

/// Reads fields from a byte range; any read past the end sets !ok() and returns zeros.
class In {
 public:
  In(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool ok() const { return ok_; }
  std::size_t offset() const { return off_; }
  std::size_t remaining() const { return ok_ ? size_ - off_ : 0; }
  const std::uint8_t* here() const { return data_ + off_; }

  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  const std::uint8_t* take(std::uint64_t n) {
    if (!ok_ || n > size_ - off_) {
      ok_ = false;
      return nullptr;
    }
    const std::uint8_t* p = data_ + off_;
    off_ += static_cast<std::size_t>(n);
    return p;
  }
  std::string str() {
    const std::uint32_t n = u32();
    const std::uint8_t* p = take(n);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p), n);
  }
  std::map<std::string, std::string> str_map() {
    std::map<std::string, std::string> m;
    const std::uint32_t n = u32();
    const std::uint8_t* p = take(n);
    if (p == nullptr) {
      return m;
    }
    In inner(p, n);
    while (inner.ok() && inner.remaining() > 0) {
      std::string k = inner.str();
      std::string v = inner.str();
      m[std::move(k)] = std::move(v);
    }
    ok_ = ok_ && inner.ok();
    return m;
  }
  /// Map<uint16, uint64>.
  std::map<std::uint16_t, std::uint64_t> u16_u64_map() {
    std::map<std::uint16_t, std::uint64_t> m;
    const std::uint32_t n = u32();
    const std::uint8_t* p = take(n);
    if (p == nullptr) {
      return m;
    }
    In inner(p, n);
    while (inner.ok() && inner.remaining() > 0) {
      const std::uint16_t k = inner.u16();
      m[k] = inner.u64();
    }
    ok_ = ok_ && inner.ok();
    return m;
  }

 private:
  std::uint64_t le(int n) {
    if (!ok_ || static_cast<std::size_t>(n) > size_ - off_) {
      ok_ = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) {
      v |= static_cast<std::uint64_t>(data_[off_ + static_cast<std::size_t>(i)]) << (8 * i);
    }
    off_ += static_cast<std::size_t>(n);
    return v;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t off_ = 0;
  bool ok_ = true;
};

}  // namespace coop::mcap::detail
