#include "lvicalib/report/plot.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

namespace lvicalib::report {
namespace {

constexpr char kFont[] = "DejaVu Sans";
constexpr char kMonoFont[] = "DejaVu Sans Mono";
constexpr double kFontPt = 8.5;
constexpr double kTitlePt = 10.0;
// A4 landscape, pt.
constexpr double kPageW = 842, kPageH = 595, kPageMargin = 36;

void SetColor(cairo_t* cr, const Color& c) { cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a); }

void Font(cairo_t* cr, double size, bool bold = false, const char* face = kFont) {
  cairo_select_font_face(cr, face, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double TextWidth(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

// Text with its anchor at (x, y): ax 0 left, 0.5 centre, 1 right; y is the baseline.
void Text(cairo_t* cr, double x, double y, const std::string& s, double ax = 0) {
  cairo_move_to(cr, x - ax * TextWidth(cr, s), y);
  cairo_show_text(cr, s.c_str());
}

// Ticks at 1, 2 or 5 times a power of ten, about `target` of them in [lo, hi].
std::vector<double> NiceTicks(double lo, double hi, int target, double* step_out) {
  std::vector<double> ticks;
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return ticks;
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  *step_out = step;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * span; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * span ? 0.0 : t);
  }
  return ticks;
}

std::string TickLabel(double v, double step) {
  char buf[64];
  const double a = std::max(std::abs(v), step);
  if (a >= 1e5 || (a > 0 && a < 1e-3)) {
    std::snprintf(buf, sizeof(buf), "%.2g", v);
  } else {
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  }
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool Valid() const { return lo <= hi; }
  // A margin of `m` of the span; an empty or one-valued range widened.
  std::pair<double, double> Padded(double m) const {
    if (!Valid()) return {0, 1};
    if (hi - lo <= 1e-12 * std::max(1.0, std::abs(lo))) {
      const double d = lo == 0 ? 1 : 0.1 * std::abs(lo);
      return {lo - d, hi + d};
    }
    const double d = m * (hi - lo);
    return {lo - d, hi + d};
  }
};

std::pair<double, double> AutoX(const Axes& a) {
  Range r;
  for (const auto& s : a.series) {
    if (s.style == Series::Style::kHLine) continue;
    for (double v : s.x) r.Add(v);
  }
  if (!a.background_png.empty()) {
    r.Add(0);
    r.Add(a.background_width);
    return {r.lo, r.hi};
  }
  return r.Padded(0.02);
}

std::pair<double, double> AutoY(const Axes& a) {
  Range r;
  for (const auto& s : a.series) {
    for (double v : s.y) r.Add(v);
    for (double v : s.y2) r.Add(v);
    if (s.style == Series::Style::kBars) r.Add(0);
  }
  if (!a.background_png.empty()) {
    r.Add(0);
    r.Add(a.background_height);
    return {r.lo, r.hi};
  }
  return r.Padded(0.06);
}

// Data to page coordinates over the plot rectangle.
struct Transform {
  double x0, y0, w, h;  // page rectangle
  double xlo, xhi, ylo, yhi;
  bool y_down = false;
  double X(double x) const { return x0 + (x - xlo) / (xhi - xlo) * w; }
  double Y(double y) const {
    const double f = (y - ylo) / (yhi - ylo);
    return y_down ? y0 + f * h : y0 + h - f * h;
  }
};

void DrawSeries(cairo_t* cr, const Series& s, const Transform& t, const Axes& a) {
  cairo_set_line_width(cr, s.line_width_pt);
  const double dash[] = {4.0, 3.0};
  cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
  switch (s.style) {
    case Series::Style::kLine: {
      SetColor(cr, s.color);
      bool open = false;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          open = false;
          continue;
        }
        if (open) {
          cairo_line_to(cr, t.X(s.x[i]), t.Y(s.y[i]));
        } else {
          cairo_move_to(cr, t.X(s.x[i]), t.Y(s.y[i]));
          open = true;
        }
      }
      cairo_stroke(cr);
      break;
    }
    case Series::Style::kPoints: {
      const double span = a.color_range.second - a.color_range.first;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        if (i < s.values.size()) {
          Color c = ColorMap(span > 0 ? (s.values[i] - a.color_range.first) / span : 0.5);
          c.a = s.color.a;
          SetColor(cr, c);
        } else {
          SetColor(cr, s.color);
        }
        cairo_arc(cr, t.X(s.x[i]), t.Y(s.y[i]), s.point_radius_pt, 0, 2 * M_PI);
        cairo_fill(cr);
      }
      break;
    }
    case Series::Style::kBand: {
      Color c = s.color;
      SetColor(cr, c);
      const size_t n = std::min({s.x.size(), s.y.size(), s.y2.size()});
      if (n < 2) break;
      cairo_move_to(cr, t.X(s.x[0]), t.Y(s.y2[0]));
      for (size_t i = 1; i < n; ++i) cairo_line_to(cr, t.X(s.x[i]), t.Y(s.y2[i]));
      for (size_t i = n; i-- > 0;) cairo_line_to(cr, t.X(s.x[i]), t.Y(s.y[i]));
      cairo_close_path(cr);
      cairo_fill(cr);
      break;
    }
    case Series::Style::kBars: {
      for (size_t i = 0; i + 1 < s.x.size() && i < s.y.size(); ++i) {
        const double xa = t.X(s.x[i]), xb = t.X(s.x[i + 1]);
        const double ya = t.Y(0), yb = t.Y(s.y[i]);
        cairo_rectangle(cr, xa, std::min(ya, yb), xb - xa, std::abs(ya - yb));
      }
      SetColor(cr, s.color);
      cairo_fill_preserve(cr);
      cairo_set_line_width(cr, 0.3);
      cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
      cairo_stroke(cr);
      break;
    }
    case Series::Style::kHLine: {
      if (s.y.empty()) break;
      SetColor(cr, s.color);
      cairo_move_to(cr, t.x0, t.Y(s.y[0]));
      cairo_line_to(cr, t.x0 + t.w, t.Y(s.y[0]));
      cairo_stroke(cr);
      break;
    }
  }
  cairo_set_dash(cr, nullptr, 0, 0);
}

