// PCD files (ascii, binary, binary_compressed) as raw clouds, through PCL's
// reader; fields keep their names, types and offsets so the PointCloud2
// decoder reads them exactly like a bag message.
#pragma once

#include <string>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/status.h"

namespace lvicalib {

StatusOr<RawCloud> ReadPcd(const std::string& path);

}  // namespace lvicalib
