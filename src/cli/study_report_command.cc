// lvicalib study-report RUNS_CSV: study.html and study.pdf of a comparison
// study (tools/study.sh --compare writes its runs.csv), through the
// report's plotting code (report/study_report.h).
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <gflags/gflags.h>

#include "commands.h"
#include "common_flags.h"
#include "lvicalib/report/study_report.h"

DECLARE_bool(quiet);

DEFINE_string(runs, "", "The study's runs.csv (tools/study.sh --compare; also accepted as the argument).");

namespace lvicalib::cli {

int RunStudyReport() {
  if (FLAGS_runs.empty()) {
    return Fail(Status::Error("lvicalib study-report: give the study's runs.csv: lvicalib study-report RUNS_CSV"));
  }
  std::string out = FLAGS_out;
  if (out.empty()) {
    const size_t slash = FLAGS_runs.find_last_of('/');
    out = slash == std::string::npos ? "." : FLAGS_runs.substr(0, slash);
  }
  if (::mkdir(out.c_str(), 0755) != 0 && errno != EEXIST) {
    return Fail(Status::Error(out + ": cannot create the folder: " + std::strerror(errno)));
  }
  auto written = report::WriteStudyReport(FLAGS_runs, out);
  if (!written.ok()) return Fail(written.status());
  if (!FLAGS_quiet) std::printf("%s", written->headline.c_str());
  std::printf("Wrote %s and %s (%d pages): %d rows, %d rigs\n", written->html_path.c_str(),
              written->pdf_path.c_str(), written->pdf_pages, written->rows, written->rigs);
  return 0;
}

}  // namespace lvicalib::cli
