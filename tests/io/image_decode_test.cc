#include "lvicalib/io/image_decode.h"

#include <gtest/gtest.h>

namespace lvicalib {
namespace {

constexpr int kW = 64, kH = 48;

/// BGR of pixel (r, c): four flat quadrants of distinct colours.
std::array<uint8_t, 3> TrueBgr(int r, int c) {
  const int q = (r >= kH / 2) * 2 + (c >= kW / 2);
  static const uint8_t kColors[4][3] = {{200, 30, 10}, {20, 180, 40}, {15, 25, 220}, {120, 120, 120}};
  return {kColors[q][0], kColors[q][1], kColors[q][2]};
}

ImageMessage RawMessage(const std::string& encoding, int channels, int bytes) {
  ImageMessage m;
  m.topic = "/cam0/image_raw";
  m.stamp_ns = 123;
  m.encoding = encoding;
  m.width = kW;
  m.height = kH;
  m.step = kW * channels * bytes + 6;  // padded rows
  m.data.assign(static_cast<size_t>(m.step) * kH, 0);
  return m;
}

ImageMessage MakeColor(const std::string& encoding) {
  const bool rgb = encoding.rfind("rgb", 0) == 0;
  const int ch = encoding.size() == 5 && encoding[3] == 'a' ? 4 : 3;
  ImageMessage m = RawMessage(encoding, ch, 1);
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const auto bgr = TrueBgr(r, c);
      uint8_t* p = m.data.data() + r * m.step + c * ch;
      p[0] = rgb ? bgr[2] : bgr[0];
      p[1] = bgr[1];
      p[2] = rgb ? bgr[0] : bgr[2];
      if (ch == 4) p[3] = 255;
    }
  return m;
}

/// Mosaic with the ROS pattern name: the top-left 2x2 block, row-major.
ImageMessage MakeBayer(const std::string& pattern) {
  ImageMessage m = RawMessage("bayer_" + pattern + "8", 1, 1);
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const char ch = pattern[(r % 2) * 2 + (c % 2)];
      const auto bgr = TrueBgr(r, c);
      m.data[r * m.step + c] = ch == 'b' ? bgr[0] : ch == 'g' ? bgr[1] : bgr[2];
    }
  return m;
}

TEST(ImageDecode, ColourEncodingsGiveBgr) {
  for (const std::string enc : {"bgr8", "rgb8", "bgra8", "rgba8"}) {
    Image img;
    ASSERT_TRUE(DecodeImage(MakeColor(enc), ImageColor::kNative, &img).ok()) << enc;
    ASSERT_EQ(img.channels, 3);
    ASSERT_EQ(img.width, kW);
    for (int r = 0; r < kH; r += 7)
      for (int c = 0; c < kW; c += 5) {
        const auto bgr = TrueBgr(r, c);
        const uint8_t* p = img.data.data() + (r * kW + c) * 3;
        ASSERT_EQ(p[0], bgr[0]) << enc;
        ASSERT_EQ(p[1], bgr[1]) << enc;
        ASSERT_EQ(p[2], bgr[2]) << enc;
      }
    Image gray;
    ASSERT_TRUE(DecodeImage(MakeColor(enc), ImageColor::kGray, &gray).ok());
    ASSERT_EQ(gray.channels, 1);
    // Rec. 601 luma of the first quadrant's colour.
    const auto bgr = TrueBgr(0, 0);
    EXPECT_NEAR(gray.data[0], 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2], 1.0) << enc;
  }
}

TEST(ImageDecode, BayerPatternsDemosaicToTheRightColours) {
  for (const std::string pattern : {"rggb", "bggr", "gbrg", "grbg"}) {
    Image img;
    ASSERT_TRUE(DecodeImage(MakeBayer(pattern), ImageColor::kNative, &img).ok()) << pattern;
    ASSERT_EQ(img.channels, 3);
    // Inside each quadrant, away from edges, the colour is recovered.
    for (int r : {6, 36})
      for (int c : {8, 50}) {
        const auto bgr = TrueBgr(r, c);
        const uint8_t* p = img.data.data() + (r * kW + c) * 3;
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(p[k], bgr[k], 2) << pattern << " at " << r << "," << c << " channel " << k;
        }
      }
  }
}

