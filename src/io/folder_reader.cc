// Folder input (docs/folder_format.md): IMU CSV, one file per scan, images
// with a stamps CSV; merged into one time-ordered stream.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <fstream>
#include <sstream>

#include "lvicalib/io/pcd_reader.h"
#include "lvicalib/io/sensor_source.h"
#include "lvicalib/time.h"
#include "lvicalib/logging.h"
#include "stream_common.h"

namespace lvicalib {
namespace {

constexpr char kImuTopic[] = "/imu";
constexpr char kLidarTopic[] = "/lidar";

bool IsDir(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool IsFile(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::vector<std::string> ListDir(const std::string& dir) {
  std::vector<std::string> names;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n != "." && n != "..") {
        names.push_back(n);
      }
    }
    closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  const size_t e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) {
    out.push_back(Trim(item));
  }
  return out;
}

bool ParseInt64(const std::string& s, int64_t* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *v = x;
  return true;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (*end != '\0') return false;
  *v = x;
  return true;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), ::tolower);
  return s;
}

/// Reads a CSV line by line, skipping blanks and comments, checking the header.
class CsvFile {
 public:
  Status Open(const std::string& path, const std::vector<std::string>& header) {
    path_ = path;
    LVICALIB_RETURN_IF_ERROR(internal::CheckRegularFile(path));
    in_.open(path);
    if (!in_) {
      return Status::Error(path + ": cannot open");
    }
    std::vector<std::string> fields;
    if (!Next(&fields)) {
      return Status::Error(path + ": empty file, expected the header line '" + Join(header) + "'");
    }
    if (fields != header) {
      return Status::Error(path + " line " + std::to_string(line_no_) + ": header should be '" +
                           Join(header) + "', but is '" + Join(fields) + "'");
    }
    return Status::Ok();
  }
  /// Next data line split into fields; false at the end.
  bool Next(std::vector<std::string>* fields) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_no_;
      const std::string t = Trim(line);
      if (t.empty() || t[0] == '#') {
        continue;
      }
      *fields = SplitCsv(t);
      return true;
    }
    return false;
  }
  std::string Where() const { return path_ + " line " + std::to_string(line_no_); }

 private:
  static std::string Join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
    return s;
  }
  std::string path_;
  std::ifstream in_;
  int64_t line_no_ = 0;
};

const std::vector<std::string> kImuHeader = {"t_ns", "wx", "wy", "wz", "ax", "ay", "az"};
const std::vector<std::string> kStampsHeader = {"t_ns", "file"};
const std::vector<std::string> kScanCsvHeader = {"x", "y", "z", "intensity", "ring", "dt_ns"};

struct ScanFile {
  int64_t stamp_ns;
  std::string path;
};

struct ImageFile {
  int64_t stamp_ns;
  std::string path;
  std::string format;
};

class FolderSource final : public SensorSource {
 public:
  explicit FolderSource(std::string path) : path_(std::move(path)) {}

  Status Scan();
  const std::string& path() const override { return path_; }
  std::vector<TopicInfo> Topics() const override { return topics_; }
  Status Read(const StreamRequest& request,
              const StreamHandlers& handlers,
              StreamReport* report) override;

 private:
  std::string Join(const std::string& a) const { return path_ + "/" + a; }
  Status LoadCameraStamps(const std::string& name, std::vector<ImageFile>* files,
                          int64_t* bad_lines) const;
  StatusOr<LidarScan> LoadScan(const ScanFile& f, const TimeFieldSpec& time, StreamReport* report,
                               bool* first) const;

  std::string path_;
  std::vector<TopicInfo> topics_;
  std::vector<ScanFile> scans_;
  std::vector<std::string> camera_dirs_;
};

