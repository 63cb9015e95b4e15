// libFuzzer target for the CDR decoders of ROS 2 messages
// (io/ros2_messages.h): the first byte picks Imu, PointCloud2, Image or
// CompressedImage, the rest is the serialized message; a decoded cloud goes
// on through the PointCloud2 decoder, as the rosbag2 reader sends it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.h"
#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/io/ros2_messages.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  if (size < 1) return 0;
  const uint8_t kind = data[0] % 4;
  ++data;
  --size;
  ros2::Header h;
  switch (kind) {
    case 0: {
      ImuSample s;
      (void)ros2::DecodeImu(data, size, &s, &h);
      break;
    }
    case 1: {
      RawCloud c;
      if (!ros2::DecodePointCloud2(data, size, &c, &h).ok()) break;
      auto decoder = PointCloudDecoder::Create(c.layout, TimeFieldSpec{});
      if (!decoder.ok()) break;
      LidarScan scan;
      if (decoder->Decode(c.data.data(), c.data.size(), c.layout.width, c.layout.height, c.layout.row_step,
                          h.stamp_ns, &scan)
              .ok()) {
        for (const auto& p : scan.points) {
          if (!p.p_L.allFinite()) std::abort();
        }
      }
      break;
    }
    case 2: {
      ImageMessage m;
      (void)ros2::DecodeImage(data, size, &m);
      break;
    }
    default: {
      ImageMessage m;
      (void)ros2::DecodeCompressedImage(data, size, &m);
      break;
    }
  }
  return 0;
}
