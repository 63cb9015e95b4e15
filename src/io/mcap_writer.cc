// The MCAP writer (io/mcap.h): ros2 profile, CDR messages in chunks with
// message indexes, a summary (schemas, channels, statistics, chunk indexes)
// and every CRC (data section, chunks, summary).
#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <cstdio>
#include <map>

#include "lvicalib/io/mcap.h"
#include "lvicalib/io/ros2_messages.h"
#include "lvicalib/output_files.h"
#include "mcap_format.h"

namespace lvicalib {
namespace {

void PutBytes(std::vector<uint8_t>* b, const void* p, size_t n) {
  const auto* c = static_cast<const uint8_t*>(p);
  b->insert(b->end(), c, c + n);
}
template <typename T>
void Put(std::vector<uint8_t>* b, T v) {
  PutBytes(b, &v, sizeof(T));
}
void PutString(std::vector<uint8_t>* b, const std::string& s) {
  Put<uint32_t>(b, static_cast<uint32_t>(s.size()));
  PutBytes(b, s.data(), s.size());
}
// A record: opcode, length, body.
void PutRecord(std::vector<uint8_t>* b, uint8_t op, const std::vector<uint8_t>& body) {
  Put<uint8_t>(b, op);
  Put<uint64_t>(b, body.size());
  PutBytes(b, body.data(), body.size());
}

}  // namespace

struct McapWriter::Impl {
  std::string path;
  FILE* file = nullptr;
  McapCompression compression = McapCompression::kNone;
  size_t chunk_bytes = 0;
  uint64_t written = 0;
  uLong crc = 0;  // of the data section, from the magic on
  struct Topic {
    uint16_t channel, schema;
    std::string type;
    uint64_t count = 0;
  };
  std::map<std::string, Topic> topics;
  std::vector<uint8_t> summary_schemas, summary_channels, chunk_indexes;
  // The open chunk.
  std::vector<uint8_t> chunk;
  uint64_t chunk_start = UINT64_MAX, chunk_end = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> index;  // channel -> (log time, offset in chunk)
  uint64_t messages = 0, first = UINT64_MAX, last = 0;
  uint32_t chunks = 0;
  bool closed = false;

  ~Impl() {
    if (file) std::fclose(file);
  }

  Status Out(const std::vector<uint8_t>& b, bool data_section) {
    if (std::fwrite(b.data(), 1, b.size(), file) != b.size()) return WriteError(path, errno);
    if (data_section) crc = crc32(crc, b.data(), static_cast<uInt>(b.size()));
    written += b.size();
    return Status::Ok();
  }

