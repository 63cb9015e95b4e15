#include <fstream>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/io/image_decode.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {
namespace {

using testing::kT0;

/// A folder with 20 IMU samples (one out of order, one malformed), two PCD
/// scans (ascii, Ouster-like 't' field) and a CSV scan, and 3 PNG images.
std::string MakeFolder() {
  const std::string dir = testing::TempDir("folder");
  {
    std::ofstream imu(dir + "/imu.csv");
    imu << "t_ns,wx,wy,wz,ax,ay,az\n# comment\n";
    for (int i = 0; i < 20; ++i) {
      const ImuSample s = testing::TestImu(i);
      imu << s.t_ns << "," << s.omega_I.x() << "," << s.omega_I.y() << "," << s.omega_I.z() << ","
          << s.accel_I.x() << "," << s.accel_I.y() << "," << s.accel_I.z() << "\n";
      if (i == 10) imu << testing::TestImu(3).t_ns << ",0,0,0,0,0,9.8\n";  // backwards
      if (i == 12) imu << "12345,1,2\n";                                    // malformed
    }
  }
  std::system(("mkdir -p " + dir + "/lidar " + dir + "/cam0").c_str());
  for (int k = 0; k < 2; ++k) {
    std::ofstream pcd(dir + "/lidar/" + std::to_string(kT0 + k * 100000000LL) + ".pcd");
    pcd << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity t ring\nSIZE 4 4 4 4 4 2\n"
           "TYPE F F F F U U\nCOUNT 1 1 1 1 1 1\nWIDTH 4\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
           "POINTS 4\nDATA ascii\n";
    for (int p = 0; p < 4; ++p) {
      pcd << (p == 1 ? 0.0 : 1.5 + p) << " " << (p == 1 ? 0.0 : -0.25 * p) << " "
          << (p == 1 ? 0.0 : 0.125) << " " << 10 * p << " " << 1000000 * p << " " << p << "\n";
    }
  }
  {
    std::ofstream csv(dir + "/lidar/" + std::to_string(kT0 + 200000000LL) + ".csv");
    csv << "x,y,z,intensity,ring,dt_ns\n1,2,3,4,5,600\n-1,-2,-3,7,1,99000000\n";
  }
  std::ofstream stamps(dir + "/cam0/stamps.csv");
  stamps << "t_ns,file\n";
  for (int j = 0; j < 3; ++j) {
    const std::string name = "img" + std::to_string(j) + ".png";
    auto png = EncodePng(testing::TestImage(j));
    std::ofstream(dir + "/cam0/" + name, std::ios::binary)
        .write(reinterpret_cast<const char*>(png->data()), png->size());
    stamps << kT0 + 30000000LL * j + 7 << "," << name << "\n";
  }
  return dir;
}

TEST(FolderReader, ReadsEveryStreamInTimeOrder) {
  const std::string dir = MakeFolder();
  auto src = OpenRecording(dir);
  ASSERT_TRUE(src.ok()) << src.status().message();
  const auto topics = (*src)->Topics();
  ASSERT_EQ(topics.size(), 3u);
  StreamRequest req;
  req.imu_topic = "/imu";
  req.lidar_topic = "/lidar";
  req.camera_topics = {"/cam0"};
  std::vector<ImuSample> imu;
  std::vector<LidarScan> scans;
  std::vector<ImageMessage> images;
  std::vector<int64_t> order;
  StreamHandlers h;
  h.on_imu = [&](const ImuSample& s) { imu.push_back(s); order.push_back(s.t_ns); };
  h.on_scan = [&](LidarScan&& s) { order.push_back(s.stamp_ns); scans.push_back(std::move(s)); };
  h.on_image = [&](ImageMessage&& m) { order.push_back(m.stamp_ns); images.push_back(std::move(m)); };
  StreamReport report;
  const Status st = (*src)->Read(req, h, &report);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(imu.size(), 20u);
  EXPECT_EQ(report.Find("/imu")->non_monotonic, 1);
  EXPECT_EQ(report.Find("/imu")->decode_failures, 1);
  EXPECT_NE(report.Find("/imu")->first_errors[0].find("imu.csv line"), std::string::npos);
  EXPECT_NEAR(imu[5].omega_I.x(), 0.05, 1e-12);
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(report.lidar_time_used.name, "t");
  ASSERT_EQ(scans[0].points.size(), 3u);  // the zero point dropped
  EXPECT_EQ(scans[0].dropped.zero_range, 1);
  EXPECT_EQ(scans[0].points[2].dt_ns, 3000000);
  EXPECT_EQ(scans[0].points[2].ring, 3);
  EXPECT_EQ(scans[0].points[1].p_L, Eigen::Vector3f(3.5f, -0.5f, 0.125f));
  ASSERT_EQ(scans[2].points.size(), 2u);
  EXPECT_EQ(scans[2].points[1].dt_ns, 99000000);
  EXPECT_EQ(scans[2].points[0].ring, 5);
  ASSERT_EQ(images.size(), 3u);
  Image img;
  ASSERT_TRUE(DecodeImage(images[2], ImageColor::kGray, &img).ok());
  EXPECT_EQ(img.data, testing::TestImage(2).data);
  EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
}

TEST(FolderReader, WrongHeadersAndNamesAreErrorsWithFileAndLine) {
  const std::string dir = MakeFolder();
  std::ofstream(dir + "/imu.csv") << "time,wx,wy,wz,ax,ay,az\n1,0,0,0,0,0,9.8\n";
  auto src = OpenFolder(dir);
  ASSERT_TRUE(src.ok());
  StreamRequest req;
  req.imu_topic = "/imu";
  const Status st = (*src)->Read(req, StreamHandlers{}, nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("imu.csv line 1: header should be 't_ns,wx,wy,wz,ax,ay,az'"),
            std::string::npos)
      << st.message();
  std::ofstream(dir + "/lidar/scan_a.pcd") << "x";
  auto bad = OpenFolder(dir);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("scan_a.pcd: the file name should be the scan stamp"),
            std::string::npos);
}

