// libFuzzer target for the folder reader: the input is split into the
// folder's imu.csv, one lidar/<stamp>.csv scan and a camera's stamps.csv,
// each of which may also be missing.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include <fuzzer/FuzzedDataProvider.h>

#include "fuzz_support.h"
#include "recording_fuzzer.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  FuzzedDataProvider in(data, size);
  const std::string dir = fuzz::ScratchDir() + "/folder";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  static const char* kFiles[] = {"folder/imu.csv", "folder/lidar/1000000000.csv",
                                 "folder/cam0/stamps.csv"};
  for (const char* name : kFiles) {
    const bool present = in.ConsumeBool();
    const std::string text = in.ConsumeRandomLengthString(4096);
    if (present) {
      fuzz::WriteScratch(name, reinterpret_cast<const uint8_t*>(text.data()), text.size());
    }
  }
  fuzz::OpenAndReadEverything(dir, [](const std::string& p) { return OpenFolder(p); });
  return 0;
}
