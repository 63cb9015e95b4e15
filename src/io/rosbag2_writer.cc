#include <sqlite3.h>
#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "lvicalib/io/ros2_messages.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/output_files.h"

namespace lvicalib {

struct Rosbag2Writer::Impl {
  std::string folder, db_name;
  sqlite3* db = nullptr;
  sqlite3_stmt* insert = nullptr;
  struct Topic {
    int64_t id;
    std::string type;
    int64_t count = 0;
  };
  std::map<std::string, Topic> topics;
  int64_t first_ns = INT64_MAX, last_ns = INT64_MIN, messages = 0;
  bool closed = false;

  ~Impl() {
    sqlite3_finalize(insert);
    sqlite3_close(db);
  }

  Status Exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string why = err ? err : "unknown error";
      sqlite3_free(err);
      return Status::Error(folder + "/" + db_name + ": " + why);
    }
    return Status::Ok();
  }

  Status Write(const std::string& topic, const char* type, int64_t stamp_ns, const std::vector<uint8_t>& cdr) {
    auto it = topics.find(topic);
    if (it == topics.end()) {
      const int64_t id = static_cast<int64_t>(topics.size()) + 1;
      sqlite3_stmt* t = nullptr;
      sqlite3_prepare_v2(db,
                         "INSERT INTO topics (id, name, type, serialization_format, offered_qos_profiles) "
                         "VALUES (?1, ?2, ?3, 'cdr', '')",
                         -1, &t, nullptr);
      sqlite3_bind_int64(t, 1, id);
      sqlite3_bind_text(t, 2, topic.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(t, 3, type, -1, SQLITE_TRANSIENT);
      const int rc = sqlite3_step(t);
      sqlite3_finalize(t);
      if (rc != SQLITE_DONE) return Status::Error(folder + ": topic '" + topic + "': " + sqlite3_errmsg(db));
      it = topics.emplace(topic, Topic{id, type}).first;
    } else if (it->second.type != type) {
      return Status::Error(folder + ": topic '" + topic + "' written as " + it->second.type + " and " + type);
    }
    sqlite3_reset(insert);
    sqlite3_bind_int64(insert, 1, it->second.id);
    sqlite3_bind_int64(insert, 2, stamp_ns);
    sqlite3_bind_blob64(insert, 3, cdr.data(), cdr.size(), SQLITE_STATIC);
    if (sqlite3_step(insert) != SQLITE_DONE) {
      return Status::Error(folder + "/" + db_name + ": writing a message of '" + topic + "': " + sqlite3_errmsg(db));
    }
    ++it->second.count;
    ++messages;
    first_ns = std::min(first_ns, stamp_ns);
    last_ns = std::max(last_ns, stamp_ns);
    return Status::Ok();
  }
};

Rosbag2Writer::Rosbag2Writer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Rosbag2Writer::~Rosbag2Writer() {
  if (impl_ && !impl_->closed) (void)Close();
}

std::string Rosbag2Writer::DatabaseName(const std::string& folder) {
  std::string base = std::filesystem::path(folder).filename().string();
  if (base.empty()) base = std::filesystem::path(folder).parent_path().filename().string();
  return base + "_0.db3";
}

StatusOr<std::unique_ptr<Rosbag2Writer>> Rosbag2Writer::Create(const std::string& folder,
                                                               const std::string& db_write_path) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) return Status::Error(folder + ": cannot create the bag's folder: " + ec.message());
  auto impl = std::make_unique<Impl>();
  impl->folder = folder;
  impl->db_name = DatabaseName(folder);
  const std::string path = db_write_path.empty() ? folder + "/" + impl->db_name : db_write_path;
  std::filesystem::remove(path, ec);  // a leftover of the same name would be appended to
  if (sqlite3_open_v2(path.c_str(), &impl->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    return Status::Error(path + ": cannot be created: " + sqlite3_errmsg(impl->db));
  }
  // rosbag2's schema (sqlite3 storage plugin); one transaction for the whole
  // bag, without a journal: a bag that is not closed is not a bag anyway.
  LVICALIB_RETURN_IF_ERROR(impl->Exec(
      "PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;"
      "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
      "INSERT INTO schema VALUES (3, 'humble');"
      "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);"
      "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
      "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
      "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
      "data BLOB NOT NULL);"
      "BEGIN;"));
  if (sqlite3_prepare_v2(impl->db, "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)", -1,
                         &impl->insert, nullptr) != SQLITE_OK) {
    return Status::Error(path + ": " + sqlite3_errmsg(impl->db));
  }
  return std::unique_ptr<Rosbag2Writer>(new Rosbag2Writer(std::move(impl)));
}

Status Rosbag2Writer::WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s) {
  return impl_->Write(topic, ros2::kImuType, s.t_ns, ros2::EncodeImu({s.t_ns, frame_id}, s));
}

Status Rosbag2Writer::WriteCloud(const std::string& topic, const std::string& frame_id, int64_t stamp_ns,
                                 const CloudLayout& layout, const std::vector<uint8_t>& data) {
  return impl_->Write(topic, ros2::kPointCloud2Type, stamp_ns,
                      ros2::EncodePointCloud2({stamp_ns, frame_id}, layout, data));
}

Status Rosbag2Writer::WriteImage(const ImageMessage& msg) {
  return impl_->Write(msg.topic, msg.compressed ? ros2::kCompressedImageType : ros2::kImageType, msg.stamp_ns,
                      ros2::EncodeImage(msg));
}

Status Rosbag2Writer::Close() {
  Impl& m = *impl_;
  if (m.closed) return Status::Ok();
  m.closed = true;
  LVICALIB_RETURN_IF_ERROR(m.Exec("COMMIT; CREATE INDEX timestamp_idx ON messages (timestamp ASC);"));
  sqlite3_finalize(m.insert);
  m.insert = nullptr;
  if (sqlite3_close(m.db) != SQLITE_OK) return Status::Error(m.folder + "/" + m.db_name + ": " + sqlite3_errmsg(m.db));
  m.db = nullptr;
  const int64_t start = m.messages ? m.first_ns : 0, duration = m.messages ? m.last_ns - m.first_ns : 0;
  std::ostringstream y;
  y << "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
    << "  duration:\n    nanoseconds: " << duration << "\n  starting_time:\n    nanoseconds_since_epoch: " << start
    << "\n  message_count: " << m.messages << "\n  topics_with_message_count:\n";
  for (const auto& [name, t] : m.topics) {
    y << "    - topic_metadata:\n        name: \"" << name << "\"\n        type: " << t.type
      << "\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: " << t.count
      << "\n";
  }
  y << "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - " << m.db_name
    << "\n  files:\n    - path: " << m.db_name << "\n      starting_time:\n        nanoseconds_since_epoch: " << start
    << "\n      duration:\n        nanoseconds: " << duration << "\n      message_count: " << m.messages << "\n";
  return WriteFileAtomically(m.folder + "/metadata.yaml", y.str());
}

}  // namespace lvicalib
