// Cost of the batch's building blocks on one core: preintegrating an IMU
// span between two nodes, and one Evaluate (residual and Jacobians) of each
// factor. Run: build/benchmarks/factors_benchmark
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "factors/camera_imu_reprojection_factor.h"
#include "factors/camera_lidar_plane_factor.h"
#include "factors/imu_preintegration_factor.h"
#include "factors/lidar_imu_pose_factor.h"
#include "factors/right_quaternion_manifold.h"

namespace lvicalib {
namespace {

std::vector<ImuSample> Stream(double seconds) {
  std::vector<ImuSample> s;
  for (int k = 0; k <= static_cast<int>(seconds * 400); ++k) {
    const double t = k / 400.0;
    ImuSample x;
    x.t_ns = SecondsToNs(10.0 + t);
    x.omega_I = Vec3(std::sin(t), 0.5 * std::cos(1.3 * t), 0.2);
    x.accel_I = Vec3(0.3 * std::sin(2 * t), 0.1, 9.81);
    s.push_back(x);
  }
  return s;
}

const ImuNoiseDensities kNoise{1e-4, 1.4e-3, 5e-6, 5e-5};

void BM_Preintegrate(benchmark::State& state) {
  const auto s = Stream(2.0);
  const int64_t span = SecondsToNs(state.range(0) / 1000.0);
  for (auto _ : state) {
    auto p = ImuPreintegration::Create(s, s[1].t_ns + 100, s[1].t_ns + 100 + span, Vec3::Zero(), Vec3::Zero(), kNoise);
    benchmark::DoNotOptimize(p);
  }
  state.SetLabel(std::to_string(state.range(0)) + " ms span at 400 Hz");
}
BENCHMARK(BM_Preintegrate)->Arg(50)->Arg(100);

template <typename Factor>
void Evaluate(benchmark::State& state, const Factor& f, std::vector<std::vector<double>> blocks) {
  std::vector<const double*> x;
  std::vector<std::vector<double>> J;
  std::vector<double*> jp;
  for (auto& b : blocks) {
    x.push_back(b.data());
    J.emplace_back(f.num_residuals() * b.size());
    jp.push_back(J.back().data());
  }
  std::vector<double> r(f.num_residuals());
  for (auto _ : state) {
    f.Evaluate(x.data(), r.data(), jp.data());
    benchmark::DoNotOptimize(r.data());
  }
}

std::vector<double> Block(const Pose& T) {
  std::vector<double> b(7);
  PoseToBlock(T, b.data());
  return b;
}

void BM_ImuPreintegrationFactor(benchmark::State& state) {
  const auto s = Stream(1.0);
  auto p = ImuPreintegration::Create(s, s[0].t_ns, s[20].t_ns, Vec3::Zero(), Vec3::Zero(), kNoise);
  const ImuPreintegrationFactor f(&*p);
  std::vector<double> vb(9, 0.01);
  Evaluate(state, f, {Block(Pose()), vb, Block(Pose(Quat::Identity(), Vec3(0.01, 0, 0))), vb, {0, 0, -9.81}});
}
BENCHMARK(BM_ImuPreintegrationFactor);

void BM_CameraImuReprojectionFactor(benchmark::State& state) {
  PinholeIntrinsics k;
  k.fu = k.fv = 1100;
  k.cu = 800;
  k.cv = 600;
  k.distortion = DistortionModel::kRadTan;
  k.coeffs = {-0.1, 0.05, 1e-4, -1e-4};
  k.width = 1600;
  k.height = 1200;
  const CameraModel cam(k);
  const CameraImuReprojectionFactor f(&cam, Vec3(0.1, 0.2, 2.0), Eigen::Vector2d(850, 700), 0.5);
  Evaluate(state, f, {Block(Pose()), Block(Pose())});
}
BENCHMARK(BM_CameraImuReprojectionFactor);

void BM_LidarImuPoseFactor(benchmark::State& state) {
  const LidarImuPoseFactor f(Pose(), Mat6::Identity() * 1e-4);
  Evaluate(state, f, {Block(Pose()), Block(Pose(Quat::Identity(), Vec3(0.1, 0, 0))), Block(Pose())});
}
BENCHMARK(BM_LidarImuPoseFactor);

void BM_CameraLidarPlaneFactor(benchmark::State& state) {
  const PlaneObservation pl{Vec3(0, 0, 1), 2.0}, pc{Vec3(0, 0, 1), 2.0};
  const CameraLidarPlaneFactor f(pl, pc, PlaneNoise{IsotropicPlaneCovariance(pl.n, -pl.d * pl.n, 0.01, 0.003),
                                                   IsotropicPlaneCovariance(pc.n, -pc.d * pc.n, 0.001, 0.001)}, Pose(), Pose(), Pose(), Pose());
  Evaluate(state, f, {Block(Pose()), Block(Pose()), Block(Pose()), Block(Pose())});
}
BENCHMARK(BM_CameraLidarPlaneFactor);

}  // namespace
}  // namespace lvicalib

BENCHMARK_MAIN();
