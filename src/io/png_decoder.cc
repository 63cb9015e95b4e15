#include "lvicalib/io/png_decoder.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace lvicalib {
namespace {

constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

uint32_t Be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}

Status Fail(const std::string& what) { return Status::Error("png: " + what); }

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

/// One decompressor per thread, kept for its frames (a libdeflate
/// decompressor must not be used by two threads at once).
libdeflate_decompressor* ThreadDecompressor() {
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> d(
      libdeflate_alloc_decompressor());
  return d.get();
}

/// Undoes one row's filter (PNG spec, section 9.2): `in` is the filtered
/// row, `up` the previous unfiltered row (zeros above the first), `out`
/// receives the unfiltered row. BPP is the filter unit, the bytes of one
/// pixel (at least 1).
template <int BPP>
bool UnfilterRow(uint8_t filter, const uint8_t* in, const uint8_t* up, uint8_t* out, size_t n) {
  switch (filter) {
    case 0:
      std::memcpy(out, in, n);
      return true;
    case 1:  // Sub
      for (size_t x = 0; x < n; ++x) {
        out[x] = static_cast<uint8_t>(in[x] + (x >= BPP ? out[x - BPP] : 0));
      }
      return true;
    case 2:  // Up
      for (size_t x = 0; x < n; ++x) out[x] = static_cast<uint8_t>(in[x] + up[x]);
      return true;
    case 3:  // Average
      for (size_t x = 0; x < BPP && x < n; ++x) out[x] = static_cast<uint8_t>(in[x] + (up[x] >> 1));
      for (size_t x = BPP; x < n; ++x) {
        out[x] = static_cast<uint8_t>(in[x] + ((unsigned{out[x - BPP]} + up[x]) >> 1));
      }
      return true;
    case 4:  // Paeth: the neighbour (left a, up b, up-left c) closest to a + b - c
      for (size_t x = 0; x < BPP && x < n; ++x) out[x] = static_cast<uint8_t>(in[x] + up[x]);
      for (size_t x = BPP; x < n; ++x) {
        const int a = out[x - BPP], b = up[x], c = up[x - BPP];
        const int pa = std::abs(b - c);          // |p - a|
        const int pb = std::abs(a - c);          // |p - b|
        const int pc = std::abs(a + b - 2 * c);  // |p - c|
        const int pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
        out[x] = static_cast<uint8_t>(in[x] + pred);
      }
      return true;
    default:
      return false;
  }
}

using UnfilterFn = bool (*)(uint8_t, const uint8_t*, const uint8_t*, uint8_t*, size_t);

UnfilterFn UnfilterFor(int bpp) {
  switch (bpp) {
    case 1: return &UnfilterRow<1>;
    case 2: return &UnfilterRow<2>;
    case 3: return &UnfilterRow<3>;
    case 4: return &UnfilterRow<4>;
    case 6: return &UnfilterRow<6>;
    default: return &UnfilterRow<8>;
  }
}

std::string At(const char* type, size_t offset) {
  return std::string("chunk '") + type + "' at byte " + std::to_string(offset);
}

}  // namespace

