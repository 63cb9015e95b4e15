// ROS 2 bags in sqlite3 storage (io/rosbag2.h) and their CDR messages
// (io/ros2_messages.h): what is written reads back exactly and the same as
// the ROS 1 bag of the same messages; the format is recognised by content;
// a real bag recorded by ROS 2 tooling lists exactly what its metadata.yaml
// says; damaged bags and messages are refused or counted, never a crash.
#include <sqlite3.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/io/image_decode.h"
#include "lvicalib/io/pointcloud_encoder.h"
#include "lvicalib/io/ros2_messages.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {
namespace {

using testing::kT0;
using testing::TempDir;
using testing::TestBagSpec;

using testing::Collected;
using testing::DefaultRequest;
using testing::ReadAll;

std::string RealBag() { return std::string(LVICALIB_TEST_DATA_DIR) + "/real/nebula_vlp16_scan/1673400471837873222"; }

// Runs SQL on a bag's database (the tests' own statements).
void Sql(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string why = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << why;
}

TEST(Ros2Messages, EveryMessageRoundTripsThroughCdr) {
  const ImuSample s = testing::TestImu(7);
  const auto imu = ros2::EncodeImu({s.t_ns, "imu_link"}, s);
  ImuSample back;
  ros2::Header h;
  ASSERT_TRUE(ros2::DecodeImu(imu.data(), imu.size(), &back, &h).ok());
  EXPECT_EQ(back.t_ns, s.t_ns);
  EXPECT_EQ(back.omega_I, s.omega_I);
  EXPECT_EQ(back.accel_I, s.accel_I);
  EXPECT_EQ(h.frame_id, "imu_link");
  // sensor_msgs/msg/Imu: 4 (encapsulation) + 8 (stamp) + 4 + 9 (frame id,
  // then padding to the doubles' 8) = 28, and 4 + 9 + 3 + 9 + 3 + 9 doubles.
  EXPECT_EQ(imu.size(), 28u + 37u * 8u);

  auto raw = EncodeCloud(LidarDriverLayout::kOuster, testing::TestScan(3), true);
  ASSERT_TRUE(raw.ok());
  const auto cloud = ros2::EncodePointCloud2({kT0, "os"}, raw->layout, raw->data);
  RawCloud cb;
  ASSERT_TRUE(ros2::DecodePointCloud2(cloud.data(), cloud.size(), &cb, &h).ok());
  EXPECT_EQ(cb.data, raw->data);
  EXPECT_EQ(cb.layout.Describe(), raw->layout.Describe());
  EXPECT_EQ(cb.layout.row_step, raw->layout.row_step);
  EXPECT_EQ(h.stamp_ns, kT0);

  ImageMessage m = testing::Mono8Message(testing::TestImage(2), "/cam", kT0 + 5);
  m.frame_id = "cam";
  const auto image = ros2::EncodeImage(m);
  ImageMessage mb;
  ASSERT_TRUE(ros2::DecodeImage(image.data(), image.size(), &mb).ok());
  EXPECT_EQ(mb.data, m.data);
  EXPECT_EQ(mb.width, m.width);
  EXPECT_EQ(mb.step, m.step);
  EXPECT_EQ(mb.encoding, "mono8");
  EXPECT_EQ(mb.stamp_ns, kT0 + 5);
  m.compressed = true;
  m.encoding = "png";
  const auto comp = ros2::EncodeImage(m);
  ASSERT_TRUE(ros2::DecodeCompressedImage(comp.data(), comp.size(), &mb).ok());
  EXPECT_TRUE(mb.compressed);
  EXPECT_EQ(mb.encoding, "png");
  EXPECT_EQ(mb.data, m.data);
}

TEST(Ros2Messages, BigEndianCdrDecodes) {
  // An Imu written big-endian by hand: encapsulation {0, 0}.
  std::vector<uint8_t> b = {0, 0, 0, 0};
  auto put = [&](const void* v, size_t n) {
    while ((b.size() - 4) % n) b.push_back(0);
    const auto* p = static_cast<const uint8_t*>(v);
    for (size_t i = 0; i < n; ++i) b.push_back(p[n - 1 - i]);  // host (little) to big
  };
  const int32_t sec = 1700000000;
  const uint32_t nsec = 250, len = 2;
  put(&sec, 4);
  put(&nsec, 4);
  put(&len, 4);
  b.push_back('i');
  b.push_back(0);
  // orientation 0-3, its covariance 4-12, angular_velocity 13-15, 16-24,
  // linear_acceleration 25-27, 28-36.
  for (int k = 0; k < 37; ++k) {
    const double v = k == 13 ? 0.5 : k == 25 ? 9.81 : 0.0;
    put(&v, 8);
  }
  ImuSample s;
  ros2::Header h;
  const Status st = ros2::DecodeImu(b.data(), b.size(), &s, &h);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(s.t_ns, 1700000000000000250);
  EXPECT_EQ(s.omega_I.x(), 0.5);
  EXPECT_EQ(s.accel_I.x(), 9.81);
  EXPECT_EQ(h.frame_id, "i");
}

TEST(Ros2Messages, EveryTruncationIsAnErrorNamingTheField) {
  auto raw = EncodeCloud(LidarDriverLayout::kVelodyne, testing::TestScan(1), false);
  ASSERT_TRUE(raw.ok());
  const auto cloud = ros2::EncodePointCloud2({kT0, "v"}, raw->layout, raw->data);
  for (size_t n = 0; n < cloud.size(); n += (n < 200 ? 1 : 97)) {
    RawCloud c;
    ros2::Header h;
    const Status st = ros2::DecodePointCloud2(cloud.data(), n, &c, &h);
    ASSERT_FALSE(st.ok()) << n;
    EXPECT_NE(st.message().find("sensor_msgs/msg/PointCloud2"), std::string::npos) << st.message();
  }
  RawCloud c;
  ros2::Header h;
  const Status st = ros2::DecodePointCloud2(cloud.data(), 30, &c, &h);
  EXPECT_NE(st.message().find("truncated at '"), std::string::npos) << st.message();
  // A field count no message could hold is refused before allocating.
  std::vector<uint8_t> huge = cloud;
  const size_t at = 4 + 8 + 4 + 2 + 2 + 8;  // stamp, frame id "v" (len 2, padded), height, width
  const uint32_t many = 0x7fffffff;
  std::memcpy(huge.data() + at, &many, 4);
  EXPECT_FALSE(ros2::DecodePointCloud2(huge.data(), huge.size(), &c, &h).ok());
  // Not CDR.
  const uint8_t xml[] = {'<', '?', 'x', 'm', 'l'};
  ImuSample s;
  const Status bad = ros2::DecodeImu(xml, sizeof(xml), &s, &h);
  EXPECT_NE(bad.message().find("is not CDR"), std::string::npos) << bad.message();
}

class Rosbag2RoundTrip : public ::testing::TestWithParam<std::tuple<LidarDriverLayout, bool>> {};

TEST_P(Rosbag2RoundTrip, ReadsBackWhatTheRos1BagHolds) {
  const auto [layout, compressed] = GetParam();
  TestBagSpec spec;
  spec.lidar = layout;
  spec.compressed_images = compressed;
  const std::string dir = TempDir("ros2");
  testing::WriteTestBag(dir + "/ros1.bag", spec);
  spec.format = RecordingFormat::kSqlite3;
  testing::WriteTestBag(dir + "/ros2", spec);
  auto a = OpenRecording(dir + "/ros1.bag");
  auto b = OpenRecording(dir + "/ros2");
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  const auto ta = (*a)->Topics(), tb = (*b)->Topics();
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    EXPECT_EQ(ta[i].name, tb[i].name);
    EXPECT_EQ(ta[i].type, Ros1TypeName(tb[i].type));
    EXPECT_NE(tb[i].type.find("/msg/"), std::string::npos) << tb[i].type;
    EXPECT_EQ(ta[i].message_count, tb[i].message_count);
  }
  Collected ca, cb;
  StreamReport ra, rb;
  ASSERT_TRUE(ReadAll(**a, DefaultRequest(compressed), &ca, &ra).ok());
  const Status st = ReadAll(**b, DefaultRequest(compressed), &cb, &rb);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(cb.imu.size(), 400u);
  ASSERT_EQ(cb.scans.size(), 10u);
  ASSERT_EQ(cb.images.size(), 20u);
  for (size_t i = 0; i < ca.imu.size(); ++i) {
    ASSERT_EQ(ca.imu[i].t_ns, cb.imu[i].t_ns);
    ASSERT_EQ(ca.imu[i].omega_I, cb.imu[i].omega_I);
    ASSERT_EQ(ca.imu[i].accel_I, cb.imu[i].accel_I);
  }
  for (size_t k = 0; k < ca.scans.size(); ++k) {
    ASSERT_EQ(ca.scans[k].stamp_ns, cb.scans[k].stamp_ns);
    ASSERT_EQ(ca.scans[k].points.size(), cb.scans[k].points.size());
    for (size_t i = 0; i < ca.scans[k].points.size(); ++i) {
      ASSERT_EQ(ca.scans[k].points[i].p_L, cb.scans[k].points[i].p_L);
      ASSERT_EQ(ca.scans[k].points[i].dt_ns, cb.scans[k].points[i].dt_ns);
      ASSERT_EQ(ca.scans[k].points[i].ring, cb.scans[k].points[i].ring);
    }
  }
  for (size_t j = 0; j < ca.images.size(); ++j) {
    ASSERT_EQ(ca.images[j].stamp_ns, cb.images[j].stamp_ns);
    ASSERT_EQ(ca.images[j].data, cb.images[j].data);
    ASSERT_EQ(ca.images[j].encoding, cb.images[j].encoding);
  }
  EXPECT_EQ(ra.lidar_layout, rb.lidar_layout);
  EXPECT_EQ(rb.Find("/imu")->frame_id, "imu");
  EXPECT_EQ(rb.Find("/os_cloud_node/points")->frame_id, "os_lidar");
  // The time window, as the ROS 1 reader keeps it.
  StreamRequest w = DefaultRequest(compressed);
  w.start_ns = kT0 + 300000000;
  w.end_ns = kT0 + 600000000;
  Collected cw;
  ASSERT_TRUE(ReadAll(**b, w, &cw).ok());
  EXPECT_EQ(cw.scans.size(), 4u);
  for (const auto& s : cw.imu) ASSERT_TRUE(s.t_ns >= w.start_ns && s.t_ns <= w.end_ns);
}

