#!/usr/bin/python3
"""Summary of tools/consistency.sh's runs.csv (tools/consistency_row.py).

For each mode (joint, camera_imu, lidar_imu) and estimator (filtered,
smoothed) over the noise draws that calibrated:
- the mean NEES against its two-sided 95 % band: N times the mean of N
  independent chi-square(k) draws is chi-square(N k), so the band is that
  distribution's 2.5 and 97.5 % quantiles over N (Wilson-Hilferty's
  approximation, within 0.1 % of the exact quantiles for N k >= 30);
- per DoF, the RMS of the error in its sigmas (1 when the sigma is right) and
  the draws outside 3 sigma, against the count a consistent estimator
  exceeds with 1 % probability (binomial, p = 0.27 %);
the efficiency per DoF: the RMS error over the draws against the RMS of the
information bound at the truth (results.yaml crlb: the Cramer-Rao bound of
the observations with their noise measured at the truth), 1 at the bound;
and the joint T_C_L against the chain of the individual ones, paired over the
draws (the paper's claim that joint estimation helps camera-LiDAR).
With --check the exit code is 1 when a checked mean NEES misses its band
(CHECKS below): the camera-IMU solutions, whose noise is the corners' alone,
on both sides; every solution with the LiDAR above it only, since their
scan-pose model is conservative by design (FilterRunOptions:: and
BatchOptions::scan_covariance_scale: 10 and floors; the measured reason is
there). An estimator that turns overconfident fails either way.
Usage: consistency_summary.py runs.csv [--check]
"""
import csv
import math
import sys

DOF = ["I_C_rx", "I_C_ry", "I_C_rz", "I_C_x", "I_C_y", "I_C_z",
       "I_L_rx", "I_L_ry", "I_L_rz", "I_L_x", "I_L_y", "I_L_z", "dt_I_C", "dt_I_L"]
Z_975, Z_025 = 1.959963984540054, -1.959963984540054
# (mode, estimator) -> which side of the band --check holds it to.
CHECKS = {("camera_imu", "filtered"): "both", ("camera_imu", "smoothed"): "both",
          ("joint", "filtered"): "upper", ("joint", "smoothed"): "upper",
          ("lidar_imu", "filtered"): "upper", ("lidar_imu", "smoothed"): "upper"}


def chi2_quantile(k, z):
    """Wilson-Hilferty: the chi-square(k) quantile at the normal quantile z."""
    a = 2.0 / (9.0 * k)
    return k * (1 - a + z * math.sqrt(a)) ** 3


def binomial_upper(n, p, alpha):
    """The smallest m with P(X > m) <= alpha for X ~ Binomial(n, p)."""
    cdf, m = 0.0, 0
    while True:
        cdf += math.comb(n, m) * p ** m * (1 - p) ** (n - m)
        if 1 - cdf <= alpha or m >= n:
            return m
        m += 1


def f(row, key):
    try:
        return float(row[key])
    except (KeyError, ValueError):
        return None


