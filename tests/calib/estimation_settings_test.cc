// The estimation: block of the rig YAML and its echo in results.yaml: every
// tunable round-trips through the YAML exactly, changes what it names, and a
// wrong key or value is refused naming the file, the key and the line.
#include <cstdio>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "io/test_bags.h"
#include "lvicalib/calib/estimation_settings.h"
#include "lvicalib/config/rig_config.h"

namespace lvicalib {
namespace {

std::string WriteRig(const std::string& name, const std::string& estimation_block) {
  const std::string path = testing::TempDir("estimation_settings") + "/" + name;
  std::ofstream(path) << "gravity_m_s2: 9.81\nestimation:\n" << estimation_block;
  return path;
}

StatusOr<CalibrationOptions> Load(const std::string& path) {
  auto rig = LoadRigConfig(path);
  if (!rig.ok()) return rig.status();
  CalibrationOptions o;
  LVICALIB_RETURN_IF_ERROR(ApplyEstimationSettings(rig->estimation, &o));
  return o;
}

TEST(EstimationSettings, EveryKeyIsUniqueAndHasASection) {
  std::set<std::string> keys;
  const auto values = ListEstimationSettings(CalibrationOptions{});
  EXPECT_GT(values.size(), 60u);
  for (const auto& v : values) {
    EXPECT_TRUE(keys.insert(v.key).second) << "duplicate " << v.key;
    EXPECT_NE(v.key.find('.'), std::string::npos) << v.key;
    EXPECT_FALSE(v.description.empty()) << v.key;
    EXPECT_FALSE(v.value.empty()) << v.key;
  }
}

// The echo, read back as a rig YAML's block, gives the same options: every
// value, changed from its default or not.
TEST(EstimationSettings, TheEchoReproducesTheOptionsExactly) {
  CalibrationOptions changed;
  changed.filter.gate_probability = 0.9999;
  changed.filter.measurement.scan_covariance_scale = 1.0 / 3.0;  // needs 17 digits
  changed.filter.measurement.plane_noise_model = MeasurementModelOptions::PlaneNoiseModel::kCoupled;
  changed.matcher.min_inliers = 57;
  changed.batch_options.scan_pose_reference = ScanPoseReference::kPreviousScan;
  changed.filter.model_odometry_drift = true;
  changed.still.spread_sigmas = 4.5;
  changed.quality.max_whitened_rms = 2.5;
  const auto before = ListEstimationSettings(changed);
  const std::string path = WriteRig("echo.yaml", FormatEstimationSettingsYaml(before, 2));
  auto loaded = Load(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().message();
  const auto after = ListEstimationSettings(*loaded);
  ASSERT_EQ(before.size(), after.size());
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(before[i].key, after[i].key);
    EXPECT_EQ(before[i].value, after[i].value) << before[i].key;
  }
  EXPECT_EQ(loaded->filter.measurement.scan_covariance_scale, 1.0 / 3.0);
  EXPECT_EQ(loaded->filter.gate_probability, 0.9999);
  EXPECT_EQ(loaded->matcher.min_inliers, 57);
  EXPECT_EQ(loaded->batch_options.scan_pose_reference, ScanPoseReference::kPreviousScan);
  EXPECT_TRUE(loaded->filter.model_odometry_drift);
  // Unchanged values keep their defaults.
  EXPECT_EQ(loaded->batch_options.function_tolerance, CalibrationOptions{}.batch_options.function_tolerance);
}

TEST(EstimationSettings, AValueSetsTheFieldItNames) {
  auto o = Load(WriteRig("one.yaml", "  batch:\n    function_tolerance: 1.0e-12\n  filter:\n    initial_accel_bias_mps2: 0.5\n"));
  ASSERT_TRUE(o.ok()) << o.status().message();
  EXPECT_EQ(o->batch_options.function_tolerance, 1e-12);
  EXPECT_EQ(o->filter.initial_accel_bias_mps2, 0.5);
  EXPECT_EQ(o->filter.gate_probability, CalibrationOptions{}.filter.gate_probability);
}

TEST(EstimationSettings, WrongKeysAndValuesAreRefusedWithTheirPlace) {
  struct Case {
    const char* block;
    std::vector<const char*> says;
  };
  const std::vector<Case> cases = {
      {"  filter:\n    gate_probabilty: 0.99\n",
       {"key 'estimation.filter.gate_probabilty' (line 4)", "unknown estimation setting 'filter.gate_probabilty'",
        "known in filter:", "gate_probability"}},
      {"  filtre:\n    gate_probability: 0.99\n", {"unknown estimation setting 'filtre.gate_probability'", "sections:",
                                                    "calibrate, measurement, filter, batch, matcher, still, quality"}},
      {"  filter:\n    gate_probability: 1.5\n", {"(line 4)", "should be above 0 and at most 1, but is 1.5"}},
      {"  filter:\n    gate_probability: high\n", {"should be a number, but is 'high'"}},
      {"  matcher:\n    min_inliers: 30.5\n", {"should be a whole number, but is '30.5'"}},
      {"  filter:\n    model_odometry_drift: yes please\n", {"should be true or false"}},
      {"  batch:\n    scan_pose_reference: last\n", {"should be first or previous, but is 'last'"}},
      {"  filter:\n    initial_position_m: -1\n", {"should be above 0, but is -1"}},
      {"  filter:\n    initial_position_m: [1, 2]\n", {"key 'estimation.filter.initial_position_m'", "should be a number"}},
      {"  gate_probability: 0.99\n", {"unknown estimation setting 'gate_probability'", "sections:"}},
      {"  - 1\n", {"key 'estimation'", "should be a map"}},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = WriteRig("bad" + std::to_string(i++) + ".yaml", c.block);
    auto o = Load(path);
    ASSERT_FALSE(o.ok()) << c.block;
    const std::string& m = o.status().message();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    for (const char* s : c.says) EXPECT_NE(m.find(s), std::string::npos) << "'" << s << "' not in: " << m;
  }
}

}  // namespace
}  // namespace lvicalib
