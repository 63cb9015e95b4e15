#include "io/test_bags.h"

#include "lvicalib/io/rosbag2.h"

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <system_error>
#include <vector>

#include <gtest/gtest.h>

#include "lvicalib/io/image_decode.h"

namespace lvicalib::testing {

namespace {

namespace fs = std::filesystem;

// The folders TempDir made, removed when their test passes (the test's own)
// or when the program ends with every test passed (the shared ones). A
// failed test's folders stay, for a look, and are named in the log; set
// LVICALIB_KEEP_TEST_DIRS=1 to keep every folder.
struct TempDirRegistry {
  fs::path root;                       // <TEST_TMPDIR or /tmp>/lvicalib_test_<pid>
  std::vector<fs::path> of_this_test;  // removed at the end of the test
  bool any_failed = false;
};

TempDirRegistry& Registry() {
  static TempDirRegistry* registry = new TempDirRegistry;
  return *registry;
}

bool KeepTestDirs() {
  const char* keep = std::getenv("LVICALIB_KEEP_TEST_DIRS");
  return keep != nullptr && std::string(keep) != "0" && std::string(keep) != "";
}

void RemoveQuietly(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
  if (ec) std::cerr << "could not remove test folder " << p << ": " << ec.message() << "\n";
}

class TempDirCleaner : public ::testing::EmptyTestEventListener {
 public:
  void OnTestEnd(const ::testing::TestInfo& info) override {
    TempDirRegistry& r = Registry();
    if (info.result()->Failed()) {
      r.any_failed = true;
      for (const auto& d : r.of_this_test) std::cerr << "test folder kept: " << d.string() << "\n";
    } else if (!KeepTestDirs()) {
      for (const auto& d : r.of_this_test) RemoveQuietly(d);
    }
    r.of_this_test.clear();
  }
  void OnTestProgramEnd(const ::testing::UnitTest& unit) override {
    TempDirRegistry& r = Registry();
    if (r.root.empty()) return;
    if (r.any_failed || !unit.Passed() || KeepTestDirs()) {
      std::cerr << "test folders kept under " << r.root.string() << "\n";
      return;
    }
    RemoveQuietly(r.root);
  }
};

// Installed before main: gtest_main's RUN_ALL_TESTS sees the listener.
const bool kCleanerInstalled = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new TempDirCleaner);
  return true;
}();

fs::path MakeFolder(const std::string& name, bool shared) {
  TempDirRegistry& r = Registry();
  if (r.root.empty()) {
    const char* base = std::getenv("TEST_TMPDIR");
    r.root = fs::path(base ? base : "/tmp") / ("lvicalib_test_" + std::to_string(getpid()));
  }
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string leaf = shared || info == nullptr ? "shared"
                                               : std::string(info->test_suite_name()) + "_" + info->name();
  const fs::path dir = r.root / (leaf + "_" + name);
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  EXPECT_FALSE(ec) << "cannot make " << dir << ": " << ec.message();
  if (!shared && info != nullptr) r.of_this_test.push_back(dir);
  return dir;
}

}  // namespace

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;  // KiB on Linux
}

std::string TempDir(const std::string& name) { return MakeFolder(name, /*shared=*/false).string(); }

std::string SharedTempDir(const std::string& name) { return MakeFolder(name, /*shared=*/true).string(); }

ImuSample TestImu(int i) {
  ImuSample s;
  s.t_ns = kT0 + static_cast<int64_t>(i) * 2500000;
  s.omega_I = Eigen::Vector3d(0.01 * i, -0.002 * i, 0.5);
  s.accel_I = Eigen::Vector3d(0.1, -0.2, 9.81 + 1e-3 * i);
  return s;
}

LidarScan TestScan(int k) {
  LidarScan scan;
  scan.stamp_ns = kT0 + static_cast<int64_t>(k) * 100000000;
  scan.width = 32;
  scan.height = 16;
  for (uint16_t r = 0; r < 16; ++r)
    for (uint16_t c = 0; c < 32; ++c) {
      if ((r + c + k) % 9 == 0) continue;
      LidarPoint p;
      p.p_L = Eigen::Vector3f(0.1f * c + k, 0.2f * r, 1.0f + 0.01f * (r * c));
      p.intensity = static_cast<float>(r + c);
      p.ring = r;
      p.column = c;
      p.dt_ns = c * 3125000;
      scan.points.push_back(p);
    }
  return scan;
}

