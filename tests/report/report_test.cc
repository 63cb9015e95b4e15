// The report's plotting (report/plot.h) and its data files
// (report/report_data.h): what is drawn is well-formed SVG, PDF and JPEG
// with the pages asked for, and a damaged results folder is refused with the
// file and line named. The end-to-end report (chromium, pdfinfo, the figures
// against results.yaml) is checked in calibrate_command_test.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "io/test_bags.h"
#include "lvicalib/report/plot.h"
#include "lvicalib/report/report_data.h"
#include "lvicalib/report/report_writer.h"

namespace lvicalib::report {
namespace {

using testing::TempDir;

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

Figure SineFigure(int points) {
  Figure f;
  f.title = "a sine";
  f.columns = 2;
  Axes a;
  a.title = "line and band";
  a.x_label = "t (s)";
  Series line, band;
  band.style = Series::Style::kBand;
  for (int i = 0; i < points; ++i) {
    const double t = 0.01 * i;
    line.x.push_back(t);
    line.y.push_back(std::sin(t));
    band.x.push_back(t);
    band.y.push_back(std::sin(t) - 0.1);
    band.y2.push_back(std::sin(t) + 0.1);
  }
  line.label = "sin";
  a.series = {band, line};
  Axes b;
  b.title = "bars";
  Series bars;
  bars.style = Series::Style::kBars;
  bars.x = {0, 1, 2, 3};
  bars.y = {1, 3, 2};
  b.series = {bars};
  b.notes = {"three bars"};
  f.axes = {a, b};
  return f;
}

// The number of pages a PDF's page tree declares (/Type /Pages ... /Count N).
int PdfPageCount(const std::string& pdf) {
  std::smatch m;
  const std::regex count("/Type /Pages[^>]*/Count ([0-9]+)");
  if (!std::regex_search(pdf, m, count)) return -1;
  return std::stoi(m[1].str());
}

TEST(Plot, SvgIsADocumentWithTheFiguresDrawing) {
  auto svg = RenderSvg(SineFigure(300));
  ASSERT_TRUE(svg.ok()) << svg.status().message();
  EXPECT_NE(svg->find("<svg"), std::string::npos);
  EXPECT_NE(svg->find("</svg>"), std::string::npos);
  // The line is a path; the text is drawn as glyphs (no fonts needed to view).
  EXPECT_NE(svg->find("<path"), std::string::npos);
  EXPECT_NE(svg->find("glyph"), std::string::npos);
  // More data, more drawing.
  auto longer = RenderSvg(SineFigure(3000));
  ASSERT_TRUE(longer.ok());
  EXPECT_GT(longer->size(), svg->size() + 10000);
}

TEST(Plot, JpegDecodesToTheFiguresSizeAndIsNotBlank) {
  auto jpeg = RenderJpeg(SineFigure(300), 2.0, 90);
  ASSERT_TRUE(jpeg.ok()) << jpeg.status().message();
  const cv::Mat img = cv::imdecode(std::vector<uchar>(jpeg->jpeg.begin(), jpeg->jpeg.end()), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, jpeg->width_px);
  EXPECT_EQ(img.rows, jpeg->height_px);
  EXPECT_EQ(img.cols, static_cast<int>(std::ceil(2.0 * 760)));
  int dark = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) dark += img.at<uchar>(y, x) < 128;
  EXPECT_GT(dark, img.rows * img.cols / 200) << "the raster figure is blank";
}

TEST(Plot, PdfHasThePagesAdded) {
  auto pdf = PdfDocument::Create("test.pdf");
  ASSERT_TRUE(pdf.ok()) << pdf.status().message();
  pdf->AddTextPage("text", {"one", "two"});
  // A text block longer than a page continues on the next.
  std::vector<std::string> many(120, "a line");
  pdf->AddTextPage("long", many);
  pdf->AddFigurePage(SineFigure(200));
  auto jpeg = RenderJpeg(SineFigure(200), 1.0, 80);
  ASSERT_TRUE(jpeg.ok());
  pdf->AddFigurePage(*jpeg);
  const int pages = pdf->pages();
  EXPECT_EQ(pages, 1 + 3 + 1 + 1);
  auto bytes = pdf->Finish();
  ASSERT_TRUE(bytes.ok()) << bytes.status().message();
  EXPECT_EQ(bytes->rfind("%PDF-", 0), 0u);
  EXPECT_EQ(PdfPageCount(*bytes), pages);
  // The JPEG is embedded as it is (DCTDecode), not re-encoded.
  EXPECT_NE(bytes->find("/DCTDecode"), std::string::npos);
}

TEST(Plot, TheColorMapRunsFromDarkToBright) {
  const Color lo = ColorMap(0), hi = ColorMap(1), mid = ColorMap(0.5);
  auto luma = [](const Color& c) { return 0.3 * c.r + 0.59 * c.g + 0.11 * c.b; };
  EXPECT_LT(luma(lo), luma(mid));
  EXPECT_LT(luma(mid), luma(hi));
  EXPECT_EQ(luma(ColorMap(-5)), luma(lo));  // clamped
  EXPECT_EQ(luma(ColorMap(NAN)), luma(lo));
}

// A minimal results folder as calibrate writes it (the keys the report reads).
void WriteResults(const std::string& dir) {
  WriteText(dir + "/results.yaml",
            "status: ok\nquality_warnings: []\nfiltered:\n  mode: joint\n"
            "  rpy_xyz_I_L: [1, 2, 3, 0.1, 0.2, 0.3]\n  sigma_I_L: [0.01, 0.01, 0.01, 0.001, 0.001, 0.001]\n"
            "  dt_I_L_s: 0.001\n  sigma_dt_I_L_s: 0.0001\n"
            "smoothed:\n  mode: joint\n  rpy_xyz_I_L: [1.1, 2, 3, 0.1, 0.2, 0.31]\n"
            "  rpy_xyz_I_C: [4, 5, 6, 0.4, 0.5, 0.6]\n  dt_I_C_s: 0.002\n"
            "  residual_rms: {pixels: 0.2, pose_rotation_deg: 0.01, pose_translation_m: 0.001, plane_angle_deg: 0.1, "
            "plane_distance_m: 0.002}\n  weak_directions: []\n  error_vs_truth:\n    I_L: [0.01, 0.002]\n"
            "estimation:\n  batch:\n    weak_rotation_deg: 0.2  # deg\n    weak_translation_m: 0.01  # m\n");
  std::string h = "# history\nt_s";
  for (const char* e : {"I_C", "I_L"})
    for (const char* d : {"roll_deg", "pitch_deg", "yaw_deg", "x_m", "y_m", "z_m"})
      h += std::string(",") + e + "_" + d + "," + e + "_" + d + "_3sigma";
  h += ",dt_I_C_s,dt_I_C_s_3sigma,dt_I_L_s,dt_I_L_s_3sigma\n";
  for (int r = 0; r < 20; ++r) {
    h += std::to_string(0.1 * r);
    for (int k = 0; k < 28; ++k) h += "," + std::to_string(1.0 + 0.01 * k) + "";
    h += "\n";
  }
  WriteText(dir + "/filter_history.csv", h);
}

TEST(ReportData, AFolderWithoutReportDataDrawsTheAnswerAndTheConvergence) {
  const std::string dir = TempDir("report_min");
  WriteResults(dir);
  auto data = ReadReportData(dir);
  ASSERT_TRUE(data.ok()) << data.status().message();
  EXPECT_FALSE(data->has_report_data);
  EXPECT_EQ(data->mode, "joint");
  ASSERT_GE(data->solutions.size(), 1u);
  EXPECT_EQ(data->solutions[0].label, "joint filtered");
  EXPECT_FALSE(data->solutions[0].has_error);
  bool smoothed_error = false;
  for (const auto& r : data->solutions) smoothed_error |= r.label == "joint smoothed" && r.has_error;
  EXPECT_TRUE(smoothed_error);
  EXPECT_DOUBLE_EQ(data->smoothed_rpy_xyz_I_L[5], 0.31);
  EXPECT_EQ(data->history.rows.size(), 20u);
  auto written = WriteReport(*data, dir);
  ASSERT_TRUE(written.ok()) << written.status().message();
  const std::string html = ReadText(dir + "/report.html");
  EXPECT_NE(html.find("id=\"convergence-I_L\""), std::string::npos);
  EXPECT_NE(html.find("This run has no batch residuals"), std::string::npos);
  EXPECT_EQ(PdfPageCount(ReadText(dir + "/report.pdf")), written->pdf_pages);
  for (const auto& f : written->figures) {
    if (f.id == "convergence-I_L") {
      EXPECT_DOUBLE_EQ(f.check_value, 0.31);
    }
  }
}

TEST(ReportData, DamagedFilesAreRefusedWithTheFileAndLine) {
  const std::string dir = TempDir("report_bad");
  auto missing = ReadReportData(dir);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find(dir + "/results.yaml: cannot be opened"), std::string::npos)
      << missing.status().message();
  // Each damaged results.yaml below must be refused: "loaded" fails the find.
  auto refusal = [&](const std::string& text) {
    WriteText(dir + "/results.yaml", text);
    auto d = ReadReportData(dir);
    return d.ok() ? std::string("loaded") : d.status().message();
  };
  std::string m = refusal("status: [unclosed\n");
  EXPECT_NE(m.find("results.yaml: YAML syntax error at line 2"), std::string::npos) << m;
  // The same key and alias check as the configuration files.
  m = refusal("status: ok\nfiltered: &f {mode: joint, again: *f}\n");
  EXPECT_NE(m.find("results.yaml: alias '*f' (line 2) is inside the value its anchor"), std::string::npos) << m;
  m = refusal("status: ok\nstatus: failed\nfiltered: {mode: joint}\n");
  EXPECT_NE(m.find("results.yaml: key 'status' (line 2) appears twice"), std::string::npos) << m;
  m = refusal("status: ok\nother: 1\n");
  EXPECT_NE(m.find("not lvicalib's results.yaml"), std::string::npos) << m;
  WriteResults(dir);
  WriteText(dir + "/filter_history.csv", "t_s,a\n0.1,2\n0.2,x3\n");
  auto bad_csv = ReadReportData(dir);
  ASSERT_FALSE(bad_csv.ok());
  EXPECT_NE(bad_csv.status().message().find("filter_history.csv:3: field 2 'x3' is not a number"), std::string::npos)
      << bad_csv.status().message();
  // A report_data/ whose CSV lost fields.
  WriteResults(dir);
  const std::string rd = dir + "/" + kReportDataDir;
  std::filesystem::create_directories(rd);
  WriteText(rd + "/report_data.yaml", "version: 1\noverlays: []\n");
  WriteText(rd + "/imu.csv", "t_s,wx_dps,wy_dps,wz_dps,ax_ms2,ay_ms2,az_ms2\n0.1,1,2,3\n");
  auto short_row = ReadReportData(dir);
  ASSERT_FALSE(short_row.ok());
  EXPECT_NE(short_row.status().message().find("imu.csv:2: 4 fields, expected 7"), std::string::npos)
      << short_row.status().message();
}

}  // namespace
}  // namespace lvicalib::report
