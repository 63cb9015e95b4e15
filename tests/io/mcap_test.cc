// MCAP files (io/mcap.h): files written by Foxglove's own writer (zstd
// chunks, plain chunks, no chunks and no summary) read back with their
// values; lvicalib's writer (none, zstd, lz4) reads back what the ROS 1 bag
// of the same messages holds; the format is recognised by content, also
// inside a rosbag2 folder; a file cut short is read up to its last whole
// record, a corrupt chunk is refused naming its byte, a damaged summary
// falls back to a scan.

#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/io/mcap.h"
#include "lvicalib/io/sensor_source.h"

namespace lvicalib {
namespace {

using testing::Collected;
using testing::DefaultRequest;
using testing::kT0;
using testing::ReadAll;
using testing::TempDir;
using testing::TestBagSpec;

std::string Fixture(const std::string& name) { return std::string(LVICALIB_TEST_DATA_DIR) + "/mcap/" + name; }

StreamRequest FixtureRequest() {
  StreamRequest r;
  r.imu_topic = "/imu";
  r.lidar_topic = "/points";
  r.camera_topics = {"/cam"};
  return r;
}

class FoxgloveFiles : public ::testing::TestWithParam<const char*> {};

TEST_P(FoxgloveFiles, ReadWithTheirValues) {
  auto src = OpenRecording(Fixture(GetParam()));
  ASSERT_TRUE(src.ok()) << src.status().message();
  const auto topics = (*src)->Topics();
  ASSERT_EQ(topics.size(), 3u);
  EXPECT_EQ(topics[0].name, "/cam");
  EXPECT_EQ(topics[0].type, "sensor_msgs/msg/Image");
  EXPECT_EQ(topics[1].name, "/imu");
  EXPECT_EQ(topics[1].message_count, 3);
  EXPECT_EQ(topics[2].message_count, 2);
  Collected c;
  StreamReport report;
  const Status st = ReadAll(**src, FixtureRequest(), &c, &report);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(c.imu.size(), 3u);
  ASSERT_EQ(c.scans.size(), 2u);
  ASSERT_EQ(c.images.size(), 2u);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_EQ(c.imu[k - 1].t_ns, 1700000000000000000 + 10000000LL * k);
    EXPECT_DOUBLE_EQ(c.imu[k - 1].omega_I.x(), 0.1 * k);
    EXPECT_DOUBLE_EQ(c.imu[k - 1].accel_I.z(), 9.81);
  }
  for (int k = 1; k <= 2; ++k) {
    const LidarScan& s = c.scans[k - 1];
    ASSERT_EQ(s.points.size(), 2u);
    EXPECT_EQ(s.points[0].p_L.x(), 1.0f + k);
    EXPECT_EQ(s.points[1].p_L.x(), 2.0f + k);
    EXPECT_EQ(s.points[1].dt_ns, 50000);
    EXPECT_EQ(s.points[1].ring, 1);
    EXPECT_EQ(s.frame_id, "lidar");
    EXPECT_EQ(c.images[k - 1].data[0], k);
    EXPECT_EQ(c.images[k - 1].width, 3u);
  }
  EXPECT_EQ(report.Find("/imu")->frame_id, "imu");
}

INSTANTIATE_TEST_SUITE_P(Layouts, FoxgloveFiles,
                         ::testing::Values("foxglove_zstd.mcap", "foxglove_none.mcap", "foxglove_unchunked.mcap"));

class McapRoundTrip : public ::testing::TestWithParam<BagCompression> {};

TEST_P(McapRoundTrip, ReadsBackWhatTheRos1BagHolds) {
  TestBagSpec spec;
  spec.compression = GetParam();  // MCAP: none, lz4, and zstd for bz2
  const std::string dir = TempDir("mcap");
  testing::WriteTestBag(dir + "/ros1.bag", spec);
  spec.format = RecordingFormat::kMcap;
  testing::WriteTestBag(dir + "/t.mcap", spec);
  auto a = OpenRecording(dir + "/ros1.bag");
  auto b = OpenRecording(dir + "/t.mcap");
  ASSERT_TRUE(a.ok() && b.ok()) << b.status().message();
  Collected ca, cb;
  ASSERT_TRUE(ReadAll(**a, DefaultRequest(), &ca).ok());
  const Status st = ReadAll(**b, DefaultRequest(), &cb);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(ca.order, cb.order);
  ASSERT_EQ(cb.scans.size(), 10u);
  for (size_t k = 0; k < ca.scans.size(); ++k) {
    ASSERT_EQ(ca.scans[k].points.size(), cb.scans[k].points.size());
    for (size_t i = 0; i < ca.scans[k].points.size(); ++i) ASSERT_EQ(ca.scans[k].points[i].p_L, cb.scans[k].points[i].p_L);
  }
  for (size_t j = 0; j < ca.images.size(); ++j) ASSERT_EQ(ca.images[j].data, cb.images[j].data);
  for (size_t i = 0; i < ca.imu.size(); ++i) ASSERT_EQ(ca.imu[i].omega_I, cb.imu[i].omega_I);
  // The time window.
  StreamRequest w = DefaultRequest();
  w.start_ns = kT0 + 300000000;
  w.end_ns = kT0 + 600000000;
  Collected cw;
  ASSERT_TRUE(ReadAll(**b, w, &cw).ok());
  EXPECT_EQ(cw.scans.size(), 4u);
}

INSTANTIATE_TEST_SUITE_P(Compression, McapRoundTrip,
                         ::testing::Values(BagCompression::kNone, BagCompression::kLz4, BagCompression::kBz2));

TEST(Mcap, RecognisedByContentAlsoInARosbag2Folder) {
  const std::string dir = TempDir("mcap_name");
  std::filesystem::copy_file(Fixture("foxglove_zstd.mcap"), dir + "/recording.bin");
  auto bare = OpenRecording(dir + "/recording.bin");
  ASSERT_TRUE(bare.ok()) << bare.status().message();
  EXPECT_EQ((*bare)->Topics().size(), 3u);
  std::filesystem::create_directories(dir + "/bag");
  std::filesystem::copy_file(Fixture("foxglove_zstd.mcap"), dir + "/bag/bag_0.mcap");
  std::ofstream(dir + "/bag/metadata.yaml") << "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n"
                                               "  relative_file_paths:\n    - bag_0.mcap\n";
  auto folder = OpenRecording(dir + "/bag");
  ASSERT_TRUE(folder.ok()) << folder.status().message();
  Collected c;
  ASSERT_TRUE(ReadAll(**folder, FixtureRequest(), &c).ok());
  EXPECT_EQ(c.imu.size(), 3u);
}

TEST(Mcap, DamagedFilesAreReadAsFarAsTheyGoOrRefusedWithTheByte) {
  const std::string dir = TempDir("mcap_bad");
  TestBagSpec spec;
  spec.format = RecordingFormat::kMcap;
  spec.mcap_chunk_bytes = 16 << 10;  // many chunks, as a long recording has
  const std::string path = dir + "/t.mcap";
  testing::WriteTestBag(path, spec);
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  auto write = [&](const std::string& name, const std::string& b) {
    std::ofstream(dir + "/" + name, std::ios::binary) << b;
    return dir + "/" + name;
  };
  // Cut short, as a recording that did not finish: no footer, no summary;
  // what is whole is read.
  {
    auto src = OpenRecording(write("cut.mcap", bytes.substr(0, bytes.size() * 6 / 10)));
    ASSERT_TRUE(src.ok()) << src.status().message();
    Collected c;
    ASSERT_TRUE(ReadAll(**src, DefaultRequest(), &c).ok());
    EXPECT_GT(c.imu.size(), 100u);
    EXPECT_LT(c.imu.size(), 400u);
    EXPECT_TRUE(std::is_sorted(c.order.begin(), c.order.end()));
  }
  // A byte of a chunk's records flipped: its CRC names it.
  {
    std::string b = bytes;
    const size_t chunk = b.find(std::string("\x06", 1), 8 + 9 + 8);
    ASSERT_NE(chunk, std::string::npos);
    b[chunk + 9 + 8 + 8 + 8 + 4 + 4 + 8 + 200] ^= 0x40;
    auto src = OpenRecording(write("flipped.mcap", b));
    ASSERT_TRUE(src.ok()) << src.status().message();
    Collected c;
    const Status st = ReadAll(**src, DefaultRequest(), &c);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("the chunk at byte " + std::to_string(chunk) + ": CRC mismatch"), std::string::npos)
        << st.message();
  }
  // A compressed chunk stating nearly 1 GiB uncompressed (mcap_fuzzer: a
  // 3 KB input made the reader allocate and zero 690 MB): refused, with
  // memory that follows the data, not the header. The peak check assumes no
  // earlier test in this process peaked 1 GiB above this one's start.
  for (const BagCompression compression : {BagCompression::kLz4, BagCompression::kBz2}) {  // lz4, zstd
    TestBagSpec zspec = spec;
    zspec.compression = compression;
    const std::string zpath = dir + "/z.mcap";
    testing::WriteTestBag(zpath, zspec);
    std::ifstream zin(zpath, std::ios::binary);
    std::string b((std::istreambuf_iterator<char>(zin)), std::istreambuf_iterator<char>());
    const size_t chunk = b.find(std::string("\x06", 1), 8 + 9 + 8);
    ASSERT_NE(chunk, std::string::npos);
    const uint64_t stated = (uint64_t{1} << 30) - 1;
    std::memcpy(&b[chunk + 9 + 8 + 8], &stated, 8);  // after the opcode, length, start and end times
    const double before_mb = testing::PeakRssMb();
    auto src = OpenRecording(write("stated.mcap", b));
    Status st = src.ok() ? Status::Ok() : src.status();
    if (src.ok()) {
      Collected c;
      st = ReadAll(**src, DefaultRequest(), &c);
    }
    const double grew_mb = testing::PeakRssMb() - before_mb;
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("the chunk at byte " + std::to_string(chunk)), std::string::npos) << st.message();
    EXPECT_NE(st.message().find(compression == BagCompression::kLz4
                                    ? "its header says 1073741823 bytes uncompressed, more than"
                                    : "bytes, its header says 1073741823"),
              std::string::npos)
        << st.message();
    EXPECT_LT(grew_mb, 256.0) << st.message();
  }
  // The summary's CRC broken: a warning and a scan, the same messages.
  {
    std::string b = bytes;
    b[b.size() - 8 - 4] ^= 0x01;  // the footer's summary_crc
    auto src = OpenRecording(write("summary.mcap", b));
    ASSERT_TRUE(src.ok()) << src.status().message();
    Collected c;
    ASSERT_TRUE(ReadAll(**src, DefaultRequest(), &c).ok());
    EXPECT_EQ(c.imu.size(), 400u);
    EXPECT_EQ(c.scans.size(), 10u);
  }
  // Not MCAP after all.
  auto none = OpenMcap(write("no.mcap", "\x89MCAP0\r\nshort"));
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no MCAP header record"), std::string::npos) << none.status().message();
}

}  // namespace
}  // namespace lvicalib
