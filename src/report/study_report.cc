#include "lvicalib/report/study_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "lvicalib/output_files.h"
#include "lvicalib/report/plot.h"
#include "text_escape.h"

namespace lvicalib::report {
namespace {

constexpr int kDof = 14;
const char* const kDofNames[kDof] = {"I_C_rx", "I_C_ry", "I_C_rz", "I_C_x", "I_C_y", "I_C_z", "I_L_rx",
                                     "I_L_ry", "I_L_rz", "I_L_x", "I_L_y", "I_L_z", "dt_I_C", "dt_I_L"};
const char* const kModes[] = {"joint", "camera_imu", "lidar_imu", "chain"};
const char* const kEstimators[] = {"filtered", "smoothed"};
constexpr double kZ975 = 1.959963984540054;

// A DoF's display unit: degrees, millimetres or milliseconds.
double DisplayScale(int i) {
  const int j = i % 6;
  if (i >= 12) return 1e3;
  return j < 3 ? 180.0 / M_PI : 1e3;
}

struct Run {
  std::string rig, seed, outcome, mode, estimator;
  double nees = NAN, dof = NAN;
  double err_C_L_deg = NAN, err_C_L_mm = NAN;
  std::array<double, kDof> z, e, b;
  Run() {
    z.fill(NAN);
    e.fill(NAN);
    b.fill(NAN);
  }
};

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

StatusOr<std::vector<Run>> ReadRuns(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::Error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) return Status::Error(path + ": empty file, expected the header of runs.csv");
  const std::vector<std::string> header = SplitCsvLine(line);
  std::map<std::string, size_t> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  std::vector<std::string> needed = {"seed", "outcome", "mode", "estimator", "nees", "dof", "err_C_L_deg", "err_C_L_mm"};
  for (const char* d : kDofNames) {
    for (const char* p : {"z_", "e_", "b_"}) needed.push_back(std::string(p) + d);
  }
  for (const auto& n : needed) {
    if (!col.count(n)) return Status::Error(path + " line 1: no column '" + n + "' (tools/consistency_row.py's header)");
  }
  const bool has_rig = col.count("rig") > 0;
  std::vector<Run> runs;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitCsvLine(line);
    const std::string where = path + " line " + std::to_string(line_no);
    if (f.size() != header.size()) {
      return Status::Error(where + ": " + std::to_string(f.size()) + " fields, the header has " +
                           std::to_string(header.size()));
    }
    auto number = [&](const std::string& name, double* v) -> Status {
      const std::string& t = f[col[name]];
      if (t.empty()) return Status::Ok();  // not estimated, or not calibrated
      char* end = nullptr;
      const double x = std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0') {
        return Status::Error(where + ", column " + name + ": '" + t + "' is not a number");
      }
      *v = x;
      return Status::Ok();
    };
    Run r;
    r.rig = has_rig ? f[col["rig"]] : "all";
    r.seed = f[col["seed"]];
    r.outcome = f[col["outcome"]];
    r.mode = f[col["mode"]];
    r.estimator = f[col["estimator"]];
    LVICALIB_RETURN_IF_ERROR(number("nees", &r.nees));
    LVICALIB_RETURN_IF_ERROR(number("dof", &r.dof));
    LVICALIB_RETURN_IF_ERROR(number("err_C_L_deg", &r.err_C_L_deg));
    LVICALIB_RETURN_IF_ERROR(number("err_C_L_mm", &r.err_C_L_mm));
    for (int i = 0; i < kDof; ++i) {
      LVICALIB_RETURN_IF_ERROR(number(std::string("z_") + kDofNames[i], &r.z[i]));
      LVICALIB_RETURN_IF_ERROR(number(std::string("e_") + kDofNames[i], &r.e[i]));
      LVICALIB_RETURN_IF_ERROR(number(std::string("b_") + kDofNames[i], &r.b[i]));
    }
    runs.push_back(r);
  }
  return runs;
}

// Wilson-Hilferty: the chi-square(k) quantile at the normal quantile z.
double Chi2Quantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}
double Chi2Density(double x, double k) {
  if (x <= 0) return 0;
  return std::exp((k / 2 - 1) * std::log(x) - x / 2 - (k / 2) * std::log(2.0) - std::lgamma(k / 2));
}

