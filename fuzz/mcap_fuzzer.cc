// libFuzzer target for the MCAP reader: the input is an .mcap file, opened
// as OpenRecording does (the magic, the header, the footer and the summary
// or a linear scan), its chunks decompressed (zstd, lz4) and CRC-checked,
// every message decoded from CDR.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.h"
#include "lvicalib/io/mcap.h"
#include "recording_fuzzer.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  const std::string path = fuzz::WriteScratch("input.mcap", data, size);
  fuzz::OpenAndReadEverything(path, [](const std::string& p) { return OpenMcap(p); });
  return 0;
}
