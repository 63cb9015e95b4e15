#include "lvicalib/config/target_config.h"

#include "yaml_fields.h"

namespace lvicalib {

StatusOr<CheckerboardTarget> LoadTargetConfig(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  std::string type;
  LVICALIB_RETURN_IF_ERROR(root->GetKey("target_type", &type));
  if (type == "aprilgrid" || type == "circlegrid") {
    // Parse what Kalibr requires, so a broken file is reported as such first.
    if (type == "aprilgrid") {
      int cols = 0, rows = 0;
      double size = 0, spacing = 0;
      LVICALIB_RETURN_IF_ERROR(root->GetKey("tagCols", &cols));
      LVICALIB_RETURN_IF_ERROR(root->GetKey("tagRows", &rows));
      LVICALIB_RETURN_IF_ERROR(root->GetKey("tagSize", &size));
      LVICALIB_RETURN_IF_ERROR(root->GetKey("tagSpacing", &spacing));
    }
    return root->Child("target_type")
        ->Error("target type '" + type +
                "' is not supported yet: lvicalib needs a rectangular checkerboard, whose plane "
                "the LiDAR also sees (target_type: checkerboard)");
  }
  if (type != "checkerboard") {
    return root->Child("target_type")
        ->Error("unknown target type '" + type + "' (checkerboard; aprilgrid not yet)");
  }
  CheckerboardTarget t;
  t.path = path;
  LVICALIB_RETURN_IF_ERROR(root->GetKey("targetCols", &t.cols));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("targetRows", &t.rows));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("colSpacingMeters", &t.col_spacing_m));
  LVICALIB_RETURN_IF_ERROR(root->GetKey("rowSpacingMeters", &t.row_spacing_m));
  if (t.cols < 2 || t.rows < 2) {
    return root->Child(t.cols < 2 ? "targetCols" : "targetRows")
        ->Error("a checkerboard needs at least 2x2 inner corners, but has " +
                std::to_string(t.cols) + "x" + std::to_string(t.rows));
  }
  // No checkerboard in use has more than a few dozen corners a side; 1000
  // keeps cols * rows (and everything sized by it) far from overflow.
  if (t.cols > 1000 || t.rows > 1000) {
    return root->Child(t.cols > 1000 ? "targetCols" : "targetRows")
        ->Error("a checkerboard of " + std::to_string(t.cols) + "x" + std::to_string(t.rows) +
                " inner corners: at most 1000 a side are accepted");
  }
  for (const char* key : {"colSpacingMeters", "rowSpacingMeters"}) {
    double v = 0;
    LVICALIB_RETURN_IF_ERROR(root->GetKey(key, &v));
    if (!(v > 0.0)) {
      return root->Child(key)->Error("should be positive, but is " + std::to_string(v));
    }
    if (v > 1.0) {
      return root->Child(key)->Error("a square of " + std::to_string(v) +
                                     " m is implausible; the unit is metres");
    }
  }
  return t;
}

}  // namespace lvicalib