// The background images of one drawing, decoded once (an overlay's two axes
// share theirs).
class ImageCache {
 public:
  ~ImageCache() {
    for (auto& [path, entry] : images_) cairo_surface_destroy(entry.surface);
  }
  // A cairo surface of the image at `path` (an error surface if unreadable).
  cairo_surface_t* Get(const std::string& path) {
    auto it = images_.find(path);
    if (it != images_.end()) return it->second.surface;
    Entry e;
    const cv::Mat grey = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (grey.empty()) {
      e.surface = cairo_image_surface_create(CAIRO_FORMAT_INVALID, 0, 0);
    } else {
      cv::cvtColor(grey, e.pixels, cv::COLOR_GRAY2BGRA);  // cairo's RGB24: B, G, R, x in memory
      e.surface = cairo_image_surface_create_for_data(e.pixels.data, CAIRO_FORMAT_RGB24, e.pixels.cols, e.pixels.rows,
                                                      static_cast<int>(e.pixels.step));
    }
    return images_.emplace(path, std::move(e)).first->second.surface;
  }

 private:
  struct Entry {
    cv::Mat pixels;
    cairo_surface_t* surface = nullptr;
  };
  std::map<std::string, Entry> images_;
};

void DrawBackground(cairo_t* cr, const Axes& a, const Transform& t, ImageCache* cache) {
  cairo_surface_t* img = cache->Get(a.background_png);
  if (cairo_surface_status(img) == CAIRO_STATUS_SUCCESS && a.background_width > 0 && a.background_height > 0) {
    const double iw = cairo_image_surface_get_width(img), ih = cairo_image_surface_get_height(img);
    cairo_save(cr);
    const double px = t.X(0), py = t.Y(0);
    const double sx = (t.X(a.background_width) - px) / iw, sy = (t.Y(a.background_height) - py) / ih;
    cairo_translate(cr, px, py);
    cairo_scale(cr, sx, sy);
    cairo_set_source_surface(cr, img, 0, 0);
    cairo_paint(cr);
    cairo_restore(cr);
  } else {
    // A missing image is drawn as a grey field with its name.
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_rectangle(cr, t.x0, t.y0, t.w, t.h);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    Font(cr, kFontPt);
    Text(cr, t.x0 + t.w / 2, t.y0 + t.h / 2, "image missing: " + a.background_png, 0.5);
  }
}