// One (rig, mode, estimator)'s statistics.
struct Cell {
  std::vector<const Run*> runs;  ///< those with a NEES (or, for the chain, a T_C_L error)
  int k = 0;
  double mean_nees = NAN, lo = NAN, hi = NAN;
  std::string verdict;
  std::array<double, kDof> rmse, bias, rms_sigma, rms_bound, efficiency;
  std::array<double, kDof> spread_efficiency;  ///< SD over the draws / RMS bound (the shared bias left out)
  std::array<int, kDof> n;
};

Cell Summarise(const std::vector<const Run*>& sel) {
  Cell c;
  c.runs = sel;
  c.rmse.fill(NAN);
  c.bias.fill(NAN);
  c.rms_sigma.fill(NAN);
  c.rms_bound.fill(NAN);
  c.efficiency.fill(NAN);
  c.spread_efficiency.fill(NAN);
  c.n.fill(0);
  std::vector<double> nees;
  for (const Run* r : sel) {
    if (std::isfinite(r->nees) && std::isfinite(r->dof)) {
      nees.push_back(r->nees);
      c.k = static_cast<int>(r->dof);
    }
  }
  if (!nees.empty() && c.k > 0) {
    const double N = static_cast<double>(nees.size());
    double sum = 0;
    for (double v : nees) sum += v;
    c.mean_nees = sum / N;
    c.lo = Chi2Quantile(N * c.k, -kZ975) / N;
    c.hi = Chi2Quantile(N * c.k, kZ975) / N;
    c.verdict = c.mean_nees < c.lo ? "conservative" : c.mean_nees > c.hi ? "overconfident" : "consistent";
  }
  for (int i = 0; i < kDof; ++i) {
    double se = 0, s = 0, ss = 0, sb = 0;
    int n = 0, ns = 0, nb = 0;
    for (const Run* r : sel) {
      if (!std::isfinite(r->e[i])) continue;
      se += r->e[i] * r->e[i];
      s += r->e[i];
      ++n;
      if (std::isfinite(r->z[i]) && r->z[i] != 0) {
        ss += std::pow(r->e[i] / r->z[i], 2);
        ++ns;
      }
      if (std::isfinite(r->b[i]) && r->b[i] > 0) {
        sb += r->b[i] * r->b[i];
        ++nb;
      }
    }
    c.n[i] = n;
    if (n == 0) continue;
    c.rmse[i] = std::sqrt(se / n);
    c.bias[i] = s / n;
    if (ns > 0) c.rms_sigma[i] = std::sqrt(ss / ns);
    if (nb > 0) c.rms_bound[i] = std::sqrt(sb / nb);
    if (nb >= 2 && nb == n) {
      c.efficiency[i] = c.rmse[i] / c.rms_bound[i];
      const double var = (se - n * c.bias[i] * c.bias[i]) / (n - 1);
      c.spread_efficiency[i] = std::sqrt(std::max(0.0, var)) / c.rms_bound[i];
    }
  }
  return c;
}

struct Paired {
  int n = 0;
  double mean_joint = NAN, mean_chain = NAN, t = NAN;
  int joint_better = 0;
  std::vector<double> joint, chain;
};
Paired PairedTest(const std::vector<double>& joint, const std::vector<double>& chain) {
  Paired p;
  p.joint = joint;
  p.chain = chain;
  p.n = static_cast<int>(joint.size());
  if (p.n < 2) return p;
  double mj = 0, mc = 0, md = 0;
  for (int i = 0; i < p.n; ++i) {
    mj += joint[i] / p.n;
    mc += chain[i] / p.n;
    md += (joint[i] - chain[i]) / p.n;
    if (joint[i] < chain[i]) ++p.joint_better;
  }
  double var = 0;
  for (int i = 0; i < p.n; ++i) var += std::pow(joint[i] - chain[i] - md, 2) / (p.n - 1);
  p.mean_joint = mj;
  p.mean_chain = mc;
  p.t = var > 0 ? md / std::sqrt(var / p.n) : INFINITY;
  return p;
}

