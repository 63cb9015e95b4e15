#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/io/pointcloud_encoder.h"
#include "lvicalib/time.h"

namespace lvicalib {
namespace {

constexpr int64_t kStamp = 1700000000123456789;

/// An organized 16 x 64 scan with every 7th cell empty; times along columns.
LidarScan MakeScan(uint32_t rings = 16, uint32_t cols = 64) {
  LidarScan scan;
  scan.stamp_ns = kStamp;
  scan.width = cols;
  scan.height = rings;
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  for (uint32_t r = 0; r < rings; ++r) {
    for (uint32_t c = 0; c < cols; ++c) {
      if ((r * cols + c) % 7 == 3) continue;  // no return
      LidarPoint p;
      p.p_L = Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.1f);
      p.intensity = static_cast<float>((r * 31 + c) % 255);
      p.ring = static_cast<uint16_t>(r);
      p.column = static_cast<uint16_t>(c);
      p.dt_ns = static_cast<int32_t>(c * 1562500);  // 100 ms over 64 columns
      scan.points.push_back(p);
    }
  }
  return scan;
}

void ExpectSamePoints(const LidarScan& expected, const LidarScan& got, int64_t time_tol_ns,
                      bool check_column) {
  ASSERT_EQ(expected.points.size(), got.points.size());
  for (size_t i = 0; i < expected.points.size(); ++i) {
    const auto& a = expected.points[i];
    const auto& b = got.points[i];
    ASSERT_EQ(a.p_L, b.p_L) << i;
    ASSERT_EQ(a.intensity, b.intensity) << i;
    ASSERT_EQ(a.ring, b.ring) << i;
    if (check_column) ASSERT_EQ(a.column, b.column) << i;
    ASSERT_LE(std::abs(static_cast<int64_t>(a.dt_ns) - b.dt_ns), time_tol_ns) << i;
  }
}

struct LayoutCase {
  LidarDriverLayout driver;
  const char* time_field;
  int64_t time_tol_ns;
};

class DriverLayoutTest : public ::testing::TestWithParam<std::tuple<LayoutCase, bool, bool>> {};

TEST_P(DriverLayoutTest, RoundTripsWithAutoDetectedTime) {
  const auto [c, organized, big_endian] = GetParam();
  const LidarScan scan = MakeScan();
  auto raw = EncodeCloud(c.driver, scan, organized, big_endian);
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  auto decoder = PointCloudDecoder::Create(raw->layout, TimeFieldSpec{});
  ASSERT_TRUE(decoder.ok()) << decoder.status().message();
  EXPECT_EQ(decoder->time_spec().name, c.time_field);
  LidarScan out;
  ASSERT_TRUE(decoder
                  ->Decode(raw->data.data(), raw->data.size(), raw->layout.width,
                           raw->layout.height, raw->layout.row_step, kStamp, &out)
                  .ok());
  EXPECT_EQ(out.stamp_ns, kStamp);
  ExpectSamePoints(scan, out, c.time_tol_ns, organized);
  if (organized) {
    EXPECT_EQ(out.dropped.zero_range, static_cast<int64_t>(16 * 64 - scan.points.size()));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Drivers, DriverLayoutTest,
    ::testing::Combine(
        ::testing::Values(LayoutCase{LidarDriverLayout::kOuster, "t", 0},
                          // float32 seconds: 100 ms has an ulp of 7.5 ns.
                          LayoutCase{LidarDriverLayout::kVelodyne, "time", 8},
                          // float64 absolute seconds near 1.7e9 s: ulp 238 ns.
                          LayoutCase{LidarDriverLayout::kHesai, "timestamp", 240},
                          LayoutCase{LidarDriverLayout::kLivox, "offset_time", 0}),
        ::testing::Bool(), ::testing::Bool()));

TEST(PointCloudDecoder, AnyFieldOrderAndPointStep) {
  // z, time, x, padding, y, ring as a hand-written layout with point_step 40.
  CloudLayout layout;
  layout.width = 3;
  layout.height = 1;
  layout.point_step = 40;
  layout.row_step = 3 * 40 + 8;  // row padding
  layout.fields = {{"z", 0, 8, 1}, {"t", 8, 6, 1}, {"x", 16, 7, 1}, {"y", 28, 7, 1},
                   {"ring", 36, 2, 1}};
  std::vector<uint8_t> data(layout.row_step, 0);
  for (int i = 0; i < 3; ++i) {
    uint8_t* p = data.data() + i * 40;
    const double z = 0.5 + i;
    const uint32_t t = 1000u * (i + 1);
    const float x = 1.0f + i, y = -2.0f - i;
    const uint8_t ring = static_cast<uint8_t>(5 + i);
    std::memcpy(p + 0, &z, 8);
    std::memcpy(p + 8, &t, 4);
    std::memcpy(p + 16, &x, 4);
    std::memcpy(p + 28, &y, 4);
    std::memcpy(p + 36, &ring, 1);
  }
  auto scan = DecodeCloud(RawCloud{layout, data}, TimeFieldSpec{}, kStamp);
  ASSERT_TRUE(scan.ok()) << scan.status().message();
  ASSERT_EQ(scan->points.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(scan->points[i].p_L, Eigen::Vector3f(1.0f + i, -2.0f - i, 0.5f + i));
    EXPECT_EQ(scan->points[i].dt_ns, 1000 * (i + 1));
    EXPECT_EQ(scan->points[i].ring, 5 + i);
  }
}

TEST(PointCloudDecoder, ConfiguredTimeFieldAndUnits) {
  LidarScan scan = MakeScan(4, 8);
  auto raw = EncodeCloud(LidarDriverLayout::kVelodyne, scan, false);
  ASSERT_TRUE(raw.ok());
  // Rename 'time' so nothing is auto-detected, then configure it.
  for (auto& f : raw->layout.fields)
    if (f.name == "time") f.name = "point_time";
  auto missing = PointCloudDecoder::Create(raw->layout, TimeFieldSpec{});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no per-point time field"), std::string::npos);
  EXPECT_NE(missing.status().message().find("point_time (float32)"), std::string::npos)
      << missing.status().message();
  auto wrong = PointCloudDecoder::Create(raw->layout, TimeFieldSpec{"stamp", TimeUnit::kSeconds,
                                                                    TimeReference::kRelativeToStamp});
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("'stamp' is not in the cloud"), std::string::npos);
  auto ok = DecodeCloud(*raw, TimeFieldSpec{"point_time", TimeUnit::kSeconds,
                                            TimeReference::kRelativeToStamp},
                        kStamp);
  ASSERT_TRUE(ok.ok());
  ExpectSamePoints(scan, *ok, 8, false);
  // The same values read as milliseconds are 1000x smaller.
  auto ms = DecodeCloud(*raw, TimeFieldSpec{"point_time", TimeUnit::kMilliseconds,
                                            TimeReference::kRelativeToStamp},
                        kStamp);
  ASSERT_TRUE(ms.ok());
  EXPECT_NEAR(ms->points.back().dt_ns, scan.points.back().dt_ns / 1000.0, 1.0);
}

TEST(PointCloudDecoder, DropsNanZeroAndOutOfScanTimes) {
  LidarScan scan = MakeScan(2, 8);
  scan.points[0].p_L.x() = std::numeric_limits<float>::quiet_NaN();
  scan.points[1].p_L = Eigen::Vector3f::Zero();
  scan.points[2].p_L.z() = std::numeric_limits<float>::infinity();
  scan.points[3].dt_ns = 1500000000;  // 1.5 s after the stamp
  auto raw = EncodeCloud(LidarDriverLayout::kOuster, scan, false);
  ASSERT_TRUE(raw.ok());
  auto out = DecodeCloud(*raw, TimeFieldSpec{}, kStamp);
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->dropped.non_finite, 2);
  EXPECT_EQ(out->dropped.zero_range, 1);
  EXPECT_EQ(out->dropped.time_out_of_scan, 1);
  EXPECT_EQ(out->points.size(), scan.points.size() - 4);
}

