// How much a compressed chunk may claim to inflate to, and how the buffer
// it is inflated into grows (internal to lvicalib_io: the ROS 1 bag's
// record walk and the MCAP reader).
//
// A chunk's header states its uncompressed size. Allocating that size up
// front lets a few damaged bytes allocate and zero the readers' 1 GiB cap
// per chunk (mcap_fuzzer: 690 MB for a 3 KB input). The readers instead
// refuse a size the format cannot reach (lz4), or inflate into a buffer that
// grows with what the decoder really produces (zstd, bz2, whose runs can
// inflate by many thousands), so that memory follows the data, not the header.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace lvicalib::internal {

/// The most an lz4 frame inflates: n bytes of lz4 hold fewer than 255 n
/// bytes of data. A sequence's match length grows by 255 for each extension
/// byte of input; its token and offset (3 bytes) give at most 19 bytes plus
/// one extension byte's 254, and literals, block and frame headers inflate by
/// at most 1. A stated size above 255 n is a damaged header.
constexpr uint64_t kMaxLz4Inflation = 255;

/// The first capacity of a buffer a chunk of `compressed` bytes, stated to
/// inflate to `stated`, is inflated into: four times the compressed size
/// (64 KiB at least), never above `stated`. Typical sensor chunks inflate by
/// 1.5-4 (point clouds and images), so one or two doublings reach `stated`.
inline size_t FirstInflateCapacity(uint64_t compressed, uint64_t stated) {
  const uint64_t guess = std::max<uint64_t>(uint64_t{1} << 16, 4 * compressed);
  return static_cast<size_t>(std::min(guess, stated));
}

/// The capacity after `current` when the decoder has filled it: double,
/// never above `stated`.
inline size_t NextInflateCapacity(size_t current, uint64_t stated) {
  return static_cast<size_t>(std::min<uint64_t>(2 * static_cast<uint64_t>(current), stated));
}

}  // namespace lvicalib::internal
