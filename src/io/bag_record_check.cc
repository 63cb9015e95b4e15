#include "bag_record_check.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <new>
#include <optional>
#include <vector>

#include "inflation_bounds.h"

namespace lvicalib::internal {
namespace {

// Op codes of the ROS bag 2.0 format (wiki.ros.org/Bags/Format/2.0).
constexpr uint8_t kOpBagHeader = 0x03;
constexpr uint8_t kOpIndexData = 0x04;
constexpr uint8_t kOpChunk = 0x05;
constexpr uint8_t kOpChunkInfo = 0x06;
constexpr uint8_t kOpConnection = 0x07;

uint32_t U32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);  // little-endian, as this host
  return v;
}

struct Record {
  uint64_t offset = 0;  // of its header length field
  uint8_t op = 0;
  std::map<std::string, std::string> fields;
  uint32_t data_len = 0;
};

// A ROS header (a sequence of 4-byte lengths, each followed by that many
// bytes of "name=value"), every length checked against the bytes left.
template <typename Fail>
Status ParseFields(const std::string& bytes, std::map<std::string, std::string>* fields, const Fail& fail) {
  for (size_t i = 0; i < bytes.size();) {
    if (bytes.size() - i < 4) return fail("a header field is cut short");
    const uint32_t field_len = U32(bytes.data() + i);
    i += 4;
    if (field_len > bytes.size() - i) {
      return fail("a header field of " + std::to_string(field_len) + " bytes runs past its header of " +
                  std::to_string(bytes.size()));
    }
    const std::string field = bytes.substr(i, field_len);
    i += field_len;
    const size_t eq = field.find('=');
    if (eq == std::string::npos) return fail("a header field has no '='");
    (*fields)[field.substr(0, eq)] = field.substr(eq + 1);
  }
  return Status::Ok();
}

// Decompresses a chunk's data as rosbag does (bz2: libbz2; lz4: roslz4's
// one-call decompressor, the frame format rosbag writes) into `out`, which
// must come to the chunk's stated uncompressed size `stated`. Memory follows
// the data, not the header (inflation_bounds.h): an lz4 size that its data
// cannot reach is refused before allocating, and bz2 (whose runs inflate
// by many thousands) is inflated into a buffer that grows with the output.
template <typename Fail>
Status Decompress(const std::string& compression, std::string* in, uint32_t stated, std::string* out,
                  const Fail& fail) {
  if (compression == "bz2") {
    bz_stream z{};
    int rc = BZ2_bzDecompressInit(&z, /*verbosity=*/0, /*small=*/0);
    if (rc != BZ_OK) return fail("a bz2 chunk: libbz2 cannot start (error " + std::to_string(rc) + ")");
    out->resize(internal::FirstInflateCapacity(in->size(), stated));
    z.next_in = in->data();
    z.avail_in = static_cast<unsigned int>(in->size());
    uint64_t produced = 0;
    for (;;) {
      if (produced == out->size() && out->size() < stated) out->resize(internal::NextInflateCapacity(out->size(), stated));
      z.next_out = out->data() + produced;
      z.avail_out = static_cast<unsigned int>(out->size() - produced);
      const unsigned int in_before = z.avail_in, out_before = z.avail_out;
      rc = BZ2_bzDecompress(&z);
      produced = out->size() - z.avail_out;
      if (rc != BZ_OK) break;                                           // the stream's end, or an error
      if (z.avail_in == in_before && z.avail_out == out_before) break;  // input ended, or output at `stated`
    }
    BZ2_bzDecompressEnd(&z);
    if (rc != BZ_STREAM_END && rc != BZ_OK) {
      return fail("a bz2 chunk does not decompress to its stated " + std::to_string(stated) + " bytes (libbz2 error " +
                  std::to_string(rc) + ")");
    }
    if (rc == BZ_OK && produced == stated) {
      return fail("a bz2 chunk holds more than its stated " + std::to_string(stated) + " bytes uncompressed");
    }
    if (rc == BZ_OK) {
      return fail("a bz2 chunk's data end after " + std::to_string(produced) + " of its stated " +
                  std::to_string(stated) + " bytes uncompressed");
    }
    if (produced != stated) {
      return fail("a bz2 chunk says " + std::to_string(stated) + " bytes uncompressed but holds " +
                  std::to_string(produced));
    }
    return Status::Ok();  // `out` holds `stated` bytes: its capacities never exceed it
  }
  if (stated > internal::kMaxLz4Inflation * in->size()) {
    return fail("an lz4 chunk says " + std::to_string(stated) + " bytes uncompressed, more than its " +
                std::to_string(in->size()) + " bytes of lz4 can hold (at most " +
                std::to_string(internal::kMaxLz4Inflation) + " times as many)");
  }
  out->resize(stated);
  unsigned int produced = stated;
  const int rc = roslz4_buffToBuffDecompress(in->data(), static_cast<unsigned int>(in->size()), out->data(), &produced);
  if (rc != ROSLZ4_OK) {
    return fail("an lz4 chunk does not decompress to its stated " + std::to_string(stated) + " bytes (roslz4 error " +
                std::to_string(rc) + ")");
  }
  if (produced != stated) {
    return fail("an lz4 chunk says " + std::to_string(stated) + " bytes uncompressed but holds " +
                std::to_string(produced));
  }
  return Status::Ok();
}