void DrawColorBar(cairo_t* cr, const Axes& a, double x, double y, double h) {
  constexpr double kW = 9;
  const int steps = 64;
  for (int i = 0; i < steps; ++i) {
    SetColor(cr, ColorMap((i + 0.5) / steps));
    cairo_rectangle(cr, x, y + h - (i + 1) * h / steps, kW, h / steps + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 0.5);
  cairo_rectangle(cr, x, y, kW, h);
  cairo_stroke(cr);
  double step = 1;
  Font(cr, kFontPt - 1);
  const auto [lo, hi] = a.color_range;
  for (double v : NiceTicks(lo, hi, 4, &step)) {
    const double py = y + h - (v - lo) / (hi - lo) * h;
    cairo_move_to(cr, x + kW, py);
    cairo_line_to(cr, x + kW + 3, py);
    cairo_stroke(cr);
    Text(cr, x + kW + 4, py + 3, TickLabel(v, step));
  }
  cairo_save(cr);
  cairo_translate(cr, x + kW + 36, y + h / 2);
  cairo_rotate(cr, -M_PI / 2);
  Text(cr, 0, 0, a.color_label, 0.5);
  cairo_restore(cr);
}

void DrawAxes(cairo_t* cr, const Axes& a, double x, double y, double w, double h, ImageCache* cache) {
  const bool bar = !a.color_label.empty();
  const double left = 52, right = bar ? 58 : 10, top = a.title.empty() ? 8 : 20, bottom = 30;
  Transform t{x + left, y + top, w - left - right, h - top - bottom, 0, 1, 0, 1, a.image_coordinates};
  std::tie(t.xlo, t.xhi) = a.x_range ? *a.x_range : AutoX(a);
  std::tie(t.ylo, t.yhi) = a.y_range ? *a.y_range : AutoY(a);
  if (a.image_coordinates) {
    // One scale on both axes: the plot rectangle shrinks to the data's aspect.
    const double sx = t.w / (t.xhi - t.xlo), sy = t.h / (t.yhi - t.ylo), s = std::min(sx, sy);
    const double nw = s * (t.xhi - t.xlo), nh = s * (t.yhi - t.ylo);
    t.x0 += (t.w - nw) / 2;
    t.y0 += (t.h - nh) / 2;
    t.w = nw;
    t.h = nh;
  }
  if (t.w <= 0 || t.h <= 0) return;
  cairo_set_source_rgb(cr, 0, 0, 0);
  if (!a.title.empty()) {
    Font(cr, kFontPt + 0.5, true);
    Text(cr, x + left, y + 13, a.title);
  }
  // Grid and ticks.
  Font(cr, kFontPt - 0.5);
  double xstep = 1, ystep = 1;
  const auto xt = NiceTicks(t.xlo, t.xhi, std::max(2, static_cast<int>(t.w / 70)), &xstep);
  const auto yt = NiceTicks(std::min(t.ylo, t.yhi), std::max(t.ylo, t.yhi), std::max(2, static_cast<int>(t.h / 35)),
                            &ystep);
  cairo_set_line_width(cr, 0.4);
  for (double v : xt) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, t.X(v), t.y0);
    cairo_line_to(cr, t.X(v), t.y0 + t.h);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    Text(cr, t.X(v), t.y0 + t.h + 10, TickLabel(v, xstep), 0.5);
  }
  for (double v : yt) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, t.x0, t.Y(v));
    cairo_line_to(cr, t.x0 + t.w, t.Y(v));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    Text(cr, t.x0 - 3, t.Y(v) + 3, TickLabel(v, ystep), 1);
  }
  // The data, clipped to the plot rectangle.
  cairo_save(cr);
  cairo_rectangle(cr, t.x0, t.y0, t.w, t.h);
  cairo_clip(cr);
  if (!a.background_png.empty()) DrawBackground(cr, a, t, cache);
  for (const auto& s : a.series) DrawSeries(cr, s, t, a);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 0.7);
  cairo_rectangle(cr, t.x0, t.y0, t.w, t.h);
  cairo_stroke(cr);
  // Labels.
  Font(cr, kFontPt);
  Text(cr, t.x0 + t.w / 2, t.y0 + t.h + 23, a.x_label, 0.5);
  cairo_save(cr);
  cairo_translate(cr, std::max(x + 11, t.x0 - 41), t.y0 + t.h / 2);
  cairo_rotate(cr, -M_PI / 2);
  Text(cr, 0, 0, a.y_label, 0.5);
  cairo_restore(cr);
  // Legend (upper right) and notes (upper left), on a translucent white.
  Font(cr, kFontPt - 0.5);
  std::vector<const Series*> labelled;
  double lw = 0;
  for (const auto& s : a.series) {
    if (s.label.empty()) continue;
    labelled.push_back(&s);
    lw = std::max(lw, TextWidth(cr, s.label));
  }
  if (!labelled.empty()) {
    const double bw = lw + 28, bh = 11.0 * labelled.size() + 4, bx = t.x0 + t.w - bw - 3, by = t.y0 + 3;
    cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
    cairo_rectangle(cr, bx, by, bw, bh);
    cairo_fill(cr);
    for (size_t i = 0; i < labelled.size(); ++i) {
      const Series& s = *labelled[i];
      const double ly = by + 9 + 11.0 * i;
      SetColor(cr, s.color);
      if (s.style == Series::Style::kPoints) {
        cairo_arc(cr, bx + 10, ly - 3, 2, 0, 2 * M_PI);
        cairo_fill(cr);
      } else if (s.style == Series::Style::kBand || s.style == Series::Style::kBars) {
        cairo_rectangle(cr, bx + 4, ly - 7, 14, 7);
        cairo_fill(cr);
      } else {
        cairo_set_line_width(cr, std::max(1.0, s.line_width_pt));
        const double dash[] = {4.0, 3.0};
        cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
        cairo_move_to(cr, bx + 4, ly - 3);
        cairo_line_to(cr, bx + 18, ly - 3);
        cairo_stroke(cr);
        cairo_set_dash(cr, nullptr, 0, 0);
      }
      cairo_set_source_rgb(cr, 0, 0, 0);
      Text(cr, bx + 22, ly, s.label);
    }
  }
  if (!a.notes.empty()) {
    double nw = 0;
    for (const auto& n : a.notes) nw = std::max(nw, TextWidth(cr, n));
    cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
    cairo_rectangle(cr, t.x0 + 3, t.y0 + 3, nw + 8, 11.0 * a.notes.size() + 4);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    for (size_t i = 0; i < a.notes.size(); ++i) Text(cr, t.x0 + 7, t.y0 + 12 + 11.0 * i, a.notes[i]);
  }
  if (bar) DrawColorBar(cr, a, t.x0 + t.w + 8, t.y0, t.h);
}

