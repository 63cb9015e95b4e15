// The MCAP reader (io/mcap.h): the summary when there is a sound one, else a
// linear scan; chunks decompressed and CRC-checked; CDR messages decoded as
// the rosbag2 reader does, with the ROS 1 reader's guarantees
// (stream_common.h).
#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <functional>
#include <map>
#include <optional>

#include "lvicalib/io/mcap.h"
#include "lvicalib/io/ros2_messages.h"
#include "lvicalib/logging.h"
#include "inflation_bounds.h"
#include "mcap_format.h"
#include "stream_common.h"

namespace lvicalib {
namespace {

using mcap::Span;

// The largest chunk lvicalib decompresses, bytes: writers make chunks of a
// few MB (a 128-ring sweep is 8 MB); a larger size in a chunk's header is a
// damaged file, refused before allocating.
constexpr uint64_t kMaxChunkBytes = uint64_t{1} << 30;

struct Channel {
  uint16_t schema_id = 0;
  std::string topic, encoding;
};

struct ChunkRef {
  uint64_t start_time = 0, end_time = 0, offset = 0, length = 0;
};

class File {
 public:
  ~File() {
    if (fd_ >= 0) ::close(fd_);
  }
  Status Open(const std::string& path) {
    path_ = path;
    // Not opened unless a regular file: opening a FIFO would wait for a
    // writer forever.
    struct stat pre;
    if (stat(path.c_str(), &pre) != 0) return Status::Error(path + ": no such file");
    if (!S_ISREG(pre.st_mode)) return Status::Error(path + ": not a regular file");
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd_ < 0) return Status::Error(path + ": cannot be opened");
    struct stat st;
    if (fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) return Status::Error(path + ": not a regular file");
    size_ = static_cast<uint64_t>(st.st_size);
    return Status::Ok();
  }
  uint64_t size() const { return size_; }
  bool ReadAt(uint64_t offset, size_t n, uint8_t* out) const {
    if (offset > size_ || size_ - offset < n) return false;
    size_t done = 0;
    while (done < n) {
      const ssize_t r = ::pread(fd_, out + done, n - done, static_cast<off_t>(offset + done));
      if (r <= 0) return false;
      done += static_cast<size_t>(r);
    }
    return true;
  }

