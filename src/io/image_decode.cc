#include "lvicalib/io/image_decode.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <utility>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lvicalib/io/png_decoder.h"

namespace lvicalib {
namespace {

struct RawEncoding {
  const char* name;
  int cv_type;     // element type of the recorded buffer
  int bayer_code;  // demosaic to BGR, -1 if not bayer
  int gray_code;   // to gray, -1 if already gray
};

// ROS bayer names give the top-left 2x2 pattern; OpenCV names the pattern by
// the second row, second and third pixels, hence the shifted codes (the same
// table as cv_bridge).
const RawEncoding kRawEncodings[] = {
    {"mono8", CV_8UC1, -1, -1},
    {"8UC1", CV_8UC1, -1, -1},
    {"mono16", CV_16UC1, -1, -1},
    {"16UC1", CV_16UC1, -1, -1},
    {"bgr8", CV_8UC3, -1, cv::COLOR_BGR2GRAY},
    {"8UC3", CV_8UC3, -1, cv::COLOR_BGR2GRAY},
    {"rgb8", CV_8UC3, -1, cv::COLOR_RGB2GRAY},
    {"bgra8", CV_8UC4, -1, cv::COLOR_BGRA2GRAY},
    {"rgba8", CV_8UC4, -1, cv::COLOR_RGBA2GRAY},
    {"bayer_rggb8", CV_8UC1, cv::COLOR_BayerBG2BGR, cv::COLOR_BayerBG2GRAY},
    {"bayer_bggr8", CV_8UC1, cv::COLOR_BayerRG2BGR, cv::COLOR_BayerRG2GRAY},
    {"bayer_gbrg8", CV_8UC1, cv::COLOR_BayerGR2BGR, cv::COLOR_BayerGR2GRAY},
    {"bayer_grbg8", CV_8UC1, cv::COLOR_BayerGB2BGR, cv::COLOR_BayerGB2GRAY},
    {"bayer_rggb16", CV_16UC1, cv::COLOR_BayerBG2BGR, cv::COLOR_BayerBG2GRAY},
    {"bayer_bggr16", CV_16UC1, cv::COLOR_BayerRG2BGR, cv::COLOR_BayerRG2GRAY},
    {"bayer_gbrg16", CV_16UC1, cv::COLOR_BayerGR2BGR, cv::COLOR_BayerGR2GRAY},
    {"bayer_grbg16", CV_16UC1, cv::COLOR_BayerGB2BGR, cv::COLOR_BayerGB2GRAY},
};

std::string Where(const ImageMessage& msg) {
  return "image on '" + msg.topic + "' at stamp " + std::to_string(msg.stamp_ns) + " ns";
}

// The decoded Mat as an Image: 8 or 16 bits, 1 or 3 channels (a decoder
// that gives anything else, e.g. a float PFM or a 2-channel PAM behind a
// "png" format string, is an error naming it).
Status ToImage(const cv::Mat& m, const ImageMessage& msg, Image* out) {
  if ((m.depth() != CV_8U && m.depth() != CV_16U) || (m.channels() != 1 && m.channels() != 3)) {
    return Status::Error(Where(msg) + ": decoded to " + std::to_string(m.channels()) + " channel(s) of OpenCV depth " +
                         std::to_string(m.depth()) + "; only 8- or 16-bit gray or colour images are supported");
  }
  out->width = m.cols;
  out->height = m.rows;
  out->channels = m.channels();
  out->bytes_per_channel = static_cast<int>(m.elemSize1());
  const size_t row_bytes = static_cast<size_t>(m.cols) * m.elemSize();
  out->data.resize(row_bytes * m.rows);
  for (int r = 0; r < m.rows; ++r) {
    std::memcpy(out->data.data() + r * row_bytes, m.ptr(r), row_bytes);
  }
  return Status::Ok();
}

/// Brings a decoded 1/3/4-channel Mat to the requested colour form.
cv::Mat Finish(const cv::Mat& m, ImageColor color, int gray_code) {
  cv::Mat out;
  if (color == ImageColor::kGray) {
    if (m.channels() == 1) {
      return m;
    }
    cv::cvtColor(m, out, gray_code);
    return out;
  }
  if (m.channels() == 4) {
    cv::cvtColor(m, out, gray_code == cv::COLOR_RGBA2GRAY ? cv::COLOR_RGBA2BGR : cv::COLOR_BGRA2BGR);
    return out;
  }
  if (gray_code == cv::COLOR_RGB2GRAY) {
    cv::cvtColor(m, out, cv::COLOR_RGB2BGR);
    return out;
  }
  return m;
}

Status DecodeRaw(const ImageMessage& msg, ImageColor color, Image* out) {
  const RawEncoding* enc = nullptr;
  for (const auto& e : kRawEncodings) {
    if (msg.encoding == e.name) {
      enc = &e;
    }
  }
  if (enc == nullptr) {
    std::string list;
    for (const auto& e : kRawEncodings) {
      list += (list.empty() ? "" : ", ") + std::string(e.name);
    }
    return Status::Error(Where(msg) + ": unknown encoding '" + msg.encoding + "' (supported: " +
                         list + ")");
  }
  if (msg.width == 0 || msg.height == 0) {
    return Status::Error(Where(msg) + ": empty image (" + std::to_string(msg.width) + "x" +
                         std::to_string(msg.height) + ")");
  }
  const size_t elem = CV_ELEM_SIZE(enc->cv_type);
  const size_t min_step = elem * msg.width;
  if (msg.step < min_step) {
    return Status::Error(Where(msg) + ": step " + std::to_string(msg.step) + " is smaller than " +
                         std::to_string(msg.width) + " x " + std::to_string(elem) + " bytes");
  }
  const size_t channel_bytes = CV_ELEM_SIZE1(enc->cv_type);
  if (msg.step % channel_bytes != 0) {
    // OpenCV cannot address rows that start inside a 16-bit sample.
    return Status::Error(Where(msg) + ": step " + std::to_string(msg.step) + " is not a multiple of the " +
                         std::to_string(channel_bytes) + "-byte sample of '" + msg.encoding + "'");
  }
  if (msg.width > static_cast<uint32_t>(INT32_MAX) || msg.height > static_cast<uint32_t>(INT32_MAX)) {
    return Status::Error(Where(msg) + ": image of " + std::to_string(msg.width) + "x" +
                         std::to_string(msg.height) + " pixels is larger than OpenCV can address");
  }
  const size_t needed = static_cast<size_t>(msg.step) * msg.height;
  if (msg.data.size() < needed) {
    return Status::Error(Where(msg) + ": data holds " + std::to_string(msg.data.size()) +
                         " bytes, " + std::to_string(msg.height) + " rows of step " +
                         std::to_string(msg.step) + " need " + std::to_string(needed));
  }
  cv::Mat view(static_cast<int>(msg.height),
               static_cast<int>(msg.width),
               enc->cv_type,
               const_cast<uint8_t*>(msg.data.data()),
               msg.step);
  cv::Mat m = view;
  const bool host_big_endian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
  if (CV_MAT_DEPTH(enc->cv_type) == CV_16U && msg.is_bigendian != host_big_endian) {
    m = view.clone();
    for (int r = 0; r < m.rows; ++r) {
      uint16_t* row = m.ptr<uint16_t>(r);
      for (int c = 0; c < m.cols; ++c) {
        row[c] = static_cast<uint16_t>((row[c] >> 8) | (row[c] << 8));
      }
    }
  }
  cv::Mat result;
  try {
    if (enc->bayer_code >= 0) {
      cv::cvtColor(m, result, color == ImageColor::kGray ? enc->gray_code : enc->bayer_code);
    } else {
      result = Finish(m, color, enc->gray_code);
    }
  } catch (const cv::Exception& e) {
    return Status::Error(Where(msg) + ": OpenCV could not convert '" + msg.encoding +
                         "': " + e.what());
  }
  return ToImage(result, msg, out);
}

cv::Mat AsMat(const Image& image) {
  const int depth = image.bytes_per_channel == 2 ? CV_16U : CV_8U;
  return cv::Mat(image.height, image.width, CV_MAKETYPE(depth, image.channels),
                 const_cast<uint8_t*>(image.data.data()));
}

Status DecodeCompressed(const ImageMessage& msg, ImageColor color, Image* out,
                        int expected_width, int expected_height) {
  std::string fmt = msg.encoding;
  std::transform(fmt.begin(), fmt.end(), fmt.begin(), ::tolower);
  if (fmt.find("png") == std::string::npos && fmt.find("jpeg") == std::string::npos &&
      fmt.find("jpg") == std::string::npos) {
    return Status::Error(Where(msg) + ": compressed format '" + msg.encoding +
                         "' is not supported (png or jpeg)");
  }
  if (msg.data.empty()) {
    return Status::Error(Where(msg) + ": empty compressed payload");
  }
  int width = 0, height = 0;
  if (!PeekCompressedImageSize(msg.data.data(), msg.data.size(), &width, &height)) {
    return Status::Error(Where(msg) + ": the " + msg.encoding + " payload of " +
                         std::to_string(msg.data.size()) +
                         " bytes has no complete PNG or JPEG header");
  }
  if (expected_width > 0 && expected_height > 0 &&
      (width != expected_width || height != expected_height)) {
    return Status::Error(Where(msg) + ": the image is " + std::to_string(width) + "x" +
                         std::to_string(height) + ", the camera's resolution " +
                         std::to_string(expected_width) + "x" + std::to_string(expected_height) +
                         " (not decoded)");
  }
  if (static_cast<int64_t>(width) * height > kMaxImagePixels) {
    return Status::Error(Where(msg) + ": the image is " + std::to_string(width) + "x" +
                         std::to_string(height) + ", more than " + std::to_string(kMaxImagePixels) +
                         " pixels (not decoded)");
  }
  // PNG first through the faster decoder (io/png_decoder.h); what it does
  // not handle or finds damaged goes to OpenCV, whose verdict stands.
  Image fast;
  const Status fast_status = DecodePng(msg.data.data(), msg.data.size(), &fast, kMaxImagePixels);
  if (fast_status.ok() && (fast.channels == 1 || (fast.channels == 3 && color == ImageColor::kNative))) {
    *out = std::move(fast);
    return Status::Ok();
  }
  cv::Mat decoded;
  if (fast_status.ok()) {
    decoded = AsMat(fast);
  } else {
    try {
      const cv::Mat buf(1, static_cast<int>(msg.data.size()), CV_8UC1,
                        const_cast<uint8_t*>(msg.data.data()));
      decoded = cv::imdecode(buf, cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
    } catch (const cv::Exception& e) {
      return Status::Error(Where(msg) + ": " + e.what());
    }
  }
  if (decoded.empty()) {
    const bool png = msg.data.size() >= 8 && msg.data[0] == 0x89 && msg.data[1] == 'P';
    return Status::Error(Where(msg) + ": the " + msg.encoding + " payload of " +
                         std::to_string(msg.data.size()) + " bytes could not be decoded" +
                         (png ? " (" + fast_status.message() + ")" : std::string()));
  }
  if ((decoded.depth() != CV_8U && decoded.depth() != CV_16U) ||
      (decoded.channels() != 1 && decoded.channels() != 3 && decoded.channels() != 4)) {
    return Status::Error(Where(msg) + ": the " + msg.encoding + " payload decoded to " +
                         std::to_string(decoded.channels()) + " channel(s) of OpenCV depth " +
                         std::to_string(decoded.depth()) +
                         "; only 8- or 16-bit gray, colour or colour+alpha images are supported");
  }
  cv::Mat result;
  try {
    if (decoded.channels() == 1) {
      result = decoded;
    } else if (color == ImageColor::kGray) {
      cv::cvtColor(decoded, result, decoded.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    } else if (decoded.channels() == 4) {
      cv::cvtColor(decoded, result, cv::COLOR_BGRA2BGR);
    } else {
      result = decoded;
    }
  } catch (const cv::Exception& e) {
    return Status::Error(Where(msg) + ": " + e.what());
  }
  return ToImage(result, msg, out);
}

StatusOr<std::vector<uint8_t>> Encode(const Image& image, const char* ext,
                                      const std::vector<int>& params) {
  if (image.empty() || (image.channels != 1 && image.channels != 3) ||
      (image.bytes_per_channel != 1 && image.bytes_per_channel != 2)) {
    return Status::Error("cannot encode an empty image or one with " +
                         std::to_string(image.channels) + " channels of " +
                         std::to_string(image.bytes_per_channel) + " bytes");
  }
  std::vector<uint8_t> buf;
  try {
    if (!cv::imencode(ext, AsMat(image), buf, params)) {
      return Status::Error(std::string("OpenCV failed to encode ") + ext);
    }
  } catch (const cv::Exception& e) {
    return Status::Error(std::string("OpenCV failed to encode ") + ext + ": " + e.what());
  }
  return buf;
}

}  // namespace

const std::vector<std::string>& SupportedImageEncodings() {
  static const std::vector<std::string> kList = [] {
    std::vector<std::string> v;
    for (const auto& e : kRawEncodings) {
      v.push_back(e.name);
    }
    return v;
  }();
  return kList;
}

Status DecodeImage(const ImageMessage& msg, ImageColor color, Image* out, int expected_width,
                   int expected_height) {
  return msg.compressed ? DecodeCompressed(msg, color, out, expected_width, expected_height)
                        : DecodeRaw(msg, color, out);
}

bool PeekCompressedImageSize(const uint8_t* p, size_t n, int* width, int* height) {
  auto be32 = [&](size_t i) {
    return (uint32_t{p[i]} << 24) | (uint32_t{p[i + 1]} << 16) | (uint32_t{p[i + 2]} << 8) | p[i + 3];
  };
  auto be16 = [&](size_t i) { return static_cast<uint32_t>((p[i] << 8) | p[i + 1]); };
  auto clamp = [](uint32_t v) { return static_cast<int>(std::min<uint32_t>(v, INT32_MAX)); };
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n >= 24 && std::equal(kPng, kPng + 8, p)) {
    if (!std::equal(p + 12, p + 16, "IHDR")) return false;
    *width = clamp(be32(16));
    *height = clamp(be32(20));
    return *width > 0 && *height > 0;
  }
  if (n < 4 || p[0] != 0xFF || p[1] != 0xD8) return false;
  size_t i = 2;
  while (i + 4 <= n) {
    if (p[i] != 0xFF) return false;
    while (i + 1 < n && p[i + 1] == 0xFF) ++i;  // fill bytes
    if (i + 4 > n) return false;
    const uint8_t marker = p[i + 1];
    if ((marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      i += 2;  // markers without a length
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return false;  // end or scan before any frame header
    const uint32_t length = be16(i + 2);
    if (length < 2) return false;
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                     marker != 0xCC;
    if (sof) {
      if (length < 7 || i + 9 > n) return false;
      *height = clamp(be16(i + 5));
      *width = clamp(be16(i + 7));
      return *width > 0 && *height > 0;
    }
    i += 2 + length;
  }
  return false;
}

StatusOr<std::vector<uint8_t>> EncodePng(const Image& image) {
  return Encode(image, ".png", {cv::IMWRITE_PNG_COMPRESSION, 3});
}

StatusOr<std::vector<uint8_t>> EncodeJpeg(const Image& image, int quality) {
  if (image.bytes_per_channel != 1) {
    return Status::Error("JPEG needs an 8-bit image");
  }
  return Encode(image, ".jpg", {cv::IMWRITE_JPEG_QUALITY, std::clamp(quality, 1, 100)});
}

}  // namespace lvicalib
