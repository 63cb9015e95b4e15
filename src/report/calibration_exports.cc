#include "lvicalib/report/calibration_exports.h"

#include <cctype>
#include <cstdio>

#include "lvicalib/output_files.h"
#include "text_escape.h"

namespace lvicalib {
namespace {

constexpr char kCamchain[] = "camchain-imucam.yaml";
constexpr char kLidarImu[] = "lidar-imu.yaml";
constexpr char kTfStatic[] = "tf_static.yaml";
constexpr char kLaunch[] = "static_transforms.launch";
constexpr char kUrdf[] = "extrinsics.urdf";

// Every double of the YAML files reads back bit for bit (%.17g), so that a
// camchain given back as --cam reproduces T_I_C exactly.
std::string Exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  std::string s = buf;
  // A whole number keeps a decimal point, so that YAML readers type it as
  // a float (PyYAML reads "1" as an int, which Kalibr's numpy arrays take
  // but a strict reader may not).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
// Launch arguments and URDF attributes: 1e-10 m and rad, far below any
// calibration's precision, and readable.
std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

bool IsRosNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '.' || c == '/';
}

// A YAML scalar for a topic name: plain when it is made of ROS name
// characters (as Kalibr writes it), else double-quoted with escapes.
// A plain scalar must also not read as another type: it starts with '/' or
// a letter or '_' (not a digit, '.', '-' or '~'), and is none of YAML 1.1's
// booleans and nulls ("yes", "off", "null", ...), which PyYAML would not
// read as a string.
std::string YamlString(const std::string& s) {
  bool plain = !s.empty() && (s[0] == '/' || s[0] == '_' || std::isalpha(static_cast<unsigned char>(s[0])));
  for (char c : s) plain = plain && IsRosNameChar(c);
  std::string lower;
  for (char c : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* word : {"y", "n", "yes", "no", "true", "false", "on", "off", "null"}) plain = plain && lower != word;
  if (plain) return s;
  return internal::YamlDoubleQuoted(s);
}

// A ROS node or joint name from frame names: letters, digits and '_'.
std::string Identifier(const std::string& s) {
  std::string out;
  for (char c : s) out += ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')) ? c : '_';
  return out;
}

// The quaternion with w >= 0 (q and -q are the same rotation; one sign
// makes the files deterministic).
Quat Canonical(const Quat& q) { return q.w() < 0 ? Quat(-q.w(), -q.x(), -q.y(), -q.z()) : q; }

void MatrixRows(std::string* y, const std::string& indent, const Pose& T) {
  const Eigen::Matrix4d M = T.Matrix();
  for (int r = 0; r < 4; ++r) {
    *y += indent + "- [" + Exact(M(r, 0)) + ", " + Exact(M(r, 1)) + ", " + Exact(M(r, 2)) + ", " + Exact(M(r, 3)) +
          "]\n";
  }
}

struct Frames {
  std::string imu = "imu", camera = "camera", lidar = "lidar";
  std::vector<std::string> notes;  // why a fallback name was used
};

Frames FramesOf(const CalibrationReport& r) {
  Frames f;
  std::string note;
  f.imu = ExportFrameName(r.sensors.imu_frame_id, "imu", &note);
  if (!note.empty()) f.notes.push_back("IMU: " + note);
  const bool lidar = !r.sensors.lidar_topic.empty(), camera = r.camera.has_value();
  // A sensor whose frame id is another's (a Livox publishes its IMU and its
  // points in one frame) needs a frame of its own: the transform between
  // them is what was calibrated.
  const auto own = [&](const std::string& frame_id, const std::string& fallback, const char* who,
                       const std::vector<const std::string*>& taken) {
    std::string why;
    std::string name = ExportFrameName(frame_id, fallback, &why);
    const auto clashes = [&](const std::string& n) {
      for (const std::string* t : taken) {
        if (*t == n) return true;
      }
      return false;
    };
    if (clashes(name)) {
      const std::string shared = name;
      name = clashes(fallback) ? "lvicalib_" + fallback : fallback;
      why = "'" + name + "': the recording's frame_id '" + shared + "' is another sensor's";
    }
    if (!why.empty()) f.notes.push_back(std::string(who) + ": " + why);
    return name;
  };
  if (lidar) f.lidar = own(r.sensors.lidar_frame_id, "lidar", "LiDAR", {&f.imu});
  if (camera) {
    f.camera = own(r.sensors.camera_frame_id, "camera", "camera",
                   lidar ? std::vector<const std::string*>{&f.imu, &f.lidar} : std::vector<const std::string*>{&f.imu});
  }
  return f;
}

// What every file says first: where the numbers come from, and whether the
// run passed its checks. `c` is the comment prefix ("# " or "").
std::string Provenance(const CalibrationReport& r, const std::string& c) {
  std::string s = c + "Written by lvicalib calibrate (mode " + r.mode + ") from the " +
                  (r.smoothed ? "smoothed (batch)" : "filtered") + " solution; results.yaml has its covariance.\n";
  if (!r.quality_warnings.empty()) {
    s += c + "WARNING: the run failed " + std::to_string(r.quality_warnings.size()) +
         " quality check(s) (results.yaml: status suspect); check them before using these numbers.\n";
  }
  return s;
}

std::string NotesOf(const Frames& f, const std::string& c) {
  std::string s;
  for (const auto& n : f.notes) s += c + "Frame name of the " + n + "\n";
  return s;
}

// The %YAML directive and the document start are what OpenCV's
// cv::FileStorage (OpenVINS's reader) needs to open a YAML file; PyYAML
// (Kalibr's) and yaml-cpp read them as the standard allows.
constexpr char kYamlStart[] = "%YAML 1.0\n---\n";

std::string Camchain(const CalibrationReport& r, const ReportedSolution& s) {
  const CameraConfig& cam = *r.camera;
  const PinholeIntrinsics& K = cam.intrinsics;
  std::string y = kYamlStart;
  y += Provenance(r, "# ");
  y += "# Kalibr's camchain-imucam form: T_cam_imu = T_C_I (p_cam = T_cam_imu * p_imu); a frame stamped t_cam\n"
       "# was exposed at IMU time t_cam + timeshift_cam_imu (s).\n";
  y += "cam0:\n  T_cam_imu:\n";
  MatrixRows(&y, "    ", s.T_I_C.Inverse());
  y += "  cam_overlaps: []\n  camera_model: pinhole\n";
  const char* model = K.distortion == DistortionModel::kRadTan        ? "radtan"
                      : K.distortion == DistortionModel::kEquidistant ? "equidistant"
                                                                      : "none";
  y += "  distortion_coeffs: [" + Exact(K.coeffs[0]) + ", " + Exact(K.coeffs[1]) + ", " + Exact(K.coeffs[2]) + ", " +
       Exact(K.coeffs[3]) + "]\n";
  y += std::string("  distortion_model: ") + model + "\n";
  y += "  intrinsics: [" + Exact(K.fu) + ", " + Exact(K.fv) + ", " + Exact(K.cu) + ", " + Exact(K.cv) + "]\n";
  y += "  resolution: [" + std::to_string(K.width) + ", " + std::to_string(K.height) + "]\n";
  y += "  rostopic: " + YamlString(cam.rostopic) + "\n";
  y += "  timeshift_cam_imu: " + Exact(s.dt_I_C_s) + "\n";
  return y;
}

std::string LidarImu(const CalibrationReport& r, const ReportedSolution& s) {
  std::string y = kYamlStart;
  y += Provenance(r, "# ");
  y += "# In the form of Kalibr's camchain: T_lidar_imu = T_L_I (p_lidar = T_lidar_imu * p_imu); a sweep stamped\n"
       "# t_lidar was taken at IMU time t_lidar + timeshift_lidar_imu (s).\n";
  y += "lidar0:\n  T_lidar_imu:\n";
  MatrixRows(&y, "    ", s.T_I_L.Inverse());
  y += "  rostopic: " + YamlString(r.sensors.lidar_topic) + "\n";
  y += "  timeshift_lidar_imu: " + Exact(s.dt_I_L_s) + "\n";
  return y;
}

struct Transform {
  std::string parent, child;
  Pose T_parent_child;
};

std::vector<Transform> TransformsOf(const ReportedSolution& s, const Frames& f) {
  std::vector<Transform> out;
  if (s.has_I_L) out.push_back({f.imu, f.lidar, s.T_I_L});
  if (s.has_I_C) out.push_back({f.imu, f.camera, s.T_I_C});
  return out;
}

std::string TfStatic(const CalibrationReport& r, const std::vector<Transform>& ts, const Frames& f) {
  std::string y = Provenance(r, "# ");
  y += NotesOf(f, "# ");
  y += "# A tf2_msgs/TFMessage (ROS 1 field names): rostopic pub -l /tf_static tf2_msgs/TFMessage -f tf_static.yaml\n"
       "# Each transform is the child frame's pose in the parent frame. The same with ROS 2:\n";
  for (const Transform& t : ts) {
    const Quat q = Canonical(t.T_parent_child.q);
    y += "#   ros2 run tf2_ros static_transform_publisher --x " + Short(t.T_parent_child.t.x()) + " --y " +
         Short(t.T_parent_child.t.y()) + " --z " + Short(t.T_parent_child.t.z()) + " --qx " + Short(q.x()) +
         " --qy " + Short(q.y()) + " --qz " + Short(q.z()) + " --qw " + Short(q.w()) + " --frame-id " + t.parent +
         " --child-frame-id " + t.child + "\n";
  }
  y += "transforms:\n";
  for (const Transform& t : ts) {
    const Quat q = Canonical(t.T_parent_child.q);
    y += "  - header:\n      seq: 0\n      stamp: {secs: 0, nsecs: 0}\n";
    y += "      frame_id: " + YamlString(t.parent) + "\n";
    y += "    child_frame_id: " + YamlString(t.child) + "\n";
    y += "    transform:\n";
    y += "      translation: {x: " + Exact(t.T_parent_child.t.x()) + ", y: " + Exact(t.T_parent_child.t.y()) +
         ", z: " + Exact(t.T_parent_child.t.z()) + "}\n";
    y += "      rotation: {x: " + Exact(q.x()) + ", y: " + Exact(q.y()) + ", z: " + Exact(q.z()) +
         ", w: " + Exact(q.w()) + "}\n";
  }
  return y;
}

// The XML declaration and a comment: provenance, frame-name notes, then
// `about`. An XML comment may not hold "--": none of these does (the frame
// names in the notes are the fallbacks).
std::string XmlHeader(const CalibrationReport& r, const Frames& f, const std::string& about) {
  return "<?xml version=\"1.0\"?>\n<!--\n" + Provenance(r, "  ") + NotesOf(f, "  ") + about + "-->\n";
}

std::string Launch(const CalibrationReport& r, const std::vector<Transform>& ts, const Frames& f) {
  // No command line in the comment ("--"): the ROS 2 form is in tf_static.yaml.
  std::string x = XmlHeader(r, f,
                            "  ROS 1: roslaunch static_transforms.launch. Arguments: x y z qx qy qz qw parent child\n"
                            "  (metres; the child frame's pose in the parent frame). ROS 2: see tf_static.yaml.\n");
  x += "<launch>\n";
  for (const Transform& t : ts) {
    const Quat q = Canonical(t.T_parent_child.q);
    x += "  <node pkg=\"tf2_ros\" type=\"static_transform_publisher\" name=\"lvicalib_" +
         Identifier(t.parent) + "_to_" + Identifier(t.child) + "\"\n        args=\"" +
         Short(t.T_parent_child.t.x()) + " " + Short(t.T_parent_child.t.y()) + " " + Short(t.T_parent_child.t.z()) +
         " " + Short(q.x()) + " " + Short(q.y()) + " " + Short(q.z()) + " " + Short(q.w()) + " " +
         internal::XmlEscape(t.parent) + " " + internal::XmlEscape(t.child) + "\" />\n";
  }
  x += "</launch>\n";
  return x;
}

std::string Urdf(const CalibrationReport& r, const std::vector<Transform>& ts, const Frames& f) {
  std::string x =
      XmlHeader(r, f,
                "  The sensors' links and fixed joints; paste the <joint> elements into the robot's description\n"
                "  (origin: the child link's pose in the parent link, xyz in metres, rpy in radians about the fixed\n"
                "  x, y, z axes: R = Rz(yaw) Ry(pitch) Rx(roll)).\n");
  x += "<robot name=\"lvicalib_extrinsics\">\n";
  x += "  <link name=\"" + internal::XmlEscape(ts.front().parent) + "\" />\n";
  for (const Transform& t : ts) x += "  <link name=\"" + internal::XmlEscape(t.child) + "\" />\n";
  for (const Transform& t : ts) {
    const Vec3 rpy = RpyFromRotation(t.T_parent_child.R());
    x += "  <joint name=\"" + Identifier(t.parent) + "_to_" + Identifier(t.child) + "\" type=\"fixed\">\n";
    x += "    <parent link=\"" + internal::XmlEscape(t.parent) + "\" />\n";
    x += "    <child link=\"" + internal::XmlEscape(t.child) + "\" />\n";
    x += "    <origin xyz=\"" + Short(t.T_parent_child.t.x()) + " " + Short(t.T_parent_child.t.y()) + " " +
         Short(t.T_parent_child.t.z()) + "\" rpy=\"" + Short(rpy(0)) + " " + Short(rpy(1)) + " " + Short(rpy(2)) +
         "\" />\n";
    x += "  </joint>\n";
  }
  x += "</robot>\n";
  return x;
}

}  // namespace

