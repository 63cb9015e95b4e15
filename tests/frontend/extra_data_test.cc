// Opt-in tests on real data whose license (GPL-3.0) is not compatible with the
// project's BSD-3-Clause, so it is not vendored under tests/data. They run when
// LVICALIB_EXTRA_DATA names a folder holding the data set (for example
// ../shared/data/real); otherwise they are reported as skipped by ctest.
#include <cstdlib>
#include <random>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "frontend/board_test_util.h"
#include "lvicalib/frontend/board_plane.h"
#include "lvicalib/io/pcd_reader.h"

namespace lvicalib {
namespace {
using testing::PerturbedPrediction;
using testing::XyzOf;

TEST(BoardPlane, RealHitszScansMatchTheAuthorsPlanes) {
  const char* extra = std::getenv("LVICALIB_EXTRA_DATA");
  if (extra == nullptr || *extra == '\0') {
    GTEST_SKIP() << "opt-in: set LVICALIB_EXTRA_DATA to a folder holding hitsz_vlp16_board/ (GPL-3.0 data, "
                    "not vendored; see tests/data/real/README.md)";
  }
  const std::string dir = std::string(extra) + "/hitsz_vlp16_board/pointcloud/";
  std::mt19937 rng(3);
  double max_angle = 0, max_dist = 0;
  for (int i = 0; i < 8; ++i) {
    auto scan = ReadPcd(dir + std::to_string(i) + ".pcd");
    auto plane = ReadPcd(dir + "plane" + std::to_string(i) + ".pcd");
    ASSERT_TRUE(scan.ok()) << scan.status().message();
    ASSERT_TRUE(plane.ok()) << plane.status().message();
    const std::vector<Vec3> pts = XyzOf(*scan), ref = XyzOf(*plane);
    Vec3 n_ref;
    double d_ref, rms_ref;
    FitPlane(ref, &n_ref, &d_ref, &rms_ref);
    Vec3 c = Vec3::Zero();
    for (const auto& p : ref) c += p;
    c /= ref.size();
    // The board's long (1.2 m) side: the authors' points' principal axis.
    Mat3 cov = Mat3::Zero();
    for (const auto& p : ref) cov += (p - c) * (p - c).transpose();
    Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
    const Vec3 long_axis = es.eigenvectors().col(2);
    // A prediction 10 cm and 5 degrees off, as a rough extrinsic would give.
    BoardPrediction pred{PerturbedPrediction(c, -n_ref, long_axis.cross(n_ref), rng, 0.10, 5.0), 0.89, 1.2};
    auto got = ExtractBoardPlane(pts, pred, BoardPlaneOptions{});
    ASSERT_TRUE(got.ok()) << "scan " << i << ": " << got.status().message();
    const double angle = std::acos(std::min(1.0, got->n_L.dot(n_ref))) * 180 / M_PI;
    max_angle = std::max(max_angle, angle);
    max_dist = std::max(max_dist, std::abs(got->d_L - d_ref));
    std::printf("  hitsz scan %d: %zu inliers (authors: %zu), normal %.3f deg, distance %.1f mm off\n", i,
                got->inliers.size(), ref.size(), angle, 1e3 * std::abs(got->d_L - d_ref));
  }
  EXPECT_LT(max_angle, 1.0);
  EXPECT_LT(max_dist, 0.02);
}

}  // namespace
}  // namespace lvicalib