Image TestImage(int j) {
  Image img;
  img.width = 40;
  img.height = 30;
  img.channels = 1;
  img.bytes_per_channel = 1;
  img.data.resize(40 * 30);
  for (int i = 0; i < 40 * 30; ++i) img.data[i] = static_cast<uint8_t>((i * 7 + j * 13) % 256);
  return img;
}

ImageMessage Mono8Message(const Image& img, const std::string& topic, int64_t stamp_ns) {
  ImageMessage m;
  m.topic = topic;
  m.stamp_ns = stamp_ns;
  m.encoding = "mono8";
  m.width = img.width;
  m.height = img.height;
  m.step = img.width;
  m.data = img.data;
  return m;
}

Status ReadAll(SensorSource& src, const StreamRequest& req, Collected* out, StreamReport* report) {
  StreamHandlers h;
  h.on_imu = [&](const ImuSample& s) {
    out->imu.push_back(s);
    out->order.push_back(s.t_ns);
  };
  h.on_scan = [&](LidarScan&& s) {
    out->order.push_back(s.stamp_ns);
    out->scans.push_back(std::move(s));
  };
  h.on_image = [&](ImageMessage&& m) {
    out->order.push_back(m.stamp_ns);
    out->images.push_back(std::move(m));
  };
  return src.Read(req, h, report);
}

StreamRequest DefaultRequest(bool compressed) {
  StreamRequest r;
  r.imu_topic = "/imu";
  r.lidar_topic = "/os_cloud_node/points";
  r.camera_topics = {compressed ? "/cam0/image_raw/compressed" : "/cam0/image_raw"};
  return r;
}

void WriteTestBag(const std::string& path, const TestBagSpec& spec) {
  auto writer = CreateRecordingWriter(spec.format, path, spec.format == RecordingFormat::kSqlite3
                                      ? path + "/" + Rosbag2Writer::DatabaseName(path) : path, spec.compression,
                                      spec.mcap_chunk_bytes);
  ASSERT_TRUE(writer.ok()) << writer.status().message();
  // Interleave in time order, as a recorder would.
  int i = 0, k = 0, j = 0;
  while (i < spec.imu_samples || k < spec.scans || j < spec.images) {
    const int64_t ti = i < spec.imu_samples ? TestImu(i).t_ns : INT64_MAX;
    const int64_t tk = k < spec.scans ? TestScan(k).stamp_ns : INT64_MAX;
    const int64_t tj = j < spec.images ? kT0 + j * 50000000LL + 1 : INT64_MAX;
    if (ti <= tk && ti <= tj) {
      ASSERT_TRUE((*writer)->WriteImu("/imu", "imu", TestImu(i++)).ok());
    } else if (tk <= tj) {
      const LidarScan scan = TestScan(k++);
      auto raw = EncodeCloud(spec.lidar, scan, spec.organized);
      ASSERT_TRUE(raw.ok()) << raw.status().message();
      ASSERT_TRUE((*writer)->WriteCloud("/os_cloud_node/points", "os_lidar", scan.stamp_ns,
                                        raw->layout, raw->data)
                      .ok());
    } else {
      const Image img = TestImage(j++);
      ImageMessage m;
      m.stamp_ns = tj;
      m.frame_id = "cam0";
      if (spec.compressed_images) {
        m.topic = "/cam0/image_raw/compressed";
        m.compressed = true;
        m.encoding = "png";
        auto png = EncodePng(img);
        ASSERT_TRUE(png.ok());
        m.data = *png;
      } else {
        m = Mono8Message(img, "/cam0/image_raw", tj);
        m.frame_id = "cam0";
      }
      ASSERT_TRUE((*writer)->WriteImage(m).ok());
    }
  }
  ASSERT_TRUE((*writer)->Close().ok());
}

}  // namespace lvicalib::testing
