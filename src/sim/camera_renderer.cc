#include "lvicalib/sim/camera_renderer.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lvicalib/logging.h"
#include "lvicalib/sim/sensors.h"

namespace lvicalib::sim {

struct CameraRenderer::Impl {
  CameraSimConfig cfg;
  CameraModel model;
  const Scene& scene;
  int W, H;
  /// Rays (x, y, 1) through the pixel corners (u, v) = (i - 0.5, j - 0.5),
  /// i in [0, W], j in [0, H].
  std::vector<Eigen::Vector2f> corner_rays;
  std::vector<float> noise;  ///< N(0, 1) table, indexed per frame from a random offset

  Impl(const Scenario& s, const Scene& sc)
      : cfg(s.camera), model(s.camera.intrinsics), scene(sc), W(cfg.intrinsics.width),
        H(cfg.intrinsics.height) {
    corner_rays.resize(static_cast<size_t>(W + 1) * (H + 1));
    for (int j = 0; j <= H; ++j) {
      for (int i = 0; i <= W; ++i) {
        Eigen::Vector3d ray;
        if (!model.Unproject(Eigen::Vector2d(i - 0.5, j - 0.5), &ray)) {
          ray = Eigen::Vector3d(((i - 0.5) - cfg.intrinsics.cu) / cfg.intrinsics.fu,
                                ((j - 0.5) - cfg.intrinsics.cv) / cfg.intrinsics.fv, 1.0);
        }
        corner_rays[static_cast<size_t>(j) * (W + 1) + i] = ray.head<2>().cast<float>();
      }
    }
    std::mt19937_64 rng(FrameSeed(s.seed, 2, 0xFFFFFFFF));
    std::normal_distribution<float> n(0.0f, 1.0f);
    noise.resize(1u << 22);
    for (float& v : noise) v = n(rng);
  }

  float Level(BoardRegion r) const {
    switch (r) {
      case BoardRegion::kBlack:
        return static_cast<float>(cfg.board_black);
      case BoardRegion::kWhite:
        return static_cast<float>(cfg.board_white);
      default:
        return static_cast<float>(cfg.background);
    }
  }
};

CameraRenderer::CameraRenderer(const Scenario& s, const Scene& scene)
    : impl_(std::make_unique<Impl>(s, scene)) {}
CameraRenderer::~CameraRenderer() = default;

Image CameraRenderer::Render(const Pose& T_W_C, uint64_t seed) const {
  const Impl& m = *impl_;
  const int W = m.W, H = m.H;
  cv::Mat img(H, W, CV_32FC1, cv::Scalar(m.cfg.background));

  // The board plane z_B = 0 seen from C: for a ray (x, y, 1) in C,
  // o_B + lambda R_B_C ray hits it at lambda = -o_B.z / (R_B_C ray).z.
  const Pose T_B_C = m.scene.T_W_B().Inverse() * T_W_C;
  const Mat3 R = T_B_C.R();
  const Vec3 o = T_B_C.t;
  auto region = [&](double x, double y) {
    const Vec3 d = R.col(0) * x + R.col(1) * y + R.col(2);
    if (d.z() * o.z() >= 0) return BoardRegion::kOff;  // parallel or pointing away
    const double lambda = -o.z() / d.z();
    return m.scene.RegionAt(o.x() + lambda * d.x(), o.y() + lambda * d.y());
  };

  // Pixel box of the board: project its outline densely; if any part is
  // behind the camera, render the whole frame.
  int u0 = 0, v0 = 0, u1 = W - 1, v1 = H - 1;
  {
    const auto outline = m.scene.BoardOutline();
    const Pose T_C_W = T_W_C.Inverse();
    bool behind = false;
    double umin = 1e30, umax = -1e30, vmin = 1e30, vmax = -1e30;
    for (int e = 0; e < 4 && !behind; ++e) {
      for (int k = 0; k < 64; ++k) {
        const Vec3 p = T_C_W * (outline[e] + (outline[(e + 1) % 4] - outline[e]) * (k / 64.0));
        Eigen::Vector2d uv;
        if (p.z() < 0.05 || !m.model.Project(p, &uv)) {
          behind = true;
          break;
        }
        umin = std::min(umin, uv.x());
        umax = std::max(umax, uv.x());
        vmin = std::min(vmin, uv.y());
        vmax = std::max(vmax, uv.y());
      }
    }
    if (!behind) {
      u0 = std::max(0, static_cast<int>(std::floor(umin)) - 3);
      v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 3);
      u1 = std::min(W - 1, static_cast<int>(std::ceil(umax)) + 3);
      v1 = std::min(H - 1, static_cast<int>(std::ceil(vmax)) + 3);
    }
  }

