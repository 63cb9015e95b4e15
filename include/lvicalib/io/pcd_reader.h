// PCD files (ascii, binary, binary_compressed) as raw clouds: fields keep
// their names, types and offsets (packed in file order), so the PointCloud2
// decoder reads them exactly like a bag message. Malformed files give a
// message naming the file and line, never a crash.
#pragma once

#include <string>

#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/status.h"

namespace lvicalib {

StatusOr<RawCloud> ReadPcd(const std::string& path);

}  // namespace lvicalib
