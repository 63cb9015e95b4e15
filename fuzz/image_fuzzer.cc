// libFuzzer target for image decoding: raw sensor_msgs/Image payloads of
// every supported encoding (the input chooses the encoding, the sizes, the
// step and the endianness) and compressed payloads (PNG, JPEG and whatever
// else the bytes are), to gray and to native colour.
#include <cstddef>
#include <cstdint>

#include <fuzzer/FuzzedDataProvider.h>

#include "fuzz_support.h"
#include "lvicalib/io/image_decode.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  FuzzedDataProvider in(data, size);
  ImageMessage msg;
  msg.topic = "/cam0";
  msg.compressed = in.ConsumeBool();
  const auto& encodings = SupportedImageEncodings();
  if (msg.compressed) {
    static const char* kFormats[] = {"png", "jpeg", "bgr8; jpeg compressed bgr8", "jpg", "tiff"};
    msg.encoding = kFormats[in.ConsumeIntegralInRange<int>(0, 4)];
  } else {
    msg.encoding = in.ConsumeBool() ? encodings[in.ConsumeIntegralInRange<size_t>(0, encodings.size() - 1)]
                                    : in.ConsumeRandomLengthString(16);
    msg.width = in.ConsumeIntegralInRange<uint32_t>(0, 64);
    msg.height = in.ConsumeIntegralInRange<uint32_t>(0, 64);
    msg.step = in.ConsumeBool() ? msg.width * in.ConsumeIntegralInRange<uint32_t>(1, 8)
                                : in.ConsumeIntegral<uint32_t>();
    msg.is_bigendian = in.ConsumeBool();
  }
  const int expected_w = in.ConsumeBool() ? in.ConsumeIntegralInRange<int>(1, 4096) : 0;
  const int expected_h = expected_w > 0 ? in.ConsumeIntegralInRange<int>(1, 4096) : 0;
  msg.data = in.ConsumeRemainingBytes<uint8_t>();
  for (ImageColor color : {ImageColor::kGray, ImageColor::kNative}) {
    Image out;
    const Status st = DecodeImage(msg, color, &out, expected_w, expected_h);
    if (st.ok()) {
      const size_t bytes = size_t(out.width) * out.height * out.channels * out.bytes_per_channel;
      if (out.data.size() != bytes || out.width <= 0 || out.height <= 0) std::abort();
      if (expected_w > 0 && msg.compressed && (out.width != expected_w || out.height != expected_h)) std::abort();
    } else if (st.message().find("/cam0") == std::string::npos) {
      std::abort();  // every error names the topic
    }
  }
  return 0;
}
