#include "lvicalib/frontend/scan_preprocess.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "lvicalib/threads.h"

namespace lvicalib {

Status DeskewScan(const PoseTrajectory& T_W_I, const Pose& T_I_L, LidarScan* scan,
                  int64_t dt_I_L_ns, const Vec3& extra_v_W) {
  if (scan->points.empty()) return Status::Ok();
  int32_t lo = scan->points.front().dt_ns, hi = lo;
  for (const auto& p : scan->points) {
    lo = std::min(lo, p.dt_ns);
    hi = std::max(hi, p.dt_ns);
  }
  const int64_t t_k = scan->stamp_ns + dt_I_L_ns;
  if (!T_W_I.Covers(t_k) || !T_W_I.Covers(t_k + lo) || !T_W_I.Covers(t_k + hi)) {
    return Status::Error("scan at " + std::to_string(scan->stamp_ns) + " ns (" +
                         std::to_string(lo * 1e-6) + " .. " + std::to_string(hi * 1e-6) +
                         " ms) is not covered by the trajectory [" +
                         (T_W_I.empty() ? std::string("empty")
                                        : std::to_string(T_W_I.start_ns()) + ", " +
                                              std::to_string(T_W_I.end_ns())) +
                         "] ns");
  }
  const Pose T_L_I = T_I_L.Inverse();
  const Pose T_Lk_W = T_L_I * T_W_I.At(t_k).Inverse();
  // One relative pose per distinct firing time (a column of a spinning LiDAR).
  std::unordered_map<int32_t, std::pair<Eigen::Matrix3f, Eigen::Vector3f>> cache;
  cache.reserve(4096);
  for (auto& p : scan->points) {
    auto it = cache.find(p.dt_ns);
    if (it == cache.end()) {
      Pose T_W_Ip = T_W_I.At(t_k + p.dt_ns);
      T_W_Ip.t += extra_v_W * (p.dt_ns * 1e-9);
      const Pose T_Lk_Lp = T_Lk_W * T_W_Ip * T_I_L;
      it = cache.emplace(p.dt_ns, std::make_pair(T_Lk_Lp.R().cast<float>(), T_Lk_Lp.t.cast<float>()))
               .first;
    }
    p.p_L = it->second.first * p.p_L + it->second.second;
    p.dt_ns = 0;
  }
  return Status::Ok();
}

namespace {

struct VoxelKey {
  int32_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

VoxelKey KeyOf(const Eigen::Vector3f& p, float inv) {
  return VoxelKey{static_cast<int32_t>(std::floor(p.x() * inv)), static_cast<int32_t>(std::floor(p.y() * inv)),
                  static_cast<int32_t>(std::floor(p.z() * inv))};
}

// Voxel -> int, open addressing with linear probing in a power-of-two
// table at most half full. The two voxel filters took 18 % of a LiDAR
// pass in a profile (perf, the 60 s default suite), most of it in
// std::unordered_map's per-entry nodes. The table only indexes: what the
// filters compute, and in which order, is unchanged.
class VoxelTable {
 public:
  explicit VoxelTable(size_t expected) {
    size_t capacity = 16;
    while (capacity < 2 * expected + 2) capacity <<= 1;
    // The thread's table from the last call, when free: zeroing a fresh
    // table of a 128-ring sweep (about 10 MB) took 6 % of a calibration in a
    // profile (perf, memset). A reused table was left empty by its last user.
    Reusable& r = ThreadTable();
    if (!r.in_use) {
      r.in_use = true;
      reusable_ = &r;
      slots_ = &r.slots;
    } else {
      slots_ = &own_;
    }
    if (slots_->size() < capacity) slots_->assign(capacity, Slot{});
    SetMask();
    used_.reserve(expected);
  }
  ~VoxelTable() {
    for (size_t i : used_) (*slots_)[i].used = false;
    if (reusable_ != nullptr) reusable_->in_use = false;
  }
  VoxelTable(const VoxelTable&) = delete;
  VoxelTable& operator=(const VoxelTable&) = delete;

