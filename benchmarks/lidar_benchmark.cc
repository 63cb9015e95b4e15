// LiDAR passes from memory: one scan-to-map odometry pass (filter and match
// every sweep) over the first seconds of a recording, on 1 and 2 threads; and reading the same
// sweeps from memory against reading and decoding them from the bag. Needs
// a recording:
//   LVICALIB_BENCH_BAG=out/paper_suite/data.bag LVICALIB_BENCH_TOPIC=/os_cloud_node/points \
//     build/benchmarks/lidar_benchmark --benchmark_repetitions=5
#include <cstdlib>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "lvicalib/calib/lidar_odometry.h"
#include "lvicalib/io/sweep_store.h"
#include "lvicalib/logging.h"

namespace lvicalib {
namespace {

constexpr double kSeconds = 10.0;  ///< of sweeps per pass

struct Recording {
  std::unique_ptr<SensorSource> bag;
  std::unique_ptr<SweepStoreSource> store;
  std::string topic;
  int64_t end_ns = INT64_MAX;
  std::string error;
};

Recording& Get() {
  static Recording r = [] {
    Recording r;
    const char* path = std::getenv("LVICALIB_BENCH_BAG");
    const char* topic = std::getenv("LVICALIB_BENCH_TOPIC");
    if (!path) {
      r.error = "set LVICALIB_BENCH_BAG to a recording (and LVICALIB_BENCH_TOPIC to its LiDAR topic)";
      return r;
    }
    r.topic = topic ? topic : "/os_cloud_node/points";
    auto bag = OpenRecording(path);
    if (!bag.ok()) {
      r.error = bag.status().message();
      return r;
    }
    r.bag = std::move(bag).value();
    SweepStoreOptions o;
    o.progress = false;
    auto store = SweepStoreSource::Load(r.bag.get(), r.topic, TimeFieldSpec{}, o);
    if (!store.ok()) {
      r.error = store.status().message();
      return r;
    }
    r.store = std::move(store).value();
    int64_t first = -1;
    StreamRequest req;
    req.lidar_topic = r.topic;
    StreamHandlers h;
    h.on_scan = [&](LidarScan&& s) {
      if (first < 0) first = s.stamp_ns;
    };
    (void)r.store->Read(req, h, nullptr);
    r.end_ns = first + static_cast<int64_t>(kSeconds * 1e9);
    return r;
  }();
  return r;
}

void BM_OdometryPassFromMemory(benchmark::State& state) {
  Recording& r = Get();
  if (!r.error.empty()) return state.SkipWithError(r.error.c_str());
  LidarOdometryOptions o;
  o.end_ns = r.end_ns;
  o.progress = false;
  o.matcher.threads = o.filter.threads = static_cast<int>(state.range(0));
  int64_t scans = 0;
  for (auto _ : state) {
    auto odo = RunLidarOdometry(*r.store, r.topic, TimeFieldSpec{}, nullptr, nullptr, o);
    if (!odo.ok()) return state.SkipWithError(odo.status().message().c_str());
    scans += odo->scans;
  }
  state.SetItemsProcessed(scans);  // sweeps per second
}
BENCHMARK(BM_OdometryPassFromMemory)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ReadSweeps(benchmark::State& state) {
  Recording& r = Get();
  if (!r.error.empty()) return state.SkipWithError(r.error.c_str());
  SensorSource* source = state.range(0) ? static_cast<SensorSource*>(r.store.get()) : r.bag.get();
  int64_t scans = 0;
  for (auto _ : state) {
    StreamRequest req;
    req.lidar_topic = r.topic;
    req.end_ns = r.end_ns;
    StreamHandlers h;
    h.on_scan = [&](LidarScan&& s) { benchmark::DoNotOptimize(s.points.data()); ++scans; };
    const Status st = source->Read(req, h, nullptr);
    if (!st.ok()) return state.SkipWithError(st.message().c_str());
  }
  state.SetItemsProcessed(scans);
  state.SetLabel(state.range(0) ? "from memory" : "read and decoded from the file");
}
BENCHMARK(BM_ReadSweeps)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace lvicalib

int main(int argc, char** argv) {
  FLAGS_minloglevel = 1;  // no per-read INFO lines between the results
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
