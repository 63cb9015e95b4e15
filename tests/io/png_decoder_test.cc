// io/png_decoder.h against OpenCV's decoder (libpng): byte-identical on
// what it handles, a named refusal on what it does not, and the refusal
// leaves DecodeImage's result to OpenCV.
#include "lvicalib/io/png_decoder.h"

#include <libdeflate.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "lvicalib/io/image_decode.h"

namespace lvicalib {
namespace {

void PutBe32(std::vector<uint8_t>* out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<uint8_t>(v >> s));
}

void PutChunk(std::vector<uint8_t>* png, const char* type, const std::vector<uint8_t>& body) {
  PutBe32(png, static_cast<uint32_t>(body.size()));
  const size_t start = png->size();
  png->insert(png->end(), type, type + 4);
  png->insert(png->end(), body.begin(), body.end());
  PutBe32(png, static_cast<uint32_t>(libdeflate_crc32(0, png->data() + start, body.size() + 4)));
}

/// The filter of PNG spec section 9.2 applied to one row (the inverse of
/// what the decoder undoes), with `bpp` bytes a pixel.
std::vector<uint8_t> FilterRow(int type, const uint8_t* row, const uint8_t* up, size_t n, int bpp) {
  std::vector<uint8_t> f(n);
  for (size_t x = 0; x < n; ++x) {
    const int a = x >= static_cast<size_t>(bpp) ? row[x - bpp] : 0;
    const int b = up ? up[x] : 0;
    const int c = (up && x >= static_cast<size_t>(bpp)) ? up[x - bpp] : 0;
    int pred = 0;
    if (type == 1) pred = a;
    if (type == 2) pred = b;
    if (type == 3) pred = (a + b) / 2;
    if (type == 4) {
      const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
    }
    f[x] = static_cast<uint8_t>(row[x] - pred);
  }
  return f;
}

struct PngSpec {
  uint32_t width = 33, height = 17;
  int color_type = 0;  // 0 gray, 2 RGB, 6 RGBA, 4 gray+alpha
  int bit_depth = 8;
  int idat_chunks = 1;   // the zlib stream split into this many IDATs
  bool trns = false;     // a tRNS chunk before the IDATs
  int interlace = 0;
  int bad_filter_row = -1;  // this row gets filter type 7
};

/// A PNG written by hand: random pixels, every row with filter (row % 5),
/// the stream split over `idat_chunks` chunks, an ancillary tEXt chunk.
std::vector<uint8_t> MakePng(const PngSpec& s, uint32_t seed = 1) {
  const int channels = s.color_type == 0 ? 1 : s.color_type == 2 ? 3 : s.color_type == 4 ? 2 : 4;
  const int bpp = channels * s.bit_depth / 8;
  const size_t row_bytes = size_t{s.width} * bpp;
  std::mt19937 rng(seed);
  std::vector<uint8_t> pixels(row_bytes * s.height);
  for (auto& p : pixels) p = static_cast<uint8_t>(rng() & 0xff);
  std::vector<uint8_t> raw;
  for (uint32_t y = 0; y < s.height; ++y) {
    const int type = static_cast<int>(y % 5);
    const uint8_t* row = pixels.data() + y * row_bytes;
    const auto f = FilterRow(type, row, y ? row - row_bytes : nullptr, row_bytes, bpp);
    raw.push_back(static_cast<uint8_t>(static_cast<int>(y) == s.bad_filter_row ? 7 : type));
    raw.insert(raw.end(), f.begin(), f.end());
  }
  libdeflate_compressor* comp = libdeflate_alloc_compressor(6);
  std::vector<uint8_t> z(libdeflate_zlib_compress_bound(comp, raw.size()));
  z.resize(libdeflate_zlib_compress(comp, raw.data(), raw.size(), z.data(), z.size()));
  libdeflate_free_compressor(comp);

  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> ihdr;
  PutBe32(&ihdr, s.width);
  PutBe32(&ihdr, s.height);
  ihdr.insert(ihdr.end(), {static_cast<uint8_t>(s.bit_depth), static_cast<uint8_t>(s.color_type), 0, 0,
                           static_cast<uint8_t>(s.interlace)});
  PutChunk(&png, "IHDR", ihdr);
  PutChunk(&png, "tEXt", {'K', 'e', 'y', 0, 'v'});
  if (s.trns) PutChunk(&png, "tRNS", std::vector<uint8_t>(s.color_type == 2 ? 6 : 2, 0));
  const size_t piece = z.size() / s.idat_chunks + 1;
  for (size_t i = 0; i < z.size(); i += piece) {
    PutChunk(&png, "IDAT", std::vector<uint8_t>(z.begin() + i, z.begin() + std::min(z.size(), i + piece)));
  }
  PutChunk(&png, "IEND", {});
  return png;
}

cv::Mat OpenCvDecode(const std::vector<uint8_t>& png) {
  return cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, const_cast<uint8_t*>(png.data())),
                      cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
}

