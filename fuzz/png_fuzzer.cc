// libFuzzer target for io/png_decoder.h, differential: whatever it decodes,
// OpenCV (libpng) must decode to the same bytes. Each input runs as it is
// and with its chunks' CRCs made right. A file it refuses is not
// checked further (OpenCV then decides in DecodeImage, which image_fuzzer
// covers).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <libdeflate.h>

#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.h"
#include "lvicalib/io/image_decode.h"
#include "lvicalib/io/png_decoder.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

namespace {

/// The same file with every chunk's CRC made right, so that mutations
/// reach the header fields, the zlib stream and the filters instead of
/// stopping at the first CRC.
std::vector<uint8_t> WithTrueCrcs(const uint8_t* data, size_t size) {
  std::vector<uint8_t> out(data, data + size);
  size_t pos = 8;
  while (size >= 12 && pos <= size - 12) {
    const uint32_t length = (uint32_t{out[pos]} << 24) | (uint32_t{out[pos + 1]} << 16) |
                            (uint32_t{out[pos + 2]} << 8) | out[pos + 3];
    if (length > size - pos - 12) break;
    const uint32_t crc = static_cast<uint32_t>(libdeflate_crc32(0, out.data() + pos + 4, length + 4));
    for (int k = 0; k < 4; ++k) out[pos + 8 + length + k] = static_cast<uint8_t>(crc >> (24 - 8 * k));
    pos += 12 + size_t{length};
  }
  return out;
}

void Check(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  Image img;
  // 2^22 pixels: a 64 KiB input can claim far more, and inflating it is
  // libdeflate's time, not this decoder's.
  const Status st = DecodePng(data, size, &img, int64_t{1} << 22);
  if (!st.ok()) {
    if (!img.empty() || st.message().rfind("png: ", 0) != 0) std::abort();
    return;
  }
  cv::Mat ref;
  try {
    ref = cv::imdecode(cv::Mat(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data)),
                       cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception&) {
  }
  if (ref.empty() || !ref.isContinuous() || ref.cols != img.width || ref.rows != img.height ||
      ref.channels() != img.channels || static_cast<int>(ref.elemSize1()) != img.bytes_per_channel ||
      ref.total() * ref.elemSize() != img.data.size() ||
      std::memcmp(ref.data, img.data.data(), img.data.size()) != 0) {
    std::abort();  // decoded here, refused or decoded otherwise by libpng
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Check(data, size);
  const std::vector<uint8_t> fixed = WithTrueCrcs(data, size);
  Check(fixed.data(), fixed.size());
  return 0;
}