 private:
  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
};

// One record read from the file: its opcode and body.
struct Record {
  uint8_t op = 0;
  std::vector<uint8_t> body;
  uint64_t end = 0;  // the offset after it
};

// The record at `offset`; nullopt (with `why`) when it runs past the file.
std::optional<Record> ReadRecord(const File& f, uint64_t offset, std::string* why) {
  uint8_t prefix[mcap::kRecordPrefix];
  if (!f.ReadAt(offset, sizeof(prefix), prefix)) {
    *why = "a record at byte " + std::to_string(offset) + " is cut short";
    return std::nullopt;
  }
  uint64_t len = 0;
  std::memcpy(&len, prefix + 1, 8);
  if (len > f.size() - offset - mcap::kRecordPrefix) {
    *why = "the record at byte " + std::to_string(offset) + " (opcode " + std::to_string(prefix[0]) + ") claims " +
           std::to_string(len) + " bytes, past the end of the file";
    return std::nullopt;
  }
  if (prefix[0] == mcap::kChunk && len > kMaxChunkBytes + 1024) {
    *why = "the chunk at byte " + std::to_string(offset) + " is " + std::to_string(len) + " bytes, above 1 GiB";
    return std::nullopt;
  }
  Record r;
  r.op = prefix[0];
  r.body.resize(static_cast<size_t>(len));
  if (!f.ReadAt(offset + mcap::kRecordPrefix, r.body.size(), r.body.data())) {
    *why = "the record at byte " + std::to_string(offset) + " could not be read";
    return std::nullopt;
  }
  r.end = offset + mcap::kRecordPrefix + len;
  return r;
}

// A chunk's records, decompressed into `out` (or, uncompressed, left where
// they are) and CRC-checked: [*records, *records + *n).
Status Decompress(const std::string& where, const uint8_t* body, size_t size, std::vector<uint8_t>* out,
                  const uint8_t** records_out, size_t* n_out) {
  Span s(body, size);
  uint64_t start = 0, end = 0, usize = 0;
  uint32_t crc = 0;
  std::string compression;
  const uint8_t* records = nullptr;
  size_t n = 0;
  if (!s.Get(&start) || !s.Get(&end) || !s.Get(&usize) || !s.Get(&crc) || !s.String(&compression) ||
      !s.Bytes<uint64_t>(&records, &n)) {
    return Status::Error(where + ": its header is cut short");
  }
  if (usize > kMaxChunkBytes) return Status::Error(where + ": " + std::to_string(usize) + " bytes uncompressed, above 1 GiB");
  if (compression.empty()) {
    if (n != usize) return Status::Error(where + ": " + std::to_string(n) + " bytes, its header says " + std::to_string(usize));
    *records_out = records;
    *n_out = n;
  } else if (compression == "zstd") {
    // Inflated into a buffer that grows with the output (inflation_bounds.h).
    ZSTD_DCtx* ctx = ZSTD_createDCtx();
    if (ctx == nullptr) return Status::Error(where + ": zstd context");
    out->resize(internal::FirstInflateCapacity(n, usize));
    ZSTD_inBuffer in{records, n, 0};
    ZSTD_outBuffer o{out->data(), out->size(), 0};
    size_t left = 1;  // ZSTD_decompressStream's: 0 once a frame is whole and flushed
    for (;;) {
      if (o.pos == o.size && out->size() < usize) {
        out->resize(internal::NextInflateCapacity(out->size(), usize));
        o.dst = out->data();
        o.size = out->size();
      }
      const size_t in_before = in.pos, out_before = o.pos;
      left = ZSTD_decompressStream(ctx, &o, &in);
      if (ZSTD_isError(left)) {
        const std::string e = ZSTD_getErrorName(left);
        ZSTD_freeDCtx(ctx);
        return Status::Error(where + ": zstd: " + e);
      }
      if (left == 0 && in.pos == in.size) break;                // every frame whole
      if (in.pos == in_before && o.pos == out_before) break;  // input ended, or output at the stated size
    }
    ZSTD_freeDCtx(ctx);
    if (left != 0 && o.pos == usize) {
      return Status::Error(where + ": zstd data go on past the " + std::to_string(usize) + " bytes its header says");
    }
    if (left != 0) {
      return Status::Error(where + ": zstd data end inside a frame, after " + std::to_string(o.pos) + " of the " +
                           std::to_string(usize) + " bytes its header says");
    }
    if (o.pos != usize) return Status::Error(where + ": zstd gave " + std::to_string(o.pos) + " bytes, its header says " + std::to_string(usize));
    *records_out = out->data();
    *n_out = static_cast<size_t>(usize);
  } else if (compression == "lz4") {
    if (usize > internal::kMaxLz4Inflation * n) {
      return Status::Error(where + ": its header says " + std::to_string(usize) + " bytes uncompressed, more than " +
                           std::to_string(n) + " bytes of lz4 can hold (at most " +
                           std::to_string(internal::kMaxLz4Inflation) + " times as many)");
    }
    out->resize(static_cast<size_t>(usize));
    *records_out = out->data();
    *n_out = out->size();
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) return Status::Error(where + ": lz4 context");
    size_t in_pos = 0, out_pos = 0;
    size_t hint = 1;
    while (hint != 0 && in_pos < n) {
      size_t in_n = n - in_pos, out_n = out->size() - out_pos;
      hint = LZ4F_decompress(ctx, out->data() + out_pos, &out_n, records + in_pos, &in_n, nullptr);
      if (LZ4F_isError(hint)) {
        const std::string e = LZ4F_getErrorName(hint);
        LZ4F_freeDecompressionContext(ctx);
        return Status::Error(where + ": lz4: " + e);
      }
      in_pos += in_n;
      out_pos += out_n;
      if (in_n == 0 && out_n == 0) break;
    }
    LZ4F_freeDecompressionContext(ctx);
    if (out_pos != usize) return Status::Error(where + ": lz4 gave " + std::to_string(out_pos) + " bytes, its header says " + std::to_string(usize));
  } else {
    return Status::Error(where + ": compression '" + compression + "' is not supported (zstd, lz4 or none)");
  }
  if (crc != 0) {
    const uint32_t got = static_cast<uint32_t>(crc32(0L, *records_out, static_cast<uInt>(*n_out)));
    if (got != crc) return Status::Error(where + ": CRC mismatch (the chunk is corrupt)");
  }
  return Status::Ok();
}

// What the file holds: channels, schema names, and where the messages are.
struct Index {
  std::map<uint16_t, Channel> channels;
  std::map<uint16_t, std::string> schemas;  // id -> name, e.g. "sensor_msgs/msg/Imu"
  std::map<uint16_t, int64_t> counts;
  std::vector<ChunkRef> chunks;  // from the summary (empty: scan linearly)
  bool from_summary = false;
  uint64_t data_start = 0;
};

