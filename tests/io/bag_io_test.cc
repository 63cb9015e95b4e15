#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/io/image_decode.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {
namespace {

using testing::kT0;
using testing::PeakRssMb;
using testing::TempDir;
using testing::TestBagSpec;

using testing::Collected;
using testing::DefaultRequest;
using testing::ReadAll;

void ExpectScansEqual(const LidarScan& a, const LidarScan& b, int64_t tol_ns) {
  ASSERT_EQ(a.stamp_ns, b.stamp_ns);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_EQ(a.points[i].p_L, b.points[i].p_L);
    ASSERT_EQ(a.points[i].ring, b.points[i].ring);
    ASSERT_EQ(a.points[i].intensity, b.points[i].intensity);
    ASSERT_LE(std::abs(int64_t(a.points[i].dt_ns) - b.points[i].dt_ns), tol_ns);
  }
}

class BagRoundTrip : public ::testing::TestWithParam<std::tuple<LidarDriverLayout, BagCompression>> {};

TEST_P(BagRoundTrip, EverythingReadsBackExactly) {
  const auto [layout, compression] = GetParam();
  TestBagSpec spec;
  spec.lidar = layout;
  spec.compression = compression;
  const std::string path = TempDir("bag") + "/test.bag";
  testing::WriteTestBag(path, spec);
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok()) << src.status().message();
  const auto topics = (*src)->Topics();
  ASSERT_EQ(topics.size(), 3u);
  Collected got;
  StreamReport report;
  ASSERT_TRUE(ReadAll(**src, DefaultRequest(), &got, &report).ok());
  ASSERT_EQ(got.imu.size(), 400u);
  ASSERT_EQ(got.scans.size(), 10u);
  ASSERT_EQ(got.images.size(), 20u);
  for (int i = 0; i < 400; ++i) {
    const ImuSample e = testing::TestImu(i);
    ASSERT_EQ(got.imu[i].t_ns, e.t_ns);
    ASSERT_EQ(got.imu[i].omega_I, e.omega_I);
    ASSERT_EQ(got.imu[i].accel_I, e.accel_I);
  }
  // float32 seconds (Velodyne) have an ulp of 7.5 ns at 0.1 s; float64
  // absolute seconds (Hesai) 238 ns at 1.6e9 s.
  const int64_t tol = layout == LidarDriverLayout::kHesai ? 240 : layout == LidarDriverLayout::kVelodyne ? 8 : 0;
  for (int k = 0; k < 10; ++k) ExpectScansEqual(testing::TestScan(k), got.scans[k], tol);
  for (int j = 0; j < 20; ++j) {
    Image img;
    ASSERT_TRUE(DecodeImage(got.images[j], ImageColor::kGray, &img).ok());
    ASSERT_EQ(img.data, testing::TestImage(j).data);
    ASSERT_EQ(got.images[j].stamp_ns, kT0 + j * 50000000LL + 1);
  }
  EXPECT_TRUE(std::is_sorted(got.order.begin(), got.order.end()));
  EXPECT_EQ(report.Find("/imu")->delivered, 400);
  EXPECT_EQ(report.Find("/imu")->non_monotonic, 0);
  EXPECT_FALSE(report.lidar_time_used.IsAuto());
}

INSTANTIATE_TEST_SUITE_P(
    Layouts, BagRoundTrip,
    ::testing::Values(std::make_tuple(LidarDriverLayout::kOuster, BagCompression::kNone),
                      std::make_tuple(LidarDriverLayout::kVelodyne, BagCompression::kLz4),
                      std::make_tuple(LidarDriverLayout::kHesai, BagCompression::kBz2),
                      std::make_tuple(LidarDriverLayout::kLivox, BagCompression::kNone)));