  if (u0 <= u1 && v0 <= v1) {
    const int bw = u1 - u0 + 1, bh = v1 - v0 + 1;
    // Regions at the pixel corners of the box.
    std::vector<BoardRegion> corner((bw + 1) * (bh + 1));
    for (int j = 0; j <= bh; ++j) {
      for (int i = 0; i <= bw; ++i) {
        const Eigen::Vector2f& r = m.corner_rays[static_cast<size_t>(v0 + j) * (W + 1) + u0 + i];
        corner[j * (bw + 1) + i] = region(r.x(), r.y());
      }
    }
    const int n = m.cfg.supersampling;
    for (int j = 0; j < bh; ++j) {
      float* row = img.ptr<float>(v0 + j);
      for (int i = 0; i < bw; ++i) {
        const BoardRegion a = corner[j * (bw + 1) + i], b = corner[j * (bw + 1) + i + 1],
                          c = corner[(j + 1) * (bw + 1) + i], d = corner[(j + 1) * (bw + 1) + i + 1];
        if (a == b && a == c && a == d) {
          row[u0 + i] = m.Level(a);
          continue;
        }
        // Supersample: rays interpolated bilinearly between the corner rays
        // (the lens is smooth at the scale of a pixel).
        const size_t base = static_cast<size_t>(v0 + j) * (W + 1) + u0 + i;
        const Eigen::Vector2f r00 = m.corner_rays[base], r10 = m.corner_rays[base + 1],
                              r01 = m.corner_rays[base + W + 1], r11 = m.corner_rays[base + W + 2];
        float sum = 0.0f;
        for (int sy = 0; sy < n; ++sy) {
          const float fy = (sy + 0.5f) / n;
          for (int sx = 0; sx < n; ++sx) {
            const float fx = (sx + 0.5f) / n;
            const Eigen::Vector2f r = (1 - fy) * ((1 - fx) * r00 + fx * r10) +
                                      fy * ((1 - fx) * r01 + fx * r11);
            sum += m.Level(region(r.x(), r.y()));
          }
        }
        row[u0 + i] = sum / (n * n);
      }
    }
    if (m.cfg.blur_sigma_px > 0) {
      const int pad = static_cast<int>(std::ceil(4 * m.cfg.blur_sigma_px)) + 1;
      const cv::Rect roi(std::max(0, u0 - pad), std::max(0, v0 - pad),
                         std::min(W, u1 + pad + 1) - std::max(0, u0 - pad),
                         std::min(H, v1 + pad + 1) - std::max(0, v0 - pad));
      cv::Mat sub = img(roi);
      cv::GaussianBlur(sub, sub, cv::Size(0, 0), m.cfg.blur_sigma_px, m.cfg.blur_sigma_px,
                       cv::BORDER_REPLICATE);
    }
  }

  Image out;
  out.width = W;
  out.height = H;
  out.channels = 1;
  out.bytes_per_channel = 1;
  out.data.resize(static_cast<size_t>(W) * H);
  const size_t table = m.noise.size();
  const size_t offset = seed % table;
  const size_t stride = ((seed >> 32) % 1024) * 2 + 1;  // odd: visits the table evenly
  const float sigma = static_cast<float>(m.cfg.noise_sigma);
  size_t idx = offset;
  for (int j = 0; j < H; ++j) {
    const float* row = img.ptr<float>(j);
    uint8_t* dst = out.data.data() + static_cast<size_t>(j) * W;
    for (int i = 0; i < W; ++i) {
      const float v = row[i] + sigma * m.noise[idx];
      idx += stride;
      if (idx >= table) idx -= table;
      dst[i] = static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;
}

}  // namespace lvicalib::sim