Status FolderSource::Scan() {
  if (IsFile(Join("imu.csv"))) {
    int64_t n = 0;
    std::ifstream in(Join("imu.csv"));
    std::string line;
    while (std::getline(in, line)) {
      const std::string t = Trim(line);
      if (!t.empty() && t[0] != '#') ++n;
    }
    topics_.push_back(TopicInfo{kImuTopic, kImuType, std::max<int64_t>(0, n - 1)});
  }
  if (IsDir(Join("lidar"))) {
    for (const auto& name : ListDir(Join("lidar"))) {
      const size_t dot = name.rfind('.');
      const std::string ext = dot == std::string::npos ? "" : Lower(name.substr(dot));
      if (ext != ".pcd" && ext != ".csv") {
        continue;
      }
      int64_t stamp = 0;
      if (!ParseInt64(name.substr(0, dot), &stamp)) {
        return Status::Error(Join("lidar/" + name) +
                             ": the file name should be the scan stamp in ns, e.g. "
                             "1000000000.pcd");
      }
      scans_.push_back(ScanFile{stamp, Join("lidar/" + name)});
    }
    std::stable_sort(scans_.begin(), scans_.end(),
                     [](const ScanFile& a, const ScanFile& b) { return a.stamp_ns < b.stamp_ns; });
    topics_.push_back(
        TopicInfo{kLidarTopic, kPointCloud2Type, static_cast<int64_t>(scans_.size())});
  }
  for (const auto& name : ListDir(path_)) {
    if (name != "lidar" && IsDir(Join(name)) && IsFile(Join(name + "/stamps.csv"))) {
      std::vector<ImageFile> files;
      int64_t bad = 0;
      LVICALIB_RETURN_IF_ERROR(LoadCameraStamps(name, &files, &bad));
      camera_dirs_.push_back(name);
      topics_.push_back(TopicInfo{"/" + name, kCompressedImageType,
                                  static_cast<int64_t>(files.size()) + bad});
    }
  }
  if (topics_.empty()) {
    return Status::Error(path_ +
                         ": not a recording folder (no imu.csv, lidar/ or <camera>/stamps.csv; "
                         "see docs/folder_format.md)");
  }
  return Status::Ok();
}

Status FolderSource::LoadCameraStamps(const std::string& name, std::vector<ImageFile>* files,
                                      int64_t* bad_lines) const {
  CsvFile csv;
  LVICALIB_RETURN_IF_ERROR(csv.Open(Join(name + "/stamps.csv"), kStampsHeader));
  std::vector<std::string> f;
  while (csv.Next(&f)) {
    int64_t t = 0;
    if (f.size() != 2 || !ParseInt64(f[0], &t)) {
      ++*bad_lines;
      LOG_FIRST_N(WARNING, 5) << csv.Where() << ": expected 't_ns,file', skipped";
      continue;
    }
    const std::string ext = Lower(f[1].substr(f[1].rfind('.') == std::string::npos
                                                  ? f[1].size()
                                                  : f[1].rfind('.')));
    const std::string format = ext == ".png" ? "png" : (ext == ".jpg" || ext == ".jpeg") ? "jpeg" : "";
    files->push_back(ImageFile{t, Join(name + "/" + f[1]), format});
  }
  return Status::Ok();
}

