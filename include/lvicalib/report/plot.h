// The report's plots: figures of axes with lines, bands, points, bars and
// images, drawn with Cairo (its SVG surface for report.html, its PDF
// surface for report.pdf), so that both files come from the same drawing
// code. Cairo's headers stay in src/report/plot.cc.
//
// A figure is a grid of axes; an axes holds series in data coordinates and
// picks its ranges and ticks from them unless given.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "lvicalib/status.h"

namespace lvicalib::report {

struct Color {
  double r = 0, g = 0, b = 0, a = 1;
};
/// A palette of distinct colours for series, by index (cycles).
Color SeriesColor(int i);
/// Viridis-like colour map: `v` in [0, 1] (clamped) from dark blue to yellow.
Color ColorMap(double v);

struct Series {
  enum class Style {
    kLine,    ///< polyline through (x, y); NaN breaks it
    kPoints,  ///< a dot at each (x, y), coloured by `values` through the map when given
    kBand,    ///< the area between y (lower) and y2 (upper) over x
    kBars,    ///< histogram bars: x holds the n+1 bin edges, y the n heights
    kHLine,   ///< a horizontal line at y[0] across the axes
  };
  Style style = Style::kLine;
  std::vector<double> x, y, y2;
  /// kPoints: one value per point, coloured through ColorMap over
  /// Axes::color_range.
  std::vector<double> values;
  Color color = SeriesColor(0);
  double line_width_pt = 1.0;
  double point_radius_pt = 1.2;
  bool dashed = false;
  std::string label;  ///< in the legend when not empty
};

struct Axes {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  /// Data ranges; from the series (with a margin) when unset.
  std::optional<std::pair<double, double>> x_range, y_range;
  /// y grows downwards (image rows), and x and y share a scale.
  bool image_coordinates = false;
  /// A PNG drawn under the series over [0, width] x [0, height] in data
  /// coordinates (image pixels), e.g. the camera image of an overlay.
  std::string background_png;
  double background_width = 0, background_height = 0;
  /// The colour map's range for kPoints `values`, and the colour bar's
  /// label (no colour bar when empty).
  std::pair<double, double> color_range{0, 1};
  std::string color_label;
  /// Lines of text in the upper-left corner of the plot area.
  std::vector<std::string> notes;
};

struct Figure {
  std::string title;
  int columns = 1;           ///< axes per row
  std::vector<Axes> axes;
  double width_pt = 760;     ///< the whole figure
  double row_height_pt = 220;
};

/// The figure as a standalone SVG document (text), for inlining in HTML.
StatusOr<std::string> RenderSvg(const Figure& figure);

/// The figure as a JPEG at `scale` pixels per point, for figures of tens
/// of thousands of points (megabytes as SVG) or with a camera image: the
/// HTML embeds these bytes and the PDF the same bytes (no second encoding).
struct RasterFigure {
  std::string jpeg;
  int width_px = 0, height_px = 0;
  double width_pt = 0, height_pt = 0;
};
StatusOr<RasterFigure> RenderJpeg(const Figure& figure, double scale, int quality);

/// A PDF of pages drawn in order: text pages (a title and monospace lines)
/// and figure pages, A4 landscape.
class PdfDocument {
 public:
  /// `name`: for messages (the file the caller writes the bytes to).
  static StatusOr<PdfDocument> Create(const std::string& name);
  PdfDocument(PdfDocument&&) noexcept;
  PdfDocument& operator=(PdfDocument&&) noexcept;
  ~PdfDocument();
  /// A page of text: the title, then the lines in a monospace font (a long
  /// block continues on further pages).
  void AddTextPage(const std::string& title, const std::vector<std::string>& lines);
  /// A page with one figure, scaled to fit.
  void AddFigurePage(const Figure& figure);
  /// A page with a figure already drawn by RenderJpeg, scaled to fit.
  void AddFigurePage(const RasterFigure& figure);
  int pages() const;
  /// Finishes the document and returns its bytes; fails naming it if Cairo
  /// reports an error.
  StatusOr<std::string> Finish();

 private:
  struct Impl;
  explicit PdfDocument(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvicalib::report