Status DecodePng(const uint8_t* data, size_t size, Image* out, int64_t max_pixels) {
  *out = Image{};
  if (size < 8 || !std::equal(kSignature, kSignature + 8, data)) return Fail("no PNG signature");
  size_t pos = 8;
  bool have_header = false, idat_done = false, have_end = false;
  uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  std::vector<uint8_t> idat;
  const uint8_t* single_idat = nullptr;  // the stream in place when it is one chunk
  size_t single_idat_size = 0;
  int idat_chunks = 0;
  while (!have_end) {
    if (size - pos < 12) return Fail("cut short at byte " + std::to_string(pos) + " (no IEND)");
    const uint32_t length = Be32(data + pos);
    char type[5] = {0};
    std::memcpy(type, data + pos + 4, 4);
    if (length > 0x7fffffffu || length > size - pos - 12) {
      return Fail(At(type, pos) + ": length " + std::to_string(length) + " runs past the " +
                  std::to_string(size) + "-byte file");
    }
    for (int k = 0; k < 4; ++k) {
      const char ch = type[k];
      if (!((ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z'))) {
        return Fail("chunk at byte " + std::to_string(pos) + ": its type is not four ASCII letters");
      }
    }
    const uint8_t* body = data + pos + 8;
    const bool critical = (type[0] & 0x20) == 0;
    const bool is_idat = std::memcmp(type, "IDAT", 4) == 0;
    if (critical) {
      const uint32_t crc = static_cast<uint32_t>(libdeflate_crc32(0, data + pos + 4, length + 4));
      if (crc != Be32(body + length)) return Fail(At(type, pos) + ": CRC mismatch");
    }
    if (!have_header) {
      if (std::memcmp(type, "IHDR", 4) != 0 || length != 13) {
        return Fail(At(type, pos) + ": the first chunk is not a 13-byte IHDR");
      }
      width = Be32(body);
      height = Be32(body + 4);
      bit_depth = body[8];
      color_type = body[9];
      if (width == 0 || height == 0 || width > 0x7fffffffu || height > 0x7fffffffu) {
        return Fail("IHDR: size " + std::to_string(width) + "x" + std::to_string(height));
      }
      if (body[10] != 0 || body[11] != 0) return Fail("IHDR: unknown compression or filter method");
      if (body[12] != 0) return Fail("interlaced (not handled here)");
      if ((color_type != 0 && color_type != 2 && color_type != 6) || (bit_depth != 8 && bit_depth != 16)) {
        return Fail("colour type " + std::to_string(color_type) + " at " + std::to_string(bit_depth) +
                    " bits (not handled here)");
      }
      if (static_cast<int64_t>(width) * height > max_pixels) {
        return Fail(std::to_string(width) + "x" + std::to_string(height) + " is more than " +
                    std::to_string(max_pixels) + " pixels");
      }
      have_header = true;
    } else if (is_idat) {
      if (idat_done) return Fail(At(type, pos) + ": IDAT chunks are not consecutive");
      if (idat_chunks++ == 0) {
        single_idat = body;
        single_idat_size = length;
      } else {
        if (idat_chunks == 2) idat.assign(single_idat, single_idat + single_idat_size);
        idat.insert(idat.end(), body, body + length);
      }
    } else {
      if (idat_chunks > 0) idat_done = true;
      if (std::memcmp(type, "IEND", 4) == 0) {
        have_end = true;
      } else if (std::memcmp(type, "tRNS", 4) == 0) {
        return Fail("a tRNS chunk (transparency: not handled here)");
      } else if (std::memcmp(type, "PLTE", 4) == 0 ? idat_chunks > 0 : critical) {
        return Fail(At(type, pos) + ": a critical chunk out of place or unknown");
      }
    }
    pos += 12 + size_t{length};
  }
  if (idat_chunks == 0) return Fail("no IDAT chunk");
  const int channels = color_type == 0 ? 1 : (color_type == 2 ? 3 : 4);
  const int bytes = bit_depth / 8;
  const int bpp = channels * bytes;
  const size_t row_bytes = size_t{width} * bpp;
  if (row_bytes + 1 > SIZE_MAX / height / 2) return Fail("an image too large to hold");
  const size_t raw_size = size_t{height} * (row_bytes + 1);
  libdeflate_decompressor* decompressor = ThreadDecompressor();
  if (decompressor == nullptr) return Fail("libdeflate could not allocate a decompressor");
  std::vector<uint8_t> raw(raw_size);
  const uint8_t* stream = idat_chunks == 1 ? single_idat : idat.data();
  const size_t stream_size = idat_chunks == 1 ? single_idat_size : idat.size();
  // nullptr for the size out-parameter: the stream must fill `raw` exactly.
  const libdeflate_result r =
      libdeflate_zlib_decompress(decompressor, stream, stream_size, raw.data(), raw_size, nullptr);
  if (r != LIBDEFLATE_SUCCESS) {
    return Fail(r == LIBDEFLATE_BAD_DATA
                    ? std::string("the IDAT stream is not valid zlib (or its Adler-32 is wrong)")
                    : "the IDAT stream does not inflate to the " + std::to_string(raw_size) +
                          " bytes of " + std::to_string(width) + "x" + std::to_string(height) +
                          " rows");
  }
  Image img;
  img.width = static_cast<int>(width);
  img.height = static_cast<int>(height);
  img.channels = channels;
  img.bytes_per_channel = bytes;
  img.data.resize(size_t{height} * row_bytes);
  const std::vector<uint8_t> zeros(row_bytes, 0);
  const UnfilterFn unfilter = UnfilterFor(bpp);
  for (size_t y = 0; y < height; ++y) {
    const uint8_t* in = raw.data() + y * (row_bytes + 1);
    uint8_t* row = img.data.data() + y * row_bytes;
    const uint8_t* up = y == 0 ? zeros.data() : row - row_bytes;
    if (!unfilter(in[0], in + 1, up, row, row_bytes)) {
      return Fail("row " + std::to_string(y) + ": unknown filter type " + std::to_string(in[0]));
    }
  }
  // To OpenCV's layout: B, G, R (, A), and native-endian 16-bit samples.
  uint8_t* p = img.data.data();
  const size_t pixels = size_t{width} * height;
  if (channels >= 3) {
    for (size_t i = 0; i < pixels; ++i, p += bpp) {
      for (int b = 0; b < bytes; ++b) std::swap(p[b], p[2 * bytes + b]);
    }
  }
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  if (bytes == 2) {
    uint8_t* q = img.data.data();
    for (size_t i = 0, n = img.data.size(); i + 1 < n; i += 2) std::swap(q[i], q[i + 1]);
  }
#endif
  *out = std::move(img);
  return Status::Ok();
}

}  // namespace lvicalib
