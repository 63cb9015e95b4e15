// Kalibr's AprilGrid: the target YAML, the printed pattern against Kalibr's
// own codes, and the detector on simulated frames against the truth (whole,
// partial and too small a part of the grid).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "lvicalib/config/target_config.h"
#include "lvicalib/frontend/aprilgrid_pattern.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/sim/camera_renderer.h"
#include "lvicalib/sim/rig_motion.h"
#include "lvicalib/sim/scene.h"
#include "lvicalib/sim/sensors.h"
#include "lvicalib/sim/simulator.h"
#include "io/test_bags.h"

namespace lvicalib {
namespace {

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir("aprilgrid") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

BoardTarget Kalibr6x6() {
  auto t = LoadTargetConfig(WriteTemp("aprilgrid.yaml",
                                      "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\n"
                                      "tagSpacing: 0.3\n"));
  EXPECT_TRUE(t.ok()) << t.status().message();
  return *t;
}

TEST(AprilGrid, TargetYamlAndKalibrCornerNumbering) {
  const BoardTarget t = Kalibr6x6();
  EXPECT_TRUE(t.IsAprilGrid());
  EXPECT_EQ(t.NumTags(), 36);
  EXPECT_EQ(t.NumCorners(), 144);
  EXPECT_EQ(t.code_offset, 0);
  // Kalibr's GridCalibrationTargetAprilgrid: point (r, c) of the 12x12 grid.
  const double s = 0.088, pitch = 1.3 * 0.088;
  EXPECT_TRUE(t.CornerInBoard(0).isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(t.CornerInBoard(1).isApprox(Eigen::Vector3d(s, 0, 0)));
  EXPECT_TRUE(t.CornerInBoard(2).isApprox(Eigen::Vector3d(pitch, 0, 0)));
  EXPECT_TRUE(t.CornerInBoard(12).isApprox(Eigen::Vector3d(0, s, 0)));
  EXPECT_TRUE(t.CornerInBoard(143).isApprox(Eigen::Vector3d(5 * pitch + s, 5 * pitch + s, 0)));
  // Tag 7 (second row, second column): lower left, lower right, upper right, upper left.
  const auto c = t.TagCorners(7);
  EXPECT_EQ(c[0], 2 * 12 + 2);
  EXPECT_TRUE(t.CornerInBoard(c[0]).isApprox(Eigen::Vector3d(pitch, pitch, 0)));
  EXPECT_TRUE(t.CornerInBoard(c[1]).isApprox(Eigen::Vector3d(pitch + s, pitch, 0)));
  EXPECT_TRUE(t.CornerInBoard(c[2]).isApprox(Eigen::Vector3d(pitch + s, pitch + s, 0)));
  EXPECT_TRUE(t.CornerInBoard(c[3]).isApprox(Eigen::Vector3d(pitch, pitch + s, 0)));
  const auto e = t.PatternExtent();
  EXPECT_NEAR(e[0], -0.3 * s, 1e-12);
  EXPECT_NEAR(e[1], 6 * pitch, 1e-12);

  auto bad = LoadTargetConfig(WriteTemp("bad.yaml", "target_type: aprilgrid\ntagCols: 6\ntagRows: 6\n"
                                                    "tagSize: 0.088\ntagSpacing: 1.5\n"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("tagSpacing"), std::string::npos) << bad.status().message();
  auto offset = LoadTargetConfig(WriteTemp("off.yaml", "target_type: aprilgrid\ntagCols: 6\ntagRows: 6\n"
                                                       "tagSize: 0.088\ntagSpacing: 0.3\ncodeOffset: 560\n"));
  ASSERT_FALSE(offset.ok());
  EXPECT_NE(offset.status().message().find("codeOffset"), std::string::npos) << offset.status().message();
  auto missing = LoadTargetConfig(WriteTemp("m.yaml", "target_type: aprilgrid\ntagCols: 6\n"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("missing key 'tagRows'"), std::string::npos);
}

// The pattern drawn from libapriltag's tag36h11 must be the one Kalibr
// prints: its createTargetPDF.py draws code bit 6 i + j black when clear,
// turned by 180 degrees, so the cell at row r, column c from the top left
// of the data is black iff bit 35 - (6 r + c) is 0. Kalibr's (ethz
// AprilTags') first three tag36h11 codes:
TEST(AprilGrid, PatternIsKalibrsPrint) {
  const uint64_t kalibr[] = {0xd5d628584ull, 0xd97f18b49ull, 0xdd280910eull};
  for (int id = 0; id < 3; ++id) {
    const std::vector<bool> cells = KalibrTag36h11Cells(id);
    ASSERT_EQ(cells.size(), 100u);
    for (int r = 0; r < 10; ++r) {
      for (int c = 0; c < 10; ++c) {
        const bool border = r < 2 || r > 7 || c < 2 || c > 7;
        const bool black = border || !((kalibr[id] >> (35 - (6 * (r - 2) + (c - 2)))) & 1u);
        EXPECT_EQ(cells[r * 10 + c], black) << "tag " << id << " cell " << r << "," << c;
      }
    }
  }
}

struct GridRun {
  int frames = 0, detected = 0;
  int64_t corners = 0;
  double corner_sq = 0, pose_t = 0, pose_r = 0, ms = 0;
  double tags = 0;
  int64_t visible = 0, found = 0;  ///< tags wholly in view, and those found
  int eligible = 0;                ///< frames with 4 tags or more wholly in view
};

// `mask`: keep only the part of the image with u < mask * width (the rest
// flat grey), a board partly out of view.
GridRun Measure(const std::string& scenario, int step, double mask = 1.0) {
  auto s = sim::LoadScenario(kConfigs + scenario + ".yaml");
  EXPECT_TRUE(s.ok()) << s.status().message();
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  BoardTarget t;
  t.type = TargetType::kAprilGrid;
  t.tag_cols = s->board.tag_cols;
  t.tag_rows = s->board.tag_rows;
  t.tag_size_m = s->board.tag_size_m;
  t.tag_spacing = s->board.tag_spacing;
  t.cols = 2 * t.tag_cols;
  t.rows = 2 * t.tag_rows;
  CameraConfig cam;
  cam.intrinsics = s->camera.intrinsics;
  auto fe = CameraFrontend::Create(cam, t, CameraFrontendOptions{});
  EXPECT_TRUE(fe.ok()) << fe.status().message();
  GridRun a;
  for (int j = 0; j < tl.images; j += step) {
    const Pose T_W_C = motion.At(tl.ImageTime(j)).T_W_I * s->T_I_C();
    const Pose T_C_B = T_W_C.Inverse() * scene.T_W_B();
    Image img = renderer.Render(T_W_C, sim::FrameSeed(s->seed, 2, j));
    const int cut = static_cast<int>(mask * img.width);
    for (int v = 0; v < img.height; ++v) {
      for (int u = cut; u < img.width; ++u) img.data[static_cast<size_t>(v) * img.width + u] = 128;
    }
    ++a.frames;
    int visible = 0;
    for (int k = 0; k < t.NumTags(); ++k) {
      bool in = true;
      for (int id : t.TagCorners(k)) {
        Eigen::Vector2d uv;
        in = in && fe->camera().Project(T_C_B * t.CornerInBoard(id), &uv) && uv.x() > 2 && uv.y() > 2 &&
             uv.x() < cut - 2 && uv.y() < img.height - 2;
      }
      visible += in;
    }
    a.eligible += visible >= 4;
    const auto t0 = std::chrono::steady_clock::now();
    const CameraFrame f = fe->ProcessFrame(testing::Mono8Message(img, "/cam", j));
    a.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (f.verdict != FrameVerdict::kAccepted) continue;
    ++a.detected;
    a.tags += f.corners_px.size() / 4.0;
    a.visible += visible;
    for (size_t i = 0; i < f.corner_ids.size(); ++i) a.found += (f.corner_ids[i] % 2 == 0 && (f.corner_ids[i] / t.cols) % 2 == 0);
    EXPECT_EQ(f.corner_ids.size(), f.corners_px.size());
    for (size_t i = 0; i < f.corners_px.size(); ++i) {
      Eigen::Vector2d uv;
      fe->camera().Project(T_C_B * t.CornerInBoard(f.corner_ids[i]), &uv);
      a.corner_sq += (f.corners_px[i] - uv).squaredNorm();
      ++a.corners;
      EXPECT_LT(f.corners_px[i].x(), cut + 1.0);
    }
    a.pose_t += (f.board.T_C_B.t - T_C_B.t).norm();
    a.pose_r += AngleBetween(f.board.T_C_B.q, T_C_B.q) * 180 / M_PI;
  }
  std::printf("%-16s mask %.2f frames %3d (%3d with 4 tags in view) detected %3d tags %.1f (%.1f %% of those in view)  corner RMS %.4f px  pose %.3f mm %.4f deg  "
              "%.1f ms/frame\n",
              scenario.c_str(), mask, a.frames, a.eligible, a.detected, a.tags / std::max(1, a.detected),
              100.0 * a.found / std::max<int64_t>(1, a.visible),
              std::sqrt(a.corner_sq / std::max<int64_t>(1, a.corners)), 1e3 * a.pose_t / std::max(1, a.detected),
              a.pose_r / std::max(1, a.detected), a.ms / a.frames);
  return a;
}

// The aim: corners within 0.1 px RMS on simulated frames; the pose
// bounds are the checkerboard's on the same scenarios (camera_frontend_test).
// Every frame with 4 tags in view counts, and 97 % of the tags in view are
// found (measured: 100 % on both).
TEST(AprilGrid, SimulatedFramesAgainstTheTruth) {
  for (const char* scenario : {"aprilgrid", "short_aprilgrid"}) {
    const GridRun a = Measure(scenario, std::string(scenario) == "aprilgrid" ? 120 : 20);
    ASSERT_GT(a.detected, 0);
    EXPECT_EQ(a.detected, a.eligible) << scenario;
    EXPECT_GE(static_cast<double>(a.found) / a.visible, 0.97) << scenario;
    EXPECT_LE(std::sqrt(a.corner_sq / a.corners), 0.1) << scenario;
    EXPECT_LE(a.pose_t / a.detected, 1e-3) << scenario;
    EXPECT_LE(a.pose_r / a.detected, 0.1) << scenario;
  }
}

// Partial views are first-class: with the right part of the image blanked,
// every frame that keeps 4 tags in view is detected, with the tags left (by
// their own ids, as accurately); with none of the grid in view, none.
TEST(AprilGrid, PartialViews) {
  const GridRun whole = Measure("aprilgrid", 240);
  const GridRun half = Measure("aprilgrid", 240, 0.5);
  ASSERT_GT(half.eligible, 0);
  EXPECT_EQ(half.detected, half.eligible);
  EXPECT_GE(static_cast<double>(half.found) / half.visible, 0.97);
  EXPECT_LT(half.tags, 0.8 * whole.tags);
  EXPECT_LE(std::sqrt(half.corner_sq / half.corners), 0.1);
  const GridRun none = Measure("aprilgrid", 240, 0.0);
  EXPECT_EQ(none.detected, 0);
}

}  // namespace
}  // namespace lvicalib
