// libFuzzer target for the records inside an MCAP chunk. Mutating a whole
// file (mcap_fuzzer) rarely gets past a compressed chunk: almost every
// change breaks the zstd or lz4 frame or the chunk's CRC, so the records in
// it are seldom parsed. Here the input is the chunk's records, uncompressed:
// byte 0 picks the compression (none, zstd, lz4), the rest follows three
// schemas and channels written by the harness (/imu sensor_msgs/msg/Imu,
// /points PointCloud2, /cam Image, CDR), so Message records on channels
// 1-3 reach the CDR decoders. The harness compresses them, writes the chunk
// with its true size and CRC, then DataEnd, a footer without a summary and
// the magic, and reads the file as OpenRecording does (a linear scan).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include "fuzz_support.h"
#include "lvicalib/io/mcap.h"
#include "recording_fuzzer.h"

namespace {

template <typename T>
void Put(std::vector<uint8_t>* b, T v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);  // little-endian hosts only, as the reader
  b->insert(b->end(), p, p + sizeof(T));
}
void PutString(std::vector<uint8_t>* b, const std::string& s) {
  Put<uint32_t>(b, static_cast<uint32_t>(s.size()));
  b->insert(b->end(), s.begin(), s.end());
}
void PutRecord(std::vector<uint8_t>* b, uint8_t op, const std::vector<uint8_t>& body) {
  b->push_back(op);
  Put<uint64_t>(b, body.size());
  b->insert(b->end(), body.begin(), body.end());
}
constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  lvicalib::fuzz::QuietLogging();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lvicalib;
  if (size < 1) return 0;
  const int compression = data[0] % 3;
  std::vector<uint8_t> records;
  const char* topics[3][2] = {{"/imu", "sensor_msgs/msg/Imu"},
                              {"/points", "sensor_msgs/msg/PointCloud2"},
                              {"/cam", "sensor_msgs/msg/Image"}};
  for (uint16_t id = 1; id <= 3; ++id) {
    std::vector<uint8_t> schema, channel;
    Put<uint16_t>(&schema, id);
    PutString(&schema, topics[id - 1][1]);
    PutString(&schema, "ros2msg");
    Put<uint32_t>(&schema, 0);
    Put<uint16_t>(&channel, id);
    Put<uint16_t>(&channel, id);
    PutString(&channel, topics[id - 1][0]);
    PutString(&channel, "cdr");
    Put<uint32_t>(&channel, 0);
    PutRecord(&records, 0x03, schema);
    PutRecord(&records, 0x04, channel);
  }
  records.insert(records.end(), data + 1, data + size);

  std::vector<uint8_t> packed;
  std::string name;
  if (compression == 1) {
    name = "zstd";
    packed.resize(ZSTD_compressBound(records.size()));
    const size_t n = ZSTD_compress(packed.data(), packed.size(), records.data(), records.size(), 1);
    if (ZSTD_isError(n)) return 0;
    packed.resize(n);
  } else if (compression == 2) {
    name = "lz4";
    packed.resize(LZ4F_compressFrameBound(records.size(), nullptr));
    const size_t n = LZ4F_compressFrame(packed.data(), packed.size(), records.data(), records.size(), nullptr);
    if (LZ4F_isError(n)) return 0;
    packed.resize(n);
  } else {
    packed = records;
  }
  std::vector<uint8_t> file(kMagic, kMagic + 8);
  std::vector<uint8_t> header;
  PutString(&header, "ros2");
  PutString(&header, "lvicalib mcap_chunk_fuzzer");
  PutRecord(&file, 0x01, header);
  std::vector<uint8_t> chunk;
  Put<uint64_t>(&chunk, 0);
  Put<uint64_t>(&chunk, UINT64_MAX);
  Put<uint64_t>(&chunk, records.size());
  Put<uint32_t>(&chunk, static_cast<uint32_t>(crc32(0L, records.data(), static_cast<uInt>(records.size()))));
  PutString(&chunk, name);
  Put<uint64_t>(&chunk, packed.size());
  chunk.insert(chunk.end(), packed.begin(), packed.end());
  PutRecord(&file, 0x06, chunk);
  std::vector<uint8_t> data_end;
  Put<uint32_t>(&data_end, 0);  // no data-section CRC (allowed by the spec)
  PutRecord(&file, 0x0F, data_end);
  std::vector<uint8_t> footer;
  Put<uint64_t>(&footer, 0);
  Put<uint64_t>(&footer, 0);
  Put<uint32_t>(&footer, 0);
  PutRecord(&file, 0x02, footer);
  file.insert(file.end(), kMagic, kMagic + 8);

  const std::string path = fuzz::WriteScratch("input.mcap", file.data(), file.size());
  fuzz::OpenAndReadEverything(path, [](const std::string& p) { return OpenMcap(p); });
  return 0;
}
