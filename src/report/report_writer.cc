#include "lvicalib/report/report_writer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "lvicalib/output_files.h"
#include "lvicalib/report/plot.h"
#include "text_escape.h"

namespace lvicalib::report {
namespace {

// An observation drawn as down-weighted when the robust loss gave it less
// than half its weight: beyond about 2 scales for Huber's and Cauchy's
// losses, where the loss is visibly at work (display only).
constexpr double kDownWeighted = 0.5;

// Figures of more points than this are embedded as images at kRasterScale
// pixels per point (2x a 72 dpi screen: sharp on a high-density display).
constexpr int64_t kMaxVectorPoints = 5000;
constexpr double kRasterScale = 2.0;
// JPEG quality of those: 90 keeps the plot's lines and text free of visible
// ringing at a tenth of a PNG's size.
constexpr int kJpegQuality = 90;

const char* kDofNames[6] = {"roll", "pitch", "yaw", "x", "y", "z"};
const char* kDofUnits[6] = {"deg", "deg", "deg", "mm", "mm", "mm"};

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

std::string Html(const std::string& s) { return internal::XmlEscape(s); }

std::string Base64(const std::string& in) {
  static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i < in.size()) {
    uint32_t v = uint8_t(in[i]) << 16;
    if (i + 1 < in.size()) v |= uint8_t(in[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

int64_t CountPoints(const Figure& f) {
  int64_t n = 0;
  for (const auto& a : f.axes)
    for (const auto& s : a.series) n += static_cast<int64_t>(s.style == Series::Style::kBars ? s.y.size() : s.x.size());
  return n;
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / v.size());
}

// A figure of the report, with its caption (what it shows and how to read it).
struct Section {
  std::string heading;
  std::string intro;  // HTML-escaped text
  struct Item {
    Figure figure;
    std::string id, caption, check;
    double check_value = 0;
  };
  std::vector<Item> items;
  std::vector<std::string> text_lines;  // a text block (PDF text page, HTML <pre>)
  std::string html_extra;              // already HTML
};

// ------------------------------------------------------------ the answer

std::vector<std::string> SummaryLines(const ReportData& d) {
  std::vector<std::string> out;
  out.push_back("status: " + d.status + (d.quality_warnings.empty() ? "" : "  (failed a quality check: see below)"));
  for (const auto& w : d.quality_warnings) out.push_back("  quality warning: " + w);
  for (const char* e : {"I_L", "I_C", "C_L"}) {
    bool any = false;
    for (const auto& r : d.solutions) any |= r.extrinsic == e;
    if (!any) continue;
    out.push_back("");
    char head[200];
    std::snprintf(head, sizeof(head), "T_%-26s %9s %9s %9s %9s %9s %9s   %s", e, "roll deg", "pitch deg", "yaw deg",
                  "x mm", "y mm", "z mm", "error vs truth");
    out.push_back(head);
    for (const auto& r : d.solutions) {
      if (r.extrinsic != e) continue;
      char line[300];
      std::snprintf(line, sizeof(line), "  %-26s %9.4f %9.4f %9.4f %9.2f %9.2f %9.2f   %s", r.label.c_str(),
                    r.rpy_xyz[0], r.rpy_xyz[1], r.rpy_xyz[2], 1e3 * r.rpy_xyz[3], 1e3 * r.rpy_xyz[4],
                    1e3 * r.rpy_xyz[5],
                    r.has_error ? (Fmt("%.4f deg, ", r.error_deg) + Fmt("%.2f mm", 1e3 * r.error_m)).c_str() : "");
      out.push_back(line);
      std::snprintf(line, sizeof(line), "  %-26s %9.4f %9.4f %9.4f %9.2f %9.2f %9.2f", "  1-sigma", r.sigma[0],
                    r.sigma[1], r.sigma[2], 1e3 * r.sigma[3], 1e3 * r.sigma[4], 1e3 * r.sigma[5]);
      out.push_back(line);
    }
  }
  if (!d.offsets.empty()) {
    out.push_back("");
    char head[200];
    std::snprintf(head, sizeof(head), "%-28s %10s %10s   %s", "clock offsets (t_I = t_S + dt)", "ms", "1-sigma ms",
                  "error vs truth");
    out.push_back(head);
    for (const auto& r : d.offsets) {
      char line[200];
      std::snprintf(line, sizeof(line), "  %-26s %10.4f %10.4f   %s", (r.label + " " + r.offset).c_str(),
                    1e3 * r.value_s, 1e3 * r.sigma_s, r.has_error ? Fmt("%.4f ms", 1e3 * r.error_s).c_str() : "");
      out.push_back(line);
    }
  }
  if (!d.weak_directions.empty()) {
    out.push_back("");
    out.push_back("weak directions (from the data's information):");
    for (const auto& w : d.weak_directions) out.push_back("  " + w);
  }
  return out;
}

// ------------------------------------------------------------ convergence

Section Convergence(const ReportData& d) {
  Section s;
  s.heading = "2. Convergence";
  s.intro = "The filter's estimate of each degree of freedom over the recording (line) with its 3-sigma band, and "
            "the smoothed (batch) value as a dashed line. A consistent run narrows the band around a settled "
            "estimate, and the smoothed value lies inside the final band.";
  const FilterHistory& h = d.history;
  const int tcol = h.Column("t_s");
  if (tcol < 0 || h.rows.empty()) return s;
  std::vector<double> t;
  for (const auto& r : h.rows) t.push_back(r[tcol]);
  const bool cam = d.mode != "lidar-imu", lidar = d.mode != "camera-imu";
  for (const char* e : {"I_C", "I_L"}) {
    if ((std::string(e) == "I_C" && !cam) || (std::string(e) == "I_L" && !lidar)) continue;
    Section::Item item;
    item.id = std::string("convergence-") + e;
    item.figure.title = std::string("T_") + e + ": filter estimate, 3-sigma band, smoothed value";
    item.figure.columns = 3;
    item.figure.row_height_pt = 170;
    const double* smoothed = std::string(e) == "I_C" ? d.smoothed_rpy_xyz_I_C : d.smoothed_rpy_xyz_I_L;
    for (int k = 0; k < 6; ++k) {
      const std::string base = std::string(e) + "_" + kDofNames[k] + (k < 3 ? "_deg" : "_m");
      const int vc = h.Column(base), sc = h.Column(base + "_3sigma");
      if (vc < 0 || sc < 0) continue;
      const double scale = k < 3 ? 1.0 : 1e3;
      Axes a;
      a.title = std::string(kDofNames[k]) + " (" + kDofUnits[k] + ")";
      a.x_label = "t (s)";
      Series band, line;
      band.style = Series::Style::kBand;
      band.color = {0.0, 0.447, 0.698, 0.22};
      band.label = "3-sigma";
      line.color = SeriesColor(0);
      line.label = "filter";
      for (size_t i = 0; i < h.rows.size(); ++i) {
        const double v = scale * h.rows[i][vc], b = scale * h.rows[i][sc];
        line.x.push_back(t[i]);
        line.y.push_back(v);
        band.x.push_back(t[i]);
        band.y.push_back(v - b);
        band.y2.push_back(v + b);
      }
      // The y range from the later half of the band, so that the wide start
      // does not flatten the settled part.
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (size_t i = h.rows.size() / 4; i < h.rows.size(); ++i) {
        lo = std::min(lo, band.y[i]);
        hi = std::max(hi, band.y2[i]);
      }
      a.series.push_back(band);
      a.series.push_back(line);
      if (d.has_smoothed) {
        Series sm;
        sm.style = Series::Style::kHLine;
        sm.y = {scale * smoothed[k]};
        sm.color = SeriesColor(1);
        sm.dashed = true;
        sm.label = "smoothed";
        a.series.push_back(sm);
        lo = std::min(lo, sm.y[0]);
        hi = std::max(hi, sm.y[0]);
        a.notes.push_back("smoothed " + Fmt(k < 3 ? "%.4f" : "%.2f", sm.y[0]));
        if (k == 5) {
          item.check = "smoothed_z_m";
          item.check_value = smoothed[k];
        }
      }
      if (hi > lo) {
        const double pad = 0.1 * (hi - lo);
        a.y_range = std::make_pair(lo - pad, hi + pad);
      }
      item.figure.axes.push_back(std::move(a));
    }
    s.items.push_back(std::move(item));
  }
  // The clock offsets.
  Section::Item item;
  item.id = "convergence-offsets";
  item.figure.title = "Clock offsets (t_I = t_S + dt_I_S): filter estimate, 3-sigma band, smoothed value";
  item.figure.columns = 2;
  item.figure.row_height_pt = 170;
  for (const char* o : {"dt_I_C", "dt_I_L"}) {
    if ((std::string(o) == "dt_I_C" && !cam) || (std::string(o) == "dt_I_L" && !lidar)) continue;
    const int vc = h.Column(std::string(o) + "_s"), sc = h.Column(std::string(o) + "_s_3sigma");
    if (vc < 0 || sc < 0) continue;
    Axes a;
    a.title = std::string(o) + " (ms)";
    a.x_label = "t (s)";
    Series band, line;
    band.style = Series::Style::kBand;
    band.color = {0.0, 0.447, 0.698, 0.22};
    line.color = SeriesColor(0);
    for (size_t i = 0; i < h.rows.size(); ++i) {
      line.x.push_back(t[i]);
      line.y.push_back(1e3 * h.rows[i][vc]);
      band.x.push_back(t[i]);
      band.y.push_back(1e3 * (h.rows[i][vc] - h.rows[i][sc]));
      band.y2.push_back(1e3 * (h.rows[i][vc] + h.rows[i][sc]));
    }
    a.series = {band, line};
    if (d.has_smoothed) {
      Series sm;
      sm.style = Series::Style::kHLine;
      sm.y = {1e3 * (std::string(o) == "dt_I_C" ? d.smoothed_dt_I_C_s : d.smoothed_dt_I_L_s)};
      sm.color = SeriesColor(1);
      sm.dashed = true;
      sm.label = "smoothed";
      a.series.push_back(sm);
      a.notes.push_back("smoothed " + Fmt("%.4f ms", sm.y[0]));
      item.check = std::string("smoothed_") + o + "_s";
      item.check_value = 1e-3 * sm.y[0];
    }
    item.figure.axes.push_back(std::move(a));
  }
  if (!item.figure.axes.empty()) s.items.push_back(std::move(item));
  return s;
}

// ------------------------------------------------------------ residuals

// Per-observation points over time, the down-weighted ones apart.
void TimeSeries(const std::vector<ReportData::Residual>& r, bool second, double scale, Axes* a) {
  Series kept, down;
  kept.style = down.style = Series::Style::kPoints;
  kept.color = SeriesColor(0);
  down.color = SeriesColor(1);
  down.point_radius_pt = 2.0;
  kept.label = "residual";
  down.label = "down-weighted by the loss";
  for (const auto& e : r) {
    Series& s = e.weight < kDownWeighted ? down : kept;
    s.x.push_back(e.t_s);
    s.y.push_back(scale * (second ? e.b : e.a));
  }
  a->series.push_back(kept);
  if (!down.x.empty()) a->series.push_back(down);
}

Section Residuals(const ReportData& d) {
  Section s;
  s.heading = "3. Residuals";
  s.intro = "Each family's residuals at the smoothed solution, against the noise the estimator assumed. A "
            "residual spread near the assumed noise (whitened RMS near 1 in results.yaml) means the noise model "
            "fits; orange points are observations the robust loss gave less than half their weight.";
  if (!d.has_report_data || (d.corners.empty() && d.scan_poses.empty() && d.planes.empty())) {
    s.intro += " This run has no batch residuals (--no-batch, or a results folder written without its report data).";
    return s;
  }
  if (!d.corners.empty()) {
    Section::Item item;
    item.id = "residuals-corners";
    item.figure.title = "Camera-IMU: corner reprojection error";
    item.figure.columns = 2;
    // Per image: the RMS of its corners' |e|.
    std::map<int, std::pair<double, double>> per_frame;  // frame -> (t, sum |e|^2)
    std::map<int, int> counts, down_counts;
    std::vector<double> comps;
    for (const auto& c : d.corners) {
      auto& pf = per_frame[c.frame];
      pf.first = c.t_s;
      pf.second += c.e_u * c.e_u + c.e_v * c.e_v;
      ++counts[c.frame];
      if (c.weight < kDownWeighted) ++down_counts[c.frame];
      comps.push_back(c.e_u);
      comps.push_back(c.e_v);
    }
    Axes per;
    per.title = "RMS per image (px)";
    per.x_label = "t (s)";
    per.y_label = "px";
    Series pts, down;
    pts.style = down.style = Series::Style::kPoints;
    pts.color = SeriesColor(0);
    down.color = SeriesColor(1);
    down.point_radius_pt = 2.0;
    pts.label = "image";
    down.label = "with down-weighted corners";
    for (const auto& [f, v] : per_frame) {
      Series& t = down_counts[f] > 0 ? down : pts;
      t.x.push_back(v.first);
      t.y.push_back(std::sqrt(v.second / counts[f]));
    }
    Series sigma;
    sigma.style = Series::Style::kHLine;
    sigma.y = {d.pixel_sigma_px * std::sqrt(2.0)};
    sigma.color = SeriesColor(2);
    sigma.dashed = true;
    sigma.label = "assumed: sigma sqrt(2)";
    per.series = {pts, sigma};
    if (!down.x.empty()) per.series.push_back(down);
    const double rms = std::sqrt(2.0) * Rms(comps);
    per.notes.push_back("all corners: RMS |e| " + Fmt("%.4f px", rms));
    item.figure.axes.push_back(per);
    // The histogram of the components against N(0, sigma).
    Axes hist;
    hist.title = "error components e_u, e_v (px)";
    hist.x_label = "px";
    hist.y_label = "count";
    double lim = 0;
    for (double c : comps) lim = std::max(lim, std::abs(c));
    lim = std::max({lim, 4 * d.pixel_sigma_px, 1e-6});
    const int bins = 41;
    const double w = 2 * lim / bins;
    Series bars;
    bars.style = Series::Style::kBars;
    bars.color = {0.0, 0.447, 0.698, 0.7};
    bars.label = "corners";
    bars.y.assign(bins, 0);
    for (int i = 0; i <= bins; ++i) bars.x.push_back(-lim + i * w);
    for (double c : comps) bars.y[std::clamp(static_cast<int>((c + lim) / w), 0, bins - 1)] += 1;
    Series gauss;
    gauss.color = SeriesColor(1);
    gauss.line_width_pt = 1.4;
    gauss.label = "N(0, assumed sigma)";
    if (d.pixel_sigma_px > 0) {
      for (int i = 0; i <= 200; ++i) {
        const double x = -lim + i * 2 * lim / 200;
        gauss.x.push_back(x);
        gauss.y.push_back(comps.size() * w * std::exp(-0.5 * x * x / (d.pixel_sigma_px * d.pixel_sigma_px)) /
                          (std::sqrt(2 * M_PI) * d.pixel_sigma_px));
      }
    }
    hist.series = {bars, gauss};
    hist.notes.push_back("assumed sigma " + Fmt("%.3f px", d.pixel_sigma_px));
    hist.notes.push_back("component RMS " + Fmt("%.4f px", Rms(comps)));
    item.figure.axes.push_back(hist);
    item.check = "rms_px";
    item.check_value = rms;
    item.caption = "Left: each image's corner RMS over time. Right: the distribution of the error components with "
                   "the Gaussian the estimator assumed; a histogram much wider than the curve means the corner "
                   "noise is underestimated (set --pixel-sigma), much narrower that it is conservative.";
    s.items.push_back(std::move(item));
  }
  auto family = [&](const std::vector<ReportData::Residual>& r, const std::string& id, const std::string& title,
                    const std::string& a_title, const std::string& b_title, const std::string& check,
                    const std::string& caption) {
    if (r.empty()) return;
    Section::Item item;
    item.id = id;
    item.figure.title = title;
    item.figure.columns = 2;
    Axes a, b;
    a.title = a_title;
    b.title = b_title;
    a.x_label = b.x_label = "t (s)";
    TimeSeries(r, false, 1.0, &a);
    TimeSeries(r, true, 1.0, &b);
    std::vector<double> va, vb, wh;
    int down = 0;
    for (const auto& e : r) {
      va.push_back(e.a);
      vb.push_back(e.b);
      wh.push_back(e.whitened);
      down += e.weight < kDownWeighted;
    }
    a.notes.push_back("RMS " + Fmt("%.4g", Rms(va)));
    b.notes.push_back("RMS " + Fmt("%.4g", Rms(vb)));
    a.notes.push_back("whitened RMS " + Fmt("%.3f", Rms(wh)) + ", down-weighted " + std::to_string(down));
    item.figure.axes = {a, b};
    item.check = check;
    item.check_value = Rms(va);
    item.caption = caption;
    s.items.push_back(std::move(item));
  };
  family(d.scan_poses, "residuals-scan-poses", "LiDAR-IMU: scan-pose residuals per sweep", "rotation (deg)",
         "translation (mm)", "rms_rotation_deg",
         "The norm of each sweep's scan-matching pose residual against the IMU trajectory and T_I_L. Spikes mark "
         "sweeps the matcher got wrong (little structure, fast motion); a slow trend marks odometry drift.");
  family(d.planes, "residuals-planes", "Camera-LiDAR: board-plane residuals per sweep", "normal angle (deg)",
         "distance (mm)", "rms_angle_deg",
         "The angle between the LiDAR's and the camera's board normals, and the distance between the planes, "
         "through T_C_L. Outliers are usually a board plane cut by occlusion or a wrong RANSAC plane.");
  return s;
}

// ------------------------------------------------------------ overlays

Section Overlays(const ReportData& d) {
  Section s;
  s.heading = "4. LiDAR points over the camera image";
  s.intro = "Sweeps spread over the recording, projected into the image nearest in time through the calibrated "
            "T_C_L, the clock offsets and the smoothed trajectory (each point at its own firing time). Left: by "
            "range; edges in depth should meet edges in the image. Right: the points on the board, by their "
            "distance to the board plane the camera saw; a calibrated rig shows them centred on 0 within the "
            "LiDAR's range noise, with no tilt across the board.";
  if (d.overlays.empty()) {
    s.intro += " This run has no overlays (they need the joint mode with the batch, and a sweep of the board).";
    return s;
  }
  for (size_t k = 0; k < d.overlays.size(); ++k) {
    const Overlay& o = d.overlays[k];
    Section::Item item;
    item.id = "overlay-" + std::to_string(k);
    item.figure.title = "Sweep at t = " + Fmt("%.2f s", o.scan_t_s) + " over the image at t = " +
                        Fmt("%.2f s", o.image_t_s);
    item.figure.columns = 2;
    item.figure.row_height_pt = 300;
    Axes range, board;
    for (Axes* a : {&range, &board}) {
      a->image_coordinates = true;
      a->background_png = o.png;
      a->background_width = o.width;
      a->background_height = o.height;
      a->x_range = std::make_pair(0.0, double(o.width));
      a->y_range = std::make_pair(0.0, double(o.height));
      a->x_label = "u (px)";
      a->y_label = "v (px)";
    }
    range.title = "all points, by range";
    board.title = "board points, by distance to the camera's plane";
    Series rs, bs;
    rs.style = bs.style = Series::Style::kPoints;
    rs.point_radius_pt = 0.6;
    bs.point_radius_pt = 1.0;
    double rmax = 0;
    std::vector<double> bd;
    for (size_t i = 0; i < o.u.size(); ++i) {
      rs.x.push_back(o.u[i]);
      rs.y.push_back(o.v[i]);
      rs.values.push_back(o.range_m[i]);
      rmax = std::max(rmax, o.range_m[i]);
      if (std::isfinite(o.board_mm[i])) {
        bs.x.push_back(o.u[i]);
        bs.y.push_back(o.v[i]);
        bs.values.push_back(o.board_mm[i]);
        bd.push_back(o.board_mm[i]);
      }
    }
    range.series = {rs};
    range.color_range = {0.0, std::max(1.0, rmax)};
    range.color_label = "range (m)";
    board.series = {bs};
    // Symmetric about 0, wide enough for 3 sigma of the LiDAR's noise.
    const double lim = std::max({3e3 * d.lidar_point_noise_m, 3 * Rms(bd), 1.0});
    board.color_range = {-lim, lim};
    board.color_label = "distance (mm)";
    double mean = 0;
    for (double v : bd) mean += v / std::max<size_t>(1, bd.size());
    board.notes.push_back(std::to_string(bd.size()) + " board points, mean " + Fmt("%.1f mm", mean) + ", RMS " +
                          Fmt("%.1f mm", Rms(bd)));
    item.figure.axes = {range, board};
    item.check = "board_rms_mm";
    item.check_value = Rms(bd);
    s.items.push_back(std::move(item));
  }
  return s;
}

// ------------------------------------------------------------ coverage and excitation

Section Coverage(const ReportData& d) {
  Section s;
  s.heading = "5. Coverage and excitation";
  s.intro = "Where the board's corners fell in the image (a lens covered to its corners constrains the camera's "
            "pose best), the IMU's angular rate and specific force (every axis should be excited), and the "
            "extrinsics' information directions from the data, weakest first: a direction above the threshold "
            "line is weak, and the recording guide (docs/recording_guide.md) says which motion fixes it.";
  if (!d.corners.empty() && d.image_width > 0) {
    Section::Item item;
    item.id = "coverage-corners";
    item.figure.title = "Board corners over the image area";
    item.figure.row_height_pt = 300;
    Axes a;
    a.image_coordinates = true;
    a.x_range = std::make_pair(0.0, double(d.image_width));
    a.y_range = std::make_pair(0.0, double(d.image_height));
    a.x_label = "u (px)";
    a.y_label = "v (px)";
    Series p;
    p.style = Series::Style::kPoints;
    p.color = {0.0, 0.447, 0.698, 0.35};
    p.point_radius_pt = 0.8;
    for (const auto& c : d.corners) {
      p.x.push_back(c.u);
      p.y.push_back(c.v);
    }
    a.series = {p};
    // The share of a 4 x 4 grid of the image that holds corners.
    bool cell[4][4] = {};
    for (const auto& c : d.corners) {
      const int i = std::clamp(static_cast<int>(4 * c.u / d.image_width), 0, 3);
      const int j = std::clamp(static_cast<int>(4 * c.v / d.image_height), 0, 3);
      cell[i][j] = true;
    }
    int covered = 0;
    for (auto& row : cell)
      for (bool b : row) covered += b;
    a.notes.push_back(std::to_string(d.corners.size()) + " corners; " + std::to_string(covered) +
                      " of 16 image cells covered");
    item.figure.axes = {a};
    item.check = "corners";
    item.check_value = static_cast<double>(d.corners.size());
    s.items.push_back(std::move(item));
  }
  if (!d.imu.empty()) {
    Section::Item item;
    item.id = "excitation-imu";
    item.figure.title = "IMU excitation";
    item.figure.columns = 1;
    item.figure.row_height_pt = 170;
    Axes w, a;
    w.title = "angular rate (deg/s)";
    a.title = "specific force (m/s^2)";
    w.x_label = a.x_label = "t (s)";
    const char* axis[3] = {"x", "y", "z"};
    double still_mean[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      Series sw, sa;
      sw.color = sa.color = SeriesColor(k);
      sw.line_width_pt = sa.line_width_pt = 0.7;
      sw.label = std::string("w") + axis[k];
      sa.label = std::string("a") + axis[k];
      std::vector<double> rates;
      for (const auto& b : d.imu) {
        sw.x.push_back(b.t_s);
        sw.y.push_back(b.w_dps[k]);
        sa.x.push_back(b.t_s);
        sa.y.push_back(b.a_ms2[k]);
        rates.push_back(b.w_dps[k]);
      }
      w.series.push_back(sw);
      a.series.push_back(sa);
      // The still start's mean, from the bins wholly inside it.
      double sum = 0;
      int n = 0;
      for (size_t i = 1; i + 1 < d.imu.size(); ++i) {
        if (d.imu[i - 1].t_s >= d.still_start_s && d.imu[i + 1].t_s <= d.still_end_s) {
          sum += d.imu[i].w_dps[k];
          ++n;
        }
      }
      still_mean[k] = n ? sum / n : 0;
      w.notes.push_back(std::string("w") + axis[k] + " RMS " + Fmt("%.1f deg/s", Rms(rates)));
    }
    if (d.still_end_s > d.still_start_s) {
      // The still start, shaded: its mean rate is the initial gyro bias.
      for (Axes* ax : {&w, &a}) {
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (const auto& s : ax->series) {
          for (double v : s.y) {
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
        }
        Series still;
        still.style = Series::Style::kBand;
        still.color = {0.5, 0.5, 0.5, 0.2};
        still.label = "still start";
        still.x = {d.still_start_s, d.still_end_s};
        still.y = {lo, lo};
        still.y2 = {hi, hi};
        ax->series.insert(ax->series.begin(), still);
      }
      w.notes.push_back("still start " + Fmt("%.2f s", d.still_end_s - d.still_start_s) + ", mean |w| " +
                        Fmt("%.3f deg/s", std::sqrt(still_mean[0] * still_mean[0] + still_mean[1] * still_mean[1] +
                                                    still_mean[2] * still_mean[2])));
    }
    item.figure.axes = {w, a};
    item.check = "still_rate_dps";
    item.check_value =
        std::sqrt(still_mean[0] * still_mean[0] + still_mean[1] * still_mean[1] + still_mean[2] * still_mean[2]);
    s.items.push_back(std::move(item));
  }
  if (!d.directions.empty()) {
    Section::Item item;
    item.id = "observability";
    item.figure.title = "Information directions of the extrinsics (weakest first)";
    item.figure.row_height_pt = 200;
    Axes a;
    a.title = "1-sigma from the data, in units of the weak-direction thresholds (" +
              Fmt("%.2g deg", d.weak_rotation_deg) + ", " + Fmt("%.2g m", d.weak_translation_m) + ")";
    a.x_label = "direction (weakest first)";
    a.y_label = "log10 sigma / threshold";
    Series bars;
    bars.style = Series::Style::kBars;
    bars.color = {0.0, 0.447, 0.698, 0.75};
    for (size_t i = 0; i < d.directions.size(); ++i) {
      bars.x.push_back(static_cast<double>(i));
      const double v = d.directions[i].sigma_thresholds;
      bars.y.push_back(std::isfinite(v) && v > 0 ? std::log10(v) : 3.0);
    }
    bars.x.push_back(static_cast<double>(d.directions.size()));
    Series thr;
    thr.style = Series::Style::kHLine;
    thr.y = {0.0};
    thr.color = SeriesColor(1);
    thr.dashed = true;
    thr.label = "weak above this line";
    a.series = {bars, thr};
    for (size_t i = 0; i < std::min<size_t>(3, d.directions.size()); ++i) {
      a.notes.push_back(std::to_string(i + 1) + ": " + d.directions[i].dominant + ", " +
                        Fmt("%.3g x threshold", d.directions[i].sigma_thresholds) + " (share " +
                        Fmt("%.0f%%)", 100 * d.directions[i].share));
    }
    item.figure.axes = {a};
    item.check = "weakest_sigma_thresholds";
    item.check_value = d.directions.front().sigma_thresholds;
    s.items.push_back(std::move(item));
  }
  return s;
}

// ------------------------------------------------------------ inputs

std::vector<std::string> InputLines(const ReportData& d) {
  std::vector<std::string> out;
  for (const auto& [what, value] : d.inputs) out.push_back(what + ": " + value);
  if (!d.notes.empty()) {
    out.push_back("");
    out.push_back("What the run said (counts, frames and sweeps rejected by reason, noise, offsets):");
    for (const auto& n : d.notes) out.push_back("  " + n);
  }
  out.push_back("");
  out.push_back("The options used (results.yaml):");
  for (const auto& l : d.estimation_yaml) out.push_back(l);
  return out;
}

std::string TextBlockHtml(const std::vector<std::string>& lines) {
  std::string o = "<pre>";
  for (const auto& l : lines) o += Html(l) + "\n";
  return o + "</pre>\n";
}

}  // namespace

StatusOr<ReportSummary> WriteReport(const ReportData& d, const std::string& dir) {
  const auto t0 = std::chrono::steady_clock::now();
  ReportSummary out;
  out.html_path = dir + "/report.html";
  out.pdf_path = dir + "/report.pdf";
  std::vector<Section> sections;
  {
    Section answer;
    answer.heading = "1. The answer";
    answer.intro = "T_A_B is the pose of B in A (p_A = T_A_B p_B); rpy: roll, pitch, yaw in degrees (R = Rz Ry Rx); "
                   "1-sigma of the right perturbation and the translation. Filtered: the EKF; smoothed: the batch "
                   "over the whole recording.";
    answer.text_lines = SummaryLines(d);
    sections.push_back(std::move(answer));
  }
  sections.push_back(Convergence(d));
  sections.push_back(Residuals(d));
  sections.push_back(Overlays(d));
  sections.push_back(Coverage(d));
  {
    Section inputs;
    inputs.heading = "6. Inputs";
    inputs.intro = "The files and topics read, what the run said about them, and every estimation option in force.";
    inputs.text_lines = InputLines(d);
    sections.push_back(std::move(inputs));
  }

  auto pdf = PdfDocument::Create(out.pdf_path);
  if (!pdf.ok()) return pdf.status();
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>lvicalib calibration report"
       << "</title>\n<style>\nbody{font-family:'DejaVu Sans',sans-serif;max-width:1000px;margin:2em auto;color:#111}"
       << "\npre{background:#f6f6f6;padding:0.8em;overflow-x:auto;font-size:12px}\nfigure{margin:1.2em 0}"
       << "\nfigure img{width:100%;height:auto;border:1px solid #ddd}\nfigcaption{font-size:13px;color:#333}"
       << "\n.suspect{background:#fee;border:1px solid #c33;padding:0.6em}\n</style></head><body>\n"
       << "<h1>lvicalib calibration report</h1>\n<p>Mode " << Html(d.mode) << ", status <b>" << Html(d.status)
       << "</b>. Folder: " << Html(d.dir) << "</p>\n";
  if (!d.quality_warnings.empty()) {
    html << "<div class=\"suspect\"><b>Suspect:</b> the result failed a quality check; do not use it as is.<ul>";
    for (const auto& w : d.quality_warnings) html << "<li>" << Html(w) << "</li>";
    html << "</ul></div>\n";
  }
  for (const Section& s : sections) {
    html << "<h2>" << Html(s.heading) << "</h2>\n<p>" << Html(s.intro) << "</p>\n";
    if (!s.text_lines.empty()) {
      html << TextBlockHtml(s.text_lines);
      pdf->AddTextPage(s.heading, s.text_lines);
    }
    for (Section::Item item : s.items) {
      // The PDF page has no heading of its own: the figure carries it.
      item.figure.title = s.heading.substr(0, s.heading.find('.') + 1) + " " + item.figure.title;
      // Dense figures (the overlays, the corner coverage) as JPEG: as SVG
      // they are megabytes of circles, slow to draw in a browser.
      const int64_t points = CountPoints(item.figure);
      const bool raster = points > kMaxVectorPoints;
      std::optional<RasterFigure> jpeg;
      std::string image;
      if (raster) {
        auto r = RenderJpeg(item.figure, kRasterScale, kJpegQuality);
        if (!r.ok()) return r.status();
        jpeg = std::move(r).value();
        image = jpeg->jpeg;
      } else {
        auto r = RenderSvg(item.figure);
        if (!r.ok()) return r.status();
        image = std::move(r).value();
      }
      FigureSummary fs;
      fs.id = item.id;
      fs.title = item.figure.title;
      fs.points = points;
      fs.check = item.check;
      fs.check_value = item.check_value;
      char data[200] = "";
      if (!item.check.empty()) {
        std::snprintf(data, sizeof(data), " data-check=\"%s\" data-value=\"%.12g\"", item.check.c_str(),
                      item.check_value);
      }
      html << "<figure id=\"" << item.id << "\" data-points=\"" << fs.points << "\"" << data << ">\n"
           << "<img alt=\"" << Html(item.figure.title) << "\" src=\"data:" << (raster ? "image/jpeg" : "image/svg+xml")
           << ";base64," << Base64(image) << "\">\n";
      if (!item.caption.empty()) html << "<figcaption>" << Html(item.caption) << "</figcaption>\n";
      html << "</figure>\n";
      if (jpeg) {
        pdf->AddFigurePage(*jpeg);
      } else {
        pdf->AddFigurePage(item.figure);
      }
      out.figures.push_back(fs);
    }
  }
  html << "<p style=\"font-size:12px;color:#666\">Written by lvicalib report; redraw with <code>lvicalib report "
       << Html(d.dir) << "</code>.</p>\n</body></html>\n";
  out.pdf_pages = pdf->pages();
  auto bytes = pdf->Finish();
  if (!bytes.ok()) return bytes.status();
  const std::string page = html.str();
  LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(out.html_path, page));
  LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(out.pdf_path, *bytes));
  out.html_bytes = static_cast<int64_t>(page.size());
  out.pdf_bytes = static_cast<int64_t>(bytes->size());
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

StatusOr<ReportSummary> WriteReportForResults(const std::string& dir) {
  auto data = ReadReportData(dir);
  if (!data.ok()) return data.status();
  return WriteReport(*data, dir);
}

}  // namespace lvicalib::report
