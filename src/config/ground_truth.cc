#include "lvicalib/config/ground_truth.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "yaml_fields.h"

namespace lvicalib {
namespace {

constexpr const char* kTrajectoryHeader = "t_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz";

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

bool IsRegularFile(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

bool TruthTrajectory::At(int64_t t_ns, State* out) const {
  if (states.empty() || t_ns < states.front().t_ns || t_ns > states.back().t_ns) return false;
  auto it = std::lower_bound(states.begin(), states.end(), t_ns,
                             [](const State& s, int64_t t) { return s.t_ns < t; });
  if (it->t_ns == t_ns) {
    *out = *it;
    return true;
  }
  const State& b = *it;
  const State& a = *(it - 1);
  const double alpha = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  out->t_ns = t_ns;
  out->T_W_I = Interpolate(a.T_W_I, b.T_W_I, alpha);
  out->v_W = a.v_W + alpha * (b.v_W - a.v_W);
  out->b_g = a.b_g + alpha * (b.b_g - a.b_g);
  out->b_a = a.b_a + alpha * (b.b_a - a.b_a);
  return true;
}

StatusOr<TruthTrajectory> LoadTruthTrajectory(const std::string& path) {
  if (!IsRegularFile(path)) return Status::Error(path + ": not a regular file");
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open");
  TruthTrajectory traj;
  traj.path = path;
  std::string line;
  int line_no = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const std::string where = path + " line " + std::to_string(line_no);
    if (!header) {
      if (line != kTrajectoryHeader) {
        return Status::Error(where + ": header should be '" + std::string(kTrajectoryHeader) + "', but is '" +
                             line + "'");
      }
      header = true;
      continue;
    }
    const char* p = line.c_str();
    char* end = nullptr;
    errno = 0;
    const long long t = std::strtoll(p, &end, 10);
    if (end == p || *end != ',' || errno == ERANGE) {
      return Status::Error(where + ": expected t_ns (an integer) and 16 numbers");
    }
    double v[16];
    for (int i = 0; i < 16; ++i) {
      p = end + 1;
      v[i] = std::strtod(p, &end);
      const char want = i + 1 < 16 ? ',' : '\0';
      if (end == p || *end != want || !std::isfinite(v[i])) {
        return Status::Error(where + ": expected t_ns and 16 finite numbers");
      }
    }
    TruthTrajectory::State s;
    s.t_ns = t;
    if (!traj.states.empty() && s.t_ns <= traj.states.back().t_ns) {
      return Status::Error(where + ": stamp " + std::to_string(s.t_ns) + " does not follow " +
                           std::to_string(traj.states.back().t_ns));
    }
    Quat q(v[6], v[3], v[4], v[5]);
    if (!(std::abs(q.norm() - 1.0) < 1e-6)) {
      return Status::Error(where + ": q_W_I is not a unit quaternion (norm " + std::to_string(q.norm()) + ")");
    }
    q.normalize();
    s.T_W_I = Pose(q, Vec3(v[0], v[1], v[2]));
    s.v_W = Vec3(v[7], v[8], v[9]);
    s.b_g = Vec3(v[10], v[11], v[12]);
    s.b_a = Vec3(v[13], v[14], v[15]);
    traj.states.push_back(s);
  }
  if (!header) return Status::Error(path + ": empty file, expected the header line '" + std::string(kTrajectoryHeader) + "'");
  if (traj.states.size() < 2) return Status::Error(path + ": fewer than 2 states");
  return traj;
}

StatusOr<GroundTruth> LoadGroundTruth(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  GroundTruth gt;
  gt.path = path;
  LVICALIB_RETURN_IF_ERROR(root->Child("T_I_L").ok() ? root->Child("T_I_L")->Get(&gt.T_I_L)
                                                     : root->Child("T_I_L").status());
  LVICALIB_RETURN_IF_ERROR(root->Child("T_I_C").ok() ? root->Child("T_I_C")->Get(&gt.T_I_C)
                                                     : root->Child("T_I_C").status());
  gt.T_C_L = gt.T_I_C.Inverse() * gt.T_I_L;
  auto board = root->Child("board");
  if (!board.ok()) return board.status();
  auto twb = board->Child("T_W_B");
  if (!twb.ok()) return twb.status();
  LVICALIB_RETURN_IF_ERROR(twb->Get(&gt.T_W_B));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("dt_I_C_s", &gt.dt_I_C_s));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("dt_I_L_s", &gt.dt_I_L_s));
  std::vector<double> v;
  LVICALIB_RETURN_IF_ERROR(root->GetKey("gravity_W", &v, 3, "[x, y, z] in m/s^2"));
  gt.gravity_W = Vec3(v[0], v[1], v[2]);
  auto imu = root->Child("imu");
  if (!imu.ok()) return imu.status();
  LVICALIB_RETURN_IF_ERROR(imu->GetKey("initial_gyro_bias", &v, 3, "[x, y, z] in rad/s"));
  gt.initial_gyro_bias = Vec3(v[0], v[1], v[2]);
  LVICALIB_RETURN_IF_ERROR(imu->GetKey("initial_accel_bias", &v, 3, "[x, y, z] in m/s^2"));
  gt.initial_accel_bias = Vec3(v[0], v[1], v[2]);
  const size_t slash = path.find_last_of('/');
  const std::string traj = (slash == std::string::npos ? std::string() : path.substr(0, slash + 1)) +
                           "gt_trajectory.csv";
  if (FileExists(traj)) {
    auto t = LoadTruthTrajectory(traj);
    if (!t.ok()) return t.status();
    gt.trajectory = std::make_shared<const TruthTrajectory>(std::move(t).value());
  }
  return gt;
}

}  // namespace lvicalib
