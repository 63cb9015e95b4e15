// A strict PCD reader (ascii, binary, binary_compressed). PCL's own reader
// crashes on some malformed files (a header without FIELDS, for one), and a
// bad file must give a message, not a crash: the header is validated line by
// line and every size is checked against the file before it is used.
#include "lvicalib/io/pcd_reader.h"

#include "stream_common.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace lvicalib {
namespace {

/// LZF decompression (the format of liblzf, which PCL uses for
/// binary_compressed). Returns false on corrupt input instead of reading or
/// writing out of bounds.
bool LzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  const uint8_t* ip = in;
  const uint8_t* const in_end = in + in_size;
  uint8_t* op = out;
  uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    const unsigned ctrl = *ip++;
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const size_t len = ctrl + 1;
      if (ip + len > in_end || op + len > out_end) return false;
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {  // back reference
      size_t len = ctrl >> 5;
      if (ip >= in_end) return false;
      if (len == 7) {
        len += *ip++;
        if (ip >= in_end) return false;
      }
      const size_t offset = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (offset > static_cast<size_t>(op - out) || op + len > out_end) return false;
      const uint8_t* ref = op - offset;
      for (size_t i = 0; i < len; ++i) *op++ = *ref++;  // may overlap
    }
  }
  return op == out_end;
}

uint8_t PcdType(char type, int size) {
  switch (type) {
    case 'I':
      return size == 1 ? 1 : size == 2 ? 3 : size == 4 ? 5 : 0;
    case 'U':
      return size == 1 ? 2 : size == 2 ? 4 : size == 4 ? 6 : 0;
    case 'F':
      return size == 4 ? 7 : size == 8 ? 8 : 0;
    default:
      return 0;
  }
}

std::vector<std::string> Words(const std::string& line) {
  std::istringstream is(line);
  std::vector<std::string> out;
  for (std::string w; is >> w;) out.push_back(w);
  return out;
}

bool ToInt(const std::string& s, long long* v) {
  char* end = nullptr;
  *v = std::strtoll(s.c_str(), &end, 10);
  return !s.empty() && *end == '\0';
}

// True for float fields, and for an integer field's value when it is finite
// and inside the type's range (a cast from outside it is undefined).
bool InIntegerRange(uint8_t datatype, double v) {
  double lo = 0, hi = 0;
  switch (datatype) {
    case 1: lo = -128; hi = 127; break;
    case 2: lo = 0; hi = 255; break;
    case 3: lo = -32768; hi = 32767; break;
    case 4: lo = 0; hi = 65535; break;
    case 5: lo = -2147483648.0; hi = 2147483647.0; break;
    case 6: lo = 0; hi = 4294967295.0; break;
    default: return true;  // float32/float64
  }
  return std::isfinite(v) && v >= lo && v <= hi;
}

}  // namespace

