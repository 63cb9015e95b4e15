// Input throughput: PointCloud2 decoding (points/s) and streamed bag reading
// with decoding (MB/s). Run: build/benchmarks/io_benchmark
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "lvicalib/io/bag_writer.h"
#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/io/pointcloud_encoder.h"
#include "lvicalib/io/recording_writer.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/logging.h"

namespace lvicalib {
namespace {

/// An Ouster OS-128 sweep: 128 x 1024, ~10% no-returns, 10 Hz column times.
LidarScan OusterScan() {
  LidarScan scan;
  scan.stamp_ns = 1700000000000000000;
  scan.width = 1024;
  scan.height = 128;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-30.f, 30.f);
  for (uint16_t r = 0; r < 128; ++r)
    for (uint16_t c = 0; c < 1024; ++c) {
      if (rng() % 10 == 0) continue;
      LidarPoint p;
      p.p_L = Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.2f);
      p.intensity = static_cast<float>(rng() % 1000);
      p.ring = r;
      p.column = c;
      p.dt_ns = c * 97656;
      scan.points.push_back(p);
    }
  return scan;
}

void BM_DecodeOuster128x1024(benchmark::State& state) {
  const auto raw = EncodeCloud(LidarDriverLayout::kOuster, OusterScan(), true);
  auto decoder = PointCloudDecoder::Create(raw->layout, TimeFieldSpec{});
  LidarScan out;
  for (auto _ : state) {
    const Status st = decoder->Decode(raw->data.data(), raw->data.size(), raw->layout.width,
                                      raw->layout.height, raw->layout.row_step, 1, &out);
    benchmark::DoNotOptimize(out.points.data());
    if (!st.ok()) state.SkipWithError(st.message().c_str());
  }
  state.SetItemsProcessed(state.iterations() * 128 * 1024);  // points (returns) per second
  state.SetBytesProcessed(state.iterations() * raw->data.size());
}
BENCHMARK(BM_DecodeOuster128x1024)->Unit(benchmark::kMillisecond);

void BM_DecodeVelodyneUnorganized(benchmark::State& state) {
  LidarScan scan = OusterScan();
  const auto raw = EncodeCloud(LidarDriverLayout::kVelodyne, scan, false);
  auto decoder = PointCloudDecoder::Create(raw->layout, TimeFieldSpec{});
  LidarScan out;
  for (auto _ : state) {
    (void)decoder->Decode(raw->data.data(), raw->data.size(), raw->layout.width, raw->layout.height,
                          raw->layout.row_step, 1, &out);
    benchmark::DoNotOptimize(out.points.data());
  }
  state.SetItemsProcessed(state.iterations() * raw->layout.width);
}
BENCHMARK(BM_DecodeVelodyneUnorganized)->Unit(benchmark::kMillisecond);

/// 2 s of the default suite's LiDAR + IMU streams (20 Ouster sweeps, 800 IMU
/// samples) in `format`.
void WriteTwoSeconds(RecordingFormat format, const std::string& path, const std::string& write_path,
                     BagCompression compression) {
  auto w = CreateRecordingWriter(format, path, write_path, compression);
  LidarScan scan = OusterScan();
  auto raw = EncodeCloud(LidarDriverLayout::kOuster, scan, true);
  for (int i = 0; i < 800; ++i) {
    ImuSample s;
    s.t_ns = scan.stamp_ns + i * 2500000LL;
    s.accel_I.z() = 9.81;
    (void)(*w)->WriteImu("/imu", "imu", s);
    if (i % 40 == 0) {
      (void)(*w)->WriteCloud("/points", "os", s.t_ns, raw->layout, raw->data);
    }
  }
  (void)(*w)->Close();
}