// StreamRequest::start_ns and end_ns: exactly the messages stamped in the
// window, as a full read filtered by stamp gives them (the report's overlays
// read a second of a recording this way).
TEST(BagReader, ReadsOnlyTheRequestedTimeWindow) {
  const std::string path = TempDir("bag") + "/w.bag";
  testing::WriteTestBag(path, TestBagSpec{});
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  Collected all, window;
  ASSERT_TRUE(ReadAll(**src, DefaultRequest(), &all).ok());
  StreamRequest req = DefaultRequest();
  req.start_ns = kT0 + 300000000;
  req.end_ns = kT0 + 600000000;
  ASSERT_TRUE(ReadAll(**src, req, &window).ok());
  std::vector<int64_t> expected;
  for (int64_t t : all.order) {
    if (t >= req.start_ns && t <= req.end_ns) expected.push_back(t);
  }
  EXPECT_EQ(window.order, expected);
  EXPECT_EQ(window.scans.size(), 4u);  // 10 Hz from kT0: 0.3, 0.4, 0.5, 0.6 s
  EXPECT_GT(window.imu.size(), 100u);
  EXPECT_LT(window.imu.size(), all.imu.size() / 2);
}

TEST(BagReader, CompressedImagesAndTheCompressedSiblingTopic) {
  TestBagSpec spec;
  spec.compressed_images = true;
  const std::string path = TempDir("bag") + "/c.bag";
  testing::WriteTestBag(path, spec);
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  auto topic = ResolveCameraTopic((*src)->Topics(), "/cam0/image_raw");
  ASSERT_TRUE(topic.ok()) << topic.status().message();
  EXPECT_EQ(*topic, "/cam0/image_raw/compressed");
  Collected got;
  ASSERT_TRUE(ReadAll(**src, DefaultRequest(true), &got).ok());
  ASSERT_EQ(got.images.size(), 20u);
  Image img;
  ASSERT_TRUE(DecodeImage(got.images[3], ImageColor::kGray, &img).ok());
  EXPECT_EQ(img.data, testing::TestImage(3).data);
}

TEST(BagReader, AnUndecodableMessageIsDroppedAndNamedNotFatal) {
  // The outside probe: one Imu message cut to 10 bytes aborted the whole
  // read with "Buffer Overrun", naming no topic and no stamp.
  const std::string dir = TempDir("corrupt");
  const std::string path = dir + "/corrupt.bag";
  const std::string cmd = std::string(LVICALIB_DEBIAN_PYTHON) + " " + LVICALIB_SOURCE_DIR +
                          "/tests/data/write_corrupt_bag.py " + path;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok()) << src.status().message();
  StreamRequest req;
  req.imu_topic = "/imu0";
  Collected got;
  StreamReport report;
  const Status st = ReadAll(**src, req, &got, &report);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(got.imu.size(), 20u);
  ASSERT_EQ(report.topics.size(), 1u);
  EXPECT_EQ(report.topics[0].decode_failures, 1);
  ASSERT_EQ(report.topics[0].first_errors.size(), 1u);
  const std::string& e = report.topics[0].first_errors[0];
  EXPECT_NE(e.find("at bag time 1500000000047500000 ns could not be read as sensor_msgs/Imu"), std::string::npos)
      << e;
  // The length walk names what is short, where.
  EXPECT_NE(e.find("more bytes (at byte 0 of 10)"), std::string::npos) << e;
}

