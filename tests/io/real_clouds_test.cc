// Real clouds from tests/data/real, written into a ROS1 bag by the test
// and read back through the bag reader: the per-point times must come out
// right for two real field layouts.
#include <sys/stat.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/io/bag_writer.h"
#include "lvicalib/io/pcd_reader.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {
namespace {

const std::string kReal = std::string(LVICALIB_TEST_DATA_DIR) + "/real/";

std::vector<LidarScan> WriteAndReadBack(const RawCloud& raw, int64_t stamp_ns,
                                        StreamReport* report) {
  const std::string path = testing::TempDir("real") + "/real.bag";
  {
    auto w = BagWriter::Create(path, BagCompression::kLz4);
    EXPECT_TRUE(w.ok());
    EXPECT_TRUE((*w)->WriteCloud("/points", "lidar", stamp_ns, raw.layout, raw.data).ok());
    EXPECT_TRUE((*w)->Close().ok());
  }
  auto src = OpenBag(path);
  EXPECT_TRUE(src.ok());
  std::vector<LidarScan> scans;
  StreamRequest req;
  req.lidar_topic = "/points";
  StreamHandlers h;
  h.on_scan = [&](LidarScan&& s) { scans.push_back(std::move(s)); };
  const Status st = (*src)->Read(req, h, report);
  EXPECT_TRUE(st.ok()) << st.message();
  return scans;
}

TEST(RealClouds, NebulaVlp16NanosecondTimeStampAndChannel) {
  const std::string pcd = kReal + "nebula_vlp16_scan/1673400472138016708.pcd";
  // Independent byte-level parse of the binary PCD (32 bytes per point:
  // x y z f32, intensity u8, return_type u8, channel u16, azimuth elevation
  // distance f32, time_stamp u32).
  std::ifstream in(pcd, std::ios::binary);
  ASSERT_TRUE(in) << pcd << " is missing";
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t data_at = bytes.find("DATA binary\n");
  ASSERT_NE(data_at, std::string::npos);
  const char* data = bytes.data() + data_at + std::strlen("DATA binary\n");
  const int n = 14831;
  ASSERT_EQ(bytes.size() - (data - bytes.data()), size_t(n) * 32);

  auto raw = ReadPcd(pcd);
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  const int64_t stamp = 1673400472138016708;  // the file name: the cloud's header stamp
  StreamReport report;
  auto scans = WriteAndReadBack(*raw, stamp, &report);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(report.lidar_time_used.name, "time_stamp");
  EXPECT_EQ(report.lidar_time_used.unit, TimeUnit::kNanoseconds);
  const LidarScan& scan = scans[0];

  // Walk the raw points, skipping the ones the decoder drops, and compare.
  size_t j = 0;
  int64_t expected_drops = 0;
  uint32_t max_t = 0;
  std::set<int> channels;
  for (int i = 0; i < n; ++i) {
    const char* p = data + i * 32;
    float x, y, z;
    uint16_t channel;
    uint32_t t;
    std::memcpy(&x, p, 4);
    std::memcpy(&y, p + 4, 4);
    std::memcpy(&z, p + 8, 4);
    std::memcpy(&channel, p + 14, 2);
    std::memcpy(&t, p + 28, 4);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || (x == 0 && y == 0 && z == 0)) {
      ++expected_drops;
      continue;
    }
    ASSERT_LT(j, scan.points.size());
    const LidarPoint& q = scan.points[j++];
    ASSERT_EQ(q.p_L, Eigen::Vector3f(x, y, z)) << i;
    ASSERT_EQ(q.dt_ns, static_cast<int32_t>(t)) << i;
    ASSERT_EQ(q.ring, channel) << i;
    max_t = std::max(max_t, t);
    channels.insert(channel);
  }
  EXPECT_EQ(j, scan.points.size());
  EXPECT_EQ(scan.dropped.Total(), expected_drops);
  // A partial VLP-16 sweep: times within ~1.3 ms, 15 channels (PROVENANCE.md).
  EXPECT_GT(max_t, 1000000u);
  EXPECT_LT(max_t, 1500000u);
  EXPECT_GE(channels.size(), 15u);
}

