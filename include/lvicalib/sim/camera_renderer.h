// Renders the board as the simulated camera sees it: every pixel's footprint
// is traced through the lens model (rays of the pixel corners, by exact
// undistortion) onto the board plane; pixels whose corners disagree (edges,
// X-junctions) are supersampled n x n; then Gaussian blur, Gaussian noise and
// 8-bit quantisation. Global shutter: one pose per frame.
#pragma once

#include <memory>
#include <vector>

#include "lvicalib/camera_model.h"
#include "lvicalib/sensor_data.h"
#include "lvicalib/sim/scene.h"

namespace lvicalib::sim {

class CameraRenderer {
 public:
  CameraRenderer(const Scenario& scenario, const Scene& scene);
  ~CameraRenderer();

  /// The gray 8-bit image seen from T_W_C; `seed` drives the noise.
  Image Render(const Pose& T_W_C, uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib::sim