TEST(BagReader, ReadsABagWrittenByPythonRosbag) {
  ASSERT_STRNE(LVICALIB_DEBIAN_PYTHON, "") << "Debian's /usr/bin/python3 is required";
  const std::string dir = TempDir("py");
  const std::string path = dir + "/py.bag";
  const std::string cmd = std::string(LVICALIB_DEBIAN_PYTHON) + " " + LVICALIB_SOURCE_DIR +
                          "/tests/data/write_python_bag.py " + path;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok()) << src.status().message();
  StreamRequest req;
  req.imu_topic = "/imu0";
  req.lidar_topic = "/velodyne_points";
  req.camera_topics = {"/camera/image"};
  Collected got;
  StreamReport report;
  ASSERT_TRUE(ReadAll(**src, req, &got, &report).ok());
  ASSERT_EQ(got.imu.size(), 50u);
  // Each topic's frame id, from its first message's header (the exported
  // tf and URDF files name the sensors by them).
  ASSERT_NE(report.Find("/imu0"), nullptr);
  EXPECT_EQ(report.Find("/imu0")->frame_id, "imu");
  EXPECT_EQ(report.Find("/velodyne_points")->frame_id, "velodyne");
  const int64_t t0 = 1500000000LL * kNsPerSecond;
  EXPECT_EQ(got.imu[7].t_ns, t0 + 7 * 5000000);
  EXPECT_EQ(got.imu[7].omega_I, Eigen::Vector3d(0.007, -0.5, 0.25));
  EXPECT_EQ(got.imu[7].accel_I, Eigen::Vector3d(0.0, 0.875, 9.80));
  ASSERT_EQ(got.scans.size(), 3u);
  EXPECT_EQ(report.lidar_time_used.name, "time");
  const LidarScan& s = got.scans[2];
  ASSERT_EQ(s.points.size(), 5u);
  for (int p = 0; p < 5; ++p) {
    EXPECT_EQ(s.points[p].p_L, Eigen::Vector3f(1.0f + p, -4.0f, 0.5f));
    EXPECT_EQ(s.points[p].ring, p);
    EXPECT_EQ(s.points[p].intensity, 10.0f * p);
    EXPECT_EQ(s.points[p].dt_ns, 15625000 * p);
  }
  ASSERT_EQ(got.images.size(), 1u);
  Image img;
  ASSERT_TRUE(DecodeImage(got.images[0], ImageColor::kNative, &img).ok());
  ASSERT_EQ(img.channels, 3);
  // rgb8 (10, 20, 30) becomes BGR (30, 20, 10).
  EXPECT_EQ(img.data[0], 30);
  EXPECT_EQ(img.data[2], 10);
  EXPECT_EQ(img.data[3 * 3 + 0], 3);  // second row, first pixel
}

TEST(BagReader, NotABagTruncatedAndMissingFiles) {
  const std::string dir = TempDir("bad");
  {
    std::ofstream(dir + "/text.bag") << "hello, I am not a bag\n";
    auto src = OpenBag(dir + "/text.bag");
    ASSERT_FALSE(src.ok());
    EXPECT_NE(src.status().message().find("text.bag: not a ROS1 bag"), std::string::npos)
        << src.status().message();
  }
  {
    auto src = OpenBag(dir + "/none.bag");
    ASSERT_FALSE(src.ok());
    EXPECT_NE(src.status().message().find("no such file"), std::string::npos);
  }
  {
    auto src = OpenBag(dir);
    ASSERT_FALSE(src.ok());
    EXPECT_NE(src.status().message().find("not a regular file"), std::string::npos);
  }
  // Truncations at several points: a clear error, never a crash.
  testing::WriteTestBag(dir + "/full.bag", TestBagSpec{});
  std::ifstream in(dir + "/full.bag", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (double frac : {0.02, 0.3, 0.7, 0.98}) {
    const std::string cut = dir + "/cut.bag";
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, size_t(bytes.size() * frac));
    auto src = OpenBag(cut);
    if (src.ok()) {
      // If the index survived, reading must fail cleanly or deliver fewer messages.
      Collected got;
      const Status st = ReadAll(**src, DefaultRequest(), &got);
      EXPECT_TRUE(!st.ok() || got.imu.size() < 400u) << frac;
    } else {
      EXPECT_NE(src.status().message().find("cut.bag"), std::string::npos);
      // The record walk sees every truncation before rosbag does.
      EXPECT_NE(src.status().message().find("truncated?"), std::string::npos)
          << src.status().message();
    }
  }
}

