// libFuzzer target for the PCD reader (ascii, binary, binary_compressed with
// its LZF decompression), followed by the cloud decoder on what it returns.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "lvicalib/io/pcd_reader.h"
#include "lvicalib/io/pointcloud_decoder.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  const std::string path = fuzz::WriteScratch("1000000000.pcd", data, size);
  auto cloud = ReadPcd(path);
  if (!cloud.ok()) {
    if (cloud.status().message().find(path) == std::string::npos) std::abort();
    return 0;
  }
  auto scan = DecodeCloud(*cloud, TimeFieldSpec{}, 1000000000);
  (void)scan;
  return 0;
}