// Walks the records of one chunk's uncompressed data of `size` bytes, read
// through `read(at, n, dst)`: each record's header and data lie inside the
// chunk, its header's fields inside the header, a connection record's
// connection header likewise. Collects where each record starts.
template <typename Read, typename Fail>
Status CheckChunkRecords(uint32_t size, const Read& read, const BagRecordLimits& limits,
                         std::vector<uint32_t>* record_starts, const Fail& fail) {
  uint64_t at = 0;
  std::string inner, data;
  while (at < size) {
    char b[4];
    if (size - at < 8) return fail("a record inside the chunk is cut short");
    read(at, 4, b);
    const uint32_t inner_header = U32(b);
    const std::string where = "a record inside the chunk, at its byte " + std::to_string(at);
    if (inner_header > size - at - 8) {
      return fail(where + ", has a header of " + std::to_string(inner_header) + " bytes, past the chunk's end");
    }
    if (inner_header > limits.max_header_bytes) {
      return fail(where + ", has a header of " + std::to_string(inner_header) +
                  " bytes, far above any real record's");
    }
    inner.resize(inner_header);
    read(at + 4, inner_header, inner.data());
    std::map<std::string, std::string> inner_fields;
    LVICALIB_RETURN_IF_ERROR(
        ParseFields(inner, &inner_fields, [&](const std::string& why) { return fail(where + ": " + why); }));
    read(at + 4 + inner_header, 4, b);
    const uint32_t inner_data = U32(b);
    if (inner_data > size - at - 8 - inner_header) {
      return fail(where + ", has " + std::to_string(inner_data) + " bytes of data, past the chunk's end");
    }
    const auto inner_op = inner_fields.find("op");
    if (inner_op != inner_fields.end() && inner_op->second.size() == 1 &&
        static_cast<uint8_t>(inner_op->second[0]) == kOpConnection) {
      // A connection record's data is a connection header, parsed by rosbag
      // the same way.
      if (inner_data > limits.max_header_bytes) {
        return fail(where + " is a connection record of " + std::to_string(inner_data) +
                    " bytes, far above any real one's");
      }
      data.resize(inner_data);
      read(at + 8 + inner_header, inner_data, data.data());
      std::map<std::string, std::string> connection;
      LVICALIB_RETURN_IF_ERROR(ParseFields(
          data, &connection, [&](const std::string& why) { return fail(where + ", a connection header: " + why); }));
    }
    record_starts->push_back(static_cast<uint32_t>(at));
    at += 8 + uint64_t{inner_header} + inner_data;
  }
  return Status::Ok();
}

}  // namespace

