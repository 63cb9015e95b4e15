// libFuzzer target for the ROS 2 bag reader (sqlite3 storage): the input is
// a .db3 file, opened by content (SQLite's header) as OpenRecording does,
// its topics and messages tables read and every message decoded from CDR.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.h"
#include "lvicalib/io/rosbag2.h"
#include "recording_fuzzer.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  const std::string path = fuzz::WriteScratch("input.db3", data, size);
  fuzz::OpenAndReadEverything(path, [](const std::string& p) { return OpenRosbag2(p); });
  return 0;
}