def main():
    args = [a for a in sys.argv[1:] if a != "--check"]
    check = "--check" in sys.argv[1:]
    rows = list(csv.DictReader(open(args[0])))
    seeds = sorted({r["seed"] for r in rows}, key=lambda s: int(s))
    failed = [r for r in rows if r["outcome"] not in ("ok", "suspect")]
    suspect = sorted({r["seed"] for r in rows if r["outcome"] == "suspect"}, key=int)
    print("consistency: %d noise draws, %d not calibrated, %d suspect%s" %
          (len(seeds), len(failed), len(suspect), (" (seeds " + " ".join(suspect) + ")") if suspect else ""))
    for r in failed:
        print("  seed %s %s: %s" % (r["seed"], r["outcome"], r["reason"]))
    outside_band = []
    print("\n%-10s %-9s %3s %4s %9s %17s %9s %17s  %s" %
          ("mode", "estimator", "N", "dof", "mean NEES", "95 % band", "extr NEES", "95 % band", "verdict"))
    per_dof = []
    for mode in ("joint", "camera_imu", "lidar_imu"):
        for est in ("filtered", "smoothed"):
            sel = [r for r in rows if r["mode"] == mode and r["estimator"] == est and f(r, "nees") is not None]
            if not sel:
                continue
            n = len(sel)
            k, ke = int(f(sel[0], "dof")), int(f(sel[0], "dof_extrinsics"))
            mean = sum(f(r, "nees") for r in sel) / n
            mean_e = sum(f(r, "nees_extrinsics") for r in sel) / n
            lo, hi = chi2_quantile(n * k, Z_025) / n, chi2_quantile(n * k, Z_975) / n
            loe, hie = chi2_quantile(n * ke, Z_025) / n, chi2_quantile(n * ke, Z_975) / n
            verdict = "consistent" if lo <= mean <= hi else ("conservative" if mean < lo else "overconfident")
            side = CHECKS.get((mode, est))
            if (side == "both" and verdict != "consistent") or (side == "upper" and mean > hi):
                outside_band.append("%s %s (%.2f, band %.2f-%.2f)" % (mode, est, mean, lo, hi))
            verdict += {"both": " (checked)", "upper": " (checked: not above)"}.get(side, "")
            print("%-10s %-9s %3d %4d %9.2f %8.2f-%-8.2f %9.2f %8.2f-%-8.2f  %s" %
                  (mode, est, n, k, mean, lo, hi, mean_e, loe, hie, verdict))
            allowed = binomial_upper(n, 0.0027, 0.01)
            for d in DOF:
                z = [f(r, "z_" + d) for r in sel if f(r, "z_" + d) is not None]
                if z:
                    rms = math.sqrt(sum(x * x for x in z) / len(z))
                    out = sum(1 for x in z if abs(x) > 3)
                    per_dof.append((mode, est, d, len(z), rms, out, allowed))
    print("\nper DoF: RMS of error/sigma (1: right; below: sigma too large) and draws outside 3 sigma")
    print("%-10s %-9s " % ("mode", "estimator") + " ".join("%7s" % d.replace("I_", "") for d in DOF))
    keys = sorted({(m, e) for m, e, *_ in per_dof}, key=lambda x: (["joint", "camera_imu", "lidar_imu"].index(x[0]), x[1]))
    for m, e in keys:
        cells = {d: (rms, out, allowed) for mm, ee, d, _, rms, out, allowed in per_dof if (mm, ee) == (m, e)}
        line = "%-10s %-9s " % (m, e)
        for d in DOF:
            if d in cells:
                rms, out, allowed = cells[d]
                line += "%5.2f%s%s" % (rms, "/" + str(out) if out else "  ", "!" if out > allowed else " ")
            else:
                line += "%7s " % "-"
        print(line)
    print("  (/M: M draws outside 3 sigma; !: more than a consistent estimator exceeds with 1 % probability)")
    # Efficiency: RMSE over the draws / RMS bound sigma, per DoF.
    eff = []
    for m, e in keys:
        sel = [r for r in rows if r["mode"] == m and r["estimator"] == e]
        cells = {}
        for d in DOF:
            pairs = [(f(r, "e_" + d), f(r, "b_" + d)) for r in sel]
            pairs = [(x, b) for x, b in pairs if x is not None and b is not None]
            if len(pairs) >= 2:
                rmse = math.sqrt(sum(x * x for x, _ in pairs) / len(pairs))
                rmsb = math.sqrt(sum(b * b for _, b in pairs) / len(pairs))
                mean = sum(x for x, _ in pairs) / len(pairs)
                sd = math.sqrt(sum((x - mean) ** 2 for x, _ in pairs) / (len(pairs) - 1))
                cells[d] = (rmse / rmsb, len(pairs), sd / rmsb)
        if cells:
            eff.append((m, e, cells))
    if eff:
        n_eff = min(c[1] for _, _, cells in eff for c in cells.values())
        # A ratio of RMS over N draws: its relative 1-sigma is about 1/sqrt(2N).
        print("\nefficiency per DoF: RMS error / RMS information bound at the truth (1: at the bound; "
              "+-%.2f from %d draws)" % (1 / math.sqrt(2 * n_eff), n_eff))
        print("%-10s %-9s " % ("mode", "estimator") + " ".join("%7s" % d.replace("I_", "") for d in DOF))
        for m, e, cells in eff:
            print("%-10s %-9s " % (m, e) + " ".join("%7.2f" % cells[d][0] if d in cells else "%7s" % "-" for d in DOF))
        print("the same with the spread alone (SD over the draws / RMS bound): what remains of the RMSE without the\n"
              "bias that every draw shares (same rig, motion and scene: the front end's systematic error)")
        for m, e, cells in eff:
            print("%-10s %-9s " % (m, e) + " ".join("%7.2f" % cells[d][2] if d in cells else "%7s" % "-" for d in DOF))
    # The joint T_C_L against the individual chain, paired per draw.
    for est in ("filtered", "smoothed"):
        pairs = []
        for s in seeds:
            j = [r for r in rows if r["seed"] == s and r["mode"] == "joint" and r["estimator"] == est]
            c = [r for r in rows if r["seed"] == s and r["mode"] == "chain" and r["estimator"] == est]
            if j and c and f(j[0], "err_C_L_deg") is not None and f(c[0], "err_C_L_deg") is not None:
                pairs.append((j[0], c[0]))
        if len(pairs) < 2:
            continue
        print("\nT_C_L %s, joint against the chain of the individual modes (%d draws):" % (est, len(pairs)))
        for key, unit in (("deg", "deg"), ("mm", "mm")):
            dj = [f(j, "err_C_L_" + key) for j, _ in pairs]
            dc = [f(c, "err_C_L_" + key) for _, c in pairs]
            diff = [a - b for a, b in zip(dj, dc)]
            mean = sum(diff) / len(diff)
            sd = math.sqrt(sum((x - mean) ** 2 for x in diff) / (len(diff) - 1)) if len(diff) > 1 else 0
            t = mean / (sd / math.sqrt(len(diff))) if sd > 0 else float("inf")
            wins = sum(1 for x in diff if x < 0)
            sj = sum(f(j, "sigma_C_L_" + key) for j, _ in pairs) / len(pairs)
            sc = sum(f(c, "sigma_C_L_" + key) for _, c in pairs) / len(pairs)
            print("  %-3s mean error joint %.4g, chain %.4g; joint better in %d of %d; paired t = %.2f; "
                  "mean 1-sigma joint %.4g, chain %.4g" %
                  (unit, sum(dj) / len(dj), sum(dc) / len(dc), wins, len(diff), t, sj, sc))
    if check and outside_band:
        print("\nchecked mean NEES outside its 95 %% band: %s" % ", ".join(outside_band))
        sys.exit(1)


if __name__ == "__main__":
    main()