StatusOr<LidarScan> FolderSource::LoadScan(const ScanFile& f, const TimeFieldSpec& time,
                                           StreamReport* report, bool* first) const {
  if (Lower(f.path.substr(f.path.size() - 4)) == ".pcd") {
    auto raw = ReadPcd(f.path);
    if (!raw.ok()) {
      return raw.status();
    }
    auto decoder = PointCloudDecoder::Create(raw->layout, time);
    if (!decoder.ok()) {
      return Status::Error(f.path + ": " + decoder.status().message());
    }
    if (*first) {
      report->lidar_time_used = decoder->time_spec();
      report->lidar_layout = raw->layout.Describe();
      *first = false;
    }
    LidarScan scan;
    const Status st = decoder->Decode(raw->data.data(), raw->data.size(), raw->layout.width,
                                      raw->layout.height, raw->layout.row_step, f.stamp_ns, &scan);
    if (!st.ok()) {
      return Status::Error(f.path + ": " + st.message());
    }
    return scan;
  }
  CsvFile csv;
  LVICALIB_RETURN_IF_ERROR(csv.Open(f.path, kScanCsvHeader));
  if (*first) {
    report->lidar_time_used = TimeFieldSpec{"dt_ns", TimeUnit::kNanoseconds,
                                            TimeReference::kRelativeToStamp};
    report->lidar_layout = "csv x,y,z,intensity,ring,dt_ns";
    *first = false;
  }
  LidarScan scan;
  scan.stamp_ns = f.stamp_ns;
  std::vector<std::string> fields;
  while (csv.Next(&fields)) {
    double v[6];
    bool ok = fields.size() == 6;
    for (int i = 0; ok && i < 6; ++i) {
      ok = ParseDouble(fields[i], &v[i]);
    }
    if (!ok) {
      return Status::Error(csv.Where() + ": expected 6 numbers x,y,z,intensity,ring,dt_ns");
    }
    // Points are kept in float, as the PointCloud2 decoder keeps them: a
    // coordinate beyond float's range (3.4e38 m) would become Inf there, so
    // it counts as non-finite, as NaN and Inf do (the folder fuzzer's
    // z = 3.1e95 passed a check made in double).
    constexpr double kFloatMax = std::numeric_limits<float>::max();
    if (!(std::abs(v[0]) <= kFloatMax && std::abs(v[1]) <= kFloatMax && std::abs(v[2]) <= kFloatMax)) {
      ++scan.dropped.non_finite;
      continue;
    }
    const Eigen::Vector3f p_L = Eigen::Vector3d(v[0], v[1], v[2]).cast<float>();
    if ((p_L.array() == 0.0f).all()) {  // also coordinates below float's smallest, rounded to 0
      ++scan.dropped.zero_range;
      continue;
    }
    // The ring is an index: a fraction, a negative number or one past
    // uint16 is a malformed file, not a point to keep or drop.
    if (!(v[4] >= 0.0 && v[4] <= 65535.0) || v[4] != std::floor(v[4])) {
      return Status::Error(csv.Where() + ": ring '" + fields[4] +
                           "' is not an integer in [0, 65535]");
    }
    if (!(std::abs(v[5]) <= 1e9)) {  // a NaN dt_ns fails this too
      ++scan.dropped.time_out_of_scan;
      continue;
    }
    LidarPoint& p = scan.points.emplace_back();
    p.p_L = p_L;
    p.intensity = static_cast<float>(v[3]);
    p.ring = static_cast<uint16_t>(v[4]);
    p.dt_ns = static_cast<int32_t>(v[5]);
  }
  scan.width = static_cast<uint32_t>(scan.points.size());
  scan.height = 1;
  return scan;
}