/// Those 2 s as a ROS 1 bag, read back with decoding.
void BM_BagReadOusterImu(benchmark::State& state) {
  const std::string path = "/tmp/lvicalib_io_benchmark_" + std::to_string(getpid()) + ".bag";
  const auto compression = static_cast<BagCompression>(state.range(0));
  WriteTwoSeconds(RecordingFormat::kRos1, path, path, compression);
  FILE* f = std::fopen(path.c_str(), "rb");
  std::fseek(f, 0, SEEK_END);
  const long bytes = std::ftell(f);
  std::fclose(f);
  int64_t points = 0;
  for (auto _ : state) {
    auto src = OpenBag(path);
    StreamRequest req;
    req.imu_topic = "/imu";
    req.lidar_topic = "/points";
    StreamHandlers h;
    h.on_scan = [&](LidarScan&& s) { points += s.points.size(); };
    const Status st = (*src)->Read(req, h, nullptr);
    if (!st.ok()) state.SkipWithError(st.message().c_str());
  }
  std::remove(path.c_str());
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["file_MB"] = bytes / 1e6;
}
BENCHMARK(BM_BagReadOusterImu)
    ->Arg(static_cast<int>(BagCompression::kNone))
    ->Arg(static_cast<int>(BagCompression::kLz4))
    ->Unit(benchmark::kMillisecond);

/// The same 2 s as a ROS 2 bag (rosbag2, sqlite3 storage, CDR), read back
/// with decoding: MB/s beside the ROS 1 reader's.
void BM_Rosbag2ReadOusterImu(benchmark::State& state) {
  const std::string dir = "/tmp/lvicalib_io_benchmark_" + std::to_string(getpid()) + "_ros2";
  std::filesystem::remove_all(dir);
  WriteTwoSeconds(RecordingFormat::kSqlite3, dir, dir + "/" + Rosbag2Writer::DatabaseName(dir),
                  BagCompression::kNone);
  const auto bytes = static_cast<int64_t>(std::filesystem::file_size(dir + "/" + Rosbag2Writer::DatabaseName(dir)));
  int64_t points = 0;
  for (auto _ : state) {
    auto src = OpenRecording(dir);
    StreamRequest req;
    req.imu_topic = "/imu";
    req.lidar_topic = "/points";
    StreamHandlers h;
    h.on_scan = [&](LidarScan&& s) { points += s.points.size(); };
    const Status st = (*src)->Read(req, h, nullptr);
    if (!st.ok()) state.SkipWithError(st.message().c_str());
  }
  std::filesystem::remove_all(dir);
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["file_MB"] = bytes / 1e6;
}
BENCHMARK(BM_Rosbag2ReadOusterImu)->Unit(benchmark::kMillisecond);

/// The same 2 s as MCAP (4 MB chunks; none, lz4 or zstd), read back with
/// decoding: MB/s of the file beside the ROS 1 reader's.
void BM_McapReadOusterImu(benchmark::State& state) {
  const std::string path = "/tmp/lvicalib_io_benchmark_" + std::to_string(getpid()) + ".mcap";
  const auto compression = static_cast<BagCompression>(state.range(0));  // kBz2 stands for zstd
  WriteTwoSeconds(RecordingFormat::kMcap, path, path, compression);
  const auto bytes = static_cast<int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    auto src = OpenRecording(path);
    StreamRequest req;
    req.imu_topic = "/imu";
    req.lidar_topic = "/points";
    StreamHandlers h;
    const Status st = (*src)->Read(req, h, nullptr);
    if (!st.ok()) state.SkipWithError(st.message().c_str());
  }
  std::filesystem::remove(path);
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["file_MB"] = bytes / 1e6;
}
BENCHMARK(BM_McapReadOusterImu)
    ->Arg(static_cast<int>(BagCompression::kNone))
    ->Arg(static_cast<int>(BagCompression::kLz4))
    ->Arg(static_cast<int>(BagCompression::kBz2))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lvicalib

int main(int argc, char** argv) {
  FLAGS_minloglevel = 1;  // no per-read INFO lines between the results
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