TEST(RealClouds, OpenCalib64BeamRingAndAbsoluteFloat64Time) {
  for (const std::string name : {"top_center_lidar/2021-10-26-16-21-29-468.pcd",
                                 "circle_board_frames/2022-01-18-15-25-03-449.pcd"}) {
    const std::string pcd = kReal + "opencalib_lidar64_ins/" + name;
    auto raw = ReadPcd(pcd);
    ASSERT_TRUE(raw.ok()) << raw.status().message();  // binary_compressed (LZF)
    // Find the absolute time range from the raw bytes.
    const PointFieldDesc* tf = nullptr;
    for (const auto& f : raw->layout.fields)
      if (f.name == "timestamp") tf = &f;
    ASSERT_NE(tf, nullptr);
    ASSERT_EQ(tf->datatype, 8);
    double t_min = 1e300, t_max = -1e300;
    const size_t npts = size_t(raw->layout.width) * raw->layout.height;
    for (size_t i = 0; i < npts; ++i) {
      double t;
      std::memcpy(&t, raw->data.data() + i * raw->layout.point_step + tf->offset, 8);
      t_min = std::min(t_min, t);
      t_max = std::max(t_max, t);
    }
    // A 10 Hz sweep: ~0.1 s of per-point times around 2021/2022.
    EXPECT_GT(t_min, 1.6e9);
    EXPECT_NEAR(t_max - t_min, 0.1, 0.01) << name;
    // Stamp the cloud at the sweep's start, as many drivers do.
    const int64_t stamp = static_cast<int64_t>(t_min * 1e6) * 1000;  // us-rounded
    StreamReport report;
    auto scans = WriteAndReadBack(*raw, stamp, &report);
    ASSERT_EQ(scans.size(), 1u);
    EXPECT_EQ(report.lidar_time_used.name, "timestamp");
    EXPECT_EQ(report.lidar_time_used.reference, TimeReference::kAbsolute);
    const LidarScan& scan = scans[0];
    EXPECT_EQ(scan.dropped.time_out_of_scan, 0);
    EXPECT_GT(scan.points.size(), npts * 9 / 10);
    int32_t lo = INT32_MAX, hi = INT32_MIN;
    std::set<int> rings;
    for (const auto& p : scan.points) {
      lo = std::min(lo, p.dt_ns);
      hi = std::max(hi, p.dt_ns);
      rings.insert(p.ring);
    }
    // dt = t_point - stamp, to the float64 resolution of the absolute times
    // (2.4e-7 s) plus the 1 us rounding of the stamp.
    const double stamp_s = stamp * 1e-9;
    EXPECT_NEAR(lo * 1e-9, t_min - stamp_s, 1.5e-6) << name;
    EXPECT_NEAR(hi * 1e-9, t_max - stamp_s, 1.5e-6) << name;
    // 64 rings (0..63); a few low rings see nothing in some sweeps.
    EXPECT_GE(rings.size(), 60u) << name;
    EXPECT_LE(*rings.rbegin(), 63);
  }
}

TEST(RealClouds, MissingRealFileFailsLoudly) {
  auto raw = ReadPcd(kReal + "nebula_vlp16_scan/does_not_exist.pcd");
  ASSERT_FALSE(raw.ok());
  EXPECT_NE(raw.status().message().find("no such PCD file"), std::string::npos);
}

}  // namespace
}  // namespace lvicalib

namespace lvicalib {
namespace {

// The outside probe's PCD cases: each is an error naming the file, never a
// crash, a hang or a huge allocation.
TEST(PcdReader, MalformedHeadersAndNonFilesAreErrors) {
  const std::string dir = testing::TempDir("pcd_bad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + "/" + name, std::ios::binary) << text;
    return dir + "/" + name;
  };
  const std::string head = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  struct Case {
    std::string name, text, expected;
  };
  const std::vector<Case> cases = {
      {"count_overflow.pcd", "VERSION .7\nFIELDS x\nSIZE 4\nTYPE F\nCOUNT 1073741824\nWIDTH 1\nHEIGHT 1\n"
                             "POINTS 1\nDATA ascii\n1\n",
       "COUNT 1073741824 of a field is above 65536"},
      {"points_4e9.pcd", head + "COUNT 1 1 1\nWIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary\n",
       "above 2^31"},
      {"points_too_many.pcd", head + "COUNT 1 1 1\nWIDTH 100000000\nHEIGHT 1\nPOINTS 100000000\nDATA binary\nabc",
       "cannot hold 100000000 points"},
      {"compressed_bomb.pcd",
       head + "COUNT 1 1 1\nWIDTH 300000000\nHEIGHT 1\nPOINTS 300000000\nDATA binary_compressed\n" +
           std::string("\x10\x00\x00\x00\x00\x2f\xaf\xd6", 8) + std::string(16, '\0'),
       "cannot hold 300000000 points"},
      {"ascii_short.pcd", head + "COUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n",
       "ascii data has 1 points, POINTS says 3"},
      {"empty_binary.pcd", head + "COUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n", ""},
      // Found by pcd_fuzzer: an ascii value outside its integer field's
      // range was cast (undefined behaviour) instead of refused.
      {"ascii_out_of_range.pcd",
       "VERSION .7\nFIELDS x y z t\nSIZE 4 4 4 2\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"
       "POINTS 2\nDATA ascii\n1 2 3 50000\n4 5 6 100000\n",
       "'100000' does not fit field 't' (uint16)"},
      {"ascii_nan_integer.pcd",
       "VERSION .7\nFIELDS x y z t\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\n"
       "POINTS 1\nDATA ascii\n1 2 3 nan\n",
       "'nan' does not fit field 't' (uint32)"},
  };
  for (const auto& c : cases) {
    const std::string path = write(c.name, c.text);
    auto raw = ReadPcd(path);
    if (c.expected.empty()) {
      EXPECT_TRUE(raw.ok()) << c.name << ": " << raw.status().message();
      continue;
    }
    ASSERT_FALSE(raw.ok()) << c.name;
    EXPECT_NE(raw.status().message().find(path), std::string::npos) << raw.status().message();
    EXPECT_NE(raw.status().message().find(c.expected), std::string::npos) << c.name << ": " << raw.status().message();
  }
  // A folder and a FIFO named like a .pcd: refused at once (a FIFO would
  // block the open forever).
  std::filesystem::create_directories(dir + "/folder.pcd");
  auto d = ReadPcd(dir + "/folder.pcd");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("is a folder, not a PCD file"), std::string::npos) << d.status().message();
  ASSERT_EQ(mkfifo((dir + "/fifo.pcd").c_str(), 0644), 0);
  auto f = ReadPcd(dir + "/fifo.pcd");
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("not a regular file"), std::string::npos) << f.status().message();
}

}  // namespace
}  // namespace lvicalib