std::string ExportFrameName(const std::string& frame_id, const std::string& fallback, std::string* note) {
  std::string id = frame_id;
  while (!id.empty() && id.front() == '/') id.erase(id.begin());  // tf2 frame ids have no leading '/'
  if (id.empty()) {
    if (note) *note = "'" + fallback + "': the recording gives no frame_id";
    return fallback;
  }
  for (char c : id) {
    if (!IsRosNameChar(c)) {
      if (note) *note = "'" + fallback + "': the recording's frame_id is not a ROS frame name";
      return fallback;
    }
  }
  return id;
}

ReportedSolution ExportedSolution(const CalibrationReport& report) {
  return report.smoothed ? FromBatch("smoothed", *report.smoothed) : report.filtered;
}

const std::vector<std::string>& ExportFileNames() {
  static const std::vector<std::string> names = {kCamchain, kLidarImu, kTfStatic, kLaunch, kUrdf};
  return names;
}

std::vector<ExportedFile> FormatExportFiles(const CalibrationReport& report) {
  const ReportedSolution s = ExportedSolution(report);
  std::vector<ExportedFile> out;
  if (s.has_I_C && report.camera) out.push_back({kCamchain, Camchain(report, s)});
  if (s.has_I_L) out.push_back({kLidarImu, LidarImu(report, s)});
  const Frames f = FramesOf(report);
  const std::vector<Transform> ts = TransformsOf(s, f);
  if (!ts.empty()) {
    out.push_back({kTfStatic, TfStatic(report, ts, f)});
    out.push_back({kLaunch, Launch(report, ts, f)});
    out.push_back({kUrdf, Urdf(report, ts, f)});
  }
  return out;
}

StatusOr<std::vector<std::string>> WriteExportFiles(const std::string& dir, const CalibrationReport& report) {
  std::vector<std::string> names;
  for (const ExportedFile& f : FormatExportFiles(report)) {
    LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(dir + "/" + f.name, f.contents));
    names.push_back(f.name);
  }
  return names;
}

}  // namespace lvicalib