bool ParseSchema(Span s, Index* ix) {
  uint16_t id = 0;
  std::string name, encoding;
  if (!s.Get(&id) || !s.String(&name) || !s.String(&encoding)) return false;
  ix->schemas[id] = name;
  return true;
}

bool ParseChannel(Span s, Index* ix) {
  uint16_t id = 0;
  Channel c;
  if (!s.Get(&id) || !s.Get(&c.schema_id) || !s.String(&c.topic) || !s.String(&c.encoding)) return false;
  ix->channels[id] = c;
  return true;
}

// The summary section, when the footer points to a sound one.
bool ReadSummary(const File& f, Index* ix, std::string* why) {
  if (f.size() < sizeof(mcap::kMagic) * 2 + mcap::kFooterRecord) return false;
  uint8_t tail[mcap::kFooterRecord + 8];
  if (!f.ReadAt(f.size() - sizeof(tail), sizeof(tail), tail)) return false;
  if (std::memcmp(tail + mcap::kFooterRecord, mcap::kMagic, 8) != 0 || tail[0] != mcap::kFooter) {
    *why = "no footer (the recording did not finish?)";
    return false;
  }
  uint64_t len = 0, summary_start = 0;
  uint32_t summary_crc = 0;
  std::memcpy(&len, tail + 1, 8);
  std::memcpy(&summary_start, tail + 9, 8);
  std::memcpy(&summary_crc, tail + 25, 4);
  const uint64_t footer_at = f.size() - sizeof(tail);
  if (len != 20 || summary_start == 0) return false;  // no summary
  if (summary_start >= footer_at) {
    *why = "the footer's summary_start is past the footer";
    return false;
  }
  std::vector<uint8_t> summary(static_cast<size_t>(footer_at - summary_start));
  if (!f.ReadAt(summary_start, summary.size(), summary.data())) return false;
  if (summary_crc != 0) {
    uLong crc = crc32(0L, summary.data(), static_cast<uInt>(summary.size()));
    crc = crc32(crc, tail, 1 + 8 + 8 + 8);  // the footer's opcode, length and offsets
    if (static_cast<uint32_t>(crc) != summary_crc) {
      *why = "the summary's CRC does not match";
      return false;
    }
  }
  Index s;
  bool stats = false;
  for (size_t pos = 0; pos + mcap::kRecordPrefix <= summary.size();) {
    uint64_t n = 0;
    std::memcpy(&n, summary.data() + pos + 1, 8);
    if (n > summary.size() - pos - mcap::kRecordPrefix) {
      *why = "a summary record runs past the summary";
      return false;
    }
    Span body(summary.data() + pos + mcap::kRecordPrefix, static_cast<size_t>(n));
    switch (summary[pos]) {
      case mcap::kSchema:
        if (!ParseSchema(body, &s)) return false;
        break;
      case mcap::kChannel:
        if (!ParseChannel(body, &s)) return false;
        break;
      case mcap::kChunkIndex: {
        ChunkRef c;
        if (!body.Get(&c.start_time) || !body.Get(&c.end_time) || !body.Get(&c.offset) || !body.Get(&c.length)) {
          return false;
        }
        if (c.offset >= f.size() || c.length > f.size() - c.offset) {
          *why = "a chunk index points past the end of the file";
          return false;
        }
        s.chunks.push_back(c);
        break;
      }
      case mcap::kStatistics: {
        uint64_t messages = 0, t0 = 0, t1 = 0;
        uint16_t schemas = 0;
        uint32_t channels = 0, attachments = 0, metadata = 0, chunks = 0, map_bytes = 0;
        if (!body.Get(&messages) || !body.Get(&schemas) || !body.Get(&channels) || !body.Get(&attachments) ||
            !body.Get(&metadata) || !body.Get(&chunks) || !body.Get(&t0) || !body.Get(&t1) ||
            !body.Get(&map_bytes) || map_bytes > body.left()) {
          return false;
        }
        for (uint32_t k = 0; k + 10 <= map_bytes; k += 10) {
          uint16_t id = 0;
          uint64_t count = 0;
          body.Get(&id);
          body.Get(&count);
          s.counts[id] = static_cast<int64_t>(std::min<uint64_t>(count, INT64_MAX));
        }
        stats = true;
        break;
      }
      default:
        break;
    }
    pos += mcap::kRecordPrefix + static_cast<size_t>(n);
  }
  if (!stats || s.chunks.empty()) return false;  // counts or chunks unknown: scan
  std::stable_sort(s.chunks.begin(), s.chunks.end(),
                   [](const ChunkRef& a, const ChunkRef& b) { return a.start_time < b.start_time; });
  s.from_summary = true;
  s.data_start = ix->data_start;
  *ix = std::move(s);
  return true;
}