Status FolderSource::Read(const StreamRequest& request,
                          const StreamHandlers& handlers,
                          StreamReport* report) {
  StreamReport local;
  if (report == nullptr) report = &local;
  *report = StreamReport{};
  internal::TopicGate gate(report, request.end_ns, request.start_ns);
  auto count_of = [&](const std::string& t) {
    const TopicInfo* info = FindTopic(topics_, t);
    return info ? info->message_count : int64_t{0};
  };

  // IMU: streamed line by line.
  CsvFile imu_csv;
  size_t imu_index = 0;
  const bool want_imu = !request.imu_topic.empty();
  if (want_imu) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.imu_topic, {kImuType}));
    LVICALIB_RETURN_IF_ERROR(imu_csv.Open(Join("imu.csv"), kImuHeader));
    imu_index = gate.Add(request.imu_topic, kImuType, count_of(request.imu_topic));
  }
  size_t lidar_index = 0;
  const bool want_lidar = !request.lidar_topic.empty();
  if (want_lidar) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.lidar_topic, {kPointCloud2Type}));
    lidar_index = gate.Add(request.lidar_topic, kPointCloud2Type, count_of(request.lidar_topic));
  }
  struct Camera {
    size_t index;
    std::string topic;
    std::vector<ImageFile> files;
    size_t next = 0;
  };
  std::vector<Camera> cameras;
  for (const auto& topic : request.camera_topics) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, topic, {kCompressedImageType}));
    Camera cam;
    cam.topic = topic;
    cam.index = gate.Add(topic, kCompressedImageType, count_of(topic));
    int64_t bad = 0;
    LVICALIB_RETURN_IF_ERROR(LoadCameraStamps(topic.substr(1), &cam.files, &bad));
    for (int64_t i = 0; i < bad; ++i) {
      gate.Fail(cam.index, "unparsable line in stamps.csv");
    }
    cameras.push_back(std::move(cam));
  }

  // The next IMU sample, read ahead by one.
  std::optional<ImuSample> imu_next;
  auto advance_imu = [&]() {
    imu_next.reset();
    std::vector<std::string> f;
    while (imu_csv.Next(&f)) {
      ImuSample s;
      double v[6];
      bool ok = f.size() == 7 && ParseInt64(f[0], &s.t_ns);
      for (int i = 0; ok && i < 6; ++i) ok = ParseDouble(f[i + 1], &v[i]) && std::isfinite(v[i]);
      if (!ok) {
        gate.Fail(imu_index, imu_csv.Where() + ": expected t_ns and 6 finite numbers");
        continue;
      }
      s.omega_I = Eigen::Vector3d(v[0], v[1], v[2]);
      s.accel_I = Eigen::Vector3d(v[3], v[4], v[5]);
      imu_next = s;
      return;
    }
  };
  if (want_imu) advance_imu();
  size_t scan_next = 0;
  bool first_scan = true;

  constexpr int64_t kEnd = std::numeric_limits<int64_t>::max();
  while (true) {
    const int64_t t_imu = imu_next ? imu_next->t_ns : kEnd;
    const int64_t t_scan = want_lidar && scan_next < scans_.size() ? scans_[scan_next].stamp_ns : kEnd;
    int64_t t_cam = kEnd;
    Camera* cam_next = nullptr;
    for (auto& c : cameras) {
      if (c.next < c.files.size() && c.files[c.next].stamp_ns < t_cam) {
        t_cam = c.files[c.next].stamp_ns;
        cam_next = &c;
      }
    }
    const int64_t t = std::min({t_imu, t_scan, t_cam});
    if (t == kEnd) break;
    if (t == t_imu) {
      if (gate.Admit(imu_index, imu_next->t_ns) && handlers.on_imu) handlers.on_imu(*imu_next);
      advance_imu();
    } else if (t == t_scan) {
      const ScanFile& f = scans_[scan_next++];
      if (!gate.Admit(lidar_index, f.stamp_ns)) continue;
      auto scan = LoadScan(f, request.lidar_time, report, &first_scan);
      if (!scan.ok()) {
        --gate.stats(lidar_index).delivered;
        gate.Fail(lidar_index, scan.status().message());
        continue;
      }
      if (handlers.on_scan) handlers.on_scan(std::move(scan).value());
    } else {
      const ImageFile& f = cam_next->files[cam_next->next++];
      if (!gate.Admit(cam_next->index, f.stamp_ns)) continue;
      ImageMessage msg;
      msg.stamp_ns = f.stamp_ns;
      msg.topic = cam_next->topic;
      msg.compressed = true;
      msg.encoding = f.format;
      if (request.image_payloads) {
        const Status regular = internal::CheckRegularFile(f.path);
        std::ifstream in;
        if (regular.ok()) in.open(f.path, std::ios::binary);
        if (!regular.ok() || !in) {
          --gate.stats(cam_next->index).delivered;
          gate.Fail(cam_next->index, regular.ok() ? f.path + ": cannot open image" : regular.message());
          continue;
        }
        msg.data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      }
      if (handlers.on_image) handlers.on_image(std::move(msg));
    }
  }
  return gate.CheckEveryTopicDelivered(path_);
}

}  // namespace

StatusOr<std::unique_ptr<SensorSource>> OpenFolder(const std::string& path) {
  if (!IsDir(path)) {
    return Status::Error(path + ": no such directory");
  }
  auto source = std::make_unique<FolderSource>(path);
  LVICALIB_RETURN_IF_ERROR(source->Scan());
  return std::unique_ptr<SensorSource>(std::move(source));
}

}  // namespace lvicalib
