// ROS 2 bags in rosbag2's sqlite3 storage: a folder with metadata.yaml and
// its .db3 files, or one .db3 file. Messages are CDR (io/ros2_messages.h),
// streamed from SQLite in receive-time order, with the ROS 1 reader's
// guarantees (stream_common.h): per-topic monotonic stamps, undecodable
// messages dropped and counted, the same errors for a missing topic or a
// wrong type.
#include <sqlite3.h>
#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>

#include "lvicalib/io/mcap.h"
#include "lvicalib/io/pointcloud_decoder.h"
#include "lvicalib/io/ros2_messages.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/logging.h"
#include "../yaml/checked_yaml.h"
#include "stream_common.h"

namespace lvicalib {
namespace {

constexpr char kSqliteMagic[] = "SQLite format 3";  // followed by a NUL: 16 bytes

// One SQLite database, read only.
class Db {
 public:
  static StatusOr<std::unique_ptr<Db>> Open(const std::string& path) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
    if (rc != SQLITE_OK) {
      const std::string why = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
      sqlite3_close(db);
      return Status::Error(path + ": cannot be opened as SQLite: " + why);
    }
    return std::unique_ptr<Db>(new Db(path, db));
  }
  ~Db() { sqlite3_close(db_); }
  sqlite3* get() const { return db_; }
  const std::string& path() const { return path_; }
  std::string Error() const { return path_ + ": " + sqlite3_errmsg(db_); }

