#include "lvicalib/config/target_config.h"

#include <cstdio>

#include "yaml_fields.h"

namespace lvicalib {

std::array<double, 4> BoardTarget::PatternExtent() const {
  if (type == TargetType::kAprilGrid) {
    const double gap = tag_spacing * tag_size_m, pitch = tag_size_m + gap;
    return {-gap, tag_cols * pitch, -gap, tag_rows * pitch};
  }
  return {-col_spacing_m, cols * col_spacing_m, -row_spacing_m, rows * row_spacing_m};
}

std::string BoardTarget::Describe() const {
  char buf[160];
  if (type == TargetType::kAprilGrid) {
    std::snprintf(buf, sizeof(buf), "aprilgrid %dx%d tags of %.4g m, spacing %.3g, code offset %d", tag_cols,
                  tag_rows, tag_size_m, tag_spacing, code_offset);
  } else {
    std::snprintf(buf, sizeof(buf), "checkerboard %dx%d inner corners, %.4g x %.4g m", cols, rows, col_spacing_m,
                  row_spacing_m);
  }
  return buf;
}

namespace {

Status LoadAprilGrid(const internal::YamlField& root, BoardTarget* t) {
  t->type = TargetType::kAprilGrid;
  LVICALIB_RETURN_IF_ERROR(root.GetKey("tagCols", &t->tag_cols));
  LVICALIB_RETURN_IF_ERROR(root.GetKey("tagRows", &t->tag_rows));
  LVICALIB_RETURN_IF_ERROR(root.GetKey("tagSize", &t->tag_size_m));
  LVICALIB_RETURN_IF_ERROR(root.GetKey("tagSpacing", &t->tag_spacing));
  if (root.Has("codeOffset")) LVICALIB_RETURN_IF_ERROR(root.GetKey("codeOffset", &t->code_offset));
  // tag36h11 has 587 codes: the grid's ids, from codeOffset on, must exist.
  constexpr int kTag36h11Codes = 587;
  if (t->tag_cols < 1 || t->tag_rows < 1 || (t->tag_cols < 2 && t->tag_rows < 2)) {
    return root.Child(t->tag_cols < 2 ? "tagCols" : "tagRows")
        ->Error("an AprilGrid needs at least 2 tags, but has " + std::to_string(t->tag_cols) + "x" +
                std::to_string(t->tag_rows));
  }
  if (static_cast<long long>(t->tag_cols) * t->tag_rows > kTag36h11Codes) {
    return root.Child("tagCols")->Error("a grid of " + std::to_string(t->tag_cols) + "x" +
                                        std::to_string(t->tag_rows) + " tags needs more than the " +
                                        std::to_string(kTag36h11Codes) + " codes of tag36h11");
  }
  if (t->code_offset < 0 || t->code_offset + t->tag_cols * t->tag_rows > kTag36h11Codes) {
    return root.Child("codeOffset")
        ->Error("tags " + std::to_string(t->code_offset) + " to " +
                std::to_string(t->code_offset + t->tag_cols * t->tag_rows - 1) + " are not all tag36h11 codes (0 to " +
                std::to_string(kTag36h11Codes - 1) + ")");
  }
  if (!(t->tag_size_m > 0.0)) return root.Child("tagSize")->Error("should be positive, but is " + std::to_string(t->tag_size_m));
  if (t->tag_size_m > 2.0) {
    return root.Child("tagSize")->Error("a tag of " + std::to_string(t->tag_size_m) +
                                        " m is implausible; the unit is metres");
  }
  // Kalibr's own generator accepts spacings in [0, 1]; with 0 the corner
  // squares vanish and neighbouring tags touch.
  if (!(t->tag_spacing > 0.0) || t->tag_spacing > 1.0) {
    return root.Child("tagSpacing")
        ->Error("should be in (0, 1] (the gap between tags over tagSize), but is " + std::to_string(t->tag_spacing));
  }
  t->cols = 2 * t->tag_cols;
  t->rows = 2 * t->tag_rows;
  return Status::Ok();
}

}  // namespace

StatusOr<BoardTarget> LoadTargetConfig(const std::string& path) {
  auto root = internal::YamlField::LoadFile(path);
  if (!root.ok()) return root.status();
  std::string type;
  LVICALIB_RETURN_IF_ERROR(root->GetKey("target_type", &type));
  BoardTarget t;
  t.path = path;
  if (type == "aprilgrid") {
    LVICALIB_RETURN_IF_ERROR(LoadAprilGrid(*root, &t));
    return t;
  }
  if (type == "circlegrid") {
    return root->Child("target_type")
        ->Error("target type 'circlegrid' is not supported: lvicalib needs a checkerboard or an AprilGrid "
                "(target_type: checkerboard or aprilgrid)");
  }
  if (type != "checkerboard") {
    return root->Child("target_type")->Error("unknown target type '" + type + "' (checkerboard or aprilgrid)");
  }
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
