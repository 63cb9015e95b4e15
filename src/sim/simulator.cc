#include "lvicalib/sim/simulator.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <future>
#include <thread>

#include "lvicalib/io/bag_writer.h"
#include "lvicalib/io/rosbag2.h"
#include "lvicalib/io/image_decode.h"
#include "lvicalib/io/pointcloud_encoder.h"
#include "lvicalib/logging.h"
#include "lvicalib/output_files.h"
#include "lvicalib/progress.h"
#include "lvicalib/sim/camera_renderer.h"
#include "lvicalib/sim/sensors.h"
#include "lvicalib/threads.h"

namespace lvicalib::sim {
namespace {

constexpr double kChunkS = 1.0;

struct ScanOut {
  int64_t stamp_ns;
  RawCloud cloud;
};

struct ChunkOut {
  std::vector<ScanOut> scans;
  std::vector<ImageMessage> images;
  Status status;
};

Status MakeDirs(const std::string& dir) {
  std::string partial;
  for (size_t i = 0; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      partial = dir.substr(0, i);
      if (!partial.empty()) {
        struct stat st;
        if (stat(partial.c_str(), &st) != 0 && mkdir(partial.c_str(), 0755) != 0) {
          return Status::Error(partial + ": cannot create the output folder");
        }
      }
    }
  }
  struct stat st;
  if (stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    return Status::Error(dir + ": not a folder");
  }
  return Status::Ok();
}

/// Runs fn(i) for i in [0, n) on `threads` threads.
template <typename F>
void ParallelFor(int n, int threads, F fn) {
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) fn(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

}  // namespace

std::string RecordingPath(const std::string& out_dir, RecordingFormat format) {
  return out_dir + (format == RecordingFormat::kRos1 ? "/data.bag" : format == RecordingFormat::kMcap ? "/data.mcap"
                                                                                                    : "/data");
}

StatusOr<SimulateReport> Simulate(Scenario s, const SimulateOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.seed) s.seed = *o.seed;
  if (o.duration_s) {
    if (!(*o.duration_s > 0)) return Status::Error("--duration should be positive");
    s.duration_s = *o.duration_s;
  }
  LVICALIB_RETURN_IF_ERROR(MakeDirs(o.out_dir));
  const int threads = WorkerThreads(o.threads);

  const Timeline tl(s);
  const RigMotion motion(s);
  const Scene scene(s);
  const CameraRenderer renderer(s, scene);
  const Pose T_I_C = s.T_I_C();

  const std::string bag_path = RecordingPath(o.out_dir, o.format);
  // The file written under a temporary name: the bag, or the rosbag2
  // folder's database.
  const std::string data_file = o.format == RecordingFormat::kRos1   ? std::string("data.bag")
                                 : o.format == RecordingFormat::kMcap ? std::string("data.mcap")
                                                                      : "data/" + Rosbag2Writer::DatabaseName(bag_path);
  const BagCompression compression = s.bag_compression == "lz4"   ? BagCompression::kLz4
                                     : s.bag_compression == "bz2" ? BagCompression::kBz2
                                                                  : BagCompression::kNone;
  // Every output is written under a temporary name, removed on failure or
  // on SIGINT/SIGTERM, and moved into place only when all are complete.
  const std::string kNames[] = {data_file, "gt_trajectory.csv", "camchain.yaml", "imu.yaml",
                                 "target.yaml", "rig.yaml", "gt.yaml"};
  std::vector<std::unique_ptr<TemporaryPath>> outputs;
  for (const auto& name : kNames) outputs.push_back(std::make_unique<TemporaryPath>(o.out_dir + "/" + name));
  const std::string kPartial = ".partial-" + std::to_string(getpid());
  auto writer = CreateRecordingWriter(o.format, bag_path, o.out_dir + "/" + data_file + kPartial, compression);
  if (!writer.ok()) return writer.status();
  const std::string traj_path = o.out_dir + "/gt_trajectory.csv";
  FILE* traj = std::fopen((traj_path + kPartial).c_str(), "w");
  if (traj == nullptr) return Status::Error(traj_path + kPartial + ": cannot write");
  std::fprintf(traj,
               "# True IMU state at every IMU sample: stamp (IMU clock, ns), p_W_I (m), q_W_I\n"
               "# (Hamilton, x y z w), v_W (m/s), gyro bias b_g (rad/s), accel bias b_a (m/s^2)\n"
               "t_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz\n");

