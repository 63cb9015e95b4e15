// libFuzzer target for the PointCloud2 decoder: the input chooses a layout
// (fields with names from the drivers' vocabulary or arbitrary, offsets,
// datatypes, counts, steps, endianness, a time convention) and the bytes.
#include <cstddef>
#include <cstdint>

#include <fuzzer/FuzzedDataProvider.h>

#include "fuzz_support.h"
#include "lvicalib/io/pointcloud_decoder.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  static const char* kNames[] = {"x", "y", "z", "intensity", "reflectivity", "ring", "channel",
                                 "t", "time", "offset_time", "time_stamp", "timestamp", "_"};
  FuzzedDataProvider in(data, size);
  CloudLayout layout;
  const int fields = in.ConsumeIntegralInRange<int>(0, 10);
  for (int i = 0; i < fields; ++i) {
    PointFieldDesc f;
    f.name = in.ConsumeBool() ? std::string(kNames[in.ConsumeIntegralInRange<size_t>(0, 12)])
                              : in.ConsumeRandomLengthString(12);
    f.offset = in.ConsumeIntegral<uint32_t>() % 64;
    f.datatype = in.ConsumeIntegralInRange<uint8_t>(0, 9);
    f.count = in.ConsumeIntegralInRange<uint32_t>(0, 3);
    layout.fields.push_back(f);
  }
  layout.point_step = in.ConsumeIntegralInRange<uint32_t>(0, 80);
  layout.width = in.ConsumeIntegralInRange<uint32_t>(0, 64);
  layout.height = in.ConsumeIntegralInRange<uint32_t>(0, 8);
  layout.row_step = in.ConsumeBool() ? layout.point_step * layout.width
                                     : in.ConsumeIntegral<uint32_t>();
  layout.is_bigendian = in.ConsumeBool();
  TimeFieldSpec spec;
  if (in.ConsumeBool()) {
    spec.name = kNames[in.ConsumeIntegralInRange<size_t>(0, 12)];
    spec.unit = static_cast<TimeUnit>(in.ConsumeIntegralInRange<int>(0, 3));
    spec.reference = static_cast<TimeReference>(in.ConsumeIntegralInRange<int>(0, 1));
  }
  const int64_t stamp = in.ConsumeIntegral<int64_t>();
  const std::vector<uint8_t> bytes = in.ConsumeRemainingBytes<uint8_t>();
  auto decoder = PointCloudDecoder::Create(layout, spec);
  if (!decoder.ok()) return 0;
  LidarScan scan;
  const Status st = decoder->Decode(bytes.data(), bytes.size(), layout.width, layout.height,
                                    layout.row_step, stamp, &scan);
  if (st.ok()) {
    for (const auto& p : scan.points) {
      if (!p.p_L.allFinite()) std::abort();  // NaN/Inf points are dropped, never delivered
    }
  }
  return 0;
}
