// MCAP's records (mcap.dev/spec), shared by the reader and the writer
// (internal to lvicalib_io): the magic, the opcodes, a bounded
// little-endian reader over a byte span, and the CRC-32 the format uses
// (zlib's).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

namespace lvicalib::mcap {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kDataEnd = 0x0F,
};

/// A record's opcode and body length: 9 bytes.
inline constexpr size_t kRecordPrefix = 9;
/// The footer record (opcode, length, summary_start, summary_offset_start,
/// summary_crc) and the trailing magic.
inline constexpr size_t kFooterRecord = kRecordPrefix + 20;

/// Reads little-endian fields from [data, data + size); a read past the end
/// fails, and so does every read after it.
class Span {
 public:
  Span(const uint8_t* data, size_t size) : p_(data), n_(size) {}
  bool ok() const { return ok_; }
  size_t pos() const { return pos_; }
  size_t left() const { return ok_ ? n_ - pos_ : 0; }
  const uint8_t* here() const { return p_ + pos_; }

  template <typename T>
  bool Get(T* out) {
    if (!ok_ || n_ - pos_ < sizeof(T)) return ok_ = false;
    std::memcpy(out, p_ + pos_, sizeof(T));  // the hosts lvicalib builds on are little-endian
    pos_ += sizeof(T);
    return true;
  }
  bool String(std::string* out) {
    uint32_t n = 0;
    if (!Get(&n) || n_ - pos_ < n) return ok_ = false;
    out->assign(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return true;
  }
  /// A u32- or u64-prefixed byte array, as a view.
  template <typename Len>
  bool Bytes(const uint8_t** begin, size_t* size) {
    Len n = 0;
    if (!Get(&n) || n_ - pos_ < n) return ok_ = false;
    *begin = p_ + pos_;
    *size = static_cast<size_t>(n);
    pos_ += static_cast<size_t>(n);
    return true;
  }
  bool Skip(size_t n) {
    if (!ok_ || n_ - pos_ < n) return ok_ = false;
    pos_ += n;
    return true;
  }

 private:
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
  bool ok_ = true;
};

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "MCAP is little-endian; so must the host be");

}  // namespace lvicalib::mcap
