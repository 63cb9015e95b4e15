#include "lvicalib/report/report_data.h"

#include <sys/stat.h>
#include <yaml-cpp/yaml.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "lvicalib/io/image_decode.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/units.h"
#include "../yaml/checked_yaml.h"
#include "text_escape.h"

namespace lvicalib::report {
namespace {

std::string Quote(const std::string& s) { return internal::YamlDoubleQuoted(s); }

// The frames of the overlays: a sweep and the accepted image nearest to it,
// `count` of them spread over the recording. The main mode's plane pairs
// (a sweep that saw the board and the image that did) come first; without
// them, every sweep placed on a node.
struct OverlayPick {
  int64_t scan_stamp_ns = 0;
  int frame = -1;  // into evidence.accepted_frames
};

std::vector<OverlayPick> PickOverlays(const CalibrationResult& r, int count) {
  const FilterSolution& f = r.filter;
  std::vector<OverlayPick> candidates;
  for (const auto& pp : f.plane_pairs) {
    if (pp.scan_node < 0 || pp.frame_node < 0) continue;
    const TrajectoryNode& s = f.nodes[pp.scan_node];
    const TrajectoryNode& c = f.nodes[pp.frame_node];
    if (s.scan_stamp_ns >= 0 && c.frame >= 0) candidates.push_back({s.scan_stamp_ns, c.frame});
  }
  if (candidates.empty()) {
    const auto& frames = r.evidence.accepted_frames;
    for (const auto& n : f.nodes) {
      if (n.scan_stamp_ns < 0 || frames.empty()) continue;
      // The accepted frame nearest in stamp.
      auto it = std::lower_bound(frames.begin(), frames.end(), n.scan_stamp_ns,
                                 [](const CameraFrame& a, int64_t t) { return a.stamp_ns < t; });
      int k = static_cast<int>(it - frames.begin());
      if (k == static_cast<int>(frames.size()) ||
          (k > 0 && n.scan_stamp_ns - frames[k - 1].stamp_ns < frames[k].stamp_ns - n.scan_stamp_ns)) {
        --k;
      }
      candidates.push_back({n.scan_stamp_ns, k});
    }
  }
  std::vector<OverlayPick> picks;
  const int n = static_cast<int>(candidates.size());
  for (int i = 0; i < count && n > 0; ++i) {
    const int k = std::min(n - 1, static_cast<int>((i + 0.5) * n / count));
    if (picks.empty() || picks.back().scan_stamp_ns != candidates[k].scan_stamp_ns) picks.push_back(candidates[k]);
  }
  return picks;
}

// An 8-bit grey copy of `img`, at most `max_width` wide.
cv::Mat GreyPreview(const Image& img, int max_width) {
  const int type = img.bytes_per_channel == 2 ? CV_16UC(img.channels) : CV_8UC(img.channels);
  cv::Mat m(img.height, img.width, type, const_cast<uint8_t*>(img.data.data()));
  cv::Mat grey;
  if (img.channels == 3) {
    cv::cvtColor(m, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = m;
  }
  if (grey.depth() == CV_16U) grey.convertTo(grey, CV_8U, 1.0 / 256);
  if (grey.cols > max_width) {
    cv::Mat small;
    cv::resize(grey, small, cv::Size(max_width, std::max(1, grey.rows * max_width / grey.cols)), 0, 0,
               cv::INTER_AREA);
    return small;
  }
  return grey.clone();
}

Status WriteOverlays(const std::string& dir, const CalibrationInputs& in, const CalibrationResult& r,
                     const ReportDataOptions& o, std::string* index) {
  const CalibrationReport& rep = r.report;
  if (rep.mode != "joint" || !rep.smoothed || rep.smoothed->trajectory.empty() || !in.camera || o.overlays <= 0 ||
      r.evidence.accepted_frames.empty()) {
    *index += "overlays: []\n";
    return Status::Ok();
  }
  const BatchSolution& b = *rep.smoothed;
  const auto picks = PickOverlays(r, o.overlays);
  // Each pick's sweep and image: a read of only the span between their
  // stamps (the bag's index finds its chunks), not of the recording.
  std::map<int64_t, LidarScan> sweeps;
  std::map<int64_t, ImageMessage> images;
  for (const auto& p : picks) {
    const int64_t image_ns = r.evidence.accepted_frames[p.frame].stamp_ns;
    StreamRequest req;
    req.lidar_topic = in.lidar_topic;
    req.camera_topics = {in.camera_topic};
    req.lidar_time = in.rig.lidar_time;
    req.start_ns = std::min(p.scan_stamp_ns, image_ns);
    req.end_ns = std::max(p.scan_stamp_ns, image_ns);
    StreamHandlers h;
    h.on_scan = [&](LidarScan&& s) {
      if (s.stamp_ns == p.scan_stamp_ns) sweeps[s.stamp_ns] = std::move(s);
    };
    h.on_image = [&](ImageMessage&& m) {
      if (m.stamp_ns == image_ns) images[m.stamp_ns] = std::move(m);
    };
    StreamReport report;
    if (Status st = in.source->Read(req, h, &report); !st.ok()) {
      LOG(WARNING) << "report: an overlay is left out: " << st.message();
    }
  }
  const CameraModel camera(in.camera->intrinsics);
  const int64_t t0 = r.filter.nodes.empty() ? 0 : r.filter.nodes.front().t_ns;
  const Pose T_C_I = b.T_I_C.Inverse();
  std::ostringstream idx;
  idx << "overlays:\n";
  int written = 0;
  for (const auto& p : picks) {
    const CameraFrame& f = r.evidence.accepted_frames[p.frame];
    auto sw = sweeps.find(p.scan_stamp_ns);
    auto im = images.find(f.stamp_ns);
    if (sw == sweeps.end() || im == images.end()) {
      LOG(WARNING) << "report: the sweep at " << p.scan_stamp_ns << " ns or the image at " << f.stamp_ns
                   << " ns was not read again; its overlay is left out";
      continue;
    }
    Image img;
    if (Status st = DecodeImage(im->second, ImageColor::kGray, &img); !st.ok()) {
      LOG(WARNING) << "report: overlay image: " << st.message();
      continue;
    }
    const int64_t t_img_I = f.stamp_ns + SecondsToNs(b.dt_I_C_s);
    if (!b.trajectory.Covers(t_img_I)) continue;
    const Pose T_C_W = T_C_I * b.trajectory.At(t_img_I).Inverse();
    const Pose T_B_C = f.board.T_C_B.Inverse();
    const std::string stem = "overlay_" + std::to_string(written);
    std::ostringstream csv;
    csv << "# " << rep.sensors.lidar_topic << " sweep at " << p.scan_stamp_ns << " ns in the image at " << f.stamp_ns
        << " ns, through the smoothed T_I_L, T_I_C, clock offsets and trajectory\n"
        << "u_px,v_px,range_m,board_distance_mm\n";
    const size_t n = sw->second.points.size();
    const size_t stride = std::max<size_t>(1, (n + o.max_overlay_points - 1) / std::max(1, o.max_overlay_points));
    int kept = 0;
    for (size_t i = 0; i < n; i += stride) {
      const LidarPoint& lp = sw->second.points[i];
      const int64_t t_pt_I = p.scan_stamp_ns + lp.dt_ns + SecondsToNs(b.dt_I_L_s);
      if (!b.trajectory.Covers(t_pt_I)) continue;
      const Vec3 p_L = lp.p_L.cast<double>();
      const Vec3 p_C = T_C_W * (b.trajectory.At(t_pt_I) * (b.T_I_L * p_L));
      Eigen::Vector2d uv;
      if (p_C.z() <= 0 || !camera.Project(p_C, &uv)) continue;
      if (uv.x() < 0 || uv.y() < 0 || uv.x() >= img.width || uv.y() >= img.height) continue;
      const Vec3 p_B = T_B_C * p_C;
      const auto& e = r.evidence.board_extent;
      const bool on_board = e && p_B.x() >= e->x_min && p_B.x() <= e->x_max && p_B.y() >= e->y_min &&
                            p_B.y() <= e->y_max && std::abs(p_B.z()) <= o.board_slab_m;
      char line[160];
      if (on_board) {
        // n_C^T p_C + d_C: positive towards the camera.
        std::snprintf(line, sizeof(line), "%.2f,%.2f,%.3f,%.2f\n", uv.x(), uv.y(), p_L.norm(),
                      1e3 * (f.n_C.dot(p_C) + f.d_C));
      } else {
        std::snprintf(line, sizeof(line), "%.2f,%.2f,%.3f,\n", uv.x(), uv.y(), p_L.norm());
      }
      csv << line;
      ++kept;
    }
    const cv::Mat grey = GreyPreview(img, o.overlay_width_px);
    Image preview;
    preview.width = grey.cols;
    preview.height = grey.rows;
    preview.channels = 1;
    preview.bytes_per_channel = 1;
    preview.data.resize(static_cast<size_t>(grey.cols) * grey.rows);
    for (int y = 0; y < grey.rows; ++y) std::copy_n(grey.ptr<uint8_t>(y), grey.cols, &preview.data[y * grey.cols]);
    auto png = EncodePng(preview);
    if (!png.ok()) return png.status().WithContext(dir + "/" + stem + ".png");
    LVICALIB_RETURN_IF_ERROR(
        WriteFileAtomically(dir + "/" + stem + ".png", std::string(png->begin(), png->end())));
    LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/" + stem + ".csv", csv.str()));
    char entry[400];
    std::snprintf(entry, sizeof(entry),
                  "  - {png: %s.png, csv: %s.csv, scan_t_s: %.4f, image_t_s: %.4f, width: %d, height: %d, "
                  "points: %d}\n",
                  stem.c_str(), stem.c_str(), 1e-9 * (p.scan_stamp_ns + SecondsToNs(b.dt_I_L_s) - t0),
                  1e-9 * (t_img_I - t0), img.width, img.height, kept);
    idx << entry;
    ++written;
  }
  *index += written ? idx.str() : "overlays: []\n";
  return Status::Ok();
}

}  // namespace

Status WriteReportData(const std::string& out, const CalibrationInputs& in, const CalibrationResult& r,
                       const ReportDataOptions& o) {
  const std::string dir = out + "/" + kReportDataDir;
  LVICALIB_RETURN_IF_ERROR(PrepareOutputFolder(dir, OutputFolderOptions{true, {}}));
  const CalibrationReport& rep = r.report;
  const int64_t t0 = r.filter.nodes.empty() ? 0 : r.filter.nodes.front().t_ns;
  const BatchSolution* b = rep.smoothed ? &*rep.smoothed : nullptr;
  char buf[512];

  std::ostringstream y;
  y << "# lvicalib calibrate: what report.html and report.pdf are drawn from (lvicalib report)\n"
    << "version: 1\nmode: " << rep.mode << "\n";
  y << "residuals_from: " << (b ? Quote(rep.mode + " smoothed") : std::string("none  # --no-batch")) << "\n";
  std::snprintf(buf, sizeof(buf), "pixel_sigma_px: %.6g\nlidar_point_noise_m: %.6g\n", r.evidence.pixel_sigma_px,
                r.evidence.lidar_point_noise_m);
  y << buf;
  if (!r.evidence.imu.empty()) {
    const double s0 = 1e-9 * (r.evidence.imu.front().t_ns - t0);
    std::snprintf(buf, sizeof(buf), "still_start_s: [%.4f, %.4f]\n", s0, s0 + rep.still_duration_s);
    y << buf;
  }
  if (rep.camera) {
    y << "image_width: " << rep.camera->intrinsics.width << "\nimage_height: " << rep.camera->intrinsics.height
      << "\n";
  }
  y << "inputs:\n";
  auto input = [&](const char* what, const std::string& v) {
    if (!v.empty()) y << "  - [" << Quote(what) << ", " << Quote(v) << "]\n";
  };
  input("recording", in.source ? in.source->path() : "");
  input("camchain", in.camchain_path);
  input("rig", in.rig.path);
  input("IMU topic", rep.sensors.imu_topic);
  input("IMU frame id", rep.sensors.imu_frame_id);
  input("camera topic", rep.sensors.camera_topic);
  input("camera frame id", rep.sensors.camera_frame_id);
  input("LiDAR topic", rep.sensors.lidar_topic);
  input("LiDAR frame id", rep.sensors.lidar_frame_id);
  y << "notes:\n";
  for (const auto& n : r.evidence.notes) y << "  - " << Quote(n) << "\n";
  std::string overlays;
  LVICALIB_RETURN_IF_ERROR(WriteOverlays(dir, in, r, o, &overlays));
  y << overlays;

  if (b) {
    std::ostringstream c;
    c << "# each corner of the final batch solve: predicted - detected, px; weight: the robust loss's rho'\n"
         "frame,t_s,corner,u_px,v_px,e_u_px,e_v_px,weight\n";
    for (const auto& k : b->residuals.corners) {
      std::snprintf(buf, sizeof(buf), "%d,%.4f,%d,%.3f,%.3f,%.6g,%.6g,%.4g\n", k.frame, k.t_s, k.corner, k.z_px.x(),
                    k.z_px.y(), k.e_px.x(), k.e_px.y(), k.weight);
      c << buf;
    }
    LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/corners.csv", c.str()));
    std::ostringstream s;
    s << "# each scan-pose residual of the final batch solve (norms)\n"
         "t_s,rotation_deg,translation_mm,whitened,weight\n";
    for (const auto& k : b->residuals.scan_poses) {
      std::snprintf(buf, sizeof(buf), "%.4f,%.6g,%.6g,%.6g,%.4g\n", k.t_s, k.rotation_deg, 1e3 * k.translation_m,
                    k.whitened, k.weight);
      s << buf;
    }
    LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/scan_poses.csv", s.str()));
    std::ostringstream p;
    p << "# each camera-LiDAR plane residual of the final batch solve: normal angle, |distance|\n"
         "t_s,angle_deg,distance_mm,whitened,weight\n";
    for (const auto& k : b->residuals.planes) {
      std::snprintf(buf, sizeof(buf), "%.4f,%.6g,%.6g,%.6g,%.4g\n", k.t_s, k.angle_deg, 1e3 * k.distance_m,
                    k.whitened, k.weight);
      p << buf;
    }
    LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/planes.csv", p.str()));
    std::ostringstream d;
    d << "# the extrinsics' information from the data, weakest direction first; sigma in units of the weak-"
         "direction thresholds (weak above 1)\ndominant,sigma_thresholds,share\n";
    for (const auto& k : b->directions) {
      std::snprintf(buf, sizeof(buf), ",%.6g,%.4f\n", k.sigma_thresholds, k.share);
      d << k.dominant << buf;
    }
    LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/observability.csv", d.str()));
  }

  std::ostringstream m;
  m << "# the IMU as used, means over " << o.imu_bin_s << " s bins: angular rate (deg/s), specific force (m/s^2)\n"
    << "t_s,wx_dps,wy_dps,wz_dps,ax_ms2,ay_ms2,az_ms2\n";
  const auto& imu = r.evidence.imu;
  const int64_t bin = std::max<int64_t>(1, SecondsToNs(o.imu_bin_s));
  for (size_t i = 0; i < imu.size();) {
    const int64_t start = imu[i].t_ns;
    Vec3 w = Vec3::Zero(), a = Vec3::Zero();
    int n = 0;
    for (; i < imu.size() && imu[i].t_ns < start + bin; ++i, ++n) {
      w += imu[i].omega_I;
      a += imu[i].accel_I;
    }
    w *= kDegPerRad / n;
    a /= n;
    std::snprintf(buf, sizeof(buf), "%.4f,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g\n", 1e-9 * (start + bin / 2 - t0), w.x(),
                  w.y(), w.z(), a.x(), a.y(), a.z());
    m << buf;
  }
  LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/imu.csv", m.str()));
  // Last, so that a folder with report_data.yaml holds the rest.
  return WriteFileAtomically(dir + "/report_data.yaml", y.str());
}

// ---------------------------------------------------------------- reading

namespace {

// A CSV of numbers after '#' comments and one header line; an empty field
// is NaN. Errors name the file and line.
Status ReadCsv(const std::string& path, size_t min_columns, std::vector<std::string>* header,
               std::vector<std::vector<double>>* rows, std::vector<std::string>* first_fields = nullptr) {
  std::ifstream f(path);
  if (!f) return Status::Error(path + ": cannot be opened");
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(f, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) fields.push_back(cell);
    if (!line.empty() && line.back() == ',') fields.push_back("");
    if (!have_header) {
      if (header) *header = fields;
      have_header = true;
      continue;
    }
    if (fields.size() < min_columns) {
      return Status::Error(path + ":" + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
                           " fields, expected " + std::to_string(min_columns));
    }
    std::vector<double> row;
    for (size_t i = 0; i < fields.size(); ++i) {
      if (first_fields && i == 0) {
        first_fields->push_back(fields[0]);
        row.push_back(0);
        continue;
      }
      if (fields[i].empty()) {
        row.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      char* end = nullptr;
      const double v = std::strtod(fields[i].c_str(), &end);
      if (end == fields[i].c_str() || *end != '\0') {
        return Status::Error(path + ":" + std::to_string(line_no) + ": field " + std::to_string(i + 1) + " '" +
                             fields[i] + "' is not a number");
      }
      row.push_back(v);
    }
    rows->push_back(std::move(row));
  }
  if (!have_header) return Status::Error(path + ": no header line");
  return Status::Ok();
}

void ReadRows(const YAML::Node& sol, const std::string& label, ReportData* d) {
  // Indexing a missing key of a missing node throws: look before.
  const YAML::Node truth = sol["error_vs_truth"];
  auto error_of = [&](const std::string& key) { return truth ? truth[key] : YAML::Node(); };
  for (const char* e : {"I_L", "I_C", "C_L"}) {
    const YAML::Node v = sol[std::string("rpy_xyz_") + e], s = sol[std::string("sigma_") + e];
    if (!v || !v.IsSequence() || v.size() != 6) continue;
    SolutionRow row;
    row.label = label;
    row.extrinsic = e;
    for (int i = 0; i < 6; ++i) {
      row.rpy_xyz[i] = v[i].as<double>();
      if (s && s.IsSequence() && s.size() == 6) row.sigma[i] = s[i].as<double>();
    }
    const YAML::Node err = error_of(e);
    if (err && err.IsSequence() && err.size() == 2) {
      row.has_error = true;
      row.error_deg = err[0].as<double>();
      row.error_m = err[1].as<double>();
    }
    d->solutions.push_back(row);
  }
  for (const char* o : {"dt_I_C", "dt_I_L"}) {
    const YAML::Node v = sol[std::string(o) + "_s"];
    if (!v) continue;
    OffsetRow row;
    row.label = label;
    row.offset = o;
    row.value_s = v.as<double>();
    if (const YAML::Node s = sol[std::string("sigma_") + o + "_s"]; s && s.IsScalar()) row.sigma_s = s.as<double>();
    if (const YAML::Node err = error_of(std::string(o) + "_s"); err && err.IsScalar()) {
      row.has_error = true;
      row.error_s = err.as<double>();
    }
    d->offsets.push_back(row);
  }
}

}  // namespace

int FilterHistory::Column(const std::string& name) const {
  auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

StatusOr<ReportData> ReadReportData(const std::string& dir) {
  ReportData d;
  d.dir = dir;
  const std::string results = dir + "/results.yaml";
  struct stat st;
  if (stat(results.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    return Status::Error(results + ": cannot be opened (is " + dir + " the --out folder of a finished calibrate?)");
  }
  // calibrate writes about 30 KB here (rig 18 of the random-rig study, with
  // its covariances and bound) and 2 KB in report_data.yaml; 4 MiB is more
  // than a hundred times either.
  constexpr std::int64_t kMaxOwnYamlBytes = 4 << 20;
  auto loaded_results = internal::LoadCheckedYamlFile(results, kMaxOwnYamlBytes, "lvicalib results.yaml");
  if (!loaded_results.ok()) return loaded_results.status();
  const YAML::Node y = *loaded_results;
  try {
    if (!y["status"] || !y["filtered"]) {
      return Status::Error(results + ": no 'status' or 'filtered': not lvicalib's results.yaml");
    }
    d.status = y["status"].as<std::string>();
    d.mode = y["filtered"]["mode"].as<std::string>();
    for (const auto& w : y["quality_warnings"]) d.quality_warnings.push_back(w.as<std::string>());
    const std::string mode_label = d.mode == "joint" ? "joint" : d.mode == "camera-imu" ? "camera-IMU" : "LiDAR-IMU";
    if (const YAML::Node ind = y["individual"]) {
      const std::pair<const char*, const char*> kInd[] = {
          {"camera_imu", "camera-IMU filtered"}, {"camera_imu_smoothed", "camera-IMU smoothed"},
          {"lidar_imu", "LiDAR-IMU filtered"},   {"lidar_imu_smoothed", "LiDAR-IMU smoothed"},
          {"chained", "chained filtered"},       {"chained_smoothed", "chained smoothed"}};
      for (const auto& [key, label] : kInd) {
        if (ind[key]) ReadRows(ind[key], label, &d);
      }
    }
    ReadRows(y["filtered"], mode_label + " filtered", &d);
    if (const YAML::Node s = y["smoothed"]) {
      d.has_smoothed = true;
      ReadRows(s, mode_label + " smoothed", &d);
      for (int i = 0; i < 6; ++i) {
        if (s["rpy_xyz_I_C"]) d.smoothed_rpy_xyz_I_C[i] = s["rpy_xyz_I_C"][i].as<double>();
        if (s["rpy_xyz_I_L"]) d.smoothed_rpy_xyz_I_L[i] = s["rpy_xyz_I_L"][i].as<double>();
      }
      if (s["dt_I_C_s"]) d.smoothed_dt_I_C_s = s["dt_I_C_s"].as<double>();
      if (s["dt_I_L_s"]) d.smoothed_dt_I_L_s = s["dt_I_L_s"].as<double>();
      if (const YAML::Node r = s["residual_rms"]) {
        d.rms_pixels = r["pixels"].as<double>(0);
        d.rms_pose_rotation_deg = r["pose_rotation_deg"].as<double>(0);
        d.rms_pose_translation_m = r["pose_translation_m"].as<double>(0);
        d.rms_plane_angle_deg = r["plane_angle_deg"].as<double>(0);
        d.rms_plane_distance_m = r["plane_distance_m"].as<double>(0);
      }
      for (const auto& w : s["weak_directions"]) d.weak_directions.push_back(w.as<std::string>());
    }
    if (const YAML::Node e = y["estimation"]) {
      if (const YAML::Node b = e["batch"]) {
        d.weak_rotation_deg = b["weak_rotation_deg"].as<double>(0);
        d.weak_translation_m = b["weak_translation_m"].as<double>(0);
      }
    }
  } catch (const YAML::Exception& e) {
    return Status::Error(results + ": " + e.what());
  }
  // The echoed options: results.yaml's estimation: block as written.
  {
    std::ifstream f(results);
    std::string line;
    bool in = false;
    while (std::getline(f, line)) {
      if (line.rfind("estimation:", 0) == 0) in = true;
      if (in) d.estimation_yaml.push_back(line);
    }
  }
  LVICALIB_RETURN_IF_ERROR(ReadCsv(dir + "/filter_history.csv", 1, &d.history.columns, &d.history.rows));

  const std::string rd = dir + "/" + kReportDataDir;
  const std::string report_yaml = rd + "/report_data.yaml";
  if (stat(report_yaml.c_str(), &st) != 0) {
    return d;  // a run from before the report, or with --no-report: the summary and convergence only
  }
  auto loaded_report = internal::LoadCheckedYamlFile(report_yaml, kMaxOwnYamlBytes, "lvicalib report_data.yaml");
  if (!loaded_report.ok()) return loaded_report.status();
  const YAML::Node m = *loaded_report;
  d.has_report_data = true;
  try {
    d.pixel_sigma_px = m["pixel_sigma_px"].as<double>(0);
    d.lidar_point_noise_m = m["lidar_point_noise_m"].as<double>(0);
    d.image_width = m["image_width"].as<int>(0);
    if (const YAML::Node s = m["still_start_s"]; s && s.IsSequence() && s.size() == 2) {
      d.still_start_s = s[0].as<double>();
      d.still_end_s = s[1].as<double>();
    }
    d.image_height = m["image_height"].as<int>(0);
    for (const auto& i : m["inputs"]) d.inputs.emplace_back(i[0].as<std::string>(), i[1].as<std::string>());
    for (const auto& n : m["notes"]) d.notes.push_back(n.as<std::string>());
    for (const auto& o : m["overlays"]) {
      Overlay ov;
      ov.png = rd + "/" + o["png"].as<std::string>();
      ov.scan_t_s = o["scan_t_s"].as<double>();
      ov.image_t_s = o["image_t_s"].as<double>();
      ov.width = o["width"].as<int>();
      ov.height = o["height"].as<int>();
      std::vector<std::string> header;
      std::vector<std::vector<double>> rows;
      LVICALIB_RETURN_IF_ERROR(ReadCsv(rd + "/" + o["csv"].as<std::string>(), 4, &header, &rows));
      for (const auto& r : rows) {
        ov.u.push_back(r[0]);
        ov.v.push_back(r[1]);
        ov.range_m.push_back(r[2]);
        ov.board_mm.push_back(r[3]);
      }
      d.overlays.push_back(std::move(ov));
    }
  } catch (const YAML::Exception& e) {
    return Status::Error(rd + "/report_data.yaml: " + e.what());
  }
  std::vector<std::vector<double>> rows;
  auto exists = [](const std::string& p) { return std::ifstream(p).good(); };
  if (exists(rd + "/corners.csv")) {
    LVICALIB_RETURN_IF_ERROR(ReadCsv(rd + "/corners.csv", 8, nullptr, &rows));
    for (const auto& r : rows) {
      d.corners.push_back({static_cast<int>(r[0]), r[1], r[3], r[4], r[5], r[6], r[7]});
    }
  }
  for (auto [name, out] : {std::pair{"scan_poses.csv", &d.scan_poses}, std::pair{"planes.csv", &d.planes}}) {
    rows.clear();
    if (!exists(rd + "/" + name)) continue;
    LVICALIB_RETURN_IF_ERROR(ReadCsv(rd + "/" + name, 5, nullptr, &rows));
    for (const auto& r : rows) out->push_back({r[0], r[1], r[2], r[3], r[4]});
  }
  rows.clear();
  LVICALIB_RETURN_IF_ERROR(ReadCsv(rd + "/imu.csv", 7, nullptr, &rows));
  for (const auto& r : rows) d.imu.push_back({r[0], {r[1], r[2], r[3]}, {r[4], r[5], r[6]}});
  if (exists(rd + "/observability.csv")) {
    rows.clear();
    std::vector<std::string> names;
    LVICALIB_RETURN_IF_ERROR(ReadCsv(rd + "/observability.csv", 3, nullptr, &rows, &names));
    for (size_t i = 0; i < rows.size(); ++i) d.directions.push_back({names[i], rows[i][1], rows[i][2]});
  }
  return d;
}

}  // namespace lvicalib::report