TEST(BagReader, LengthsAndOffsetsPastTheFileAreRefusedBeforeRosbagAllocates) {
  // The fuzzer: a record header length of 2.3 GB in a 20 KB bag made
  // rosbag allocate it. Every length and offset is checked first.
  const std::string dir = TempDir("lengths");
  testing::WriteTestBag(dir + "/full.bag", TestBagSpec{});
  std::ifstream in(dir + "/full.bag", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto patched = [&](size_t at, uint64_t value, int width) {
    std::string b = bytes;
    std::memcpy(&b[at], &value, width);
    const std::string path = dir + "/patched.bag";
    std::ofstream(path, std::ios::binary) << b;
    return path;
  };
  // The first record's header length (just after the 13-byte magic line).
  auto a = OpenBag(patched(13, 0x8A000000u, 4));
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("header length 2315255808 runs past the end of the file"),
            std::string::npos)
      << a.status().message();
  EXPECT_NE(a.status().message().find("record at byte 13 of"), std::string::npos) << a.status().message();
  // The bag header's index position pointing inside a chunk.
  const size_t index_pos = bytes.find("index_pos=") + 10;
  auto b = OpenBag(patched(index_pos, 5000, 8));
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("index position 5000 is not at a connection or chunk-info record"),
            std::string::npos)
      << b.status().message();
  // An uncompressed chunk's size that disagrees with its data.
  const size_t size_field = bytes.find("size=", bytes.find("compression=none")) + 5;
  if (bytes.find("compression=none") != std::string::npos) {
    auto c = OpenBag(patched(size_field, 0xF0000000u, 4));
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("an uncompressed chunk says 4026531840 bytes"), std::string::npos)
        << c.status().message();
  }
}

TEST(BagReader, ACompressedChunkStatingAGibibyteIsRefusedWithoutAllocatingIt) {
  // mcap_fuzzer: a 3 KB input whose chunk header stated nearly 1 GiB made
  // the reader allocate and zero 690 MB; the bag walk allocated the stated
  // size of every compressed chunk the same way. Now memory follows the data:
  // lz4 is refused when its data cannot inflate that far, bz2 is inflated
  // into a buffer that grows with the output. (The peak check assumes that no
  // earlier test in this process peaked 1 GiB above this one's start, which
  // holds for these small bags; with the stated size allocated the peak
  // grows by a gibibyte.)
  for (const BagCompression compression : {BagCompression::kLz4, BagCompression::kBz2}) {
    const std::string dir = TempDir("gibibyte");
    TestBagSpec spec;
    spec.compression = compression;
    testing::WriteTestBag(dir + "/full.bag", spec);
    std::ifstream in(dir + "/full.bag", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t at = bytes.find("size=") + 5;  // the first chunk's stated uncompressed size
    ASSERT_NE(at, std::string::npos + 5);
    const uint32_t stated = (1u << 30) - 1;  // just inside the walk's 1 GiB cap
    std::memcpy(&bytes[at], &stated, 4);
    const std::string path = dir + "/stated.bag";
    std::ofstream(path, std::ios::binary) << bytes;
    const double before_mb = PeakRssMb();
    auto src = OpenBag(path);
    const double grew_mb = PeakRssMb() - before_mb;
    ASSERT_FALSE(src.ok());
    const std::string& m = src.status().message();
    EXPECT_NE(m.find("stated.bag"), std::string::npos) << m;
    if (compression == BagCompression::kLz4) {
      EXPECT_NE(m.find("an lz4 chunk says 1073741823 bytes uncompressed, more than its"), std::string::npos) << m;
      EXPECT_NE(m.find("bytes of lz4 can hold (at most 255 times as many)"), std::string::npos) << m;
    } else {
      EXPECT_NE(m.find("a bz2 chunk says 1073741823 bytes uncompressed but holds"), std::string::npos) << m;
    }
    EXPECT_LT(grew_mb, 256.0) << m;
  }
}

TEST(BagReader, MissingTopicAndWrongTypeNameBoth) {
  const std::string path = TempDir("t") + "/t.bag";
  testing::WriteTestBag(path, TestBagSpec{});
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  Collected got;
  StreamRequest req;
  req.imu_topic = "/imu_missing";
  Status st = ReadAll(**src, req, &got);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("topic '/imu_missing' (sensor_msgs/Imu) is not in the recording"),
            std::string::npos)
      << st.message();
  EXPECT_NE(st.message().find("/os_cloud_node/points (sensor_msgs/PointCloud2)"), std::string::npos);
  req.imu_topic = "/os_cloud_node/points";
  st = ReadAll(**src, req, &got);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("has type sensor_msgs/PointCloud2, expected sensor_msgs/Imu"),
            std::string::npos)
      << st.message();
  EXPECT_TRUE(got.imu.empty());
  auto cam = ResolveCameraTopic((*src)->Topics(), "/cam1/image_raw");
  ASSERT_FALSE(cam.ok());
  EXPECT_NE(cam.status().message().find("image topics present: /cam0/image_raw"), std::string::npos);
}

