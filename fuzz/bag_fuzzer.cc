// libFuzzer target for the ROS1 bag reader: opening (version, index and
// connection records), chunk decompression (none, bz2, lz4) through
// librosbag-storage, and message decoding (the length walk, Imu,
// PointCloud2, Image and CompressedImage).
#include <cstddef>
#include <cstdint>

#include <console_bridge/console.h>

#include "fuzz_support.h"
#include "recording_fuzzer.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  const std::string path = fuzz::WriteScratch("input.bag", data, size);
  fuzz::OpenAndReadEverything(path, [](const std::string& p) { return OpenBag(p); });
  return 0;
}
