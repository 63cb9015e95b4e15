#include "lvicalib/io/recording_writer.h"

#include "lvicalib/io/mcap.h"
#include "lvicalib/io/rosbag2.h"

namespace lvicalib {
namespace {

template <typename W>
class Adapter : public RecordingWriter {
 public:
  explicit Adapter(std::unique_ptr<W> w) : w_(std::move(w)) {}
  Status WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s) override {
    return w_->WriteImu(topic, frame_id, s);
  }
  Status WriteCloud(const std::string& topic, const std::string& frame_id, int64_t stamp_ns,
                    const CloudLayout& layout, const std::vector<uint8_t>& data) override {
    return w_->WriteCloud(topic, frame_id, stamp_ns, layout, data);
  }
  Status WriteImage(const ImageMessage& msg) override { return w_->WriteImage(msg); }
  Status Close() override { return w_->Close(); }

 private:
  std::unique_ptr<W> w_;
};

}  // namespace

StatusOr<RecordingFormat> ParseRecordingFormat(const std::string& name) {
  if (name == "ros1") return RecordingFormat::kRos1;
  if (name == "sqlite3") return RecordingFormat::kSqlite3;
  if (name == "mcap") return RecordingFormat::kMcap;
  return Status::Error("recording format '" + name + "' is not ros1, sqlite3 or mcap");
}

std::string RecordingFormatName(RecordingFormat f) {
  return f == RecordingFormat::kRos1 ? "ros1" : f == RecordingFormat::kSqlite3 ? "sqlite3" : "mcap";
}

StatusOr<std::unique_ptr<RecordingWriter>> CreateRecordingWriter(RecordingFormat format, const std::string& path,
                                                                 const std::string& write_path,
                                                                 BagCompression compression, size_t mcap_chunk_bytes) {
  if (format == RecordingFormat::kRos1) {
    auto w = BagWriter::Create(write_path, compression);
    if (!w.ok()) return w.status();
    return std::unique_ptr<RecordingWriter>(std::make_unique<Adapter<BagWriter>>(std::move(w).value()));
  }
  if (format == RecordingFormat::kMcap) {
    const McapCompression c = compression == BagCompression::kLz4   ? McapCompression::kLz4
                              : compression == BagCompression::kBz2 ? McapCompression::kZstd
                                                                    : McapCompression::kNone;
    auto w = McapWriter::Create(write_path, c, mcap_chunk_bytes);
    if (!w.ok()) return w.status();
    return std::unique_ptr<RecordingWriter>(std::make_unique<Adapter<McapWriter>>(std::move(w).value()));
  }
  auto w = Rosbag2Writer::Create(path, write_path);
  if (!w.ok()) return w.status();
  return std::unique_ptr<RecordingWriter>(std::make_unique<Adapter<Rosbag2Writer>>(std::move(w).value()));
}

}  // namespace lvicalib