TEST(BagReader, CloudWithoutTimeFieldIsAStructuralError) {
  const std::string path = TempDir("nt") + "/nt.bag";
  {
    auto w = BagWriter::Create(path, BagCompression::kNone);
    ASSERT_TRUE(w.ok());
    auto raw = EncodeCloud(LidarDriverLayout::kOuster, testing::TestScan(0), true);
    ASSERT_TRUE(raw.ok());
    for (auto& f : raw->layout.fields)
      if (f.name == "t") f.name = "unknown_time";
    ASSERT_TRUE((*w)->WriteCloud("/os_cloud_node/points", "l", kT0, raw->layout, raw->data).ok());
    ASSERT_TRUE((*w)->Close().ok());
  }
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  StreamRequest req;
  req.lidar_topic = "/os_cloud_node/points";
  Collected got;
  Status st = ReadAll(**src, req, &got);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("no per-point time field"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("/os_cloud_node/points"), std::string::npos);
  EXPECT_NE(st.message().find("unknown_time (uint32)"), std::string::npos);
  // Configured, the same bag reads.
  req.lidar_time = TimeFieldSpec{"unknown_time", TimeUnit::kNanoseconds,
                                 TimeReference::kRelativeToStamp};
  ASSERT_TRUE(ReadAll(**src, req, &got).ok());
  ASSERT_EQ(got.scans.size(), 1u);
}

