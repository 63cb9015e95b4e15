#include "lvicalib/io/sweep_store.h"

#include <gtest/gtest.h>

#include "test_bags.h"

namespace lvicalib {
namespace {

using testing::TempDir;
using testing::TestBagSpec;
using testing::WriteTestBag;

std::vector<LidarScan> ReadScans(SensorSource& s, int64_t end_ns = INT64_MAX, StreamReport* report = nullptr,
                                 int64_t start_ns = INT64_MIN) {
  StreamRequest req;
  req.lidar_topic = "/os_cloud_node/points";
  req.end_ns = end_ns;
  req.start_ns = start_ns;
  StreamHandlers h;
  std::vector<LidarScan> out;
  h.on_scan = [&](LidarScan&& scan) { out.push_back(std::move(scan)); };
  EXPECT_TRUE(s.Read(req, h, report).ok());
  return out;
}

/// A 12-sweep bag of `layout` (Ouster organized, Velodyne not), opened.
std::unique_ptr<SensorSource> TwelveSweepBag(const std::string& name, LidarDriverLayout layout) {
  const std::string path = TempDir("sweep_store") + "/" + name;
  TestBagSpec spec;
  spec.scans = 12;
  spec.lidar = layout;
  spec.organized = layout == LidarDriverLayout::kOuster;
  WriteTestBag(path, spec);
  auto bag = OpenBag(path);
  EXPECT_TRUE(bag.ok()) << bag.status().message();
  return bag.ok() ? std::move(bag).value() : nullptr;
}

void ExpectSameScans(const std::vector<LidarScan>& a, const std::vector<LidarScan>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].stamp_ns, b[k].stamp_ns);
    EXPECT_EQ(a[k].frame_id, b[k].frame_id);
    EXPECT_EQ(a[k].width, b[k].width);
    EXPECT_EQ(a[k].height, b[k].height);
    EXPECT_EQ(a[k].dropped.Total(), b[k].dropped.Total());
    EXPECT_EQ(a[k].dropped.zero_range, b[k].dropped.zero_range);
    ASSERT_EQ(a[k].points.size(), b[k].points.size());
    for (size_t i = 0; i < a[k].points.size(); ++i) {
      // Bit for bit what the estimation reads: position, time and ring.
      ASSERT_EQ(a[k].points[i].p_L, b[k].points[i].p_L) << "sweep " << k << " point " << i;
      ASSERT_EQ(a[k].points[i].dt_ns, b[k].points[i].dt_ns);
      ASSERT_EQ(a[k].points[i].ring, b[k].points[i].ring);
    }
  }
}

TEST(SweepStore, ServesTheSameSweepsAsTheRecordingFromMemory) {
  for (const auto layout : {LidarDriverLayout::kOuster, LidarDriverLayout::kVelodyne}) {
    auto bag = TwelveSweepBag("a.bag", layout);
    ASSERT_NE(bag, nullptr);
    const std::vector<LidarScan> direct = ReadScans(*bag);
    ASSERT_EQ(direct.size(), 12u);

    auto store = SweepStoreSource::Load(bag.get(), "/os_cloud_node/points", TimeFieldSpec{}, SweepStoreOptions{});
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE((*store)->held()) << (*store)->Describe();
    EXPECT_EQ((*store)->sweeps(), 12);
    EXPECT_GT((*store)->bytes(), 0);
    // Twice: a pass does not consume the store.
    for (int pass = 0; pass < 2; ++pass) {
      StreamReport report;
      ExpectSameScans(direct, ReadScans(**store, INT64_MAX, &report));
      const TopicReadStats* t = report.Find("/os_cloud_node/points");
      ASSERT_NE(t, nullptr);
      EXPECT_EQ(t->delivered, 12);
      EXPECT_FALSE(report.lidar_time_used.IsAuto());
    }
    // The request's end is honoured as the reader honours it.
    const int64_t end = direct[4].stamp_ns;
    StreamReport report;
    ExpectSameScans(ReadScans(*bag, end), ReadScans(**store, end, &report));
    EXPECT_EQ(report.Find("/os_cloud_node/points")->delivered, 5);
  }
}

TEST(SweepStore, OtherReadsGoToTheRecording) {
  const std::string path = TempDir("sweep_store") + "/b.bag";
  WriteTestBag(path, TestBagSpec{});
  auto bag = OpenBag(path);
  ASSERT_TRUE(bag.ok());
  auto store = SweepStoreSource::Load(bag->get(), "/os_cloud_node/points", TimeFieldSpec{}, SweepStoreOptions{});
  ASSERT_TRUE(store.ok());
  EXPECT_EQ((*store)->path(), path);
  EXPECT_EQ((*store)->Topics().size(), (*bag)->Topics().size());
  // The IMU with the LiDAR: not the held request, so read from the bag.
  StreamRequest req;
  req.imu_topic = "/imu";
  req.lidar_topic = "/os_cloud_node/points";
  int imu = 0, scans = 0;
  StreamHandlers h;
  h.on_imu = [&](const ImuSample&) { ++imu; };
  h.on_scan = [&](LidarScan&&) { ++scans; };
  ASSERT_TRUE((*store)->Read(req, h, nullptr).ok());
  EXPECT_EQ(imu, 400);
  EXPECT_EQ(scans, 10);
  // Another time field than the held one is read from the bag, with its error.
  StreamRequest other;
  other.lidar_topic = "/os_cloud_node/points";
  other.lidar_time.name = "no_such_field";
  const Status st = (*store)->Read(other, h, nullptr);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("no_such_field"), std::string::npos) << st.message();
}