INSTANTIATE_TEST_SUITE_P(Layouts, Rosbag2RoundTrip,
                         ::testing::Values(std::make_tuple(LidarDriverLayout::kOuster, false),
                                           std::make_tuple(LidarDriverLayout::kVelodyne, true),
                                           std::make_tuple(LidarDriverLayout::kHesai, false)));

TEST(Rosbag2, RecognisedByContentNotByName) {
  const std::string dir = TempDir("ros2_name");
  TestBagSpec spec;
  spec.format = RecordingFormat::kSqlite3;
  testing::WriteTestBag(dir + "/bag", spec);
  // The database alone, under a name that says nothing.
  std::filesystem::copy_file(dir + "/bag/" + Rosbag2Writer::DatabaseName(dir + "/bag"), dir + "/recording.bin");
  auto db = OpenRecording(dir + "/recording.bin");
  ASSERT_TRUE(db.ok()) << db.status().message();
  Collected c;
  ASSERT_TRUE(ReadAll(**db, DefaultRequest(), &c).ok());
  EXPECT_EQ(c.imu.size(), 400u);
  // A ROS 1 bag named .db3 is still read as a ROS 1 bag.
  spec.format = RecordingFormat::kRos1;
  testing::WriteTestBag(dir + "/ros1.db3", spec);
  auto r1 = OpenRecording(dir + "/ros1.db3");
  ASSERT_TRUE(r1.ok()) << r1.status().message();
  EXPECT_EQ((*r1)->Topics()[0].type.find("/msg/"), std::string::npos);
}