// A message of a chunk or of the data section.
struct Msg {
  uint16_t channel;
  uint64_t log_time;
  const uint8_t* data;
  size_t size;
};

// The records of a chunk (or of a run of the data section): schemas and
// channels into `ix`, messages into `out`.
bool ParseRecords(const uint8_t* p, size_t n, Index* ix, std::vector<Msg>* out) {
  for (size_t pos = 0; pos + mcap::kRecordPrefix <= n;) {
    uint64_t len = 0;
    std::memcpy(&len, p + pos + 1, 8);
    if (len > n - pos - mcap::kRecordPrefix) return false;
    Span body(p + pos + mcap::kRecordPrefix, static_cast<size_t>(len));
    switch (p[pos]) {
      case mcap::kSchema:
        if (!ParseSchema(body, ix)) return false;
        break;
      case mcap::kChannel:
        if (!ParseChannel(body, ix)) return false;
        break;
      case mcap::kMessage: {
        Msg m;
        uint32_t sequence = 0;
        uint64_t publish_time = 0;
        if (!body.Get(&m.channel) || !body.Get(&sequence) || !body.Get(&m.log_time) || !body.Get(&publish_time)) {
          return false;
        }
        m.data = body.here();
        m.size = body.left();
        out->push_back(m);
        break;
      }
      default:
        break;
    }
    pos += mcap::kRecordPrefix + static_cast<size_t>(len);
  }
  return true;
}

// Walks the data section record by record: each chunk decompressed, its
// records and the bare ones handed to `on_records` (the bytes stay valid
// during the call). Stops at DataEnd, the footer, or a record cut short
// (warned: a recording that did not finish).
Status ScanData(const File& f, const std::string& path, uint64_t from,
                const std::function<Status(const uint8_t*, size_t, uint64_t)>& on_records) {
  std::vector<uint8_t> chunk;
  for (uint64_t offset = from; offset < f.size();) {
    std::string why;
    auto r = ReadRecord(f, offset, &why);
    if (!r) {
      LOG(WARNING) << path << ": " << why << ": read up to there";
      return Status::Ok();
    }
    if (r->op == mcap::kDataEnd || r->op == mcap::kFooter) return Status::Ok();
    if (r->op == mcap::kChunk) {
      const uint8_t* records = nullptr;
      size_t n = 0;
      LVICALIB_RETURN_IF_ERROR(Decompress(path + ": the chunk at byte " + std::to_string(offset), r->body.data(),
                                          r->body.size(), &chunk, &records, &n));
      LVICALIB_RETURN_IF_ERROR(on_records(records, n, offset));
    } else if (r->op == mcap::kSchema || r->op == mcap::kChannel || r->op == mcap::kMessage) {
      // A bare record: hand it over with its prefix.
      std::vector<uint8_t> one(mcap::kRecordPrefix + r->body.size());
      one[0] = r->op;
      const uint64_t len = r->body.size();
      std::memcpy(one.data() + 1, &len, 8);
      std::copy(r->body.begin(), r->body.end(), one.begin() + mcap::kRecordPrefix);
      LVICALIB_RETURN_IF_ERROR(on_records(one.data(), one.size(), offset));
    }
    offset = r->end;
  }
  return Status::Ok();
}

class McapSource : public SensorSource {
 public:
  McapSource(std::string path, std::unique_ptr<File> file, Index index, std::vector<TopicInfo> topics)
      : path_(std::move(path)), file_(std::move(file)), ix_(std::move(index)), topics_(std::move(topics)) {}
  const std::string& path() const override { return path_; }
  std::vector<TopicInfo> Topics() const override { return topics_; }
  Status Read(const StreamRequest& request, const StreamHandlers& handlers, StreamReport* report) override;

 private:
  std::string path_;
  std::unique_ptr<File> file_;
  Index ix_;
  std::vector<TopicInfo> topics_;
};