Status CheckBagRecords(const std::string& path, const BagRecordLimits& limits) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return Status::Error(path + ": no such file");
  const uint64_t file_size = static_cast<uint64_t>(st.st_size);
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot be opened for reading");
  auto fail = [&](uint64_t at, const std::string& why) {
    return Status::Error(path + ": not a readable ROS1 bag: " + why + " (record at byte " +
                         std::to_string(at) + " of " + std::to_string(file_size) + ")");
  };
  char magic[13] = {};
  in.read(magic, 13);
  const std::string head(magic, static_cast<size_t>(in.gcount()));
  if (head != "#ROSBAG V2.0\n") {
    if (head.rfind("#ROSBAG V", 0) == 0) {
      const std::string version = head.substr(9, head.find('\n') == std::string::npos
                                                     ? std::string::npos
                                                     : head.find('\n') - 9);
      return Status::Error(path + ": ROS bag format version " + version +
                           " is not supported (2.0, written by ROS 1 since Groovy, is)");
    }
    return Status::Error(path + ": not a ROS1 bag (it does not start with '#ROSBAG V2.0')");
  }
  std::map<uint64_t, uint8_t> op_at;  // record offset -> op
  // Every chunk, and every index record with the chunk before it, which its
  // entries point into.
  struct ChunkWalk {
    uint64_t record_offset = 0, data_pos = 0;
    uint32_t data_len = 0, size = 0;  // compressed and uncompressed
    std::string compression;
    std::vector<uint32_t> record_starts;  // sorted
  };
  struct IndexCheck {
    uint64_t record_offset = 0;
    size_t chunk = 0;
    std::vector<uint32_t> offsets;
  };
  std::vector<ChunkWalk> chunks;
  std::vector<IndexCheck> index_checks;
  std::optional<uint64_t> index_pos;
  uint32_t conn_count = 0, chunk_count = 0;  // the bag header's
  uint32_t connections_after_index = 0, chunk_infos_after_index = 0;  // found there
  std::vector<std::pair<uint64_t, uint64_t>> chunk_refs;  // (chunk info offset, chunk_pos)
  uint64_t pos = 13;
  std::string header;
  while (pos < file_size) {
    Record r;
    r.offset = pos;
    char len[4];
    if (file_size - pos < 4) return fail(pos, "the file ends inside a record (truncated? `rosbag reindex` may recover what is complete)");
    in.seekg(static_cast<std::streamoff>(pos));
    in.read(len, 4);
    const uint32_t header_len = U32(len);
    pos += 4;
    if (header_len > file_size - pos) {
      return fail(r.offset, "header length " + std::to_string(header_len) +
                                " runs past the end of the file (truncated? `rosbag reindex` may recover what is complete)");
    }
    if (header_len > limits.max_header_bytes) {
      return fail(r.offset, "header length " + std::to_string(header_len) + " is far above any "
                            "real record's (at most " + std::to_string(limits.max_header_bytes) + ")");
    }
    header.resize(header_len);
    in.read(header.data(), header_len);
    pos += header_len;
    LVICALIB_RETURN_IF_ERROR(ParseFields(header, &r.fields, [&](const std::string& why) {
      return fail(r.offset, why);
    }));
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1) {
      return fail(r.offset, "the record has no one-byte 'op' field");
    }
    r.op = static_cast<uint8_t>(op->second[0]);
    if (file_size - pos < 4) return fail(r.offset, "the file ends before the record's data length");
    in.read(len, 4);
    r.data_len = U32(len);
    pos += 4;
    if (r.data_len > file_size - pos) {
      return fail(r.offset, "data length " + std::to_string(r.data_len) +
                                " runs past the end of the file (truncated? `rosbag reindex` may recover what is complete)");
    }
    auto field_u32 = [&](const char* name, uint32_t* v) {
      const auto f = r.fields.find(name);
      if (f == r.fields.end() || f->second.size() != 4) return false;
      *v = U32(f->second.data());
      return true;
    };
    auto field_u64 = [&](const char* name, uint64_t* v) {
      const auto f = r.fields.find(name);
      if (f == r.fields.end() || f->second.size() != 8) return false;
      std::memcpy(v, f->second.data(), 8);
      return true;
    };
    switch (r.op) {
      case kOpBagHeader: {
        uint64_t v;
        if (!field_u64("index_pos", &v) || !field_u32("conn_count", &conn_count) ||
            !field_u32("chunk_count", &chunk_count)) {
          return fail(r.offset, "the bag header lacks its 8-byte index_pos or 4-byte conn_count, chunk_count");
        }
        index_pos = v;
        break;
      }
      case kOpConnection: {
        // Its data is a connection header (topic, type, md5sum, definition),
        // parsed by rosbag with the same unchecked lengths.
        if (r.data_len > limits.max_header_bytes) {
          return fail(r.offset, "a connection record of " + std::to_string(r.data_len) +
                                    " bytes is far above any real one's");
        }
        std::string data(r.data_len, '\0');
        in.read(data.data(), r.data_len);
        std::map<std::string, std::string> connection;
        LVICALIB_RETURN_IF_ERROR(ParseFields(data, &connection, [&](const std::string& why) {
          return fail(r.offset, "connection header: " + why);
        }));
        if (index_pos && r.offset >= *index_pos) ++connections_after_index;
        break;
      }
      case kOpChunk: {
        uint32_t size = 0;
        const auto compression = r.fields.find("compression");
        if (compression == r.fields.end() || !field_u32("size", &size)) {
          return fail(r.offset, "a chunk lacks its 'compression' or 4-byte 'size' field");
        }
        const std::string& c = compression->second;
        if (c != "none" && c != "bz2" && c != "lz4") {
          return fail(r.offset, "chunk compression '" + c + "' is not one of none, bz2, lz4");
        }
        if (c == "none" && size != r.data_len) {
          return fail(r.offset, "an uncompressed chunk says " + std::to_string(size) +
                                    " bytes but holds " + std::to_string(r.data_len));
        }
        if (size > limits.max_chunk_bytes) {
          return fail(r.offset, "a chunk's uncompressed size " + std::to_string(size) +
                                    " is far above any real chunk's (at most " +
                                    std::to_string(limits.max_chunk_bytes) + ")");
        }
        // rosbag reads a message inside a chunk by the lengths in its
        // records without checking them against the chunk (the fuzzer: a
        // heap-buffer-overflow read in readMessageDataIntoStream, and in
        // ros::Header::parse from a field length past its header, in an
        // uncompressed chunk and later in an lz4 one). Each chunk's records
        // are walked: an uncompressed chunk's here, in the file; a
        // compressed one's after the walk, decompressed as rosbag will,
        // chunks in parallel.
        ChunkWalk walk;
        walk.record_offset = r.offset;
        walk.data_pos = pos;
        walk.data_len = r.data_len;
        walk.size = size;
        walk.compression = c;
        if (c == "none") {
          const uint64_t data_at = pos;
          LVICALIB_RETURN_IF_ERROR(CheckChunkRecords(
              size,
              [&](uint64_t at, uint32_t n, char* dst) {
                in.seekg(static_cast<std::streamoff>(data_at + at));
                in.read(dst, n);
              },
              limits, &walk.record_starts, [&](const std::string& why) { return fail(r.offset, why); }));
        } else if (r.data_len > limits.max_chunk_bytes) {
          return fail(r.offset, "a compressed chunk of " + std::to_string(r.data_len) +
                                    " bytes is far above any real chunk's (at most " +
                                    std::to_string(limits.max_chunk_bytes) + ")");
        }
        chunks.push_back(std::move(walk));
        break;
      }
      case kOpIndexData: {
        uint32_t count = 0;
        if (!field_u32("count", &count) || uint64_t{count} * 12 != r.data_len) {
          return fail(r.offset, "an index record's data (" + std::to_string(r.data_len) +
                                    " bytes) does not hold its count of 12-byte entries");
        }
        if (chunks.empty()) return fail(r.offset, "an index record comes before any chunk");
        // Its entries point into the chunk before it; checked once that
        // chunk's records are known.
        IndexCheck check;
        check.record_offset = r.offset;
        check.chunk = chunks.size() - 1;
        std::string entries(r.data_len, '\0');
        in.seekg(static_cast<std::streamoff>(pos));
        in.read(entries.data(), r.data_len);
        check.offsets.resize(count);
        for (uint32_t k = 0; k < count; ++k) check.offsets[k] = U32(entries.data() + 12 * k + 8);  // after the time
        index_checks.push_back(std::move(check));
        break;
      }
      case kOpChunkInfo: {
        uint32_t count = 0;
        uint64_t chunk_pos = 0;
        if (!field_u32("count", &count) || uint64_t{count} * 8 != r.data_len ||
            !field_u64("chunk_pos", &chunk_pos)) {
          return fail(r.offset, "a chunk info record's fields or data size are inconsistent");
        }
        chunk_refs.emplace_back(r.offset, chunk_pos);
        if (index_pos && r.offset >= *index_pos) ++chunk_infos_after_index;
        break;
      }
      default:
        break;
    }
    op_at[r.offset] = r.op;
    pos += r.data_len;
  }
  // The compressed chunks, each decompressed and walked on its own; the
  // first failure in file order is reported.
  std::vector<Status> chunk_status(chunks.size(), Status::Ok());
