#include "lvicalib/io/ros2_messages.h"

#include <cstring>

namespace lvicalib::ros2 {
namespace {

// Reads XCDR1 from a buffer; the first failure is kept (field and offset)
// and every later read fails too.
class CdrReader {
 public:
  CdrReader(const uint8_t* data, size_t size, const char* message) : data_(data), size_(size), message_(message) {
    if (size < 4) {
      Fail("encapsulation header", 0);
      return;
    }
    if (data[0] != 0 || (data[1] != 0 && data[1] != 1)) {
      error_ = std::string(message_) + ": encapsulation {" + std::to_string(data[0]) + ", " +
               std::to_string(data[1]) + "} is not CDR (0, 0: big-endian; 0, 1: little-endian)";
      return;
    }
    little_ = data[1] == 1;
    pos_ = 4;
  }

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

  template <typename T>
  bool Read(const char* field, T* out) {
    if (!ok()) return false;
    const size_t a = sizeof(T);
    size_t p = 4 + ((pos_ - 4 + a - 1) / a) * a;
    if (p > size_ || size_ - p < a) return Fail(field, pos_);
    uint8_t b[sizeof(T)];
    std::memcpy(b, data_ + p, a);
    if (little_ != kHostLittle) {
      for (size_t i = 0; i < a / 2; ++i) std::swap(b[i], b[a - 1 - i]);
    }
    std::memcpy(out, b, a);
    pos_ = p + a;
    return true;
  }

  bool String(const char* field, std::string* out) {
    uint32_t n = 0;
    if (!Read(field, &n)) return false;
    if (n > size_ - pos_) return Fail(field, pos_);
    // n counts the NUL; an empty string may be written with n = 0 or 1.
    out->assign(reinterpret_cast<const char*>(data_ + pos_), n > 0 ? n - 1 : 0);
    pos_ += n;
    return true;
  }

  // A uint8[] without copying it: its first byte and its length.
  bool BytesView(const char* field, const uint8_t** begin, size_t* n_out) {
    uint32_t n = 0;
    if (!Read(field, &n)) return false;
    if (n > size_ - pos_) return Fail(field, pos_);
    *begin = data_ + pos_;
    *n_out = n;
    pos_ += n;
    return true;
  }

  bool Bytes(const char* field, std::vector<uint8_t>* out) {
    uint32_t n = 0;
    if (!Read(field, &n)) return false;
    if (n > size_ - pos_) return Fail(field, pos_);
    out->assign(data_ + pos_, data_ + pos_ + n);
    pos_ += n;
    return true;
  }

  bool Header(ros2::Header* h) {
    int32_t sec = 0;
    uint32_t nanosec = 0;
    if (!Read("header.stamp.sec", &sec) || !Read("header.stamp.nanosec", &nanosec)) return false;
    if (nanosec >= 1000000000u) {
      error_ = std::string(message_) + ": header.stamp.nanosec " + std::to_string(nanosec) + " is not below 1e9";
      return false;
    }
    h->stamp_ns = int64_t{sec} * 1000000000 + nanosec;
    return String("header.frame_id", &h->frame_id);
  }

  template <int N>
  bool Doubles(const char* field, double (&v)[N]) {
    for (int i = 0; i < N; ++i) {
      if (!Read(field, &v[i])) return false;
    }
    return true;
  }

 private:
  static constexpr bool kHostLittle = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

  bool Fail(const char* field, size_t at) {
    if (error_.empty()) {
      error_ = std::string(message_) + ": truncated at '" + field + "' (byte " + std::to_string(at) + " of " +
               std::to_string(size_) + ")";
    }
    return false;
  }

  const uint8_t* data_;
  size_t size_;
  const char* message_;
  bool little_ = true;
  size_t pos_ = 0;
  std::string error_;
};

// Writes little-endian XCDR1.
class CdrWriter {
 public:
  CdrWriter() : out_{0, 1, 0, 0} {}
  template <typename T>
  void Put(T v) {
    const size_t a = sizeof(T);
    while ((out_.size() - 4) % a != 0) out_.push_back(0);
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, a);
    out_.insert(out_.end(), b, b + a);
  }
  void String(const std::string& s) {
    Put<uint32_t>(static_cast<uint32_t>(s.size() + 1));
    out_.insert(out_.end(), s.begin(), s.end());
    out_.push_back(0);
  }
  void Bytes(const std::vector<uint8_t>& b) {
    Put<uint32_t>(static_cast<uint32_t>(b.size()));
    out_.insert(out_.end(), b.begin(), b.end());
  }
  void Header(const ros2::Header& h) {
    Put<int32_t>(static_cast<int32_t>(h.stamp_ns / 1000000000));
    Put<uint32_t>(static_cast<uint32_t>(h.stamp_ns % 1000000000));
    String(h.frame_id);
  }
  std::vector<uint8_t> Take() { return std::move(out_); }

 private:
  std::vector<uint8_t> out_;
};

}  // namespace

Status DecodeImu(const uint8_t* data, size_t size, ImuSample* out, Header* header) {
  CdrReader r(data, size, kImuType);
  double q[4], cov[9], w[3], a[3];
  if (r.Header(header) && r.Doubles("orientation", q) && r.Doubles("orientation_covariance", cov) &&
      r.Doubles("angular_velocity", w) && r.Doubles("angular_velocity_covariance", cov) &&
      r.Doubles("linear_acceleration", a) && r.Doubles("linear_acceleration_covariance", cov)) {
    out->t_ns = header->stamp_ns;
    out->omega_I = Eigen::Vector3d(w[0], w[1], w[2]);
    out->accel_I = Eigen::Vector3d(a[0], a[1], a[2]);
    return Status::Ok();
  }
  return Status::Error(r.error());
}