Status McapSource::Read(const StreamRequest& request, const StreamHandlers& handlers, StreamReport* report) {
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
  auto count_of = [&](const std::string& name) {
    const TopicInfo* t = FindTopic(topics_, name);
    return t ? t->message_count : int64_t{0};
  };
  if (!request.imu_topic.empty()) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.imu_topic, {kImuType}));
    wanted[request.imu_topic] = {Kind::kImu, gate.Add(request.imu_topic, kImuType, count_of(request.imu_topic))};
  }
  if (!request.lidar_topic.empty()) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, request.lidar_topic, {kPointCloud2Type}));
    wanted[request.lidar_topic] = {Kind::kCloud,
                                   gate.Add(request.lidar_topic, kPointCloud2Type, count_of(request.lidar_topic))};
  }
  for (const auto& cam : request.camera_topics) {
    LVICALIB_RETURN_IF_ERROR(CheckTopic(topics_, path_, cam, {kImageType, kCompressedImageType}));
    const bool raw = IsRosType(type_of(cam), kImageType);
    wanted[cam] = {raw ? Kind::kImage : Kind::kCompressed,
                   gate.Add(cam, raw ? kImageType : kCompressedImageType, count_of(cam))};
  }
  if (wanted.empty()) return Status::Ok();
  const uint64_t lo = request.start_ns > 1000000000LL ? static_cast<uint64_t>(request.start_ns - 1000000000LL) : 0;
  const uint64_t hi = request.end_ns < INT64_MAX - 1000000000LL ? static_cast<uint64_t>(request.end_ns + 1000000000LL)
                                                                : UINT64_MAX;
  Index ix = ix_;  // channels met in the data (a scan) add to it
  std::optional<PointCloudDecoder> decoder;
  std::vector<Msg> msgs;
  Status structural = Status::Ok();
  auto deliver = [&](const uint8_t* p, size_t n, uint64_t at) -> Status {
    msgs.clear();
    if (!ParseRecords(p, n, &ix, &msgs)) {
      return Status::Error(path_ + ": the records at byte " + std::to_string(at) + " are malformed");
    }
    std::stable_sort(msgs.begin(), msgs.end(), [](const Msg& a, const Msg& b) { return a.log_time < b.log_time; });
    for (const Msg& m : msgs) {
      if (m.log_time < lo || m.log_time > hi) continue;
      auto ch = ix.channels.find(m.channel);
      if (ch == ix.channels.end()) continue;
      auto it = wanted.find(ch->second.topic);
      if (it == wanted.end()) continue;
      const auto [kind, index] = it->second;
      const std::string& topic = ch->second.topic;
      const std::string where = "message logged at " + std::to_string(m.log_time) + " ns";
      switch (kind) {
        case Kind::kImu: {
          ImuSample s;
          ros2::Header h;
          if (Status st = ros2::DecodeImu(m.data, m.size, &s, &h); !st.ok()) {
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
          CloudLayout layout;
          const uint8_t* points = nullptr;
          size_t points_size = 0;
          ros2::Header h;
          if (Status st = ros2::DecodePointCloud2(m.data, m.size, &layout, &points, &points_size, &h); !st.ok()) {
            gate.Fail(index, where + ": " + st.message());
            break;
          }
          if (!decoder || !decoder->MatchesLayout(layout)) {
            auto created = PointCloudDecoder::Create(layout, request.lidar_time);
            if (!created.ok()) {
              return Status::Error(path_ + ": topic '" + topic + "' at stamp " + std::to_string(h.stamp_ns) +
                                   " ns: " + created.status().message() + " [layout: " + layout.Describe() + "]");
            }
            if (!decoder) {
              report->lidar_time_used = created->time_spec();
              report->lidar_layout = layout.Describe();
              LOG(INFO) << "'" << topic << "': per-point time " << created->time_spec().Describe()
                        << (request.lidar_time.IsAuto() ? " (auto-detected)" : " (configured)");
            }
            decoder = std::move(created).value();
          }
          if (!gate.Admit(index, h.stamp_ns)) break;
          LidarScan scan;
          scan.frame_id = h.frame_id;
          const Status st =
              decoder->Decode(points, points_size, layout.width, layout.height, layout.row_step, h.stamp_ns, &scan);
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
          ImageMessage im;
          const Status st = kind == Kind::kImage ? ros2::DecodeImage(m.data, m.size, &im)
                                                 : ros2::DecodeCompressedImage(m.data, m.size, &im);
          if (!st.ok()) {
            gate.Fail(index, where + ": " + st.message());
            break;
          }
          im.topic = topic;
          if (!request.image_payloads) im.data.clear();
          if (gate.Admit(index, im.stamp_ns)) {
            gate.NoteFrame(index, im.frame_id);
            if (handlers.on_image) handlers.on_image(std::move(im));
          }
          break;
        }
      }
    }
    return Status::Ok();
  };
  if (ix.from_summary) {
    std::vector<uint8_t> chunk;
    for (const ChunkRef& c : ix.chunks) {
      if (c.end_time < lo || c.start_time > hi) continue;
      std::string why;
      auto r = ReadRecord(*file_, c.offset, &why);
      if (!r || r->op != mcap::kChunk) {
        return Status::Error(path_ + ": the chunk index points to byte " + std::to_string(c.offset) +
                             ", where there is no chunk" + (why.empty() ? "" : " (" + why + ")"));
      }
      const uint8_t* records = nullptr;
      size_t n = 0;
      LVICALIB_RETURN_IF_ERROR(Decompress(path_ + ": the chunk at byte " + std::to_string(c.offset), r->body.data(),
                                          r->body.size(), &chunk, &records, &n));
      LVICALIB_RETURN_IF_ERROR(deliver(records, n, c.offset));
    }
  } else {
    LVICALIB_RETURN_IF_ERROR(ScanData(*file_, path_, ix.data_start, deliver));
  }
  return gate.CheckEveryTopicDelivered(path_);
}

}  // namespace

