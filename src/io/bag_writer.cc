#include "lvicalib/io/bag_writer.h"

#include <cerrno>
#include <memory>

#include <rosbag/bag.h>
#include <rosbag/exceptions.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include "lvicalib/output_files.h"
#include "lvicalib/time.h"

namespace lvicalib {
namespace {

ros::Time RosTime(int64_t t_ns) {
  ros::Time t;
  t.sec = static_cast<uint32_t>(t_ns / kNsPerSecond);
  t.nsec = static_cast<uint32_t>(t_ns % kNsPerSecond);
  return t;
}

}  // namespace

struct BagWriter::Impl {
  std::string path;
  // On the heap so that a bag whose file can no longer be written is
  // abandoned, not destroyed: rosbag::Bag's destructor closes the file and
  // throws when the disk is full, which would end the process from a
  // destructor. The caller removes the abandoned file (TemporaryPath).
  std::unique_ptr<rosbag::Bag> owned = std::make_unique<rosbag::Bag>();
  rosbag::Bag& bag = *owned;
  bool open = false;

  Status Abandon(const std::string& what, const std::exception& e, int error_number) {
    open = false;
    (void)owned.release();
    const Status cause = WriteError(path, error_number);
    return Status::Error(cause.message() + " (" + what + ": " + e.what() + ")");
  }

  template <typename Msg>
  Status Write(const std::string& topic, int64_t t_ns, const Msg& msg) {
    if (!open) {
      return Status::Error(path + ": write after Close()");
    }
    if (t_ns <= 0) {
      return Status::Error(path + ": topic '" + topic + "': stamp " + std::to_string(t_ns) +
                           " ns is not positive (ROS1 time is unsigned)");
    }
    errno = 0;
    try {
      bag.write(topic, RosTime(t_ns), msg);
    } catch (const std::exception& e) {
      return Abandon("writing '" + topic + "'", e, errno);
    }
    return Status::Ok();
  }
};

BagWriter::BagWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

BagWriter::~BagWriter() {
  if (impl_ && impl_->open) {
    (void)Close();
  }
}

StatusOr<std::unique_ptr<BagWriter>> BagWriter::Create(const std::string& path,
                                                       BagCompression compression) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  try {
    impl->bag.open(path, rosbag::bagmode::Write);
    switch (compression) {
      case BagCompression::kNone:
        impl->bag.setCompression(rosbag::compression::Uncompressed);
        break;
      case BagCompression::kLz4:
        impl->bag.setCompression(rosbag::compression::LZ4);
        break;
      case BagCompression::kBz2:
        impl->bag.setCompression(rosbag::compression::BZ2);
        break;
    }
  } catch (const std::exception& e) {
    return Status::Error(path + ": cannot create the bag: " + e.what());
  }
  impl->open = true;
  return std::unique_ptr<BagWriter>(new BagWriter(std::move(impl)));
}

Status BagWriter::WriteImu(const std::string& topic, const std::string& frame_id,
                           const ImuSample& s) {
  sensor_msgs::Imu msg;
  msg.header.stamp = RosTime(s.t_ns);
  msg.header.frame_id = frame_id;
  msg.orientation_covariance[0] = -1.0;  // no orientation estimate
  msg.angular_velocity.x = s.omega_I.x();
  msg.angular_velocity.y = s.omega_I.y();
  msg.angular_velocity.z = s.omega_I.z();
  msg.linear_acceleration.x = s.accel_I.x();
  msg.linear_acceleration.y = s.accel_I.y();
  msg.linear_acceleration.z = s.accel_I.z();
  return impl_->Write(topic, s.t_ns, msg);
}

Status BagWriter::WriteCloud(const std::string& topic,
                             const std::string& frame_id,
                             int64_t stamp_ns,
                             const CloudLayout& layout,
                             const std::vector<uint8_t>& data) {
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp = RosTime(stamp_ns);
  msg.header.frame_id = frame_id;
  msg.width = layout.width;
  msg.height = layout.height;
  msg.point_step = layout.point_step;
  msg.row_step = layout.row_step;
  msg.is_bigendian = layout.is_bigendian;
  msg.is_dense = false;
  for (const auto& f : layout.fields) {
    sensor_msgs::PointField pf;
    pf.name = f.name;
    pf.offset = f.offset;
    pf.datatype = f.datatype;
    pf.count = f.count;
    msg.fields.push_back(pf);
  }
  msg.data = data;
  return impl_->Write(topic, stamp_ns, msg);
}

Status BagWriter::WriteImage(const ImageMessage& in) {
  if (in.compressed) {
    sensor_msgs::CompressedImage msg;
    msg.header.stamp = RosTime(in.stamp_ns);
    msg.header.frame_id = in.frame_id;
    msg.format = in.encoding;
    msg.data = in.data;
    return impl_->Write(in.topic, in.stamp_ns, msg);
  }
  sensor_msgs::Image msg;
  msg.header.stamp = RosTime(in.stamp_ns);
  msg.header.frame_id = in.frame_id;
  msg.encoding = in.encoding;
  msg.width = in.width;
  msg.height = in.height;
  msg.step = in.step;
  msg.is_bigendian = in.is_bigendian;
  msg.data = in.data;
  return impl_->Write(in.topic, in.stamp_ns, msg);
}

Status BagWriter::Close() {
  if (!impl_->open) {
    return Status::Ok();
  }
  errno = 0;
  try {
    impl_->bag.close();
  } catch (const std::exception& e) {
    return impl_->Abandon("closing the bag", e, errno);
  }
  impl_->open = false;
  return Status::Ok();
}

}  // namespace lvicalib