TEST(ImageDecode, Mono16HonoursEndianness) {
  for (bool big : {false, true}) {
    ImageMessage m = RawMessage("mono16", 1, 2);
    m.is_bigendian = big;
    for (int r = 0; r < kH; ++r)
      for (int c = 0; c < kW; ++c) {
        const uint16_t v = static_cast<uint16_t>(r * 1000 + c);
        uint8_t* p = m.data.data() + r * m.step + c * 2;
        p[big ? 0 : 1] = static_cast<uint8_t>(v >> 8);
        p[big ? 1 : 0] = static_cast<uint8_t>(v & 0xff);
      }
    Image img;
    ASSERT_TRUE(DecodeImage(m, ImageColor::kGray, &img).ok());
    ASSERT_EQ(img.bytes_per_channel, 2);
    const uint16_t* px = reinterpret_cast<const uint16_t*>(img.data.data());
    EXPECT_EQ(px[5 * kW + 7], 5007) << "big-endian " << big;
  }
}

TEST(ImageDecode, Mono8KeepsPixelsAndDropsRowPadding) {
  ImageMessage m = RawMessage("mono8", 1, 1);
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) m.data[r * m.step + c] = static_cast<uint8_t>(r + c);
  Image img;
  ASSERT_TRUE(DecodeImage(m, ImageColor::kNative, &img).ok());
  ASSERT_EQ(img.data.size(), static_cast<size_t>(kW * kH));
  EXPECT_EQ(img.data[10 * kW + 20], 30);
}

TEST(ImageDecode, PngAndJpegRoundTrip) {
  Image src;
  ASSERT_TRUE(DecodeImage(MakeColor("bgr8"), ImageColor::kNative, &src).ok());
  for (bool png : {true, false}) {
    auto bytes = png ? EncodePng(src) : EncodeJpeg(src, 95);
    ASSERT_TRUE(bytes.ok());
    ImageMessage m;
    m.topic = "/cam0/image_raw/compressed";
    m.compressed = true;
    m.encoding = png ? "png" : "bgr8; jpeg compressed bgr8";
    m.data = *bytes;
    Image out;
    ASSERT_TRUE(DecodeImage(m, ImageColor::kNative, &out).ok());
    ASSERT_EQ(out.width, kW);
    ASSERT_EQ(out.channels, 3);
    // PNG is lossless; JPEG's chroma subsampling blurs the colour edges, so
    // it is checked inside the flat quadrants.
    int max_diff = 0;
    for (int r = 0; r < kH; ++r)
      for (int c = 0; c < kW; ++c) {
        if (!png && (std::abs(r - kH / 2) < 4 || std::abs(c - kW / 2) < 4)) continue;
        for (int k = 0; k < 3; ++k) {
          const size_t i = (r * kW + c) * 3 + k;
          max_diff = std::max(max_diff, std::abs(int(out.data[i]) - int(src.data[i])));
        }
      }
    EXPECT_LE(max_diff, png ? 0 : 6);
    Image gray;
    ASSERT_TRUE(DecodeImage(m, ImageColor::kGray, &gray).ok());
    EXPECT_EQ(gray.channels, 1);
  }
}

TEST(ImageDecode, PayloadsThatDecodeToUnsupportedFormsAreErrors) {
  // The outside probe: a "png" CompressedImage whose bytes are a float PFM
  // or a 2-channel PAM. OpenCV decodes both by their content; they must be a
  // clear error, not a CHECK failure.
  const std::string pfm = std::string("Pf\n2 2\n-1.0\n") + std::string(16, '\0');
  const std::string pam = "P7\nWIDTH 2\nHEIGHT 2\nDEPTH 2\nMAXVAL 255\nTUPLTYPE GRAYSCALE_ALPHA\nENDHDR\n" +
                          std::string(8, '\x40');
  for (const std::string& payload : {pfm, pam}) {
    ImageMessage m;
    m.topic = "/cam0/image_raw/compressed";
    m.stamp_ns = 42;
    m.compressed = true;
    m.encoding = "png";
    m.data.assign(payload.begin(), payload.end());
    for (ImageColor color : {ImageColor::kGray, ImageColor::kNative}) {
      Image out;
      const Status st = DecodeImage(m, color, &out);
      ASSERT_FALSE(st.ok());
      EXPECT_NE(st.message().find("'/cam0/image_raw/compressed' at stamp 42 ns"), std::string::npos) << st.message();
      EXPECT_NE(st.message().find("has no complete PNG or JPEG header"), std::string::npos)
          << st.message();
    }
  }
}

