// report.html and report.pdf from a results folder (report/report_data.h):
// the answer, the filter's convergence, the residuals per family, the
// LiDAR-over-image overlays, coverage and excitation, and the inputs. Both
// files carry the same figures, drawn by report/plot.h; the HTML is one
// self-contained file (figures as embedded SVG) that opens offline.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lvicalib/report/report_data.h"

namespace lvicalib::report {

/// A figure as written, with one number computed from the data it draws
/// (for the tests: e.g. the RMS of the plotted corner errors, to compare
/// with results.yaml's residual_rms).
struct FigureSummary {
  std::string id;       ///< the HTML element id, e.g. "residuals-corners"
  std::string title;
  int64_t points = 0;   ///< data points drawn
  std::string check;    ///< what `check_value` is, e.g. "rms_px"
  double check_value = 0;
};

struct ReportSummary {
  std::string html_path, pdf_path;
  int64_t html_bytes = 0, pdf_bytes = 0;
  int pdf_pages = 0;
  std::vector<FigureSummary> figures;
  double wall_s = 0;
};

/// Writes <dir>/report.html and <dir>/report.pdf (each under a temporary
/// name until complete) from `data`.
StatusOr<ReportSummary> WriteReport(const ReportData& data, const std::string& dir);

/// ReadReportData(dir), then WriteReport into the same folder: what
/// `lvicalib report DIR` and the end of `calibrate` run.
StatusOr<ReportSummary> WriteReportForResults(const std::string& dir);

}  // namespace lvicalib::report