std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  return buf;
}

std::string Cell7(double v, const char* fmt = "%7.3g") {
  return std::isfinite(v) ? Format(fmt, v) : std::string("      -");
}

struct RigStudy {
  std::string rig;
  std::map<std::pair<std::string, std::string>, Cell> cells;  // (mode, estimator)
  std::map<std::string, std::pair<Paired, Paired>> c_l;       // estimator -> (deg, mm)
  int draws = 0, calibrated = 0;
};

RigStudy StudyOf(const std::string& rig, const std::vector<Run>& runs) {
  RigStudy s;
  s.rig = rig;
  std::map<std::string, bool> seeds;
  for (const Run& r : runs) {
    if (r.rig != rig) continue;
    const bool ok = r.outcome == "ok" || r.outcome == "suspect";
    seeds[r.seed] = seeds[r.seed] || ok;
  }
  s.draws = static_cast<int>(seeds.size());
  for (const auto& [seed, ok] : seeds) s.calibrated += ok ? 1 : 0;
  for (const char* m : kModes) {
    for (const char* e : kEstimators) {
      std::vector<const Run*> sel;
      for (const Run& r : runs) {
        if (r.rig == rig && r.mode == m && r.estimator == e && (r.outcome == "ok" || r.outcome == "suspect")) {
          sel.push_back(&r);
        }
      }
      if (!sel.empty()) s.cells[{m, e}] = Summarise(sel);
    }
  }
  for (const char* e : kEstimators) {
    std::vector<double> jd, cd, jm, cm;
    for (const Run& j : runs) {
      if (j.rig != rig || j.mode != std::string("joint") || j.estimator != e || !std::isfinite(j.err_C_L_deg)) continue;
      for (const Run& c : runs) {
        if (c.rig == rig && c.seed == j.seed && c.mode == std::string("chain") && c.estimator == e &&
            std::isfinite(c.err_C_L_deg) && std::isfinite(j.err_C_L_mm) && std::isfinite(c.err_C_L_mm)) {
          jd.push_back(j.err_C_L_deg);
          cd.push_back(c.err_C_L_deg);
          jm.push_back(j.err_C_L_mm);
          cm.push_back(c.err_C_L_mm);
        }
      }
    }
    if (jd.size() >= 2) s.c_l[e] = {PairedTest(jd, cd), PairedTest(jm, cm)};
  }
  return s;
}

// The headline: per rig, mode and estimator, the mean NEES and its band,
// and the efficiency's worst DoF.
std::vector<std::string> HeadlineLines(const std::vector<RigStudy>& studies) {
  std::vector<std::string> out;
  out.push_back(Format("%-14s %-10s %-9s %3s %4s %9s %15s %-13s %10s %-8s", "rig", "mode", "estimator", "N", "dof",
                       "mean NEES", "95 % band", "verdict", "worst eff.", "(DoF)"));
  for (const RigStudy& s : studies) {
    for (const auto& [key, c] : s.cells) {
      if (key.first == "chain") continue;
      int worst = -1;
      for (int i = 0; i < kDof; ++i) {
        if (std::isfinite(c.efficiency[i]) && (worst < 0 || c.efficiency[i] > c.efficiency[worst])) worst = i;
      }
      out.push_back(Format("%-14s %-10s %-9s %3zu %4d %9.2f %7.2f-%-7.2f %-13s %10s %-8s", s.rig.c_str(),
                           key.first.c_str(), key.second.c_str(), c.runs.size(), c.k, c.mean_nees, c.lo, c.hi,
                           c.verdict.c_str(), worst >= 0 ? Format("%.2f", c.efficiency[worst]).c_str() : "-",
                           worst >= 0 ? kDofNames[worst] : ""));
    }
    for (const auto& [est, p] : s.c_l) {
      out.push_back(Format("%-14s T_C_L %s, joint vs chain over %d draws: %.4f vs %.4f deg (t = %.2f, joint "
                           "better in %d), %.3f vs %.3f mm (t = %.2f, joint better in %d)",
                           s.rig.c_str(), est.c_str(), p.first.n, p.first.mean_joint, p.first.mean_chain, p.first.t,
                           p.first.joint_better, p.second.mean_joint, p.second.mean_chain, p.second.t,
                           p.second.joint_better));
    }
  }
  return out;
}