TEST(ImageDecode, CompressedSizesAreReadFromTheHeaderAndBoundedBeforeDecoding) {
  Image img;
  img.width = 37;
  img.height = 23;
  img.channels = 1;
  img.bytes_per_channel = 1;
  img.data.assign(37 * 23, 128);
  for (const bool png : {true, false}) {
    auto bytes = png ? EncodePng(img) : EncodeJpeg(img, 90);
    ASSERT_TRUE(bytes.ok());
    int w = 0, h = 0;
    ASSERT_TRUE(PeekCompressedImageSize(bytes->data(), bytes->size(), &w, &h)) << png;
    EXPECT_EQ(w, 37);
    EXPECT_EQ(h, 23);
    EXPECT_FALSE(PeekCompressedImageSize(bytes->data(), png ? 20 : 3, &w, &h)) << "cut short";
    ImageMessage m;
    m.topic = "/cam0/image_raw/compressed";
    m.stamp_ns = 7;
    m.compressed = true;
    m.encoding = png ? "png" : "jpeg";
    m.data = *bytes;
    Image out;
    EXPECT_TRUE(DecodeImage(m, ImageColor::kGray, &out, 37, 23).ok());
    const Status st = DecodeImage(m, ImageColor::kGray, &out, 800, 600);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("the image is 37x23, the camera's resolution 800x600 (not decoded)"),
              std::string::npos)
        << st.message();
  }
  // The outside probe's 20000x20000 PNG (1.6 GB and 8 s): refused from its
  // header, in no time, with or without an expected size.
  auto bytes = EncodePng(img);
  ASSERT_TRUE(bytes.ok());
  std::vector<uint8_t> huge = *bytes;
  for (int k = 0; k < 2; ++k) {
    const uint32_t v = 20000;
    huge[16 + 4 * k] = v >> 24;
    huge[17 + 4 * k] = (v >> 16) & 0xff;
    huge[18 + 4 * k] = (v >> 8) & 0xff;
    huge[19 + 4 * k] = v & 0xff;
  }
  ImageMessage m;
  m.topic = "/cam";
  m.compressed = true;
  m.encoding = "png";
  m.data = huge;
  Image out;
  const Status st = DecodeImage(m, ImageColor::kGray, &out);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("the image is 20000x20000, more than 268435456 pixels"), std::string::npos)
      << st.message();
}

TEST(ImageDecode, BadImagesAreClearErrors) {
  Image img;
  {
    ImageMessage m = RawMessage("mono8", 1, 1);
    m.width = 0;
    const Status st = DecodeImage(m, ImageColor::kGray, &img);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("empty image"), std::string::npos);
    EXPECT_NE(st.message().find("/cam0/image_raw"), std::string::npos);
  }
  {
    ImageMessage m = RawMessage("yuv422_weird", 1, 1);
    const Status st = DecodeImage(m, ImageColor::kGray, &img);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("unknown encoding 'yuv422_weird'"), std::string::npos);
  }
  {
    ImageMessage m = RawMessage("bgr8", 3, 1);
    m.data.resize(100);
    const Status st = DecodeImage(m, ImageColor::kGray, &img);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("data holds 100 bytes"), std::string::npos) << st.message();
  }
  {
    ImageMessage m;
    m.topic = "/c";
    m.compressed = true;
    m.encoding = "png";
    m.data = {1, 2, 3, 4, 5};
    const Status st = DecodeImage(m, ImageColor::kGray, &img);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("has no complete PNG or JPEG header"), std::string::npos) << st.message();
    m.data.clear();
    EXPECT_FALSE(DecodeImage(m, ImageColor::kGray, &img).ok());
    m.encoding = "tiff";
    m.data = {1};
    EXPECT_NE(DecodeImage(m, ImageColor::kGray, &img).message().find("not supported"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace lvicalib