StatusOr<RawCloud> ReadPcd(const std::string& path) {
  LVICALIB_RETURN_IF_ERROR(internal::CheckRegularFile(path, "PCD file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Status::Error(path + ": no such PCD file");
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto error = [&](int line, const std::string& what) {
    return Status::Error(path + (line > 0 ? " line " + std::to_string(line) : "") + ": " + what);
  };

  std::vector<std::string> names, types;
  std::vector<long long> sizes, counts;
  long long width = -1, height = 1, points = -1;
  std::string data_kind;
  size_t pos = 0;
  int line_no = 0;
  while (pos < bytes.size() && data_kind.empty()) {
    const size_t eol = bytes.find('\n', pos);
    const std::string line =
        bytes.substr(pos, (eol == std::string::npos ? bytes.size() : eol) - pos);
    pos = eol == std::string::npos ? bytes.size() : eol + 1;
    ++line_no;
    std::vector<std::string> w = Words(line);
    if (w.empty() || w[0][0] == '#') continue;
    const std::string key = w[0];
    w.erase(w.begin());
    auto ints = [&](std::vector<long long>* out) -> Status {
      out->clear();
      for (const auto& s : w) {
        long long v;
        if (!ToInt(s, &v) || v <= 0) return error(line_no, key + " should list positive integers");
        out->push_back(v);
      }
      return Status::Ok();
    };
    auto one_int = [&](long long* out) -> Status {
      if (w.size() != 1 || !ToInt(w[0], out) || *out < 0) {
        return error(line_no, key + " should be one non-negative integer");
      }
      return Status::Ok();
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      names = w;
    } else if (key == "SIZE") {
      LVICALIB_RETURN_IF_ERROR(ints(&sizes));
    } else if (key == "TYPE") {
      types = w;
    } else if (key == "COUNT") {
      LVICALIB_RETURN_IF_ERROR(ints(&counts));
    } else if (key == "WIDTH") {
      LVICALIB_RETURN_IF_ERROR(one_int(&width));
    } else if (key == "HEIGHT") {
      LVICALIB_RETURN_IF_ERROR(one_int(&height));
    } else if (key == "POINTS") {
      LVICALIB_RETURN_IF_ERROR(one_int(&points));
    } else if (key == "DATA") {
      if (w.size() != 1 || (w[0] != "ascii" && w[0] != "binary" && w[0] != "binary_compressed")) {
        return error(line_no, "DATA should be ascii, binary or binary_compressed");
      }
      data_kind = w[0];
    } else {
      return error(line_no, "not a PCD header line: '" + line.substr(0, 60) + "'");
    }
  }
  if (data_kind.empty()) return error(0, "not a PCD file (no DATA line)");
  if (names.empty()) return error(0, "PCD header has no FIELDS");
  if (counts.empty()) counts.assign(names.size(), 1);
  if (sizes.size() != names.size() || types.size() != names.size() ||
      counts.size() != names.size()) {
    return error(0, "PCD header lists " + std::to_string(names.size()) + " FIELDS but " +
                        std::to_string(sizes.size()) + " SIZE, " + std::to_string(types.size()) +
                        " TYPE and " + std::to_string(counts.size()) + " COUNT values");
  }
  // Bounds before any product: a header may claim anything.
  constexpr long long kMaxDimension = 1LL << 31;
  if (width > kMaxDimension || height > kMaxDimension || points > kMaxDimension) {
    return error(0, "WIDTH, HEIGHT or POINTS above 2^31");
  }
  for (size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] > 65536) return error(0, "COUNT " + std::to_string(counts[i]) + " of a field is above 65536");
  }
  if (width < 0) width = points;
  if (points < 0) points = width * height;
  if (width * height != points) {
    return error(0, "WIDTH x HEIGHT (" + std::to_string(width) + " x " + std::to_string(height) +
                        ") differs from POINTS " + std::to_string(points));
  }

  RawCloud cloud;
  CloudLayout& layout = cloud.layout;
  layout.width = static_cast<uint32_t>(width);
  layout.height = static_cast<uint32_t>(height);
  uint32_t offset = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    const uint8_t type = types[i].size() == 1 ? PcdType(types[i][0], static_cast<int>(sizes[i])) : 0;
    if (type == 0) {
      return error(0, "field '" + names[i] + "' has an unsupported TYPE/SIZE " + types[i] + "/" +
                          std::to_string(sizes[i]));
    }
    layout.fields.push_back(PointFieldDesc{names[i], offset, type, static_cast<uint32_t>(counts[i])});
    const uint64_t step = static_cast<uint64_t>(offset) + static_cast<uint64_t>(sizes[i]) * counts[i];
    if (step > (1u << 20)) return error(0, "a point of the header's fields takes more than 1 MiB");
    offset = static_cast<uint32_t>(step);
  }
  layout.point_step = offset;
  layout.row_step = layout.point_step * layout.width;
  const uint64_t total = static_cast<uint64_t>(points) * layout.point_step;
  // The data must fit the file before anything is allocated: binary holds
  // `total` bytes, ascii at least 2 bytes a point, and LZF expands at most
  // about 100 times (a 3-byte back-reference copies up to 264 bytes).
  const uint64_t available = bytes.size() - pos;
  if ((data_kind == "binary" && total > available) || (data_kind == "ascii" && static_cast<uint64_t>(points) > available) ||
      (data_kind == "binary_compressed" && total > 100 * available + 1024)) {
    return error(0, data_kind + " data of " + std::to_string(available) + " bytes cannot hold " +
                        std::to_string(points) + " points of " + std::to_string(layout.point_step) + " bytes");
  }
  cloud.data.assign(total, 0);

  if (data_kind == "binary") {
    if (bytes.size() - pos < total) {
      return error(0, "binary data holds " + std::to_string(bytes.size() - pos) + " bytes, " +
                          std::to_string(points) + " points need " + std::to_string(total));
    }
    if (total > 0) std::memcpy(cloud.data.data(), bytes.data() + pos, total);
  } else if (data_kind == "binary_compressed") {
    uint32_t compressed = 0, uncompressed = 0;
    if (bytes.size() - pos < 8) return error(0, "binary_compressed data is truncated");
    std::memcpy(&compressed, bytes.data() + pos, 4);
    std::memcpy(&uncompressed, bytes.data() + pos + 4, 4);
    if (uncompressed != total) {
      return error(0, "binary_compressed data unpacks to " + std::to_string(uncompressed) +
                          " bytes, " + std::to_string(points) + " points need " +
                          std::to_string(total));
    }
    if (bytes.size() - pos - 8 < compressed) {
      return error(0, "binary_compressed data is truncated (" + std::to_string(compressed) +
                          " bytes announced)");
    }
    std::vector<uint8_t> columns(total);
    if (total > 0 && !LzfDecompress(reinterpret_cast<const uint8_t*>(bytes.data() + pos + 8),
                                    compressed, columns.data(), total)) {
      return error(0, "binary_compressed data is corrupt (LZF)");
    }
    // Column-major (all values of field 0, then field 1, ...) to point-major.
    size_t col_start = 0;
    for (const auto& f : layout.fields) {
      const size_t fsize = static_cast<size_t>(PointFieldTypeSize(f.datatype)) * f.count;
      for (long long p = 0; p < points; ++p) {
        std::memcpy(cloud.data.data() + p * layout.point_step + f.offset,
                    columns.data() + col_start + p * fsize, fsize);
      }
      col_start += fsize * points;
    }
  } else {  // ascii
    std::istringstream is(bytes.substr(pos));
    std::string line;
    long long p = 0;
    while (p < points && std::getline(is, line)) {
      ++line_no;
      const std::vector<std::string> w = Words(line);
      if (w.empty()) continue;
      size_t k = 0;
      uint8_t* dst = cloud.data.data() + p * layout.point_step;
      for (const auto& f : layout.fields) {
        for (uint32_t c = 0; c < f.count; ++c, ++k) {
          if (k >= w.size()) return error(line_no, "too few values for point " + std::to_string(p));
          char* end = nullptr;
          const double v = std::strtod(w[k].c_str(), &end);
          if (*end != '\0' && w[k] != "nan") {
            return error(line_no, "'" + w[k] + "' is not a number");
          }
          const double value = w[k] == "nan" ? std::nan("") : v;
          if (!InIntegerRange(f.datatype, value)) {
            return error(line_no, "'" + w[k] + "' does not fit field '" + f.name + "' (" +
                                      PointFieldTypeName(f.datatype) + ")");
          }
          uint8_t* at = dst + f.offset + c * PointFieldTypeSize(f.datatype);
          switch (f.datatype) {
            case 1: { int8_t x = static_cast<int8_t>(value); std::memcpy(at, &x, 1); break; }
            case 2: { uint8_t x = static_cast<uint8_t>(value); std::memcpy(at, &x, 1); break; }
            case 3: { int16_t x = static_cast<int16_t>(value); std::memcpy(at, &x, 2); break; }
            case 4: { uint16_t x = static_cast<uint16_t>(value); std::memcpy(at, &x, 2); break; }
            case 5: { int32_t x = static_cast<int32_t>(value); std::memcpy(at, &x, 4); break; }
            case 6: { uint32_t x = static_cast<uint32_t>(value); std::memcpy(at, &x, 4); break; }
            case 7: { float x = static_cast<float>(value); std::memcpy(at, &x, 4); break; }
            case 8: { std::memcpy(at, &value, 8); break; }
          }
        }
      }
      ++p;
    }
    if (p < points) {
      return error(0, "ascii data has " + std::to_string(p) + " points, POINTS says " +
                          std::to_string(points));
    }
  }
  return cloud;
}

}  // namespace lvicalib