Status DecodePointCloud2(const uint8_t* data, size_t size, RawCloud* out, Header* header) {
  const uint8_t* points = nullptr;
  size_t n = 0;
  LVICALIB_RETURN_IF_ERROR(DecodePointCloud2(data, size, &out->layout, &points, &n, header));
  out->data.assign(points, points + n);
  return Status::Ok();
}

Status DecodePointCloud2(const uint8_t* data, size_t size, CloudLayout* layout, const uint8_t** points,
                         size_t* points_size, Header* header) {
  CdrReader r(data, size, kPointCloud2Type);
  CloudLayout& l = *layout;
  uint32_t nfields = 0;
  if (!r.Header(header) || !r.Read("height", &l.height) || !r.Read("width", &l.width) ||
      !r.Read("fields", &nfields)) {
    return Status::Error(r.error());
  }
  // Each field takes at least 13 bytes: more than the buffer holds is a
  // corrupt count, refused before reserving for it.
  if (nfields > size / 13) return Status::Error(std::string(kPointCloud2Type) + ": " + std::to_string(nfields) +
                                                " fields in a " + std::to_string(size) + "-byte message");
  l.fields.resize(nfields);
  for (auto& f : l.fields) {
    if (!r.String("fields.name", &f.name) || !r.Read("fields.offset", &f.offset) ||
        !r.Read("fields.datatype", &f.datatype) || !r.Read("fields.count", &f.count)) {
      return Status::Error(r.error());
    }
  }
  uint8_t big = 0, dense = 0;
  if (!r.Read("is_bigendian", &big) || !r.Read("point_step", &l.point_step) || !r.Read("row_step", &l.row_step) ||
      !r.BytesView("data", points, points_size) || !r.Read("is_dense", &dense)) {
    return Status::Error(r.error());
  }
  l.is_bigendian = big != 0;
  return Status::Ok();
}

Status DecodeImage(const uint8_t* data, size_t size, ImageMessage* out) {
  CdrReader r(data, size, kImageType);
  Header h;
  uint8_t big = 0;
  if (!r.Header(&h) || !r.Read("height", &out->height) || !r.Read("width", &out->width) ||
      !r.String("encoding", &out->encoding) || !r.Read("is_bigendian", &big) || !r.Read("step", &out->step) ||
      !r.Bytes("data", &out->data)) {
    return Status::Error(r.error());
  }
  out->stamp_ns = h.stamp_ns;
  out->frame_id = h.frame_id;
  out->is_bigendian = big != 0;
  out->compressed = false;
  return Status::Ok();
}

Status DecodeCompressedImage(const uint8_t* data, size_t size, ImageMessage* out) {
  CdrReader r(data, size, kCompressedImageType);
  Header h;
  if (!r.Header(&h) || !r.String("format", &out->encoding) || !r.Bytes("data", &out->data)) {
    return Status::Error(r.error());
  }
  out->stamp_ns = h.stamp_ns;
  out->frame_id = h.frame_id;
  out->compressed = true;
  out->width = out->height = out->step = 0;
  return Status::Ok();
}

std::vector<uint8_t> EncodeImu(const Header& header, const ImuSample& s) {
  CdrWriter w;
  w.Header(header);
  for (double v : {0.0, 0.0, 0.0, 1.0}) w.Put(v);
  // orientation_covariance[0] = -1: no orientation (REP 145).
  w.Put(-1.0);
  for (int i = 1; i < 9; ++i) w.Put(0.0);
  for (int i = 0; i < 3; ++i) w.Put(s.omega_I(i));
  for (int i = 0; i < 9; ++i) w.Put(0.0);
  for (int i = 0; i < 3; ++i) w.Put(s.accel_I(i));
  for (int i = 0; i < 9; ++i) w.Put(0.0);
  return w.Take();
}

std::vector<uint8_t> EncodePointCloud2(const Header& header, const CloudLayout& l, const std::vector<uint8_t>& points) {
  CdrWriter w;
  w.Header(header);
  w.Put<uint32_t>(l.height);
  w.Put<uint32_t>(l.width);
  w.Put<uint32_t>(static_cast<uint32_t>(l.fields.size()));
  for (const auto& f : l.fields) {
    w.String(f.name);
    w.Put<uint32_t>(f.offset);
    w.Put<uint8_t>(f.datatype);
    w.Put<uint32_t>(f.count);
  }
  w.Put<uint8_t>(l.is_bigendian ? 1 : 0);
  w.Put<uint32_t>(l.point_step);
  w.Put<uint32_t>(l.row_step);
  w.Bytes(points);
  w.Put<uint8_t>(1);
  return w.Take();
}

std::vector<uint8_t> EncodeImage(const ImageMessage& m) {
  CdrWriter w;
  w.Header({m.stamp_ns, m.frame_id});
  if (m.compressed) {
    w.String(m.encoding);
    w.Bytes(m.data);
  } else {
    w.Put<uint32_t>(m.height);
    w.Put<uint32_t>(m.width);
    w.String(m.encoding);
    w.Put<uint8_t>(m.is_bigendian ? 1 : 0);
    w.Put<uint32_t>(m.step);
    w.Bytes(m.data);
  }
  return w.Take();
}

}  // namespace lvicalib::ros2
