// Overlay images for people to check a detection: the frame with its corners
// drawn (corner 0 ringed, the board's x and y axes as lines), green when the
// frame was accepted, red otherwise.
#pragma once

#include <string>

#include "lvicalib/frontend/camera_frontend.h"

namespace lvicalib {

/// The overlay as PNG bytes; errors name `name` (the file it is meant for).
StatusOr<std::string> RenderCornerOverlayPng(const ImageMessage& msg, const CameraFrame& frame,
                                             const BoardTarget& target, const std::string& name);

}  // namespace lvicalib