TEST(PointCloudDecoder, AbsoluteTimesOfAnotherClockAreDroppedNotSilentlyKept) {
  // Hesai absolute times but the stamp is 100 s off: every point is out of scan.
  LidarScan scan = MakeScan(2, 8);
  auto raw = EncodeCloud(LidarDriverLayout::kHesai, scan, false);
  ASSERT_TRUE(raw.ok());
  auto out = DecodeCloud(*raw, TimeFieldSpec{}, kStamp + 100 * kNsPerSecond);
  ASSERT_TRUE(out.ok());
  EXPECT_TRUE(out->points.empty());
  EXPECT_EQ(out->dropped.time_out_of_scan, static_cast<int64_t>(scan.points.size()));
}

TEST(PointCloudDecoder, BadLayoutsAreRefusedWithTheirReason) {
  LidarScan scan = MakeScan(2, 4);
  auto raw = EncodeCloud(LidarDriverLayout::kOuster, scan, false);
  ASSERT_TRUE(raw.ok());
  {
    CloudLayout l = raw->layout;
    l.fields.erase(l.fields.begin() + 1);  // no y
    auto d = PointCloudDecoder::Create(l, TimeFieldSpec{});
    ASSERT_FALSE(d.ok());
    EXPECT_NE(d.status().message().find("no 'y' field"), std::string::npos);
  }
  {
    CloudLayout l = raw->layout;
    l.fields[0].offset = 46;  // x past point_step
    auto d = PointCloudDecoder::Create(l, TimeFieldSpec{});
    ASSERT_FALSE(d.ok());
    EXPECT_NE(d.status().message().find("runs past point_step"), std::string::npos);
  }
  {
    CloudLayout l = raw->layout;
    l.fields[0].datatype = 4;  // x as uint16
    auto d = PointCloudDecoder::Create(l, TimeFieldSpec{});
    ASSERT_FALSE(d.ok());
    EXPECT_NE(d.status().message().find("should be float32 or float64"), std::string::npos);
  }
  {
    // The outside probe: a second 'x' and fields sharing bytes were decoded
    // silently from whichever came first.
    CloudLayout l = raw->layout;
    l.fields.push_back(l.fields[0]);
    l.fields.back().offset = 12;
    l.point_step += 4;
    auto d = PointCloudDecoder::Create(l, TimeFieldSpec{});
    ASSERT_FALSE(d.ok());
    EXPECT_NE(d.status().message().find("field 'x' is listed twice"), std::string::npos)
        << d.status().message();
    CloudLayout o = raw->layout;
    o.fields[1].offset = 2;  // y inside x
    auto e = PointCloudDecoder::Create(o, TimeFieldSpec{});
    ASSERT_FALSE(e.ok());
    EXPECT_NE(e.status().message().find("fields 'x' (bytes 0-3) and 'y' (bytes 2-5) overlap"),
              std::string::npos)
        << e.status().message();
  }
  {
    auto d = PointCloudDecoder::Create(raw->layout, TimeFieldSpec{});
    ASSERT_TRUE(d.ok());
    LidarScan out;
    const Status st = d->Decode(raw->data.data(), raw->data.size() - 1, raw->layout.width,
                                raw->layout.height, raw->layout.row_step, kStamp, &out);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("data holds"), std::string::npos) << st.message();
  }
}

TEST(PointCloudDecoder, OrganizedCloudWithoutRingUsesTheRow) {
  LidarScan scan = MakeScan(4, 8);
  auto raw = EncodeCloud(LidarDriverLayout::kOuster, scan, true);
  ASSERT_TRUE(raw.ok());
  for (auto& f : raw->layout.fields)
    if (f.name == "ring") f.name = "beam";
  auto out = DecodeCloud(*raw, TimeFieldSpec{}, kStamp);
  ASSERT_TRUE(out.ok());
  ExpectSamePoints(scan, *out, 0, true);
}

}  // namespace
}  // namespace lvicalib