#pragma omp parallel
  {
    std::ifstream chunk_in;
    std::string compressed, decompressed;
#pragma omp for schedule(dynamic)
    for (size_t i = 0; i < chunks.size(); ++i) {
      ChunkWalk& walk = chunks[i];
      if (walk.compression == "none") continue;
      if (!chunk_in.is_open()) chunk_in.open(path, std::ios::binary);
      auto chunk_fail = [&](const std::string& why) { return fail(walk.record_offset, why); };
      try {  // both at most max_chunk_bytes, checked in the walk
        compressed.resize(walk.data_len);
        chunk_in.seekg(static_cast<std::streamoff>(walk.data_pos));
        chunk_in.read(compressed.data(), walk.data_len);
        if (!chunk_in) {
          chunk_status[i] = chunk_fail("the chunk's data cannot be read");
          chunk_in.clear();
          continue;
        }
        chunk_status[i] = Decompress(walk.compression, &compressed, walk.size, &decompressed, chunk_fail);
      } catch (const std::bad_alloc&) {  // an exception may not leave the parallel region
        chunk_status[i] = chunk_fail("the chunk's " + std::to_string(walk.data_len) + " bytes and " +
                                     std::to_string(walk.size) + " bytes uncompressed cannot be allocated");
        continue;
      }
      if (!chunk_status[i].ok()) continue;
      chunk_status[i] = CheckChunkRecords(
          walk.size, [&](uint64_t at, uint32_t n, char* dst) { std::memcpy(dst, decompressed.data() + at, n); },
          limits, &walk.record_starts, chunk_fail);
    }
  }
  for (const Status& st : chunk_status) LVICALIB_RETURN_IF_ERROR(st);
  for (const IndexCheck& check : index_checks) {
    const ChunkWalk& walk = chunks[check.chunk];
    for (size_t k = 0; k < check.offsets.size(); ++k) {
      const uint32_t offset = check.offsets[k];
      if (!std::binary_search(walk.record_starts.begin(), walk.record_starts.end(), offset)) {
        return fail(check.record_offset, "index entry " + std::to_string(k) + " points at byte " +
                                             std::to_string(offset) + " of its chunk, where no record starts "
                                             "(the chunk holds " + std::to_string(walk.size) + " bytes)");
      }
    }
  }
  if (index_pos && *index_pos != 0) {
    const auto it = op_at.find(*index_pos);
    if (it == op_at.end() || (it->second != kOpConnection && it->second != kOpChunkInfo)) {
      return Status::Error(path + ": not a readable ROS1 bag: the bag header's index position " +
                           std::to_string(*index_pos) + " is not at a connection or chunk-info record");
    }
  }
  if (index_pos && *index_pos != 0 &&
      (conn_count > connections_after_index || chunk_count > chunk_infos_after_index)) {
    // rosbag reads that many records from index_pos on, whatever is there.
    return Status::Error(path + ": not a readable ROS1 bag: the bag header announces " + std::to_string(conn_count) +
                         " connections and " + std::to_string(chunk_count) + " chunks, its index holds " +
                         std::to_string(connections_after_index) + " and " + std::to_string(chunk_infos_after_index));
  }
  for (const auto& [at, chunk_pos] : chunk_refs) {
    const auto it = op_at.find(chunk_pos);
    if (it == op_at.end() || it->second != kOpChunk) {
      return fail(at, "a chunk info record points at byte " + std::to_string(chunk_pos) +
                          ", where no chunk starts");
    }
  }
  return Status::Ok();
}

}  // namespace lvicalib::internal