TEST(BagReader, NonMonotonicStampsAreDroppedAndCountedAndBadMessagesSkipped) {
  const std::string path = TempDir("nm") + "/nm.bag";
  {
    auto w = BagWriter::Create(path, BagCompression::kNone);
    ASSERT_TRUE(w.ok());
    // Header stamps 0,1,2,1(dup back),3,3(repeat),4 in bag order.
    for (int i : {0, 1, 2, 1, 3, 3, 4}) {
      ASSERT_TRUE((*w)->WriteImu("/imu", "imu", testing::TestImu(i)).ok());
    }
    ImuSample nan = testing::TestImu(5);
    nan.accel_I.x() = std::numeric_limits<double>::quiet_NaN();
    ASSERT_TRUE((*w)->WriteImu("/imu", "imu", nan).ok());
    // A cloud whose data is shorter than its layout says.
    auto raw = EncodeCloud(LidarDriverLayout::kOuster, testing::TestScan(0), true);
    raw->data.resize(raw->data.size() / 2);
    ASSERT_TRUE((*w)->WriteCloud("/os_cloud_node/points", "l", kT0, raw->layout, raw->data).ok());
    auto good = EncodeCloud(LidarDriverLayout::kOuster, testing::TestScan(1), true);
    ASSERT_TRUE((*w)->WriteCloud("/os_cloud_node/points", "l", kT0 + 100000000, good->layout,
                                 good->data)
                    .ok());
    // An empty image is recorded; decoding it later says so.
    ImageMessage empty;
    empty.topic = "/cam0/image_raw";
    empty.stamp_ns = kT0 + 5;
    empty.encoding = "mono8";
    ASSERT_TRUE((*w)->WriteImage(empty).ok());
    ASSERT_TRUE((*w)->Close().ok());
  }
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  Collected got;
  StreamReport report;
  ASSERT_TRUE(ReadAll(**src, DefaultRequest(), &got, &report).ok());
  ASSERT_EQ(got.imu.size(), 5u);
  EXPECT_EQ(report.Find("/imu")->non_monotonic, 2);
  EXPECT_EQ(report.Find("/imu")->decode_failures, 1);
  EXPECT_TRUE(std::is_sorted(got.imu.begin(), got.imu.end(),
                             [](auto& a, auto& b) { return a.t_ns < b.t_ns; }));
  ASSERT_EQ(got.scans.size(), 1u);
  EXPECT_EQ(report.Find("/os_cloud_node/points")->decode_failures, 1);
  EXPECT_EQ(report.Find("/os_cloud_node/points")->delivered, 1);
  EXPECT_NE(report.Find("/os_cloud_node/points")->first_errors[0].find("data holds"),
            std::string::npos);
  ASSERT_EQ(got.images.size(), 1u);
  Image img;
  const Status st = DecodeImage(got.images[0], ImageColor::kGray, &img);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("empty image"), std::string::npos);
}

TEST(BagReader, OpenRecordingDispatches) {
  auto missing = OpenRecording("/nonexistent/recording");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no such file or directory"), std::string::npos);
  const std::string dir = TempDir("empty_dir");
  auto empty = OpenRecording(dir);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("not a recording folder"), std::string::npos);
}

}  // namespace
}  // namespace lvicalib

