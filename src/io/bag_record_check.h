// A walk over the top-level records of a ROS1 bag (format 2.0) before
// librosbag-storage opens it. rosbag sizes its buffers from the file's
// length fields before it checks them against the file (the fuzzer: a
// corrupt record header length made it allocate 2.3 GB); this walk checks
// every length and offset it can against the file first, so that a
// malformed bag is refused with the byte where it goes wrong.
#pragma once

#include <cstdint>
#include <string>

#include "lvicalib/status.h"

namespace lvicalib::internal {

struct BagRecordLimits {
  /// A record header holds a few named fields (op, conn, topic, sizes,
  /// times): well under 1 KB in every bag written by rosbag; 1 MiB is a
  /// thousand times that.
  uint32_t max_header_bytes = 1u << 20;
  /// A chunk's uncompressed size. rosbag's chunks are 768 KB by default
  /// and one message larger than that makes a chunk of its own size (a
  /// 128x2048 Ouster cloud is 12.6 MB, a 4K RGB frame 25 MB); 1 GiB is
  /// far above both.
  uint32_t max_chunk_bytes = 1u << 30;
};

/// Ok when every top-level record lies inside the file, every header field
/// inside its header, the bag header's index position and every chunk
/// info's chunk position at a record of the right kind, chunk sizes are
/// consistent with their compression, index and chunk-info data have the
/// size their counts say, and every record inside a chunk lies inside it,
/// its header fields inside its header, each index entry at one of them.
/// Compressed chunks are decompressed for that, one at a time: an lz4 bag's
/// open decompresses it once more than reading it does. Errors name the
/// path and the byte offset.
Status CheckBagRecords(const std::string& path, const BagRecordLimits& limits = BagRecordLimits{});

}  // namespace lvicalib::internal