TEST(FolderReader, UnreadableScanIsSkippedAndCounted) {
  const std::string dir = MakeFolder();
  std::ofstream(dir + "/lidar/" + std::to_string(kT0 + 300000000LL) + ".pcd") << "garbage\n";
  auto src = OpenFolder(dir);
  ASSERT_TRUE(src.ok());
  StreamRequest req;
  req.lidar_topic = "/lidar";
  int scans = 0;
  StreamHandlers h;
  h.on_scan = [&](LidarScan&&) { ++scans; };
  StreamReport report;
  ASSERT_TRUE((*src)->Read(req, h, &report).ok());
  EXPECT_EQ(scans, 3);
  EXPECT_EQ(report.Find("/lidar")->decode_failures, 1);
  EXPECT_EQ(report.Find("/lidar")->delivered, 3);
}

// Found by folder_fuzzer: a ring of 1e6 was cast to uint16 (undefined). A
// ring that is not a uint16 integer is a malformed scan: skipped, counted,
// and named with its file and line.
TEST(FolderReader, RingThatIsNotAUint16IsAnErrorWithFileAndLine) {
  for (const char* ring : {"1e6", "-1", "2.5", "nan"}) {
    const std::string dir = MakeFolder();
    const std::string name = std::to_string(kT0 + 200000000LL) + ".csv";
    std::ofstream(dir + "/lidar/" + name)
        << "x,y,z,intensity,ring,dt_ns\n1,2,3,4,5,600\n1,2,3,4," << ring << ",700\n";
    auto src = OpenFolder(dir);
    ASSERT_TRUE(src.ok());
    StreamRequest req;
    req.lidar_topic = "/lidar";
    int scans = 0;
    StreamHandlers h;
    h.on_scan = [&](LidarScan&&) { ++scans; };
    StreamReport report;
    ASSERT_TRUE((*src)->Read(req, h, &report).ok());
    EXPECT_EQ(scans, 2) << ring;
    ASSERT_EQ(report.Find("/lidar")->decode_failures, 1) << ring;
    ASSERT_FALSE(report.Find("/lidar")->first_errors.empty());
    const std::string& e = report.Find("/lidar")->first_errors[0];
    EXPECT_NE(e.find(name + " line 3: ring '" + ring + "' is not an integer in [0, 65535]"),
              std::string::npos)
        << e;
  }
}

// Points are kept in float: a coordinate that is finite as a double but
// beyond float's range is dropped as non-finite, not kept as Inf (the folder
// fuzzer's z = 3.1e95), and one below float's smallest counts as zero range.
TEST(FolderReader, CoordinatesBeyondFloatAreDroppedAsNonFinite) {
  const std::string dir = MakeFolder();
  std::ofstream(dir + "/lidar/" + std::to_string(kT0 + 200000000LL) + ".csv")
      << "x,y,z,intensity,ring,dt_ns\n1,2,3,4,5,600\n0,2,3.1e95,10,0,0\n-1e39,1,1,4,1,700\n"
         "nan,1,1,4,1,700\n1e-50,0,0,4,1,700\n3.4e38,-1,2,4,2,800\n";
  auto src = OpenFolder(dir);
  ASSERT_TRUE(src.ok()) << src.status().message();
  StreamRequest req;
  req.lidar_topic = "/lidar";
  std::vector<LidarScan> scans;
  StreamHandlers h;
  h.on_scan = [&](LidarScan&& s) { scans.push_back(std::move(s)); };
  StreamReport report;
  ASSERT_TRUE((*src)->Read(req, h, &report).ok());
  ASSERT_EQ(scans.size(), 3u);
  const LidarScan& csv = scans[2];
  ASSERT_EQ(csv.points.size(), 2u);
  EXPECT_EQ(csv.dropped.non_finite, 3);
  EXPECT_EQ(csv.dropped.zero_range, 1);
  for (const LidarPoint& p : csv.points) EXPECT_TRUE(p.p_L.allFinite()) << p.p_L.transpose();
  EXPECT_FLOAT_EQ(csv.points[1].p_L.x(), 3.4e38f);
}

}  // namespace
}  // namespace lvicalib