TEST(Rosbag2, ARealBagFromRos2ToolingListsWhatItsMetadataSays) {
  auto src = OpenRecording(RealBag());
  ASSERT_TRUE(src.ok()) << src.status().message();
  const auto topics = (*src)->Topics();
  ASSERT_EQ(topics.size(), 1u);
  EXPECT_EQ(topics[0].name, "/velodyne_packets");
  EXPECT_EQ(topics[0].type, "velodyne_msgs/msg/VelodyneScan");
  EXPECT_EQ(topics[0].message_count, 4);
  // Not a type lvicalib reads: the error says which it has and which it wants.
  StreamRequest req;
  req.lidar_topic = "/velodyne_packets";
  Collected c;
  const Status st = ReadAll(**src, req, &c);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("has type velodyne_msgs/msg/VelodyneScan, expected sensor_msgs/PointCloud2"),
            std::string::npos)
      << st.message();
  req.lidar_topic = "/points";
  const Status missing = ReadAll(**src, req, &c);
  EXPECT_NE(missing.message().find("topic '/points' (sensor_msgs/PointCloud2) is not in the recording; topics "
                                   "present: /velodyne_packets (velodyne_msgs/msg/VelodyneScan)"),
            std::string::npos)
      << missing.message();
}

TEST(Rosbag2, DamagedBagsAreRefusedWithTheFileNamed) {
  const std::string dir = TempDir("ros2_bad");
  TestBagSpec spec;
  spec.format = RecordingFormat::kSqlite3;
  const std::string bag = dir + "/bag";
  testing::WriteTestBag(bag, spec);
  const std::string db = bag + "/" + Rosbag2Writer::DatabaseName(bag);
  std::string meta;
  {
    std::ifstream f(bag + "/metadata.yaml");
    meta.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  auto write_meta = [&](const std::string& text) { std::ofstream(bag + "/metadata.yaml") << text; };
  auto open_error = [&]() {
    auto s = OpenRecording(bag);
    return s.ok() ? std::string("opened") : s.status().message();
  };
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: [x.mcap]\n");
  EXPECT_NE(open_error().find("x.mcap: missing, or not an MCAP file"), std::string::npos) << open_error();
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: rosbag_v1\n  relative_file_paths: [x]\n");
  EXPECT_NE(open_error().find("storage_identifier 'rosbag_v1' is not supported"), std::string::npos) << open_error();
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths: [../../etc/x]\n");
  EXPECT_NE(open_error().find("leaves the bag's folder"), std::string::npos) << open_error();
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths: [gone.db3]\n");
  EXPECT_NE(open_error().find("gone.db3: missing, or not a SQLite file"), std::string::npos) << open_error();
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  compression_format: zstd\n"
             "  relative_file_paths: [a.db3]\n");
  EXPECT_NE(open_error().find("compression_format 'zstd'"), std::string::npos) << open_error();
  write_meta("rosbag2_bagfile_information: [\n");
  EXPECT_NE(open_error().find("metadata.yaml: YAML syntax error at line 2"), std::string::npos) << open_error();
  // The metadata goes through the same key and alias check as the
  // configuration files: a second storage_identifier would be silently
  // ignored, and a self-containing list would loop whoever walks it.
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  storage_identifier: mcap\n"
             "  relative_file_paths: [a.db3]\n");
  EXPECT_NE(open_error().find("metadata.yaml: key 'storage_identifier' (line 3) appears twice"), std::string::npos)
      << open_error();
  write_meta("rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths: &p [a.db3, *p]\n");
  EXPECT_NE(open_error().find("metadata.yaml: alias '*p' (line 3) is inside the value its anchor '&p' names"),
            std::string::npos)
      << open_error();
  {
    std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
    for (int i = 1; i <= 6; ++i) {
      const std::string p = "a" + std::to_string(i - 1);
      bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [*" + p + ", *" + p + ", *" + p + ", *" + p +
              ", *" + p + ", *" + p + ", *" + p + ", *" + p + ", *" + p + ", *" + p + "]\n";
    }
    write_meta(bomb + meta);
    EXPECT_NE(open_error().find("metadata.yaml: more than 100000 YAML values once aliases are expanded"),
              std::string::npos)
        << open_error();
  }
  write_meta(meta);
  ASSERT_EQ(open_error(), "opened");

  // An undecodable message: dropped and counted, named in the report.
  Sql(db, "UPDATE messages SET data = x'00010000ffff' WHERE id = (SELECT MIN(id) FROM messages WHERE topic_id = "
          "(SELECT id FROM topics WHERE name = '/imu') AND timestamp > 1600000000500000000)");
  auto src = OpenRecording(bag);
  ASSERT_TRUE(src.ok());
  StreamRequest req;
  req.imu_topic = "/imu";
  Collected c;
  StreamReport report;
  ASSERT_TRUE(ReadAll(**src, req, &c, &report).ok());
  EXPECT_EQ(c.imu.size(), 399u);
  EXPECT_EQ(report.Find("/imu")->decode_failures, 1);
  ASSERT_FALSE(report.Find("/imu")->first_errors.empty());
  EXPECT_NE(report.Find("/imu")->first_errors[0].find("sensor_msgs/msg/Imu: truncated at 'header.stamp.sec'"),
            std::string::npos)
      << report.Find("/imu")->first_errors[0];

  // A database cut short: an error naming it, not a crash.
  std::filesystem::resize_file(db, std::filesystem::file_size(db) / 3);
  auto cut = OpenRecording(bag);
  if (cut.ok()) {
    Collected cc;
    const Status st = ReadAll(**cut, DefaultRequest(), &cc);
    EXPECT_FALSE(st.ok());
    EXPECT_NE(st.message().find(db), std::string::npos) << st.message();
  } else {
    EXPECT_NE(cut.status().message().find(db), std::string::npos) << cut.status().message();
  }
}

}  // namespace
}  // namespace lvicalib