  /// The value of `k`, inserted as `fresh` when absent (`*inserted` says which).
  int32_t& FindOrInsert(const VoxelKey& k, int32_t fresh, bool* inserted) {
    if (2 * (used_.size() + 1) > slots_->size()) Grow();
    std::vector<Slot>& slots = *slots_;
    for (size_t i = Home(k);; i = (i + 1) & mask_) {
      Slot& s = slots[i];
      if (!s.used) {
        s = Slot{k, fresh, true};
        used_.push_back(i);
        *inserted = true;
        return s.value;
      }
      if (s.key == k) {
        *inserted = false;
        return s.value;
      }
    }
  }
  bool Contains(const VoxelKey& k) const {
    const std::vector<Slot>& slots = *slots_;
    for (size_t i = Home(k);; i = (i + 1) & mask_) {
      const Slot& s = slots[i];
      if (!s.used) return false;
      if (s.key == k) return true;
    }
  }

 private:
  struct Slot {
    VoxelKey key{0, 0, 0};
    int32_t value = 0;
    bool used = false;
  };
  struct Reusable {
    std::vector<Slot> slots;  // every slot unused between calls
    bool in_use = false;
  };
  static Reusable& ThreadTable() {
    thread_local Reusable table;
    return table;
  }
  void SetMask() {
    mask_ = slots_->size() - 1;
    shift_ = 64;
    for (size_t c = slots_->size(); c > 1; c >>= 1) --shift_;
  }
 public:
  /// Which of `shares` thread shares the voxel `k` belongs to (a mix of
  /// the key independent of the table's size).
  static int Share(const VoxelKey& k, int shares) {
    return static_cast<int>((Scrambled(k) >> 40) % static_cast<uint64_t>(shares));
  }

