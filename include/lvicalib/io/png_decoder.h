// A PNG decoder for the images cameras record, faster than OpenCV's.
//
// Why it exists: on the 40 s recording of 1600x1200 PNG frames (issue 11),
// decoding took 60 % of the camera stage. cv::imdecode goes through libpng,
// which inflates with zlib a row at a time (zlib and libpng were 35 % and
// 24 % of the stage's profile); this decoder inflates the whole IDAT stream
// in one call of libdeflate and undoes the row filters in one pass: 13-15 ms
// a frame became 5-7 ms (measured in the closing note of issue 11).
//
// It handles what camera drivers write (image_transport's compressed PNG,
// cv::imwrite, folder recordings): non-interlaced 8- or 16-bit gray, RGB
// and RGBA, without a tRNS chunk. Everything else (palette, gray+alpha,
// 1/2/4-bit depths, Adam7 interlacing, tRNS) is not handled here, and
// neither is a file it finds damaged: in both cases it returns an error and
// the caller hands the bytes to OpenCV, whose verdict stands. What it does
// decode is byte-identical to cv::imdecode(IMREAD_UNCHANGED | IMREAD_ANYDEPTH):
// B, G, R (, A) order and native-endian 16-bit samples (tested against
// OpenCV on every filter type, depth and colour type, and fuzzed
// differentially).
//
// Checks, as libpng makes them for the chunks it needs: the signature;
// chunk types of four ASCII letters; an IHDR first, 13 bytes, with a known
// colour type, bit depth, compression, filter and interlace method; the CRC
// of every critical chunk (IHDR, PLTE, IDAT, IEND; ancillary chunks are
// skipped unread, as libpng only warns on theirs); PLTE before the IDATs;
// consecutive IDAT chunks; an IEND; a zlib stream whose Adler-32 matches
// and whose inflated size is exactly the image's rows with their filter
// bytes; filter types 0-4.
#pragma once

#include <cstddef>
#include <cstdint>

#include "lvicalib/sensor_data.h"
#include "lvicalib/status.h"

namespace lvicalib {

/// Decodes `size` bytes of PNG at `data` into `out` (1, 3 or 4 channels of
/// 8 or 16 bits, B, G, R, A order, rows packed). An image of more than
/// `max_pixels` pixels is refused before anything is inflated. On error
/// `out` is left empty and the message says what was not handled or what
/// was damaged (with the chunk and its byte offset).
Status DecodePng(const uint8_t* data, size_t size, Image* out, int64_t max_pixels);

}  // namespace lvicalib