std::vector<std::string> DetailLines(const RigStudy& s) {
  std::vector<std::string> out;
  out.push_back(Format("%d noise draws, %d calibrated. Units: deg, mm, ms.", s.draws, s.calibrated));
  std::string head = Format("%-10s %-9s %-10s", "mode", "estimator", "");
  for (const char* d : kDofNames) head += Format(" %7s", d);
  for (const auto& [key, c] : s.cells) {
    out.push_back("");
    out.push_back(head);
    const struct {
      const char* name;
      const std::array<double, kDof>* v;
      bool scaled;
    } rows[] = {{"RMSE", &c.rmse, true},       {"bias", &c.bias, true},       {"RMS sigma", &c.rms_sigma, true},
                {"RMS bound", &c.rms_bound, true}, {"RMSE/bound", &c.efficiency, false},
                {"SD/bound", &c.spread_efficiency, false}};
    for (const auto& row : rows) {
      std::string line = Format("%-10s %-9s %-10s", key.first.c_str(), key.second.c_str(), row.name);
      for (int i = 0; i < kDof; ++i) line += " " + Cell7((*row.v)[i] * (row.scaled ? DisplayScale(i) : 1.0));
      out.push_back(line);
    }
    if (std::isfinite(c.mean_nees)) {
      out.push_back(Format("  mean NEES %.2f over %zu draws (dof %d; 95 %% band %.2f-%.2f): %s", c.mean_nees,
                           c.runs.size(), c.k, c.lo, c.hi, c.verdict.c_str()));
    }
  }
  // Filter against smoother.
  out.push_back("");
  std::string fs = Format("%-20s", "RMSE filt/smooth");
  for (const char* d : kDofNames) fs += Format(" %7s", d);
  out.push_back(fs);
  for (const char* m : kModes) {
    auto f = s.cells.find({m, "filtered"}), sm = s.cells.find({m, "smoothed"});
    if (f == s.cells.end() || sm == s.cells.end()) continue;
    std::string line = Format("%-20s", m);
    for (int i = 0; i < kDof; ++i) line += " " + Cell7(f->second.rmse[i] / sm->second.rmse[i], "%7.2f");
    out.push_back(line);
  }
  return out;
}

Axes NeesAxes(const Cell& c, const std::string& title) {
  Axes a;
  a.title = title;
  a.x_label = "NEES";
  a.y_label = "draws";
  std::vector<double> v;
  for (const Run* r : c.runs) {
    if (std::isfinite(r->nees)) v.push_back(r->nees);
  }
  const double k = c.k > 0 ? c.k : 1;
  double top = 3 * k;
  for (double x : v) top = std::max(top, x);
  const int bins = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(v.size()))) + 3, 5, 30);
  const double w = top / bins;
  Series bars;
  bars.style = Series::Style::kBars;
  bars.label = "runs";
  for (int i = 0; i <= bins; ++i) bars.x.push_back(i * w);
  bars.y.assign(bins, 0.0);
  for (double x : v) bars.y[std::min(bins - 1, static_cast<int>(x / w))] += 1;
  a.series.push_back(bars);
  Series pdf;
  pdf.label = "chi-square(" + std::to_string(c.k) + ")";
  pdf.color = SeriesColor(1);
  pdf.line_width_pt = 1.5;
  for (int i = 0; i <= 200; ++i) {
    const double x = top * i / 200.0;
    pdf.x.push_back(x);
    pdf.y.push_back(v.size() * w * Chi2Density(x, k));
  }
  a.series.push_back(pdf);
  a.notes.push_back(Format("mean %.2f, band %.2f-%.2f", c.mean_nees, c.lo, c.hi));
  return a;
}