  Status FlushChunk() {
    if (chunk.empty()) return Status::Ok();
    std::vector<uint8_t> packed;
    std::string name;
    if (compression == McapCompression::kZstd) {
      name = "zstd";
      packed.resize(ZSTD_compressBound(chunk.size()));
      const size_t n = ZSTD_compress(packed.data(), packed.size(), chunk.data(), chunk.size(), 1);
      if (ZSTD_isError(n)) return Status::Error(path + ": zstd: " + ZSTD_getErrorName(n));
      packed.resize(n);
    } else if (compression == McapCompression::kLz4) {
      name = "lz4";
      packed.resize(LZ4F_compressFrameBound(chunk.size(), nullptr));
      const size_t n = LZ4F_compressFrame(packed.data(), packed.size(), chunk.data(), chunk.size(), nullptr);
      if (LZ4F_isError(n)) return Status::Error(path + ": lz4: " + LZ4F_getErrorName(n));
      packed.resize(n);
    } else {
      packed = chunk;
    }
    std::vector<uint8_t> body;
    Put<uint64_t>(&body, chunk_start);
    Put<uint64_t>(&body, chunk_end);
    Put<uint64_t>(&body, chunk.size());
    Put<uint32_t>(&body, static_cast<uint32_t>(crc32(0L, chunk.data(), static_cast<uInt>(chunk.size()))));
    PutString(&body, name);
    Put<uint64_t>(&body, packed.size());
    PutBytes(&body, packed.data(), packed.size());
    const uint64_t chunk_at = written;
    std::vector<uint8_t> rec;
    PutRecord(&rec, mcap::kChunk, body);
    LVICALIB_RETURN_IF_ERROR(Out(rec, true));
    const uint64_t chunk_length = rec.size();
    // Its message indexes, one record per channel.
    std::vector<uint8_t> offsets, indexes;
    for (const auto& [channel, entries] : index) {
      Put<uint16_t>(&offsets, channel);
      Put<uint64_t>(&offsets, written + indexes.size());
      std::vector<uint8_t> mi;
      Put<uint16_t>(&mi, channel);
      Put<uint32_t>(&mi, static_cast<uint32_t>(entries.size() * 16));
      for (const auto& [t, off] : entries) {
        Put<uint64_t>(&mi, t);
        Put<uint64_t>(&mi, off);
      }
      PutRecord(&indexes, mcap::kMessageIndex, mi);
    }
    LVICALIB_RETURN_IF_ERROR(Out(indexes, true));
    std::vector<uint8_t> ci;
    Put<uint64_t>(&ci, chunk_start);
    Put<uint64_t>(&ci, chunk_end);
    Put<uint64_t>(&ci, chunk_at);
    Put<uint64_t>(&ci, chunk_length);
    Put<uint32_t>(&ci, static_cast<uint32_t>(offsets.size()));
    PutBytes(&ci, offsets.data(), offsets.size());
    Put<uint64_t>(&ci, indexes.size());
    PutString(&ci, name);
    Put<uint64_t>(&ci, packed.size());
    Put<uint64_t>(&ci, chunk.size());
    PutRecord(&chunk_indexes, mcap::kChunkIndex, ci);
    ++chunks;
    chunk.clear();
    index.clear();
    chunk_start = UINT64_MAX;
    chunk_end = 0;
    return Status::Ok();
  }

  Status Write(const std::string& topic, const char* type, int64_t stamp_ns, const std::vector<uint8_t>& cdr) {
    if (closed) return Status::Error(path + ": written after Close");
    auto it = topics.find(topic);
    if (it == topics.end()) {
      const auto id = static_cast<uint16_t>(topics.size() + 1);
      it = topics.emplace(topic, Topic{id, id, type}).first;
      // The schema (its ros2msg text left empty: lvicalib knows its four
      // types by name) and the channel, in the chunk and in the summary.
      std::vector<uint8_t> schema, channel;
      Put<uint16_t>(&schema, id);
      PutString(&schema, type);
      PutString(&schema, "ros2msg");
      Put<uint32_t>(&schema, 0);
      Put<uint16_t>(&channel, id);
      Put<uint16_t>(&channel, id);
      PutString(&channel, topic);
      PutString(&channel, "cdr");
      Put<uint32_t>(&channel, 0);
      PutRecord(&chunk, mcap::kSchema, schema);
      PutRecord(&chunk, mcap::kChannel, channel);
      PutRecord(&summary_schemas, mcap::kSchema, schema);
      PutRecord(&summary_channels, mcap::kChannel, channel);
    } else if (it->second.type != type) {
      return Status::Error(path + ": topic '" + topic + "' written as " + it->second.type + " and " + type);
    }
    const uint64_t t = static_cast<uint64_t>(stamp_ns);
    std::vector<uint8_t> body;
    Put<uint16_t>(&body, it->second.channel);
    Put<uint32_t>(&body, static_cast<uint32_t>(it->second.count));
    Put<uint64_t>(&body, t);
    Put<uint64_t>(&body, t);
    PutBytes(&body, cdr.data(), cdr.size());
    index[it->second.channel].emplace_back(t, chunk.size());
    PutRecord(&chunk, mcap::kMessage, body);
    ++it->second.count;
    ++messages;
    chunk_start = std::min(chunk_start, t);
    chunk_end = std::max(chunk_end, t);
    first = std::min(first, t);
    last = std::max(last, t);
    return chunk.size() >= chunk_bytes ? FlushChunk() : Status::Ok();
  }
};

McapWriter::McapWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

McapWriter::~McapWriter() {
  if (impl_ && !impl_->closed) (void)Close();
}

StatusOr<std::unique_ptr<McapWriter>> McapWriter::Create(const std::string& path, McapCompression compression,
                                                         size_t chunk_bytes) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->compression = compression;
  impl->chunk_bytes = chunk_bytes;
  impl->file = std::fopen(path.c_str(), "wb");
  if (impl->file == nullptr) return WriteError(path, errno);
  std::vector<uint8_t> b(mcap::kMagic, mcap::kMagic + 8), header;
  PutString(&header, "ros2");
  PutString(&header, "lvicalib");
  PutRecord(&b, mcap::kHeader, header);
  LVICALIB_RETURN_IF_ERROR(impl->Out(b, true));
  return std::unique_ptr<McapWriter>(new McapWriter(std::move(impl)));
}