bool IsMcap(const std::string& path) {
  File f;
  if (!f.Open(path).ok()) return false;
  uint8_t head[8];
  return f.ReadAt(0, 8, head) && std::memcmp(head, mcap::kMagic, 8) == 0;
}

StatusOr<std::unique_ptr<SensorSource>> OpenMcap(const std::string& path) {
  auto file = std::make_unique<File>();
  LVICALIB_RETURN_IF_ERROR(file->Open(path));
  uint8_t head[8];
  if (!file->ReadAt(0, 8, head) || std::memcmp(head, mcap::kMagic, 8) != 0) {
    return Status::Error(path + ": not an MCAP file (no magic 0x89 MCAP0)");
  }
  std::string why;
  auto header = ReadRecord(*file, 8, &why);
  if (!header || header->op != mcap::kHeader) {
    return Status::Error(path + ": no MCAP header record after the magic" + (why.empty() ? "" : " (" + why + ")"));
  }
  Index ix;
  ix.data_start = header->end;
  std::string summary_why;
  if (!ReadSummary(*file, &ix, &summary_why)) {
    if (!summary_why.empty()) LOG(WARNING) << path << ": " << summary_why << "; scanning the whole file";
    // A scan for the channels and the counts.
    std::vector<Msg> msgs;
    Index scanned;
    scanned.data_start = ix.data_start;
    LVICALIB_RETURN_IF_ERROR(ScanData(*file, path, ix.data_start, [&](const uint8_t* p, size_t n, uint64_t at) {
      msgs.clear();
      if (!ParseRecords(p, n, &scanned, &msgs)) {
        return Status::Error(path + ": the records at byte " + std::to_string(at) + " are malformed");
      }
      for (const Msg& m : msgs) ++scanned.counts[m.channel];
      return Status::Ok();
    }));
    ix = std::move(scanned);
  }
  std::map<std::string, TopicInfo> by_topic;
  for (const auto& [id, c] : ix.channels) {
    auto s = ix.schemas.find(c.schema_id);
    const std::string type = s != ix.schemas.end() ? s->second : "(no schema)";
    TopicInfo& t = by_topic[c.topic];
    if (!t.name.empty() && t.type != type) {
      return Status::Error(path + ": topic '" + c.topic + "' carries two message types, " + t.type + " and " + type);
    }
    if (c.encoding != "cdr" && (IsRosType(type, kImuType) || IsRosType(type, kPointCloud2Type) ||
                                IsRosType(type, kImageType) || IsRosType(type, kCompressedImageType))) {
      return Status::Error(path + ": topic '" + c.topic + "' is encoded as '" + c.encoding + "', not cdr");
    }
    t.name = c.topic;
    t.type = type;
    auto n = ix.counts.find(id);
    t.message_count += n != ix.counts.end() ? n->second : 0;
  }
  std::vector<TopicInfo> topics;
  for (auto& [name, t] : by_topic) topics.push_back(t);
  return std::unique_ptr<SensorSource>(std::make_unique<McapSource>(path, std::move(file), std::move(ix), topics));
}

}  // namespace lvicalib