double FigureHeight(const Figure& f) {
  const int cols = std::max(1, f.columns);
  const int rows = (static_cast<int>(f.axes.size()) + cols - 1) / cols;
  return (f.title.empty() ? 0 : 22) + rows * f.row_height_pt;
}

void DrawFigure(cairo_t* cr, const Figure& f, double x, double y) {
  ImageCache cache;
  const int cols = std::max(1, f.columns);
  double top = y;
  if (!f.title.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    Font(cr, kTitlePt + 1, true);
    Text(cr, x, y + 14, f.title);
    top += 22;
  }
  const double cw = f.width_pt / cols;
  for (size_t i = 0; i < f.axes.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    DrawAxes(cr, f.axes[i], x + c * cw, top + r * f.row_height_pt, cw, f.row_height_pt, &cache);
  }
}

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

Color SeriesColor(int i) {
  // Okabe-Ito's colour-blind-safe palette.
  static const Color kPalette[] = {{0.0, 0.447, 0.698}, {0.835, 0.369, 0.0}, {0.0, 0.620, 0.451},
                                   {0.8, 0.475, 0.655}, {0.902, 0.624, 0.0}, {0.337, 0.706, 0.914},
                                   {0.4, 0.4, 0.4}};
  const int n = sizeof(kPalette) / sizeof(kPalette[0]);
  return kPalette[((i % n) + n) % n];
}

