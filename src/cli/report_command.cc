// lvicalib report RESULTS_DIR: redraws report.html and report.pdf from a
// finished calibrate's folder (results.yaml, filter_history.csv,
// report_data/) without recomputing anything.
#include <cstdio>

#include <gflags/gflags.h>

#include "commands.h"
#include "common_flags.h"
#include "lvicalib/report/report_writer.h"

DEFINE_string(results, "", "The --out folder of a finished 'lvicalib calibrate' (also accepted as the argument).");

namespace lvicalib::cli {

int RunReport() {
  if (FLAGS_results.empty()) {
    return Fail(Status::Error("lvicalib report: give the results folder: lvicalib report RESULTS_DIR"));
  }
  auto written = report::WriteReportForResults(FLAGS_results);
  if (!written.ok()) return Fail(written.status());
  std::printf("Wrote %s (%.1f MB) and %s (%d pages, %.1f MB) in %.1f s\n", written->html_path.c_str(),
              written->html_bytes / 1e6, written->pdf_path.c_str(), written->pdf_pages, written->pdf_bytes / 1e6,
              written->wall_s);
  return 0;
}

}  // namespace lvicalib::cli