Status McapWriter::WriteImu(const std::string& topic, const std::string& frame_id, const ImuSample& s) {
  return impl_->Write(topic, ros2::kImuType, s.t_ns, ros2::EncodeImu({s.t_ns, frame_id}, s));
}

Status McapWriter::WriteCloud(const std::string& topic, const std::string& frame_id, int64_t stamp_ns,
                              const CloudLayout& layout, const std::vector<uint8_t>& data) {
  return impl_->Write(topic, ros2::kPointCloud2Type, stamp_ns,
                      ros2::EncodePointCloud2({stamp_ns, frame_id}, layout, data));
}

Status McapWriter::WriteImage(const ImageMessage& msg) {
  return impl_->Write(msg.topic, msg.compressed ? ros2::kCompressedImageType : ros2::kImageType, msg.stamp_ns,
                      ros2::EncodeImage(msg));
}

Status McapWriter::Close() {
  Impl& m = *impl_;
  if (m.closed) return Status::Ok();
  m.closed = true;
  LVICALIB_RETURN_IF_ERROR(m.FlushChunk());
  std::vector<uint8_t> end, body;
  Put<uint32_t>(&body, static_cast<uint32_t>(m.crc));
  PutRecord(&end, mcap::kDataEnd, body);
  LVICALIB_RETURN_IF_ERROR(m.Out(end, false));
  const uint64_t summary_start = m.written;
  std::vector<uint8_t> summary = m.summary_schemas;
  summary.insert(summary.end(), m.summary_channels.begin(), m.summary_channels.end());
  std::vector<uint8_t> stats;
  Put<uint64_t>(&stats, m.messages);
  Put<uint16_t>(&stats, static_cast<uint16_t>(m.topics.size()));
  Put<uint32_t>(&stats, static_cast<uint32_t>(m.topics.size()));
  Put<uint32_t>(&stats, 0);
  Put<uint32_t>(&stats, 0);
  Put<uint32_t>(&stats, m.chunks);
  Put<uint64_t>(&stats, m.messages ? m.first : 0);
  Put<uint64_t>(&stats, m.messages ? m.last : 0);
  Put<uint32_t>(&stats, static_cast<uint32_t>(m.topics.size() * 10));
  for (const auto& [name, t] : m.topics) {
    Put<uint16_t>(&stats, t.channel);
    Put<uint64_t>(&stats, t.count);
  }
  PutRecord(&summary, mcap::kStatistics, stats);
  summary.insert(summary.end(), m.chunk_indexes.begin(), m.chunk_indexes.end());
  std::vector<uint8_t> footer;
  Put<uint8_t>(&footer, mcap::kFooter);
  Put<uint64_t>(&footer, 20);
  Put<uint64_t>(&footer, summary_start);
  Put<uint64_t>(&footer, 0);
  uLong crc = crc32(0L, summary.data(), static_cast<uInt>(summary.size()));
  crc = crc32(crc, footer.data(), static_cast<uInt>(footer.size()));
  Put<uint32_t>(&footer, static_cast<uint32_t>(crc));
  footer.insert(footer.end(), mcap::kMagic, mcap::kMagic + 8);
  LVICALIB_RETURN_IF_ERROR(m.Out(summary, false));
  LVICALIB_RETURN_IF_ERROR(m.Out(footer, false));
  if (std::fclose(m.file) != 0) {
    m.file = nullptr;
    return WriteError(m.path, errno);
  }
  m.file = nullptr;
  return Status::Ok();
}

}  // namespace lvicalib