namespace lvicalib {
namespace {

std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path << " is missing";
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(BagReader, EveryImageEncodingRoundTripsThroughABag) {
  // A byte pattern in every raw encoding, plus PNG and JPEG.
  const int w = 24, rows = 16;
  std::vector<ImageMessage> written;
  for (const std::string& enc : SupportedImageEncodings()) {
    ImageMessage m;
    m.topic = "/cam/" + enc;
    m.stamp_ns = testing::kT0 + 1000;
    m.encoding = enc;
    m.width = w;
    m.height = rows;
    const bool sixteen = enc.find("16") != std::string::npos;
    const int ch = (enc == "bgr8" || enc == "rgb8" || enc == "8UC3") ? 3
                   : (enc == "bgra8" || enc == "rgba8")              ? 4
                                                                     : 1;
    m.step = w * ch * (sixteen ? 2 : 1);
    m.data.resize(m.step * rows);
    for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = static_cast<uint8_t>((i * 37 + 11) % 256);
    written.push_back(m);
  }
  Image gray;
  gray.width = w;
  gray.height = rows;
  gray.channels = 1;
  gray.bytes_per_channel = 1;
  gray.data.resize(w * rows);
  for (int i = 0; i < w * rows; ++i) gray.data[i] = static_cast<uint8_t>(i % 256);
  for (const bool png : {true, false}) {
    ImageMessage m;
    m.topic = png ? "/cam/png/compressed" : "/cam/jpeg/compressed";
    m.stamp_ns = testing::kT0 + 1000;
    m.compressed = true;
    m.encoding = png ? "png" : "jpeg";
    m.data = png ? *EncodePng(gray) : *EncodeJpeg(gray, 100);
    written.push_back(m);
  }
  const std::string path = testing::TempDir("enc") + "/enc.bag";
  {
    auto wr = BagWriter::Create(path, BagCompression::kNone);
    ASSERT_TRUE(wr.ok());
    for (const auto& m : written) ASSERT_TRUE((*wr)->WriteImage(m).ok()) << m.topic;
    ASSERT_TRUE((*wr)->Close().ok());
  }
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  StreamRequest req;
  for (const auto& m : written) req.camera_topics.push_back(m.topic);
  std::map<std::string, ImageMessage> got;
  StreamHandlers h;
  h.on_image = [&](ImageMessage&& m) { got[m.topic] = std::move(m); };
  ASSERT_TRUE((*src)->Read(req, h, nullptr).ok());
  ASSERT_EQ(got.size(), written.size());
  for (const auto& m : written) {
    const ImageMessage& g = got[m.topic];
    EXPECT_EQ(g.encoding, m.encoding);
    EXPECT_EQ(g.data, m.data) << m.topic;  // payload bytes exactly
    Image a, b;
    ASSERT_TRUE(DecodeImage(m, ImageColor::kNative, &a).ok()) << m.topic;
    ASSERT_TRUE(DecodeImage(g, ImageColor::kNative, &b).ok()) << m.topic;
    EXPECT_EQ(a.data, b.data) << m.topic;
    EXPECT_EQ(b.width, w);
    EXPECT_EQ(b.height, rows);
  }
  Image png_back;
  ASSERT_TRUE(DecodeImage(got["/cam/png/compressed"], ImageColor::kGray, &png_back).ok());
  EXPECT_EQ(png_back.data, gray.data);
}

TEST(BagReader, RealImagesThroughCompressedAndRawMessages) {
  const std::string real = std::string(LVICALIB_TEST_DATA_DIR) + "/real/";
  struct RealImage {
    std::string file, format;
    int width, height;
  };
  const RealImage images[] = {
      {real + "heethesh_camera_chessboard/images/left-0000.png", "png", 964, 724},
      {real + "opencv_stereo_chessboard/left01.jpg", "jpeg", 640, 480},
  };
  const std::string path = testing::TempDir("realimg") + "/real.bag";
  std::vector<Image> decoded;
  {
    auto wr = BagWriter::Create(path, BagCompression::kLz4);
    ASSERT_TRUE(wr.ok());
    int64_t t = testing::kT0;
    for (const auto& ri : images) {
      ImageMessage m;
      m.topic = "/real/compressed";
      m.stamp_ns = t += 1000;
      m.compressed = true;
      m.encoding = ri.format;
      m.data = ReadBytes(ri.file);
      Image img;
      ASSERT_TRUE(DecodeImage(m, ImageColor::kGray, &img).ok()) << ri.file;
      ASSERT_EQ(img.width, ri.width) << ri.file;
      ASSERT_EQ(img.height, ri.height) << ri.file;
      ASSERT_TRUE((*wr)->WriteImage(m).ok());
      // The same pixels as a raw mono8 message.
      ASSERT_TRUE((*wr)->WriteImage(testing::Mono8Message(img, "/real/raw", t)).ok());
      decoded.push_back(img);
    }
    ASSERT_TRUE((*wr)->Close().ok());
  }
  auto src = OpenBag(path);
  ASSERT_TRUE(src.ok());
  StreamRequest req;
  req.camera_topics = {"/real/compressed", "/real/raw"};
  std::vector<Image> from_compressed, from_raw;
  StreamHandlers h;
  h.on_image = [&](ImageMessage&& m) {
    Image img;
    ASSERT_TRUE(DecodeImage(m, ImageColor::kGray, &img).ok());
    (m.compressed ? from_compressed : from_raw).push_back(img);
  };
  ASSERT_TRUE((*src)->Read(req, h, nullptr).ok());
  ASSERT_EQ(from_compressed.size(), 2u);
  ASSERT_EQ(from_raw.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(from_compressed[i].data, decoded[i].data);
    EXPECT_EQ(from_raw[i].data, decoded[i].data);
  }
}

}  // namespace
}  // namespace lvicalib
