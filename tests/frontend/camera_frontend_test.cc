// The camera front-end on simulated frames (against the truth), on real
// images from tests/data/real, and on bad frames.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "io/test_bags.h"
#include "lvicalib/frontend/board_order.h"
#include "lvicalib/frontend/camera_frontend.h"
#include "lvicalib/io/bag_writer.h"
#include "lvicalib/io/image_decode.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/sim/camera_renderer.h"
#include "lvicalib/sim/sensors.h"
#include "lvicalib/sim/simulator.h"

namespace lvicalib {
namespace {

const std::string kConfigs = std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/";
const std::string kReal = std::string(LVICALIB_TEST_DATA_DIR) + "/real/";

BoardTarget TargetOf(const sim::Scenario& s) {
  BoardTarget t;
  t.cols = s.board.cols;
  t.rows = s.board.rows;
  t.col_spacing_m = t.row_spacing_m = s.board.spacing_m;
  t.path = "sim";
  return t;
}

CameraConfig CameraOf(const sim::Scenario& s) {
  CameraConfig c;
  c.name = "cam0";
  c.rostopic = s.camera.topic;
  c.intrinsics = s.camera.intrinsics;
  return c;
}

ImageMessage AsMessage(const Image& img, int64_t stamp) { return testing::Mono8Message(img, "/cam", stamp); }

struct Accuracy {
  int frames = 0, detected = 0;
  double corner_sq = 0;
  int64_t corners = 0;
  double pose_t = 0, pose_r = 0;
  double ms = 0;
};

Accuracy Measure(const std::string& scenario, CornerMethod method, int step) {
  auto s = sim::LoadScenario(kConfigs + scenario + ".yaml");
  EXPECT_TRUE(s.ok());
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  CameraFrontendOptions o;
  o.detector.method = method;
  auto fe = CameraFrontend::Create(CameraOf(*s), TargetOf(*s), o);
  EXPECT_TRUE(fe.ok()) << fe.status().message();
  Accuracy a;
  for (int j = 0; j < tl.images; j += step) {
    const Pose T_W_C = motion.At(tl.ImageTime(j)).T_W_I * s->T_I_C();
    const Pose T_C_B = T_W_C.Inverse() * scene.T_W_B();
    const Image img = renderer.Render(T_W_C, sim::FrameSeed(s->seed, 2, j));
    ++a.frames;
    const auto t0 = std::chrono::steady_clock::now();
    const CameraFrame f = fe->ProcessFrame(AsMessage(img, j));
    a.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (f.verdict != FrameVerdict::kAccepted) continue;
    ++a.detected;
    for (size_t i = 0; i < f.corners_px.size(); ++i) {
      Eigen::Vector2d uv;
      fe->camera().Project(T_C_B * fe->target().CornerInBoard(static_cast<int>(i)), &uv);
      a.corner_sq += (f.corners_px[i] - uv).squaredNorm();
      ++a.corners;
    }
    a.pose_t += (f.board.T_C_B.t - T_C_B.t).norm();
    a.pose_r += AngleBetween(f.board.T_C_B.q, T_C_B.q) * 180 / M_PI;
  }
  std::printf("%-12s %-8s frames %3d detected %3d  corner RMS %.4f px  pose %.3f mm %.4f deg  %.1f ms/frame\n",
              scenario.c_str(), method == CornerMethod::kClassic ? "classic" : "SB", a.frames,
              a.detected, std::sqrt(a.corner_sq / std::max<int64_t>(1, a.corners)),
              1e3 * a.pose_t / std::max(1, a.detected), a.pose_r / std::max(1, a.detected),
              a.ms / a.frames);
  return a;
}

// Both OpenCV detectors, measured on the same frames (printed). Classic +
// cornerSubPix is the default: as accurate as SB here (0.03 px on the default
// suite) at 50x less time. Bounds: the aims on the default suite (board
// at ~2.8 m, 1600x1200); the 640x480 VLP-16 variant has 2.4x fewer pixels per
// metre, so its rotation bound is twice as wide.
TEST(CameraFrontend, SimulatedFramesAgainstTheTruthBothMethods) {
  struct Case {
    std::string scenario;
    CornerMethod method;
    double corner_px, pose_m, pose_deg;
  };
  const Case cases[] = {
      {"paper_suite", CornerMethod::kClassic, 0.1, 1e-3, 0.05},
      {"vlp16", CornerMethod::kClassic, 0.1, 1e-3, 0.1},
      {"paper_suite", CornerMethod::kSectorBased, 0.1, 1e-3, 0.05},
      {"vlp16", CornerMethod::kSectorBased, 0.2, 2e-3, 0.2},
  };
  for (const Case& c : cases) {
    const int step = (c.scenario == "paper_suite" ? 120 : 60) * (c.method == CornerMethod::kSectorBased ? 2 : 1);
    const Accuracy a = Measure(c.scenario, c.method, step);
    ASSERT_GT(a.detected, 0);
    EXPECT_GE(static_cast<double>(a.detected) / a.frames, 0.8) << c.scenario;
    EXPECT_LE(std::sqrt(a.corner_sq / a.corners), c.corner_px) << c.scenario;
    EXPECT_LE(a.pose_t / a.detected, c.pose_m) << c.scenario;
    EXPECT_LE(a.pose_r / a.detected, c.pose_deg) << c.scenario;
  }
}

// A board far away in a large frame (random rig 11 of the study, where 4 of
// 690 frames were found): 2448 x 2048 px over 94 degrees, the default
// suite's 11 x 8 board of 80 mm squares at 4.2 m, tilted 15 degrees and
// rolled in the image: 22 px squares, 9 px on the detector's 1000 px copy.
// The classic detector retries such a frame at full size.
TEST(CameraFrontend, ASmallBoardInALargeFrameIsFound) {
  auto s = sim::LoadScenario(kConfigs + "paper_suite.yaml");
  ASSERT_TRUE(s.ok());
  s->camera.intrinsics = PinholeIntrinsics{1141, 1141, 1224, 1024, DistortionModel::kNone, {0, 0, 0, 0}, 0, 2448, 2048};
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  auto fe = CameraFrontend::Create(CameraOf(*s), TargetOf(*s), CameraFrontendOptions{});
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  const Vec3 centre_B(0.5 * (s->board.cols - 1) * s->board.spacing_m, 0.5 * (s->board.rows - 1) * s->board.spacing_m, 0);
  int found = 0, tried = 0;
  for (const double roll_deg : {0.0, 15.0, 30.0, 45.0, 60.0, 75.0}) {
    // The camera looks along z_B at the board's centre (z_B points away from it).
    const Quat q_B_C = ExpQuat<double>(Vec3(15.0 * M_PI / 180, 0, 0)) * ExpQuat<double>(Vec3(0, 0, roll_deg * M_PI / 180));
    const Pose T_B_C(q_B_C, centre_B - 4.2 * (q_B_C * Vec3::UnitZ()));
    const Pose T_W_C = scene.T_W_B() * T_B_C;
    const CameraFrame f = fe->ProcessFrame(AsMessage(renderer.Render(T_W_C, sim::FrameSeed(s->seed, 2, tried)), tried));
    ++tried;
    if (f.verdict != FrameVerdict::kAccepted) continue;
    ++found;
    double sq = 0;
    for (size_t i = 0; i < f.corners_px.size(); ++i) {
      Eigen::Vector2d uv;
      fe->camera().Project(T_B_C.Inverse() * fe->target().CornerInBoard(static_cast<int>(i)), &uv);
      sq += (f.corners_px[i] - uv).squaredNorm();
    }
    EXPECT_LT(std::sqrt(sq / f.corners_px.size()), 0.1) << "roll " << roll_deg << " deg";
  }
  std::printf("small board in a 2448 x 2048 frame: %d of %d found\n", found, tried);
  EXPECT_EQ(found, tried);
}

ImageMessage FileMessage(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path << " is missing";
  ImageMessage m;
  m.topic = path;
  m.compressed = true;
  m.encoding = path.substr(path.size() - 3) == "png" ? "png" : "jpeg";
  m.data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return m;
}

Pose FromRvecTvec(const double* r, const double* t) {
  const Vec3 w(r[0], r[1], r[2]);
  return Pose(ExpQuat<double>(w), Vec3(t[0], t[1], t[2]));
}

TEST(CameraFrontend, RealOpenCvStereoBoardsAndStoredPoses) {
  const std::string dir = kReal + "opencv_stereo_chessboard/";
  cv::FileStorage fs(dir + "left_intrinsics.yml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat K, D, E, per_view;
  fs["per_view_reprojection_errors"] >> per_view;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  fs["extrinsic_parameters"] >> E;
  ASSERT_EQ(E.rows, 13);
  CameraConfig cam;
  cam.intrinsics = PinholeIntrinsics{K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2),
                                     K.at<double>(1, 2), DistortionModel::kRadTan,
                                     {D.at<double>(0), D.at<double>(1), D.at<double>(2), D.at<double>(3)},
                                     640, 480};
  cam.intrinsics.radtan_k3 = D.at<double>(4);
  BoardTarget target;
  target.cols = 9;
  target.rows = 6;
  target.col_spacing_m = target.row_spacing_m = static_cast<double>(fs["square_size"]);
  CameraFrontendOptions o;
  o.max_reproj_rms_px = 2.0;
  auto fe = CameraFrontend::Create(cam, target, o);
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  // The 180-degree turn of the board frame, for comparing with OpenCV's order.
  const Pose flip(ExpQuat<double>(Vec3(0, 0, M_PI)), Vec3(8 * target.col_spacing_m, 5 * target.row_spacing_m, 0));
  int detected = 0, view = 0;
  double max_t = 0, max_r = 0;
  std::vector<double> errs_t, errs_r;
  for (const char* side : {"left", "right"}) {
    for (int i = 1; i <= 14; ++i) {
      if (i == 10) continue;  // not in the data set
      char name[32];
      std::snprintf(name, sizeof(name), "%s%02d.jpg", side, i);
      const CameraFrame f = fe->ProcessFrame(FileMessage(dir + name));
      if (f.verdict == FrameVerdict::kAccepted) ++detected;
      if (std::string(side) != "left") continue;
      ASSERT_EQ(f.verdict, FrameVerdict::kAccepted) << name;
      const double* row = E.ptr<double>(view++);
      const Pose ref = FromRvecTvec(row, row + 3);
      Pose mine = f.board.T_C_B;
      if (AngleBetween((mine * flip).q, ref.q) < AngleBetween(mine.q, ref.q)) mine = mine * flip;
      const double et = (mine.t - ref.t).norm(), er = AngleBetween(mine.q, ref.q) * 180 / M_PI;
      const double ref_rms = per_view.at<float>(view - 1);
      std::printf("  %s: %.2f mm %.3f deg (our RMS %.3f px, the stored calibration's %.3f px)\n", name,
                  1e3 * et, er, f.board.rms_px, ref_rms);
      errs_t.push_back(et);
      errs_r.push_back(er);
      // left02's stored pose came from corners with 1.18 px RMS (ours: 0.19 px):
      // the reference itself is off there; the bound is for good references.
      if (ref_rms < 0.5) {
        max_t = std::max(max_t, et);
        max_r = std::max(max_r, er);
      }
    }
  }
  std::nth_element(errs_t.begin(), errs_t.begin() + 6, errs_t.end());
  std::nth_element(errs_r.begin(), errs_r.begin() + 6, errs_r.end());
  std::printf("opencv stereo: %d of 26 detected; left poses vs the stored calibration: median %.3f mm "
              "%.4f deg, max %.2f mm %.3f deg (views with a stored RMS < 0.5 px)\n",
              detected, 1e3 * errs_t[6], errs_r[6], 1e3 * max_t, max_r);
  EXPECT_EQ(detected, 26);
  EXPECT_LT(errs_t[6], 0.05e-3);
  EXPECT_LT(errs_r[6], 0.02);
  EXPECT_LT(max_t, 0.5e-3);
  EXPECT_LT(max_r, 0.3);
}

std::vector<std::string> DetectAll(const std::vector<std::string>& files, int cols, int rows,
                                   int width, int height) {
  BoardTarget target;
  target.cols = cols;
  target.rows = rows;
  target.col_spacing_m = target.row_spacing_m = 0.05;
  // No reference intrinsics: a nominal pinhole (the order is OpenCV's anyway
  // on these boards, whose cols + rows are even).
  const CameraModel cam(PinholeIntrinsics{double(width), double(width), width / 2.0, height / 2.0,
                                          DistortionModel::kNone, {0, 0, 0, 0}, 0.0, width, height});
  const BoardDetector detector(target, cam, BoardDetectorOptions{});
  std::vector<std::string> missed;
  for (const auto& f : files) {
    Image gray;
    EXPECT_TRUE(DecodeImage(FileMessage(f), ImageColor::kGray, &gray).ok()) << f;
    const BoardDetection d = detector.Detect(gray);
    if (d.outcome != DetectionOutcome::kDetected) missed.push_back(f.substr(f.rfind('/') + 1));
    EXPECT_FALSE(d.order_resolved);
  }
  return missed;
}

TEST(CameraFrontend, RealWideAngleAndSmallBoards) {
  std::vector<std::string> wide, small;
  for (int i = 2; i <= 22; i += 4) wide.push_back(kReal + "opencalib_camera_intrinsic_chessboard/" + std::to_string(i) + ".png");
  for (int i = 0; i <= 22; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "heethesh_camera_chessboard/images/left-%04d.png", i);
    small.push_back(kReal + name);
  }
  const auto wide_missed = DetectAll(wide, 17, 15, 1920, 1200);
  const auto small_missed = DetectAll(small, 7, 5, 964, 724);
  std::string w, s;
  for (const auto& m : wide_missed) w += m + " ";
  for (const auto& m : small_missed) s += m + " ";
  std::printf("17x15 wide-angle: %zu of 6 detected (missed: %s); 7x5: %zu of 23 (missed: %s)\n",
              wide.size() - wide_missed.size(), w.c_str(), small.size() - small_missed.size(), s.c_str());
  EXPECT_TRUE(wide_missed.empty()) << w;
  EXPECT_TRUE(small_missed.empty()) << s;
}

TEST(CameraFrontend, SquareBoardsAreRefusedEvenOnesAccepted) {
  BoardTarget t;
  t.path = "target.yaml";
  t.cols = 7;
  t.rows = 5;
  t.col_spacing_m = t.row_spacing_m = 0.05;
  CameraConfig cam;
  cam.intrinsics = PinholeIntrinsics{500, 500, 320, 240, DistortionModel::kNone, {0, 0, 0, 0}, 640, 480};
  EXPECT_TRUE(CameraFrontend::Create(cam, t, CameraFrontendOptions{}).ok());
  t.cols = t.rows = 6;
  auto fe = CameraFrontend::Create(cam, t, CameraFrontendOptions{});
  ASSERT_FALSE(fe.ok());
  EXPECT_NE(fe.status().message().find("target.yaml: a square grid of 6x6 inner corners looks the same turned by "
                                       "90 degrees"),
            std::string::npos)
      << fe.status().message();
}

// A board with cols + rows even (10x8) along the short suite's motion: the
// detector cannot tell the 180-degree turn, ResolveBoardOrder must give
// every frame one order (the first frame's), from the IMU's turn and from
// the camera's continuity alone, and refuse frames too far apart to call.
// Every other frame is turned by hand first, so both orders occur.
TEST(CameraFrontend, EvenBoardsOrderResolvedAcrossFrames) {
  auto s = sim::LoadScenario(kConfigs + "short_test.yaml");
  ASSERT_TRUE(s.ok());
  s->board.cols = 10;
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  const BoardTarget t = TargetOf(*s);
  auto fe = CameraFrontend::Create(CameraOf(*s), t, CameraFrontendOptions{});
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  const Pose F(ExpQuat<double>(Vec3(0, 0, M_PI)), Vec3((t.cols - 1) * t.col_spacing_m, (t.rows - 1) * t.row_spacing_m, 0));
  std::vector<CameraFrame> frames;
  std::vector<Pose> truth;
  for (int j = 0; j < tl.images; j += 3) {
    const Pose T_W_C = motion.At(tl.ImageTime(j)).T_W_I * s->T_I_C();
    CameraFrame f = fe->ProcessFrame(AsMessage(renderer.Render(T_W_C, sim::FrameSeed(s->seed, 2, j)),
                                               tl.t0_ns + SecondsToNs(tl.ImageTime(j))));
    if (f.verdict != FrameVerdict::kAccepted) continue;
    EXPECT_FALSE(f.order_resolved);
    if (frames.size() % 2 == 1) {
      std::reverse(f.corners_px.begin(), f.corners_px.end());
      f.board.T_C_B = f.board.T_C_B * F;
    }
    frames.push_back(f);
    truth.push_back(T_W_C.Inverse() * scene.T_W_B());
  }
  ASSERT_GT(frames.size(), 40u);
  // Which order a frame is in: the truth's, or turned.
  auto turned = [&](const CameraFrame& f, const Pose& T) {
    return AngleBetween(f.board.T_C_B.q, (T * F).q) < AngleBetween(f.board.T_C_B.q, T.q);
  };
  const ImuAngleFn imu = [&](int64_t t0, int64_t t1) -> std::optional<ImuAngle> {
    const double a = AngleBetween(motion.At(NsToSeconds(t0 - tl.t0_ns)).T_W_I.q, motion.At(NsToSeconds(t1 - tl.t0_ns)).T_W_I.q);
    return ImuAngle{a, s->imu.gyroscope_noise_density * std::sqrt(NsToSeconds(t1 - t0))};
  };
  for (const bool with_imu : {true, false}) {
    std::vector<CameraFrame> fs = frames;
    const BoardOrderSummary sum = ResolveBoardOrder(t, with_imu ? imu : ImuAngleFn(), BoardOrderOptions{}, &fs);
    std::printf("%s: %s\n", with_imu ? "IMU" : "continuity", sum.Describe().c_str());
    EXPECT_EQ(sum.frames, static_cast<int>(fs.size()));
    EXPECT_EQ(sum.refused, 0);
    EXPECT_GE(sum.flipped, static_cast<int>(fs.size()) / 2 - 1);
    const bool first = turned(fs.front(), truth.front());
    for (size_t i = 0; i < fs.size(); ++i) {
      ASSERT_EQ(fs[i].verdict, FrameVerdict::kAccepted) << i;
      EXPECT_TRUE(fs[i].order_resolved);
      EXPECT_EQ(turned(fs[i], truth[i]), first) << "frame " << i;
      // The corners follow the pose: corner 0 reprojects onto corners_px[0].
      Eigen::Vector2d uv;
      fe->camera().Project(fs[i].board.T_C_B * t.CornerInBoard(0), &uv);
      EXPECT_LT((uv - fs[i].corners_px[0]).norm(), 1.0) << "frame " << i;
    }
  }
  // Frames 4 s apart and no IMU: a turn a second could be anything, so
  // every frame after the first is refused.
  std::vector<CameraFrame> sparse;
  for (size_t i = 0; i < frames.size(); i += 20) sparse.push_back(frames[i]);
  ASSERT_GE(sparse.size(), 2u);
  const BoardOrderSummary sum = ResolveBoardOrder(t, ImuAngleFn(), BoardOrderOptions{}, &sparse);
  EXPECT_EQ(sum.refused, static_cast<int>(sparse.size()) - 1) << sum.Describe();
}

// A folder recording (here a rosbag2 folder) whose database is rewritten in
// place: the folder's own size and time do not change, its file's do, and
// the cache must not serve the old detections.
TEST(CameraFrontend, AFolderRecordingRewrittenInPlaceIsNotServedFromTheCache) {
  auto s = sim::LoadScenario(kConfigs + "short_test.yaml");
  ASSERT_TRUE(s.ok());
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  const std::string dir = testing::TempDir("camfe_ros2");
  const std::string bag = dir + "/ros2";
  {
    auto w = Rosbag2Writer::Create(bag);
    ASSERT_TRUE(w.ok()) << w.status().message();
    for (int j = 0; j < 4; ++j) {
      const Pose T_W_C = motion.At(tl.ImageTime(j * 5)).T_W_I * s->T_I_C();
      ImageMessage m = AsMessage(renderer.Render(T_W_C, j), testing::kT0 + j * 33333333LL);
      m.topic = "/camera/image_raw";
      ASSERT_TRUE((*w)->WriteImage(m).ok());
    }
    ASSERT_TRUE((*w)->Close().ok());
  }
  CameraFrontendOptions o;
  o.cache_dir = dir + "/cache";
  o.progress = false;
  auto fe = CameraFrontend::Create(CameraOf(*s), TargetOf(*s), o);
  ASSERT_TRUE(fe.ok());
  auto src = OpenRecording(bag);
  ASSERT_TRUE(src.ok()) << src.status().message();
  CameraFrontendSummary first, second, third;
  ASSERT_TRUE(fe->ProcessRecording(**src, "/camera/image_raw", &first).ok());
  ASSERT_TRUE(fe->ProcessRecording(**src, "/camera/image_raw", &second).ok());
  EXPECT_FALSE(first.from_cache);
  EXPECT_TRUE(second.from_cache);
  const std::string db = bag + "/" + Rosbag2Writer::DatabaseName(bag);
  const auto folder_time = std::filesystem::last_write_time(bag);
  std::filesystem::last_write_time(db, std::filesystem::last_write_time(db) + std::chrono::seconds(5));
  ASSERT_EQ(std::filesystem::last_write_time(bag), folder_time);
  ASSERT_TRUE(fe->ProcessRecording(**src, "/camera/image_raw", &third).ok());
  EXPECT_FALSE(third.from_cache) << "the rewritten database was served from the cache";
  EXPECT_EQ(third.frames, 4);
}

TEST(CameraFrontend, BadFramesAreCountedAndTheSequenceIsCached) {
  auto s = sim::LoadScenario(kConfigs + "short_test.yaml");
  ASSERT_TRUE(s.ok());
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  const std::string dir = testing::TempDir("camfe");
  const std::string bag = dir + "/frames.bag";
  int good = 0;
  {
    auto w = BagWriter::Create(bag, BagCompression::kNone);
    ASSERT_TRUE(w.ok());
    for (int j = 0; j < 24; ++j) {
      const Pose T_W_C = motion.At(tl.ImageTime(j * 5)).T_W_I * s->T_I_C();
      Image img = renderer.Render(T_W_C, j);
      const int kind = j % 6;
      if (kind == 1) {
        std::fill(img.data.begin(), img.data.end(), 110);  // no board
      } else if (kind == 2) {
        std::fill(img.data.begin(), img.data.end(), 255);  // overexposed
      } else if (kind == 3) {
        // Occlude the middle of the board with a 60 px gray square.
        Eigen::Vector2d c;
        const CameraModel cam(s->camera.intrinsics);
        ASSERT_TRUE(cam.Project(T_W_C.Inverse() * scene.T_W_B() * Vec3(0.4, 0.28, 0), &c));
        for (int r = std::max(0, int(c.y()) - 30); r < std::min(img.height, int(c.y()) + 30); ++r)
          for (int q = std::max(0, int(c.x()) - 30); q < std::min(img.width, int(c.x()) + 30); ++q)
            img.data[r * img.width + q] = 110;
      } else {
        ++good;
      }
      ImageMessage m = AsMessage(img, testing::kT0 + j * 33333333LL);
      m.topic = "/camera/image_raw";
      m.frame_id = "camera_color_optical_frame";
      if (kind == 4) {
        m.compressed = true;  // a corrupt compressed frame on its own topic
        m.topic = "/camera/image_raw/compressed";
      }
      ASSERT_TRUE((*w)->WriteImage(m).ok());
    }
    ASSERT_TRUE((*w)->Close().ok());
  }
  CameraFrontendOptions o;
  o.cache_dir = dir + "/cache";
  o.progress = false;
  auto fe = CameraFrontend::Create(CameraOf(*s), TargetOf(*s), o);
  ASSERT_TRUE(fe.ok());
  auto src = OpenBag(bag);
  ASSERT_TRUE(src.ok());
  CameraFrontendSummary first, second;
  auto a = fe->ProcessRecording(**src, "/camera/image_raw", &first);
  ASSERT_TRUE(a.ok()) << a.status().message();
  std::printf("first run: %s\n", first.Describe().c_str());
  EXPECT_FALSE(first.from_cache);
  EXPECT_EQ(first.frames, 20);
  EXPECT_EQ(first.Count(FrameVerdict::kNoBoard), 12);  // blank, overexposed, occluded
  EXPECT_EQ(first.Count(FrameVerdict::kAccepted), good - 4);
  auto b = fe->ProcessRecording(**src, "/camera/image_raw", &second);
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(second.from_cache);
  // The topic's frame id, from the first image, and kept by the cache.
  EXPECT_EQ(first.frame_id, "camera_color_optical_frame");
  EXPECT_EQ(second.frame_id, "camera_color_optical_frame");
  ASSERT_EQ(a->size(), b->size());
  for (size_t i = 0; i < a->size(); ++i) {
    EXPECT_EQ((*a)[i].verdict, (*b)[i].verdict);
    EXPECT_EQ((*a)[i].stamp_ns, (*b)[i].stamp_ns);
    if ((*a)[i].verdict == FrameVerdict::kAccepted) {
      // Bit for bit: a run from the cache is the run that detected.
      EXPECT_EQ((*a)[i].board.T_C_B.t, (*b)[i].board.T_C_B.t);
      EXPECT_EQ((*a)[i].board.T_C_B.q.coeffs(), (*b)[i].board.T_C_B.q.coeffs());
      EXPECT_EQ((*a)[i].board.covariance, (*b)[i].board.covariance);
      EXPECT_EQ((*a)[i].board.rms_px, (*b)[i].board.rms_px);
      EXPECT_EQ((*a)[i].corners_px, (*b)[i].corners_px);
      EXPECT_EQ((*a)[i].n_C, (*b)[i].n_C);
      EXPECT_EQ((*a)[i].d_C, (*b)[i].d_C);
    }
  }
  // A corrupted cache (the outside probe's cases: a verdict of 1000, a corner
  // count of 1e11) is dropped and the images are detected again.
  std::string cache_file;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/cache")) {
    if (e.path().filename().string().rfind("camera_", 0) == 0) cache_file = e.path().string();
  }
  ASSERT_FALSE(cache_file.empty());
  std::string text;
  {
    std::ifstream in(cache_file);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  // The first frame's line, after the header line and the frame id's.
  const size_t line2 = text.find('\n', text.find('\n') + 1) + 1;
  for (const std::string& bad : {std::string(" 1000 "), std::string(" 100000000000")}) {
    std::string corrupt = text;
    const size_t first_space = corrupt.find(' ', line2);
    if (bad == " 1000 ") {
      const size_t second_space = corrupt.find(' ', first_space + 1);
      corrupt.replace(first_space, second_space - first_space + 1, bad);  // the verdict
    } else {
      // The corner count: the 13th field of the first frame.
      size_t at = line2;
      for (int k = 0; k < 12; ++k) at = corrupt.find(' ', at) + 1;
      const size_t end = corrupt.find(' ', at);
      corrupt.replace(at - 1, end - at + 1, bad);
    }
    std::ofstream(cache_file, std::ios::trunc) << corrupt;
    CameraFrontendSummary again;
    auto d = fe->ProcessRecording(**src, "/camera/image_raw", &again);
    ASSERT_TRUE(d.ok()) << d.status().message();
    EXPECT_FALSE(again.from_cache) << "corrupted with '" << bad << "'";
    EXPECT_EQ(again.Count(FrameVerdict::kAccepted), good - 4);
  }
  // The compressed topic holds only the 4 corrupt frames: a topic of which
  // no frame can be used is an error naming it and the first cause (a
  // single bad frame among good ones is counted, as above).
  CameraFrontendSummary third;
  auto c = fe->ProcessRecording(**src, "/camera/image_raw/compressed", &third);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("camera topic '/camera/image_raw/compressed': none of its 4 frames could be used"),
            std::string::npos)
      << c.status().message();
  // Subsampling: every 2nd frame.
  CameraFrontendOptions half = o;
  half.every_nth = 2;
  half.cache_dir.clear();
  auto fe2 = CameraFrontend::Create(CameraOf(*s), TargetOf(*s), half);
  CameraFrontendSummary sub;
  ASSERT_TRUE(fe2->ProcessRecording(**src, "/camera/image_raw", &sub).ok());
  EXPECT_EQ(sub.Count(FrameVerdict::kSubsampled), 10);
  // Frames of another size than the camchain's resolution are not used, and
  // each says why (the outside probe: they were used with the wrong
  // intrinsics).
  CameraConfig wrong = CameraOf(*s);
  wrong.intrinsics.width *= 2;
  wrong.intrinsics.height *= 2;
  auto fe3 = CameraFrontend::Create(wrong, TargetOf(*s), half);
  ASSERT_TRUE(fe3.ok());
  CameraFrontendSummary mismatch;
  // Every frame of the wrong size: the topic is refused, and says why.
  auto e = fe3->ProcessRecording(**src, "/camera/image_raw", &mismatch);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("none of its 10 frames could be used; the first: the image is 800x600, "
                                      "the camchain's resolution 1600x1200"),
            std::string::npos)
      << e.status().message();
  // A cache folder that cannot be made (under a regular file): the frames
  // are detected, and not cached.
  std::ofstream(dir + "/plain_file") << "not a folder\n";
  CameraFrontendOptions no_folder = o;
  no_folder.cache_dir = dir + "/plain_file/cache";
  auto fe4 = CameraFrontend::Create(CameraOf(*s), TargetOf(*s), no_folder);
  ASSERT_TRUE(fe4.ok());
  for (int run = 0; run < 2; ++run) {
    CameraFrontendSummary uncached;
    ASSERT_TRUE(fe4->ProcessRecording(**src, "/camera/image_raw", &uncached).ok());
    EXPECT_FALSE(uncached.from_cache) << "run " << run;
    EXPECT_EQ(uncached.Count(FrameVerdict::kAccepted), good - 4);
  }
}

}  // namespace
}  // namespace lvicalib
