// libFuzzer target for the ROS1 bag reader: opening (version, index and
// connection records), chunk decompression (none, bz2, lz4) through
// librosbag-storage, and message decoding (the length walk, Imu,
// PointCloud2, Image and CompressedImage).
#include <cstddef>
#include <cstdint>

#include <console_bridge/console.h>
#include <rosbag/bag.h>

#include "fuzz_support.h"
#include "recording_fuzzer.h"

// The Bag kept for the process (LLVMFuzzerInitialize says why). A global
// with external linkage, so that the compiler keeps the pointer and
// LeakSanitizer finds the Bag reachable at exit; a function-local static
// that is never read was optimised away under RelWithDebInfo, and the
// sanitizer build's replay of the regression inputs then reported the Bag
// and its plugin as leaked.
rosbag::Bag* g_bag_keeping_plugin_loaded = nullptr;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  // Every rosbag::Bag loads its encryptor plugin through class_loader and
  // unloads it when it is destroyed, so each input would dlopen the plugin
  // anew and leave its static destructors registered with atexit: more
  // allocations than frees per input, which libFuzzer answers by running the
  // input again under leak tracing (a third of the throughput). One Bag kept
  // for the process holds the plugin loaded; the inputs' Bags then share it.
  if (g_bag_keeping_plugin_loaded == nullptr) g_bag_keeping_plugin_loaded = new rosbag::Bag();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  const std::string path = fuzz::WriteScratch("input.bag", data, size);
  fuzz::OpenAndReadEverything(path, [](const std::string& p) { return OpenBag(p); });
  return 0;
}
