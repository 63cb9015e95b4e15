// Board detection on one core, per frame: the AprilGrid detector
// (configs/sim/aprilgrid.yaml) beside the checkerboard's
// (configs/sim/paper_suite.yaml), both 1600x1200 frames rendered by the
// simulator along the scenario's motion (24 frames over the recording,
// rendered once, before the timing). BoardDetector::Detect alone: no
// decoding, no PnP.
//   build/benchmarks/camera_benchmark --benchmark_repetitions=5
#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "lvicalib/config/target_config.h"
#include "lvicalib/frontend/board_detector.h"
#include "lvicalib/sim/camera_renderer.h"
#include "lvicalib/sim/rig_motion.h"
#include "lvicalib/sim/scene.h"
#include "lvicalib/sim/sensors.h"
#include "lvicalib/sim/simulator.h"

namespace lvicalib {
namespace {

struct Frames {
  std::vector<Image> images;
  BoardTarget target;
  CameraModel camera{PinholeIntrinsics{}};
  std::string error;
};

const Frames& Get(const std::string& scenario) {
  static std::map<std::string, Frames> cache;
  auto it = cache.find(scenario);
  if (it != cache.end()) return it->second;
  Frames& f = cache[scenario];
  auto s = sim::LoadScenario(std::string(LVICALIB_SOURCE_DIR) + "/configs/sim/" + scenario + ".yaml");
  if (!s.ok()) {
    f.error = s.status().message();
    return f;
  }
  const sim::Timeline tl(*s);
  const sim::RigMotion motion(*s);
  const sim::Scene scene(*s);
  const sim::CameraRenderer renderer(*s, scene);
  for (int k = 0; k < 24; ++k) {
    const int j = (k * tl.images) / 24;
    const Pose T_W_C = motion.At(tl.ImageTime(j)).T_W_I * s->T_I_C();
    f.images.push_back(renderer.Render(T_W_C, sim::FrameSeed(s->seed, 2, j)));
  }
  const sim::BoardConfig& b = s->board;
  if (b.IsAprilGrid()) {
    f.target.type = TargetType::kAprilGrid;
    f.target.tag_cols = b.tag_cols;
    f.target.tag_rows = b.tag_rows;
    f.target.tag_size_m = b.tag_size_m;
    f.target.tag_spacing = b.tag_spacing;
    f.target.cols = 2 * b.tag_cols;
    f.target.rows = 2 * b.tag_rows;
  } else {
    f.target.cols = b.cols;
    f.target.rows = b.rows;
    f.target.col_spacing_m = f.target.row_spacing_m = b.spacing_m;
  }
  f.camera = CameraModel(s->camera.intrinsics);
  return f;
}

void Detect(benchmark::State& state, const std::string& scenario) {
  const Frames& f = Get(scenario);
  if (!f.error.empty()) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  const BoardDetector detector(f.target, f.camera, BoardDetectorOptions{});
  size_t k = 0;
  int64_t corners = 0, frames = 0;
  for (auto _ : state) {
    const BoardDetection d = detector.Detect(f.images[k]);
    corners += static_cast<int64_t>(d.corners_px.size());
    ++frames;
    k = (k + 1) % f.images.size();
  }
  state.counters["corners_per_frame"] = static_cast<double>(corners) / std::max<int64_t>(1, frames);
  state.SetLabel(std::to_string(f.images.front().width) + "x" + std::to_string(f.images.front().height));
}

BENCHMARK_CAPTURE(Detect, aprilgrid, std::string("aprilgrid"))->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK_CAPTURE(Detect, checkerboard, std::string("paper_suite"))->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace
}  // namespace lvicalib

BENCHMARK_MAIN();