 private:
  /// The key's hash, spread over all 64 bits (Fibonacci hashing).
  static uint64_t Scrambled(const VoxelKey& k) {
    const uint64_t h = (static_cast<uint64_t>(static_cast<uint32_t>(k.x)) * 73856093u) ^
                       (static_cast<uint64_t>(static_cast<uint32_t>(k.y)) * 19349663u) ^
                       (static_cast<uint64_t>(static_cast<uint32_t>(k.z)) * 83492791u);
    return h * 0x9E3779B97F4A7C15ull;
  }
  size_t Home(const VoxelKey& k) const { return static_cast<size_t>(Scrambled(k) >> shift_); }  // the high bits
  void Grow() {
    std::vector<Slot> old(slots_->size() * 2);
    old.swap(*slots_);  // *slots_ is the empty, larger table
    SetMask();
    const std::vector<size_t> was = std::move(used_);
    used_.clear();
    bool inserted;
    for (size_t i : was) FindOrInsert(old[i].key, old[i].value, &inserted);
  }
  std::vector<Slot>* slots_ = nullptr;
  std::vector<Slot> own_;          // when the thread's table is taken
  Reusable* reusable_ = nullptr;   // the thread's table, when this holds it
  std::vector<size_t> used_;       // the slots in use, to leave the table empty
  size_t mask_ = 0;
  int shift_ = 64;
};

}  // namespace

PointsL VoxelDownsample(const PointsL& points, double voxel_m, int min_points, int threads) {
  if (voxel_m <= 0) return points;
  const float inv = static_cast<float>(1.0 / voxel_m);
  // A share's index is a byte. Inside a parallel region (the batch's
  // per-sweep work) the region's threads are taken: one share, not shares
  // that one thread would each scan the whole sweep for.
  int shares = std::min(255, WorkerThreads(threads));
#ifdef _OPENMP
  if (omp_in_parallel()) shares = 1;
#endif
  // The voxels split among the threads by their key (each voxel wholly in
  // one share), each share's in first-seen order: sum, count and first
  // point. Merged by first point, the output is the one-thread output, each
  // centroid summed in the points' order.
  struct Voxel {
    Eigen::Vector3f sum;
    int count;
    int64_t first;
  };
  std::vector<VoxelKey> keys(points.size());
  std::vector<uint8_t> share_of(shares > 1 ? points.size() : 0);
  std::vector<std::vector<Voxel>> share_voxels(shares);
  const int64_t n = static_cast<int64_t>(points.size());
#pragma omp parallel num_threads(shares)
  {
#pragma omp for schedule(static)
    for (int64_t i = 0; i < n; ++i) {
      keys[i] = KeyOf(points[i], inv);
      if (shares > 1) share_of[i] = static_cast<uint8_t>(VoxelTable::Share(keys[i], shares));
    }
#pragma omp for schedule(static, 1)
    for (int s = 0; s < shares; ++s) {
      VoxelTable index(points.size() / (2 * shares) + 16);
      std::vector<Voxel>& voxels = share_voxels[s];
      voxels.reserve(points.size() / (2 * shares) + 16);
      for (int64_t i = 0; i < n; ++i) {
        if (shares > 1 && share_of[i] != s) continue;
        bool inserted = false;
        const int32_t at = index.FindOrInsert(keys[i], static_cast<int32_t>(voxels.size()), &inserted);
        if (inserted) voxels.push_back({Eigen::Vector3f::Zero(), 0, i});
        voxels[at].sum += points[i];
        ++voxels[at].count;
      }
    }
  }
  size_t total = 0;
  for (const auto& v : share_voxels) total += v.size();
  PointsL out;
  out.reserve(total);
  std::vector<size_t> next(shares, 0);
  for (size_t k = 0; k < total; ++k) {
    int pick = -1;
    for (int s = 0; s < shares; ++s) {
      if (next[s] < share_voxels[s].size() &&
          (pick < 0 || share_voxels[s][next[s]].first < share_voxels[pick][next[pick]].first)) {
        pick = s;
      }
    }
    const Voxel& v = share_voxels[pick][next[pick]++];
    if (v.count >= min_points) out.push_back(v.sum / static_cast<float>(v.count));
  }
  return out;
}

PointsL RemoveIsolatedPoints(const PointsL& points, double voxel_m, int min_neighbours, int threads) {
  if (voxel_m <= 0 || min_neighbours <= 0) return points;
  const float inv = static_cast<float>(1.0 / voxel_m);
  std::vector<VoxelKey> keys;
  keys.reserve(points.size());
  VoxelTable occupied(points.size());
  for (const auto& p : points) {
    keys.push_back(KeyOf(p, inv));
    bool inserted = false;
    ++occupied.FindOrInsert(keys.back(), 0, &inserted);
  }
  // The neighbour counts on every core (the table is only read), then the
  // kept points in their order.
  std::vector<char> keep(points.size());
  const int64_t count = static_cast<int64_t>(points.size());
  const int workers = WorkerThreads(threads);
#pragma omp parallel for schedule(static) num_threads(workers)
  for (int64_t i = 0; i < count; ++i) {
    const VoxelKey& k = keys[i];
    int n = 0;
    for (int dx = -1; dx <= 1 && n < min_neighbours; ++dx)
      for (int dy = -1; dy <= 1 && n < min_neighbours; ++dy)
        for (int dz = -1; dz <= 1 && n < min_neighbours; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          n += occupied.Contains(VoxelKey{k.x + dx, k.y + dy, k.z + dz});
        }
    keep[i] = n >= min_neighbours;
  }
  PointsL out;
  out.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (keep[i]) out.push_back(points[i]);
  }
  return out;
}

PointsL FilterScan(const LidarScan& scan, const ScanFilterOptions& o) {
  PointsL kept;
  kept.reserve(scan.points.size());
  const float r0 = static_cast<float>(o.min_range_m * o.min_range_m);
  const float r1 = static_cast<float>(o.max_range_m * o.max_range_m);
  for (const auto& p : scan.points) {
    const float r2 = p.p_L.squaredNorm();
    if (r2 >= r0 && r2 <= r1) kept.push_back(p.p_L);
  }
  return RemoveIsolatedPoints(VoxelDownsample(kept, o.voxel_m, o.min_points_per_voxel, o.threads), o.voxel_m,
                              o.min_neighbours, o.threads);
}

std::vector<Vec3> ScanPointsL(const LidarScan& scan) {
  std::vector<Vec3> pts;
  pts.reserve(scan.points.size());
  for (const auto& p : scan.points) pts.push_back(p.p_L.cast<double>());
  return pts;
}

}  // namespace lvicalib