TEST(SweepStore, ARecordingThatDoesNotFitIsReadFromTheFileAtEveryPass) {
  const std::string path = TempDir("sweep_store") + "/c.bag";
  WriteTestBag(path, TestBagSpec{});
  auto bag = OpenBag(path);
  ASSERT_TRUE(bag.ok());
  const std::vector<LidarScan> direct = ReadScans(**bag);
  SweepStoreOptions small;
  small.max_bytes = 4096;  // less than one 16 x 32 sweep times ten
  auto store = SweepStoreSource::Load(bag->get(), "/os_cloud_node/points", TimeFieldSpec{}, small);
  ASSERT_TRUE(store.ok());
  EXPECT_FALSE((*store)->held());
  EXPECT_EQ((*store)->sweeps(), 0);
  EXPECT_NE((*store)->Describe().find("do not all fit"), std::string::npos) << (*store)->Describe();
  ExpectSameScans(direct, ReadScans(**store));
  SweepStoreOptions off;
  off.max_bytes = 0;
  auto none = SweepStoreSource::Load(bag->get(), "/os_cloud_node/points", TimeFieldSpec{}, off);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE((*none)->held());
  ExpectSameScans(direct, ReadScans(**none));
}

TEST(SweepStore, ATopicLargerThanTheStoreIsHeldInPartAndReadOnFromTheFile) {
  for (const auto layout : {LidarDriverLayout::kOuster, LidarDriverLayout::kVelodyne}) {
    auto bag = TwelveSweepBag("partial.bag", layout);
    ASSERT_NE(bag, nullptr);
    const std::vector<LidarScan> direct = ReadScans(*bag);
    ASSERT_EQ(direct.size(), 12u);
    auto whole = SweepStoreSource::Load(bag.get(), "/os_cloud_node/points", TimeFieldSpec{}, SweepStoreOptions{});
    ASSERT_TRUE(whole.ok());
    ASSERT_TRUE((*whole)->complete());
    // Room for 5 of the 12 sweeps.
    SweepStoreOptions five;
    five.max_bytes = (*whole)->bytes() * 5 / 12 + 1;
    auto store = SweepStoreSource::Load(bag.get(), "/os_cloud_node/points", TimeFieldSpec{}, five);
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE((*store)->held());
    EXPECT_FALSE((*store)->complete());
    EXPECT_EQ((*store)->sweeps(), 5);
    EXPECT_LE((*store)->bytes(), five.max_bytes);
    EXPECT_NE((*store)->Describe().find("the first 5 of 12 sweeps in memory"), std::string::npos)
        << (*store)->Describe();
    for (int pass = 0; pass < 2; ++pass) {
      StreamReport report;
      ExpectSameScans(direct, ReadScans(**store, INT64_MAX, &report));
      EXPECT_EQ(report.Find("/os_cloud_node/points")->delivered, 12);
    }
    // Ends inside the held part, at its last sweep and past it; starts past it.
    for (const int last : {2, 4, 5, 8}) {
      const int64_t end = direct[last].stamp_ns;
      StreamReport report;
      ExpectSameScans(ReadScans(*bag, end), ReadScans(**store, end, &report));
      EXPECT_EQ(report.Find("/os_cloud_node/points")->delivered, last + 1);
    }
    const std::vector<LidarScan> late = ReadScans(*bag, INT64_MAX, nullptr, direct[7].stamp_ns);
    EXPECT_EQ(late.size(), 5u);
    ExpectSameScans(late, ReadScans(**store, INT64_MAX, nullptr, direct[7].stamp_ns));
  }
}

TEST(SweepStore, AStructuralErrorOfTheRecordingIsReturnedAsTheReaderGivesIt) {
  const std::string path = TempDir("sweep_store") + "/d.bag";
  WriteTestBag(path, TestBagSpec{});
  auto bag = OpenBag(path);
  ASSERT_TRUE(bag.ok());
  auto store = SweepStoreSource::Load(bag->get(), "/no/such/topic", TimeFieldSpec{}, SweepStoreOptions{});
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("/no/such/topic"), std::string::npos) << store.status().message();
}

}  // namespace
}  // namespace lvicalib
