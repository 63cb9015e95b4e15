// The comparison study's report (tools/study.sh --compare): study.html and
// study.pdf from the study's runs.csv, through the report's plotting code
// (report/plot.h). One row per rig, noise draw, mode and estimator, with the
// columns of tools/consistency_row.py and a leading `rig` column (a CSV
// without it is one rig). Per rig it shows, for each mode (joint, the
// individual camera-IMU and LiDAR-IMU, their chain) and estimator (filtered,
// smoothed):
//   - the mean NEES against its two-sided 95 % chi-square band, and the NEES
//     histogram against the chi-square density;
//   - per DoF, the RMS error, the bias (mean error), the RMS reported sigma
//     and the RMS information bound at the truth (results.yaml crlb), and the
//     efficiency RMSE / bound;
//   - the joint T_C_L against the chained one, paired over the draws;
//   - filter against smoother, per DoF (RMSE filtered / smoothed).
#pragma once

#include <string>

#include "lvicalib/status.h"

namespace lvicalib::report {

struct StudyReportFiles {
  std::string html_path, pdf_path;
  int rigs = 0, rows = 0, pdf_pages = 0;
  std::string headline;  ///< the headline table as text (also in the HTML and the PDF)
};

/// Reads `runs_csv` and writes `out_dir`/study.html and study.pdf (each
/// written whole or not at all). A missing column, a malformed number or a
/// CSV without a calibrated draw is an error naming the file, the line and
/// the column.
StatusOr<StudyReportFiles> WriteStudyReport(const std::string& runs_csv, const std::string& out_dir);

}  // namespace lvicalib::report