std::vector<Figure> FiguresOf(const RigStudy& s) {
  std::vector<Figure> figs;
  {
    Figure f;
    f.title = s.rig + ": NEES against the chi-square density";
    f.columns = 2;
    for (const char* m : {"joint", "camera_imu", "lidar_imu"}) {
      for (const char* e : kEstimators) {
        auto it = s.cells.find({m, e});
        if (it != s.cells.end() && std::isfinite(it->second.mean_nees)) {
          f.axes.push_back(NeesAxes(it->second, std::string(m) + " " + e));
        }
      }
    }
    if (!f.axes.empty()) figs.push_back(f);
  }
  {
    Figure f;
    f.title = s.rig + ": smoothed error per DoF: RMSE, |bias|, reported sigma and the bound (RMS over draws)";
    f.columns = 3;
    const struct {
      const char* title;
      int first[2];
      int count;
    } groups[] = {{"rotation (deg)", {0, 6}, 3}, {"translation (mm)", {3, 9}, 3}, {"clock offset (ms)", {12, 13}, 1}};
    for (const char* m : {"joint", "camera_imu", "lidar_imu"}) {
      auto it = s.cells.find({m, "smoothed"});
      if (it == s.cells.end()) continue;
      const Cell& c = it->second;
      for (const auto& g : groups) {
        Axes a;
        a.title = std::string(m) + ": " + g.title;
        a.x_label = "DoF (T_I_C x y z, then T_I_L)";
        const struct {
          const std::array<double, kDof>* v;
          const char* label;
          bool points, dashed, absolute;
        } rows[] = {{&c.rmse, "RMSE", true, false, false},
                    {&c.bias, "|bias|", true, false, true},
                    {&c.rms_sigma, "sigma", false, true, false},
                    {&c.rms_bound, "bound", false, false, false}};
        int colour = 0;
        for (const auto& row : rows) {
          Series sr;
          sr.style = row.points ? Series::Style::kPoints : Series::Style::kLine;
          sr.point_radius_pt = 2.5;
          sr.dashed = row.dashed;
          sr.label = row.label;
          sr.color = SeriesColor(colour++);
          int x = 0;
          for (int b = 0; b < 2; ++b) {
            for (int j = 0; j < g.count; ++j, ++x) {
              const int i = g.first[b] + j;
              const double v = (*row.v)[i] * DisplayScale(i);
              sr.x.push_back(x);
              sr.y.push_back(std::isfinite(v) ? (row.absolute ? std::abs(v) : v) : NAN);
            }
          }
          a.series.push_back(sr);
        }
        a.x_range = std::make_pair(-0.5, 2 * g.count - 0.5);
        f.axes.push_back(a);
      }
    }
    if (!f.axes.empty()) figs.push_back(f);
  }
  if (!s.c_l.empty()) {
    Figure f;
    f.title = s.rig + ": T_C_L error, joint against the chain of the individual modes (one point a draw)";
    f.columns = 2;
    for (int unit = 0; unit < 2; ++unit) {
      Axes a;
      a.title = unit == 0 ? "rotation (deg)" : "translation (mm)";
      a.x_label = "chain";
      a.y_label = "joint";
      double top = 0;
      int colour = 0;
      for (const auto& [est, p] : s.c_l) {
        const Paired& q = unit == 0 ? p.first : p.second;
        Series pts;
        pts.style = Series::Style::kPoints;
        pts.point_radius_pt = 2.5;
        pts.label = est;
        pts.color = SeriesColor(colour++);
        pts.x = q.chain;
        pts.y = q.joint;
        for (double v : q.chain) top = std::max(top, v);
        for (double v : q.joint) top = std::max(top, v);
        a.series.push_back(pts);
        a.notes.push_back(Format("%s: joint better in %d of %d, paired t = %.2f", est.c_str(), q.joint_better, q.n, q.t));
      }
      Series diag;
      diag.x = {0, top};
      diag.y = {0, top};
      diag.dashed = true;
      diag.color = Color{0.4, 0.4, 0.4, 1};
      diag.label = "equal";
      a.series.push_back(diag);
      f.axes.push_back(a);
    }
    figs.push_back(f);
  }
  {
    Figure f;
    f.title = s.rig + ": what the smoother buys: RMSE filtered / RMSE smoothed per DoF";
    f.columns = 1;
    Axes a;
    a.x_label = "DoF: T_I_C rx ry rz x y z, T_I_L rx ry rz x y z, dt_I_C, dt_I_L";
    a.y_label = "ratio";
    int colour = 0;
    for (const char* m : kModes) {
      auto fi = s.cells.find({m, "filtered"}), sm = s.cells.find({m, "smoothed"});
      if (fi == s.cells.end() || sm == s.cells.end()) continue;
      Series sr;
      sr.style = Series::Style::kPoints;
      sr.point_radius_pt = 2.5;
      sr.label = m;
      sr.color = SeriesColor(colour++);
      for (int i = 0; i < kDof; ++i) {
        sr.x.push_back(i);
        sr.y.push_back(fi->second.rmse[i] / sm->second.rmse[i]);
      }
      a.series.push_back(sr);
    }
    Series one;
    one.style = Series::Style::kHLine;
    one.y = {1.0};
    one.dashed = true;
    one.color = Color{0.4, 0.4, 0.4, 1};
    a.series.push_back(one);
    a.x_range = std::make_pair(-0.5, kDof - 0.5);
    f.axes.push_back(a);
    figs.push_back(f);
  }
  return figs;
}