Color ColorMap(double v) {
  // Viridis at nine stops, linearly interpolated.
  static const double kStops[9][3] = {{0.267, 0.005, 0.329}, {0.283, 0.141, 0.458}, {0.254, 0.265, 0.530},
                                      {0.207, 0.372, 0.553}, {0.164, 0.471, 0.558}, {0.128, 0.567, 0.551},
                                      {0.135, 0.659, 0.518}, {0.478, 0.821, 0.318}, {0.993, 0.906, 0.144}};
  if (!std::isfinite(v)) v = 0;
  v = std::clamp(v, 0.0, 1.0) * 8;
  const int i = std::min(7, static_cast<int>(v));
  const double f = v - i;
  return {kStops[i][0] + f * (kStops[i + 1][0] - kStops[i][0]), kStops[i][1] + f * (kStops[i + 1][1] - kStops[i][1]),
          kStops[i][2] + f * (kStops[i + 1][2] - kStops[i][2])};
}

StatusOr<std::string> RenderSvg(const Figure& figure) {
  std::string svg;
  const double h = FigureHeight(figure);
  cairo_surface_t* surface = cairo_svg_surface_create_for_stream(&AppendToString, &svg, figure.width_pt, h);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  DrawFigure(cr, figure, 0, 0);
  const cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t sst = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS || sst != CAIRO_STATUS_SUCCESS) {
    return Status::Error("figure '" + figure.title + "': Cairo failed to draw it: " +
                         cairo_status_to_string(st != CAIRO_STATUS_SUCCESS ? st : sst));
  }
  return svg;
}

namespace {

// The figure drawn on an image surface of `scale` pixels per point.
cairo_surface_t* Rasterise(const Figure& figure, double scale) {
  const double h = FigureHeight(figure);
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(std::ceil(figure.width_pt * scale)),
                                                    static_cast<int>(std::ceil(h * scale)));
  cairo_t* cr = cairo_create(img);
  cairo_scale(cr, scale, scale);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  DrawFigure(cr, figure, 0, 0);
  cairo_destroy(cr);
  cairo_surface_flush(img);
  return img;
}

}  // namespace

StatusOr<RasterFigure> RenderJpeg(const Figure& figure, double scale, int quality) {
  cairo_surface_t* img = Rasterise(figure, scale);
  RasterFigure out;
  cairo_status_t st = cairo_surface_status(img);
  if (st == CAIRO_STATUS_SUCCESS) {
    out.width_px = cairo_image_surface_get_width(img);
    out.height_px = cairo_image_surface_get_height(img);
    out.width_pt = figure.width_pt;
    out.height_pt = FigureHeight(figure);
    // RGB24 is B, G, R, x in memory on little-endian machines, which is
    // OpenCV's BGRA order.
    const cv::Mat bgra(out.height_px, out.width_px, CV_8UC4, cairo_image_surface_get_data(img),
                       cairo_image_surface_get_stride(img));
    cv::Mat bgr;
    cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
    std::vector<uchar> bytes;
    if (cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
      out.jpeg.assign(bytes.begin(), bytes.end());
    } else {
      st = CAIRO_STATUS_WRITE_ERROR;
    }
  }
  cairo_surface_destroy(img);
  if (st != CAIRO_STATUS_SUCCESS) {
    return Status::Error("figure '" + figure.title + "': Cairo failed to draw it: " + cairo_status_to_string(st));
  }
  return out;
}

struct PdfDocument::Impl {
  std::string path;
  std::string bytes;
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  int pages = 0;
  ~Impl() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
};