void ExpectSameAsOpenCv(const std::vector<uint8_t>& png, const std::string& what) {
  Image img;
  const Status st = DecodePng(png.data(), png.size(), &img, kMaxImagePixels);
  ASSERT_TRUE(st.ok()) << what << ": " << st.message();
  const cv::Mat ref = OpenCvDecode(png);
  ASSERT_FALSE(ref.empty()) << what;
  ASSERT_EQ(img.width, ref.cols) << what;
  ASSERT_EQ(img.height, ref.rows) << what;
  ASSERT_EQ(img.channels, ref.channels()) << what;
  ASSERT_EQ(img.bytes_per_channel, static_cast<int>(ref.elemSize1())) << what;
  ASSERT_TRUE(ref.isContinuous());
  ASSERT_EQ(img.data.size(), ref.total() * ref.elemSize()) << what;
  EXPECT_EQ(0, std::memcmp(img.data.data(), ref.data, img.data.size())) << what << ": pixels differ";
}

TEST(PngDecoder, EveryFilterDepthAndColourTypeMatchesOpenCv) {
  for (int color_type : {0, 2, 6}) {
    for (int depth : {8, 16}) {
      for (uint32_t width : {1u, 2u, 7u, 33u}) {
        for (int chunks : {1, 3}) {
          PngSpec s;
          s.color_type = color_type;
          s.bit_depth = depth;
          s.width = width;
          s.idat_chunks = chunks;
          ExpectSameAsOpenCv(MakePng(s, width * 7 + chunks),
                             "colour type " + std::to_string(color_type) + ", " + std::to_string(depth) +
                                 " bits, width " + std::to_string(width) + ", " + std::to_string(chunks) +
                                 " IDAT");
        }
      }
    }
  }
}

TEST(PngDecoder, OpenCvWrittenFramesMatch) {
  // libpng picks each row's filter itself here; a smooth image with noise,
  // as a camera frame is.
  for (int channels : {1, 3}) {
    for (int level : {1, 3, 9}) {
      cv::Mat m(120, 161, CV_8UC(channels));
      std::mt19937 rng(level);
      for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols * channels; ++c) m.ptr(r)[c] = static_cast<uint8_t>(r + c / 3 + rng() % 9);
      std::vector<uint8_t> png;
      ASSERT_TRUE(cv::imencode(".png", m, png, {cv::IMWRITE_PNG_COMPRESSION, level}));
      ExpectSameAsOpenCv(png, std::to_string(channels) + " channel(s), level " + std::to_string(level));
    }
  }
}

