#include "lvicalib/io/pcd_reader.h"

#include <sys/stat.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

namespace lvicalib {

StatusOr<RawCloud> ReadPcd(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    return Status::Error(path + ": no such PCD file");
  }
  pcl::PCLPointCloud2 cloud;
  pcl::PCDReader reader;
  int result = -1;
  try {
    result = reader.read(path, cloud);
  } catch (const std::exception& e) {
    return Status::Error(path + ": not a readable PCD file (" + e.what() + ")");
  }
  if (result < 0) {
    return Status::Error(path + ": not a readable PCD file (PCL error " + std::to_string(result) +
                         ")");
  }
  RawCloud out;
  out.layout.width = cloud.width;
  out.layout.height = cloud.height;
  out.layout.point_step = cloud.point_step;
  out.layout.row_step = cloud.row_step;
  out.layout.is_bigendian = cloud.is_bigendian;
  for (const auto& f : cloud.fields) {
    out.layout.fields.push_back(PointFieldDesc{f.name, f.offset, f.datatype, f.count});
  }
  out.data = std::move(cloud.data);
  return out;
}

}  // namespace lvicalib
