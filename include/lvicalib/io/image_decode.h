// Decoding of recorded camera messages (sensor_msgs/Image and
// sensor_msgs/CompressedImage payloads) into lvicalib::Image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

enum class ImageColor {
  kGray,    ///< 1 channel, what the board detector wants
  kNative,  ///< mono stays 1 channel; colour and bayer become 3-channel BGR
};

/// Raw encodings accepted for sensor_msgs/Image.
const std::vector<std::string>& SupportedImageEncodings();

/// Decodes a message. Raw images: mono8, mono16, bgr8, rgb8, bgra8, rgba8,
/// bayer_{rggb,bggr,gbrg,grbg}{8,16}, 8UC1, 8UC3, 16UC1 (is_bigendian and
/// step honoured). Compressed: png and jpeg (the `format` field as
/// image_transport writes it, e.g. "jpeg" or "bgr8; jpeg compressed bgr8").
/// Errors name the topic, the stamp and what was wrong (empty data, size
/// mismatch, unknown encoding, undecodable payload).
///
/// A compressed payload's size is read from its PNG or JPEG header before
/// anything is decoded: a payload that is neither, or whose size differs
/// from `expected_width` x `expected_height` (when given, e.g. the
/// camchain's resolution), or that has more than kMaxImagePixels pixels,
/// is refused without decoding it (the outside probe: a 20000x20000 PNG
/// took 1.6 GB and 8 s).
Status DecodeImage(const ImageMessage& msg, ImageColor color, Image* out,
                   int expected_width = 0, int expected_height = 0);

/// The largest image decoded when no size is expected: 2^28 pixels
/// (268 MP), above the largest machine-vision sensors (150 MP) and far
/// above any camera calibrated with a checkerboard.
inline constexpr int64_t kMaxImagePixels = int64_t{1} << 28;

/// Width and height from a PNG (IHDR) or baseline/progressive JPEG (SOFn)
/// header; false when `data` is neither or its header is cut short.
bool PeekCompressedImageSize(const uint8_t* data, size_t size, int* width, int* height);

/// Encodes an 8/16-bit gray or BGR image as PNG (used by writers and tests).
StatusOr<std::vector<uint8_t>> EncodePng(const Image& image);
/// Encodes an 8-bit image as JPEG with the given quality (1..100).
StatusOr<std::vector<uint8_t>> EncodeJpeg(const Image& image, int quality);

}  // namespace lvicalib
