// Helpers that write small ROS1 bags for the tests with the C++ writer.
#pragma once

#include <string>
#include <vector>

#include "lvicalib/io/bag_writer.h"
#include "lvicalib/io/pointcloud_encoder.h"
#include "lvicalib/io/recording_writer.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/sensor_data.h"

namespace lvicalib::testing {

constexpr int64_t kT0 = 1600000000000000000;  // 2020-09-13, ns

/// A fresh folder for the running test, under $TEST_TMPDIR (or /tmp)
/// /lvicalib_test_<pid>/. It is removed when the test passes; a failed test's
/// folders are kept and named on stderr (LVICALIB_KEEP_TEST_DIRS=1 keeps all).
std::string TempDir(const std::string& name);
/// A fresh folder shared by several tests of the program (a suite simulated
/// once); removed when the program ends with every test passed.
std::string SharedTempDir(const std::string& name);

/// The process's peak resident memory so far (getrusage's ru_maxrss), MB.
/// A test that bounds what one call allocates compares it before and after.
double PeakRssMb();

/// IMU sample i of a deterministic stream at 400 Hz starting at kT0.
ImuSample TestImu(int i);
/// Organized 16 x 32 scan k at 10 Hz with a few empty cells.
LidarScan TestScan(int k);
/// Gray 40 x 30 image j at 20 Hz.
Image TestImage(int j);

/// A raw mono8 sensor_msgs/Image message of an 8-bit gray image.
ImageMessage Mono8Message(const Image& img, const std::string& topic, int64_t stamp_ns);

struct TestBagSpec {
  int imu_samples = 400;
  int scans = 10;
  int images = 20;
  LidarDriverLayout lidar = LidarDriverLayout::kOuster;
  bool organized = true;
  bool compressed_images = false;
  BagCompression compression = BagCompression::kNone;
  /// kSqlite3: `path` is the rosbag2 folder written.
  RecordingFormat format = RecordingFormat::kRos1;
  size_t mcap_chunk_bytes = 4 << 20;
};

/// What a read delivered, and every stamp in delivery order.
struct Collected {
  std::vector<ImuSample> imu;
  std::vector<LidarScan> scans;
  std::vector<ImageMessage> images;
  std::vector<int64_t> order;
};
Status ReadAll(SensorSource& src, const StreamRequest& req, Collected* out, StreamReport* report = nullptr);
/// The request for WriteTestBag's three topics.
StreamRequest DefaultRequest(bool compressed = false);

/// Writes /imu, /os_cloud_node/points and /cam0/image_raw (or .../compressed).
void WriteTestBag(const std::string& path, const TestBagSpec& spec);

}  // namespace lvicalib::testing