std::string Pre(const std::vector<std::string>& lines) {
  std::string out = "<pre>";
  for (const auto& l : lines) out += internal::XmlEscape(l) + "\n";
  return out + "</pre>\n";
}

}  // namespace

StatusOr<StudyReportFiles> WriteStudyReport(const std::string& runs_csv, const std::string& out_dir) {
  auto runs = ReadRuns(runs_csv);
  if (!runs.ok()) return runs.status();
  std::vector<std::string> rigs;
  for (const Run& r : *runs) {
    if (std::find(rigs.begin(), rigs.end(), r.rig) == rigs.end()) rigs.push_back(r.rig);
  }
  std::vector<RigStudy> studies;
  for (const auto& rig : rigs) {
    studies.push_back(StudyOf(rig, *runs));
    if (studies.back().cells.empty()) studies.pop_back();
  }
  if (studies.empty()) {
    return Status::Error(runs_csv + ": no calibrated draw (every row's outcome is neither ok nor suspect)");
  }
  StudyReportFiles files;
  files.rigs = static_cast<int>(studies.size());
  files.rows = static_cast<int>(runs->size());
  const std::vector<std::string> headline = HeadlineLines(studies);
  for (const auto& l : headline) files.headline += l + "\n";

  auto pdf = PdfDocument::Create(out_dir + "/study.pdf");
  if (!pdf.ok()) return pdf.status();
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>lvicalib comparison study</title>\n"
       << "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}pre{font-size:11px;overflow-x:auto}"
       << "</style></head><body>\n<h1>lvicalib comparison study</h1>\n"
       << "<p>From " << internal::XmlEscape(runs_csv) << ": " << files.rows << " rows, " << files.rigs
       << " rigs. NEES: the error against the truth in the reported covariance (its DoF on average when the "
       << "covariance is right); the band is the two-sided 95 % band of the mean. The bound: the information "
       << "bound at the truth (results.yaml crlb); RMSE/bound is the efficiency (1: at the bound).</p>\n"
       << "<h2>Headline</h2>\n"
       << Pre(headline);
  pdf->AddTextPage("lvicalib comparison study: headline", headline);
  for (const RigStudy& s : studies) {
    const std::vector<std::string> detail = DetailLines(s);
    html << "<h2>" << internal::XmlEscape(s.rig) << "</h2>\n" << Pre(detail);
    pdf->AddTextPage(s.rig, detail);
    for (const Figure& f : FiguresOf(s)) {
      auto svg = RenderSvg(f);
      if (!svg.ok()) return svg.status();
      html << "<div>" << *svg << "</div>\n";
      pdf->AddFigurePage(f);
    }
  }
  html << "</body></html>\n";
  files.pdf_pages = pdf->pages();
  auto bytes = pdf->Finish();
  if (!bytes.ok()) return bytes.status();
  files.html_path = out_dir + "/study.html";
  files.pdf_path = out_dir + "/study.pdf";
  LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(files.html_path, html.str()));
  LVICALIB_RETURN_IF_ERROR(WriteFileAtomically(files.pdf_path, *bytes));
  return files;
}

}  // namespace lvicalib::report