TEST(PngDecoder, WhatItDoesNotHandleIsNamedAndOpenCvDecodesIt) {
  struct Case {
    PngSpec spec;
    std::string fragment;
  };
  std::vector<Case> cases(3);
  cases[0].spec.color_type = 4;  // gray + alpha
  cases[0].fragment = "colour type 4";
  cases[1].spec.color_type = 2;
  cases[1].spec.trns = true;
  cases[1].fragment = "tRNS";
  cases[2].spec.interlace = 1;  // the header says Adam7; OpenCV is not asked
  cases[2].fragment = "interlaced";
  for (const auto& c : cases) {
    const auto png = MakePng(c.spec);
    Image img;
    const Status st = DecodePng(png.data(), png.size(), &img, kMaxImagePixels);
    ASSERT_FALSE(st.ok()) << c.fragment;
    EXPECT_NE(st.message().find(c.fragment), std::string::npos) << st.message();
    EXPECT_TRUE(img.empty());
  }
  // DecodeImage hands the gray+alpha and tRNS ones to OpenCV.
  for (int i = 0; i < 2; ++i) {
    ImageMessage msg;
    msg.topic = "/cam0/image_raw/compressed";
    msg.compressed = true;
    msg.encoding = "png";
    msg.data = MakePng(cases[i].spec);
    Image img;
    const Status st = DecodeImage(msg, ImageColor::kNative, &img);
    ASSERT_TRUE(st.ok()) << cases[i].fragment << ": " << st.message();
    EXPECT_EQ(img.width, 33);
    EXPECT_EQ(img.channels, 3);
  }
}

TEST(PngDecoder, DamageIsNamedWithItsChunk) {
  const PngSpec s;
  const auto good = MakePng(s);
  struct Case {
    std::vector<uint8_t> png;
    std::string fragment;
  };
  std::vector<Case> cases;
  {
    auto png = good;
    png[png.size() - 20] ^= 0x40;  // inside the last IDAT's data
    cases.push_back({png, "CRC mismatch"});
  }
  {
    auto png = good;
    png.resize(png.size() - 12);  // no IEND
    cases.push_back({png, "no IEND"});
  }
  {
    auto png = good;
    png.resize(png.size() - 30);  // the IDAT cut inside its data
    cases.push_back({png, "runs past"});
  }
  {
    // Found by png_fuzzer: an ancillary-looking chunk whose type is not
    // letters, which libpng refuses (and this decoder had skipped).
    auto png = good;
    std::vector<uint8_t> bad;
    PutChunk(&bad, "tEXt", {'a'});
    std::fill(bad.begin() + 4, bad.begin() + 8, 0xA6);
    png.insert(png.end() - 12, bad.begin(), bad.end());
    cases.push_back({png, "not four ASCII letters"});
  }
  {
    PngSpec bad = s;
    bad.bad_filter_row = 5;
    cases.push_back({MakePng(bad), "row 5: unknown filter type 7"});
    // (index 4, used below)
  }
  {
    PngSpec tall = s;
    tall.height = 18;  // a stream one row longer than the header says
    auto png = MakePng(tall);
    auto ref = MakePng(s);
    // Replace the IHDR (with its CRC) by the 17-row one.
    std::copy(ref.begin() + 8, ref.begin() + 33, png.begin() + 8);
    cases.push_back({png, "does not inflate to the"});
  }
  for (const auto& c : cases) {
    Image img;
    const Status st = DecodePng(c.png.data(), c.png.size(), &img, kMaxImagePixels);
    ASSERT_FALSE(st.ok()) << c.fragment;
    EXPECT_NE(st.message().find(c.fragment), std::string::npos) << st.message();
    EXPECT_TRUE(img.empty());
  }
  // Through DecodeImage, a frame neither decoder accepts names the first
  // one's reason beside the topic and stamp.
  ImageMessage msg;
  msg.topic = "/cam0/image_raw/compressed";
  msg.stamp_ns = 42;
  msg.compressed = true;
  msg.encoding = "png";
  msg.data = cases[4].png;
  Image img;
  const Status st = DecodeImage(msg, ImageColor::kGray, &img);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("/cam0/image_raw/compressed"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("unknown filter type 7"), std::string::npos) << st.message();
}

TEST(PngDecoder, ALargeImageIsRefusedBeforeInflating) {
  PngSpec s;
  s.width = 40;
  s.height = 30;
  const auto png = MakePng(s);
  Image img;
  const Status st = DecodePng(png.data(), png.size(), &img, 1199);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("more than 1199 pixels"), std::string::npos) << st.message();
  EXPECT_TRUE(DecodePng(png.data(), png.size(), &img, 1200).ok());
}

}  // namespace
}  // namespace lvicalib