PdfDocument::PdfDocument(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PdfDocument::PdfDocument(PdfDocument&&) noexcept = default;
PdfDocument& PdfDocument::operator=(PdfDocument&&) noexcept = default;
PdfDocument::~PdfDocument() = default;

StatusOr<PdfDocument> PdfDocument::Create(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->surface = cairo_pdf_surface_create_for_stream(&AppendToString, &impl->bytes, kPageW, kPageH);
  if (cairo_surface_status(impl->surface) != CAIRO_STATUS_SUCCESS) {
    return Status::Error(path + ": cannot create the PDF: " + cairo_status_to_string(cairo_surface_status(impl->surface)));
  }
  cairo_pdf_surface_set_metadata(impl->surface, CAIRO_PDF_METADATA_TITLE, "lvicalib calibration report");
  cairo_pdf_surface_set_metadata(impl->surface, CAIRO_PDF_METADATA_CREATOR, "lvicalib");
  impl->cr = cairo_create(impl->surface);
  return PdfDocument(std::move(impl));
}

void PdfDocument::AddTextPage(const std::string& title, const std::vector<std::string>& lines) {
  cairo_t* cr = impl_->cr;
  constexpr double kLine = 9.6;
  const int per_page = static_cast<int>((kPageH - 2 * kPageMargin - 30) / kLine);
  size_t i = 0;
  do {
    cairo_set_source_rgb(cr, 0, 0, 0);
    Font(cr, kTitlePt + 3, true);
    Text(cr, kPageMargin, kPageMargin + 12, i == 0 ? title : title + " (continued)");
    Font(cr, 7.2, false, kMonoFont);
    for (int k = 0; k < per_page && i < lines.size(); ++k, ++i) {
      Text(cr, kPageMargin, kPageMargin + 36 + k * kLine, lines[i]);
    }
    cairo_show_page(cr);
    ++impl_->pages;
  } while (i < lines.size());
}

void PdfDocument::AddFigurePage(const Figure& figure) {
  cairo_t* cr = impl_->cr;
  const double w = kPageW - 2 * kPageMargin, h = kPageH - 2 * kPageMargin;
  const double s = std::min(w / figure.width_pt, h / FigureHeight(figure));
  cairo_save(cr);
  cairo_translate(cr, kPageMargin, kPageMargin);
  cairo_scale(cr, s, s);
  DrawFigure(cr, figure, 0, 0);
  cairo_restore(cr);
  cairo_show_page(cr);
  ++impl_->pages;
}

void PdfDocument::AddFigurePage(const RasterFigure& figure) {
  cairo_t* cr = impl_->cr;
  const double w = kPageW - 2 * kPageMargin, h = kPageH - 2 * kPageMargin;
  const double s = std::min(w / figure.width_pt, h / figure.height_pt);
  // The PDF embeds the JPEG's bytes as they are (the surface's pixels are
  // never read); the surface only gives it its size.
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, figure.width_px, figure.height_px);
  auto* copy = new std::string(figure.jpeg);
  cairo_surface_set_mime_data(img, CAIRO_MIME_TYPE_JPEG, reinterpret_cast<const unsigned char*>(copy->data()),
                              copy->size(), [](void* p) { delete static_cast<std::string*>(p); }, copy);
  cairo_save(cr);
  cairo_translate(cr, kPageMargin, kPageMargin);
  cairo_scale(cr, s * figure.width_pt / figure.width_px, s * figure.height_pt / figure.height_px);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
  cairo_show_page(cr);
  ++impl_->pages;
}

int PdfDocument::pages() const { return impl_->pages; }

StatusOr<std::string> PdfDocument::Finish() {
  cairo_status_t st = cairo_status(impl_->cr);
  cairo_destroy(impl_->cr);
  impl_->cr = nullptr;
  cairo_surface_finish(impl_->surface);
  if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(impl_->surface);
  cairo_surface_destroy(impl_->surface);
  impl_->surface = nullptr;
  if (st != CAIRO_STATUS_SUCCESS) return Status::Error(impl_->path + ": writing the PDF failed: " + cairo_status_to_string(st));
  return std::move(impl_->bytes);
}

}  // namespace lvicalib::report