  const int chunks = static_cast<int>(std::ceil(s.duration_s / kChunkS));
  auto generate = [&](int c) {
    ChunkOut out;
    const double t0 = c * kChunkS, t1 = (c + 1) * kChunkS;
    std::vector<int> scan_ids, image_ids;
    for (int k = 0; k < tl.scans; ++k) {
      if (tl.ScanStart(k) >= t0 && tl.ScanStart(k) < t1) scan_ids.push_back(k);
    }
    for (int j = 0; j < tl.images; ++j) {
      if (tl.ImageTime(j) >= t0 && tl.ImageTime(j) < t1) image_ids.push_back(j);
    }
    out.scans.resize(scan_ids.size());
    out.images.resize(image_ids.size());
    std::vector<Status> errors(scan_ids.size() + image_ids.size());
    ParallelFor(static_cast<int>(errors.size()), threads, [&](int i) {
      if (i < static_cast<int>(scan_ids.size())) {
        const SimScan sim = SimulateLidarScan(s, tl, motion, scene, scan_ids[i]);
        auto raw = EncodeCloud(s.lidar.layout, sim.scan, s.lidar.organized);
        if (!raw.ok()) {
          errors[i] = raw.status();
          return;
        }
        out.scans[i] = ScanOut{sim.scan.stamp_ns, std::move(raw).value()};
        return;
      }
      const int idx = i - static_cast<int>(scan_ids.size());
      const int j = image_ids[idx];
      const double t = tl.ImageTime(j);
      const Pose T_W_C = motion.At(t).T_W_I * T_I_C;
      Image img = renderer.Render(T_W_C, FrameSeed(s.seed, 2, j));
      ImageMessage& m = out.images[idx];
      m.stamp_ns = tl.StampNs(t, s.camera.dt_I_C_s);
      m.frame_id = s.camera.frame_id;
      if (s.camera.encoding == "png") {
        m.topic = s.camera.topic + "/compressed";
        m.compressed = true;
        m.encoding = "mono8; png compressed";
        auto png = EncodePng(img);
        if (!png.ok()) {
          errors[i] = png.status();
          return;
        }
        m.data = std::move(png).value();
      } else {
        m.topic = s.camera.topic;
        m.encoding = "mono8";
        m.width = img.width;
        m.height = img.height;
        m.step = img.width;
        m.data = std::move(img.data);
      }
    });
    for (const Status& e : errors) {
      if (!e.ok()) {
        out.status = e;
        break;
      }
    }
    return out;
  };

  ImuSimulator imu(s, tl, motion);
  int imu_next = 0;
  SimulateReport report;
  Progress progress("simulating " + s.name + " (s)", chunks, o.progress && Progress::DefaultEnabled());
  std::future<ChunkOut> pending = std::async(std::launch::async, generate, 0);
  for (int c = 0; c < chunks; ++c) {
    ChunkOut chunk = pending.get();
    if (c + 1 < chunks) pending = std::async(std::launch::async, generate, c + 1);
    if (!chunk.status.ok()) {
      if (c + 1 < chunks) pending.wait();
      std::fclose(traj);
      return chunk.status;
    }
    // Write in stamp order: IMU samples of this chunk, scans and images.
    const double t_end = c + 1 == chunks ? 1e300 : (c + 1) * kChunkS;
    size_t si = 0, ii = 0;
    while (true) {
      const int64_t t_imu = imu_next < tl.imu_samples && tl.ImuTime(imu_next) < t_end
                                ? tl.StampNs(tl.ImuTime(imu_next), 0.0)
                                : INT64_MAX;
      const int64_t t_scan = si < chunk.scans.size() ? chunk.scans[si].stamp_ns : INT64_MAX;
      const int64_t t_img = ii < chunk.images.size() ? chunk.images[ii].stamp_ns : INT64_MAX;
      const int64_t t = std::min({t_imu, t_scan, t_img});
      if (t == INT64_MAX) break;
      Status st;
      if (t == t_imu) {
        RigState x;
        Vec3 b_g, b_a;
        const ImuSample m = imu.Next(&x, &b_g, &b_a);
        ++imu_next;
        st = (*writer)->WriteImu(s.imu.topic, s.imu.frame_id, m);
        const Quat& q = x.T_W_I.q;
        std::fprintf(traj,
                     "%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                     "%.17g,%.17g,%.17g,%.17g\n",
                     static_cast<long long>(m.t_ns), x.T_W_I.t.x(), x.T_W_I.t.y(), x.T_W_I.t.z(),
                     q.x(), q.y(), q.z(), q.w(), x.v_W.x(), x.v_W.y(), x.v_W.z(), b_g.x(), b_g.y(),
                     b_g.z(), b_a.x(), b_a.y(), b_a.z());
        ++report.imu_samples;
      } else if (t == t_scan) {
        const ScanOut& so = chunk.scans[si++];
        st = (*writer)->WriteCloud(s.lidar.topic, s.lidar.frame_id, so.stamp_ns, so.cloud.layout,
                                   so.cloud.data);
        ++report.scans;
      } else {
        st = (*writer)->WriteImage(chunk.images[ii++]);
        ++report.images;
      }
      if (!st.ok()) {
        if (c + 1 < chunks) pending.wait();
        std::fclose(traj);
        return st;
      }
    }
    progress.Update(c + 1);
  }
  progress.Finish();
  if (std::ferror(traj) || std::fclose(traj) != 0) return WriteError(traj_path, errno);
  LVICALIB_RETURN_IF_ERROR((*writer)->Close());
  LVICALIB_RETURN_IF_ERROR(WriteScenarioFiles(s, o.out_dir, kPartial));
  for (auto& out : outputs) LVICALIB_RETURN_IF_ERROR(out->Commit());
  struct stat st;
  if (stat((o.out_dir + "/" + data_file).c_str(), &st) == 0) report.bag_bytes = st.st_size;
  report.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace lvicalib::sim