 private:
  Db(std::string path, sqlite3* db) : path_(std::move(path)), db_(db) {}
  std::string path_;
  sqlite3* db_;
};

class Statement {
 public:
  Statement(const Db& db, const char* sql) {
    if (sqlite3_prepare_v2(db.get(), sql, -1, &stmt_, nullptr) != SQLITE_OK) stmt_ = nullptr;
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  sqlite3_stmt* get() const { return stmt_; }
  explicit operator bool() const { return stmt_ != nullptr; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

struct Ros2Topic {
  int64_t id = 0;  // in its database
  std::string name, type, serialization;
};

class Rosbag2Source : public SensorSource {
 public:
  Rosbag2Source(std::string path, std::vector<std::unique_ptr<Db>> dbs,
                std::vector<std::vector<Ros2Topic>> db_topics, std::vector<TopicInfo> topics)
      : path_(std::move(path)), dbs_(std::move(dbs)), db_topics_(std::move(db_topics)), topics_(std::move(topics)) {}

  const std::string& path() const override { return path_; }
  std::vector<TopicInfo> Topics() const override { return topics_; }
  Status Read(const StreamRequest& request, const StreamHandlers& handlers, StreamReport* report) override;

 private:
  int64_t CountOf(const std::string& topic) const {
    const TopicInfo* t = FindTopic(topics_, topic);
    return t ? t->message_count : 0;
  }

  std::string path_;
  std::vector<std::unique_ptr<Db>> dbs_;
  std::vector<std::vector<Ros2Topic>> db_topics_;
  std::vector<TopicInfo> topics_;
};

Status Rosbag2Source::Read(const StreamRequest& request, const StreamHandlers& handlers, StreamReport* report) {
  StreamReport local;
  if (report == nullptr) report = &local;
  *report = StreamReport{};
  internal::TopicGate gate(report, request.end_ns, request.start_ns);
  enum class Kind { kImu, kCloud, kImage, kCompressed };
  std::map<std::string, std::pair<Kind, size_t>> wanted;
  auto type_of = [&](const std::string& name) {
    const TopicInfo* t = FindTopic(topics_, name);
    return t ? t->type : std::string();
  };
  if (!request.imu_topic.empty()) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.imu_topic, {kImuType}));
    wanted[request.imu_topic] = {Kind::kImu, gate.Add(request.imu_topic, kImuType, CountOf(request.imu_topic))};
  }
  if (!request.lidar_topic.empty()) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.lidar_topic, {kPointCloud2Type}));
    wanted[request.lidar_topic] = {Kind::kCloud,
                                   gate.Add(request.lidar_topic, kPointCloud2Type, CountOf(request.lidar_topic))};
  }
  for (const auto& cam : request.camera_topics) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, cam, {kImageType, kCompressedImageType}));
    const bool raw = IsRosType(type_of(cam), kImageType);
    wanted[cam] = {raw ? Kind::kImage : Kind::kCompressed,
                   gate.Add(cam, raw ? kImageType : kCompressedImageType, CountOf(cam))};
  }
  if (wanted.empty()) return Status::Ok();

  // The receive-time window: a second of slack on either side of the
  // stamps asked for, as the ROS 1 reader keeps.
  const int64_t lo = request.start_ns > INT64_MIN + 1000000000LL ? request.start_ns - 1000000000LL : INT64_MIN;
  const int64_t hi = request.end_ns < INT64_MAX - 1000000000LL ? request.end_ns + 1000000000LL : INT64_MAX;
  std::optional<PointCloudDecoder> decoder;
  for (size_t d = 0; d < dbs_.size(); ++d) {
    const Db& db = *dbs_[d];
    std::map<int64_t, std::pair<Kind, size_t>> by_id;
    std::map<int64_t, std::string> names;
    for (const Ros2Topic& t : db_topics_[d]) {
      auto it = wanted.find(t.name);
      if (it == wanted.end()) continue;
      if (t.serialization != "cdr") {
        return Status::Error(db.path() + ": topic '" + t.name + "' is serialized as '" + t.serialization +
                             "', not cdr");
      }
      by_id[t.id] = it->second;
      names[t.id] = t.name;
    }
    if (by_id.empty()) continue;
    Statement q(db,
                "SELECT topic_id, timestamp, data FROM messages WHERE timestamp >= ?1 AND timestamp <= ?2 "
                "ORDER BY timestamp, id");
    if (!q) return Status::Error(db.Error() + " (not a rosbag2 messages table?)");
    sqlite3_bind_int64(q.get(), 1, lo);
    sqlite3_bind_int64(q.get(), 2, hi);
    int rc;
    while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
      auto it = by_id.find(sqlite3_column_int64(q.get(), 0));
      if (it == by_id.end()) continue;
      const auto [kind, index] = it->second;
      const std::string& topic = names[it->first];
      const int64_t received = sqlite3_column_int64(q.get(), 1);
      const auto* data = static_cast<const uint8_t*>(sqlite3_column_blob(q.get(), 2));
      const size_t size = static_cast<size_t>(sqlite3_column_bytes(q.get(), 2));
      const std::string where = "message received at " + std::to_string(received) + " ns";
      switch (kind) {
        case Kind::kImu: {
          ImuSample s;
          ros2::Header h;
          if (Status st = ros2::DecodeImu(data, size, &s, &h); !st.ok()) {
            gate.Fail(index, where + ": " + st.message());
            break;
          }
          if (!s.omega_I.allFinite() || !s.accel_I.allFinite()) {
            gate.Fail(index, "IMU sample at " + std::to_string(s.t_ns) + " ns has NaN/Inf values");
            break;
          }
          if (gate.Admit(index, s.t_ns)) {
            gate.NoteFrame(index, h.frame_id);
            if (handlers.on_imu) handlers.on_imu(s);
          }
          break;
        }
        case Kind::kCloud: {
          RawCloud cloud;  // its layout; the points stay in SQLite's row
          const uint8_t* points = nullptr;
          size_t points_size = 0;
          ros2::Header h;
          if (Status st = ros2::DecodePointCloud2(data, size, &cloud.layout, &points, &points_size, &h); !st.ok()) {
            gate.Fail(index, where + ": " + st.message());
            break;
          }
          if (!decoder || !decoder->MatchesLayout(cloud.layout)) {
            auto created = PointCloudDecoder::Create(cloud.layout, request.lidar_time);
            if (!created.ok()) {
              return Status::Error(path_ + ": topic '" + topic + "' at stamp " + std::to_string(h.stamp_ns) +
                                   " ns: " + created.status().message() + " [layout: " + cloud.layout.Describe() +
                                   "]");
            }
            if (!decoder) {
              report->lidar_time_used = created->time_spec();
              report->lidar_layout = cloud.layout.Describe();
              LOG(INFO) << "'" << topic << "': per-point time " << created->time_spec().Describe()
                        << (request.lidar_time.IsAuto() ? " (auto-detected)" : " (configured)");
            }
            decoder = std::move(created).value();
          }
          if (!gate.Admit(index, h.stamp_ns)) break;
          LidarScan scan;
          scan.frame_id = h.frame_id;
          const Status st = decoder->Decode(points, points_size, cloud.layout.width,
                                            cloud.layout.height, cloud.layout.row_step, h.stamp_ns, &scan);
          if (!st.ok()) {
            --report->topics[index].delivered;
            gate.Fail(index, "cloud at " + std::to_string(h.stamp_ns) + " ns: " + st.message());
            break;
          }
          gate.NoteFrame(index, scan.frame_id);
          if (handlers.on_scan) handlers.on_scan(std::move(scan));
          break;
        }
        case Kind::kImage:
        case Kind::kCompressed: {
          ImageMessage m;
          const Status st = kind == Kind::kImage ? ros2::DecodeImage(data, size, &m)
                                                 : ros2::DecodeCompressedImage(data, size, &m);
          if (!st.ok()) {
            gate.Fail(index, where + ": " + st.message());
            break;
          }
          m.topic = topic;
          if (!request.image_payloads) m.data.clear();
          if (gate.Admit(index, m.stamp_ns)) {
            gate.NoteFrame(index, m.frame_id);
            if (handlers.on_image) handlers.on_image(std::move(m));
          }
          break;
        }
      }
    }
    if (rc != SQLITE_DONE) return Status::Error(db.Error() + " (while reading its messages: truncated or corrupt?)");
  }
  return gate.CheckEveryTopicDelivered(path_);
}

