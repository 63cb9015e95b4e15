// libFuzzer target for the configuration loaders: built once per loader
// with LVICALIB_FUZZ_LOADER naming it (camchain, imu, target, rig,
// ground_truth; 6: the truth's gt_trajectory.csv). Any input must give a value or an error, never a crash, a
// hang or an unbounded allocation.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.h"
#include "lvicalib/config/camchain.h"
#include "lvicalib/config/ground_truth.h"
#include "lvicalib/config/imu_config.h"
#include "lvicalib/config/rig_config.h"
#include "lvicalib/config/target_config.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
#if LVICALIB_FUZZ_LOADER == 6
  const std::string path = fuzz::WriteScratch("gt_trajectory.csv", data, size);
#else
  const std::string path = fuzz::WriteScratch("input.yaml", data, size);
#endif
#if LVICALIB_FUZZ_LOADER == 1
  auto r = LoadCameraChain(path);
#elif LVICALIB_FUZZ_LOADER == 2
  auto r = LoadImuConfig(path);
#elif LVICALIB_FUZZ_LOADER == 3
  auto r = LoadTargetConfig(path);
#elif LVICALIB_FUZZ_LOADER == 4
  auto r = LoadRigConfig(path);
#elif LVICALIB_FUZZ_LOADER == 5
  auto r = LoadGroundTruth(path);
#elif LVICALIB_FUZZ_LOADER == 6
  auto r = LoadTruthTrajectory(path);
#else
#error "LVICALIB_FUZZ_LOADER must name a loader"
#endif
  // An error must say which file it is about.
  if (!r.ok() && r.status().message().find(path) == std::string::npos) std::abort();
  return 0;
}