// Regular files only: opening a FIFO would wait for a writer forever.
bool IsRegularFile(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool HasSqliteMagic(const std::string& path) {
  if (!IsRegularFile(path)) return false;
  std::ifstream f(path, std::ios::binary);
  char head[16] = {};
  f.read(head, sizeof(head));
  return f.gcount() == 16 && std::memcmp(head, kSqliteMagic, sizeof(kSqliteMagic)) == 0;
}

// The topics of one database, with their message counts.
Status ReadTopics(const Db& db, std::vector<Ros2Topic>* topics, std::map<std::string, int64_t>* counts) {
  Statement t(db, "SELECT id, name, type, serialization_format FROM topics ORDER BY id");
  if (!t) return Status::Error(db.Error() + " (not a rosbag2 sqlite3 file: no topics table)");
  while (sqlite3_step(t.get()) == SQLITE_ROW) {
    Ros2Topic r;
    r.id = sqlite3_column_int64(t.get(), 0);
    auto text = [&](int i) {
      const unsigned char* s = sqlite3_column_text(t.get(), i);
      return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    r.name = text(1);
    r.type = text(2);
    r.serialization = text(3);
    topics->push_back(r);
  }
  Statement c(db, "SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id");
  if (!c) return Status::Error(db.Error() + " (not a rosbag2 sqlite3 file: no messages table)");
  std::map<int64_t, int64_t> by_id;
  int rc;
  while ((rc = sqlite3_step(c.get())) == SQLITE_ROW) by_id[sqlite3_column_int64(c.get(), 0)] = sqlite3_column_int64(c.get(), 1);
  if (rc != SQLITE_DONE) return Status::Error(db.Error() + " (while counting its messages: truncated or corrupt?)");
  for (const Ros2Topic& r : *topics) (*counts)[r.name] += by_id[r.id];
  return Status::Ok();
}

}  // namespace

bool IsRosbag2(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return false;
  if (S_ISDIR(st.st_mode)) return IsRegularFile(path + "/metadata.yaml");
  return S_ISREG(st.st_mode) && HasSqliteMagic(path);
}

StatusOr<std::unique_ptr<SensorSource>> OpenRosbag2(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return Status::Error(path + ": no such file or directory");
  std::vector<std::string> files;
  std::string storage;
  if (S_ISDIR(st.st_mode)) {
    const std::string meta = path + "/metadata.yaml";
    if (!IsRegularFile(meta)) return Status::Error(meta + ": missing, or not a regular file (a rosbag2 folder has one)");
    // ros2 bag writes about 20 lines per topic and per split file; 16 MiB
    // holds some 100,000 of them, far beyond any recording.
    constexpr std::int64_t kMaxMetadataBytes = 16 << 20;
    auto loaded = internal::LoadCheckedYamlFile(meta, kMaxMetadataBytes, "rosbag2 metadata.yaml");
    if (!loaded.ok()) return loaded.status();
    const YAML::Node m = *loaded;
    try {
      const YAML::Node info = m["rosbag2_bagfile_information"];
      if (!info) return Status::Error(meta + ": no rosbag2_bagfile_information: not a rosbag2 metadata file");
      storage = info["storage_identifier"] ? info["storage_identifier"].as<std::string>() : "";
      if (storage != "sqlite3" && storage != "mcap") {
        return Status::Error(meta + ": storage_identifier '" + storage + "' is not supported (sqlite3 and mcap are)");
      }
      const std::string compression =
          info["compression_format"] ? info["compression_format"].as<std::string>() : std::string();
      if (!compression.empty()) {
        return Status::Error(meta + ": compression_format '" + compression +
                             "' (a compressed rosbag2) is not supported; `ros2 bag decompress` writes a plain copy");
      }
      for (const auto& f : info["relative_file_paths"]) {
        const std::string name = f.as<std::string>();
        if (name.empty() || name[0] == '/' || name.find("..") != std::string::npos) {
          return Status::Error(meta + ": relative_file_paths entry '" + name + "' leaves the bag's folder");
        }
        files.push_back(path + "/" + name);
      }
    } catch (const YAML::Exception& e) {
      return Status::Error(meta + ": " + e.what());
    }
    if (files.empty()) return Status::Error(meta + ": relative_file_paths lists no file");
    if (storage == "mcap") {
      // A rosbag2 folder of MCAP storage: its file is a whole MCAP.
      if (files.size() != 1) {
        return Status::Error(meta + ": " + std::to_string(files.size()) +
                             " MCAP files; lvicalib reads a rosbag2 folder of one (give each .mcap as --bag)");
      }
      if (!IsMcap(files[0])) return Status::Error(files[0] + ": missing, or not an MCAP file (listed by metadata.yaml)");
      return OpenMcap(files[0]);
    }
  } else {
    if (!HasSqliteMagic(path)) return Status::Error(path + ": not a SQLite file (a rosbag2 .db3 is expected)");
    files.push_back(path);
  }
  std::vector<std::unique_ptr<Db>> dbs;
  std::vector<std::vector<Ros2Topic>> db_topics;
  std::map<std::string, int64_t> counts;
  std::map<std::string, std::string> types;
  for (const std::string& f : files) {
    if (!HasSqliteMagic(f)) return Status::Error(f + ": missing, or not a SQLite file (listed by metadata.yaml)");
    auto db = Db::Open(f);
    if (!db.ok()) return db.status();
    std::vector<Ros2Topic> topics;
    LVICALIB_RETURN_IF_ERROR(ReadTopics(**db, &topics, &counts));
    for (const Ros2Topic& t : topics) {
      auto [it, inserted] = types.emplace(t.name, t.type);
      if (!inserted && it->second != t.type) {
        return Status::Error(f + ": topic '" + t.name + "' carries two message types, " + it->second + " and " +
                             t.type);
      }
    }
    dbs.push_back(std::move(db).value());
    db_topics.push_back(std::move(topics));
  }
  std::vector<TopicInfo> topics;
  for (const auto& [name, type] : types) topics.push_back(TopicInfo{name, type, counts[name]});
  return std::unique_ptr<SensorSource>(
      std::make_unique<Rosbag2Source>(path, std::move(dbs), std::move(db_topics), std::move(topics)));
}

}  // namespace lvicalib
