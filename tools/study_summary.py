#!/usr/bin/python3
"""Summary of the random-rig study's rigs.csv (tools/study.sh).

Prints the outcome counts, the success rate against the targets
(smoothed T_I_C within 0.02 deg / 1 mm, T_I_L within 0.05 deg / 3 mm, the
offsets within 0.02 ms / 0.2 ms, the truth inside 3 sigma), the error
percentiles by IMU grade, LiDAR noise and ring count, and every rig that did
not calibrate, with its cause. Exit code 1 when any rig is confidently wrong.

Against the information bound (the rows' crlb_* columns): how many rigs an
estimator at the bound would bring within the targets (the sum over rigs of
p_targets_at_bound), and per quantity the RMS over rigs of the error over the
bound's 1-sigma norm (1: at the bound on average).
"""
import csv
import math
import sys

from study_row import TARGETS


def pct(values, q):
    v = sorted(values)
    if not v:
        return float("nan")
    k = (len(v) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def f(row, key):
    try:
        return float(row[key])
    except (KeyError, ValueError):
        return float("nan")


def within_targets(r):
    return r["outcome"] == "calibrated" and all(abs(f(r, "err_" + k)) <= v for k, v in TARGETS.items())


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    n = len(rows)
    print("random-rig study: %d rigs" % n)
    outcomes = {}
    for r in rows:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    for k in sorted(outcomes):
        print("  %-18s %3d (%.0f %%)" % (k, outcomes[k], 100.0 * outcomes[k] / max(n, 1)))
    ok = [r for r in rows if within_targets(r)]
    print("  within the targets (T_I_C 0.02 deg / 1 mm, T_I_L 0.05 deg / 3 mm, dt 0.02 / 0.2 ms, 3 sigma): "
          "%d of %d (%.0f %%)" % (len(ok), n, 100.0 * len(ok) / max(n, 1)))
    done = [r for r in rows if r["outcome"] in ("calibrated", "confidently_wrong", "suspect")]
    bounded = [r for r in done if r.get("p_targets_at_bound", "") != ""]
    if bounded:
        expected = sum(f(r, "p_targets_at_bound") for r in bounded)
        print("  an estimator at the information bound: %.1f of %d rigs within the targets expected (%.0f %%)" % (
            expected, len(bounded), 100.0 * expected / len(bounded)))
        print("  error / bound (RMS over %d rigs; 1: at the bound):" % len(bounded), end="")
        for name, e, b in [("T_I_C rot", "err_I_C_deg", "crlb_I_C_deg"), ("T_I_C trans", "err_I_C_mm", "crlb_I_C_mm"),
                           ("T_I_L rot", "err_I_L_deg", "crlb_I_L_deg"), ("T_I_L trans", "err_I_L_mm", "crlb_I_L_mm"),
                           ("dt_I_C", "err_dt_I_C_ms", "crlb_dt_I_C_ms"), ("dt_I_L", "err_dt_I_L_ms", "crlb_dt_I_L_ms")]:
            ratios = [(f(r, e) / f(r, b)) ** 2 for r in bounded if f(r, b) > 0]
            print(" %s %.2f" % (name, math.sqrt(sum(ratios) / len(ratios))) if ratios else "", end="")
        print()

    def table(title, key_of):
        groups = {}
        for r in done:
            groups.setdefault(key_of(r), []).append(r)
        print("\n%s" % title)
        print("  %-16s %4s %24s %24s %18s" % ("group", "n", "T_I_C deg / mm (p50 p90)", "T_I_L deg / mm (p50 p90)",
                                               "dt_C / dt_L ms p90"))
        for g in sorted(groups):
            rs = groups[g]
            col = lambda k: [abs(f(r, k)) for r in rs]
            print("  %-16s %4d  %5.3f %5.3f / %5.2f %5.2f  %5.3f %5.3f / %5.2f %5.2f  %7.4f / %7.4f" % (
                g, len(rs), pct(col("err_I_C_deg"), .5), pct(col("err_I_C_deg"), .9), pct(col("err_I_C_mm"), .5),
                pct(col("err_I_C_mm"), .9), pct(col("err_I_L_deg"), .5), pct(col("err_I_L_deg"), .9),
                pct(col("err_I_L_mm"), .5), pct(col("err_I_L_mm"), .9), pct(col("err_dt_I_C_ms"), .9),
                pct(col("err_dt_I_L_ms"), .9)))

    table("by IMU grade (noise factor on a VN-300's)",
          lambda r: "tactical (<3x)" if f(r, "imu_noise_factor") < 3 else "MEMS (3-10x)")
    table("by LiDAR range noise",
          lambda r: "1-2 cm" if f(r, "lidar_range_noise_m") < 0.02 else
          ("2-3.5 cm" if f(r, "lidar_range_noise_m") < 0.035 else "3.5-5 cm"))
    table("by LiDAR rings", lambda r: "%3d rings" % int(f(r, "lidar_rings")))
    print("\nrigs not within the targets, with the cause:")
    for r in rows:
        if within_targets(r):
            continue
        cause = r["reason"] or ("errors T_I_C %.3f deg %.2f mm, T_I_L %.3f deg %.2f mm, dt %.3f / %.3f ms" % (
            f(r, "err_I_C_deg"), f(r, "err_I_C_mm"), f(r, "err_I_L_deg"), f(r, "err_I_L_mm"),
            f(r, "err_dt_I_C_ms"), f(r, "err_dt_I_L_ms")))
        bound = ""
        if r.get("p_targets_at_bound", "") != "":
            bound = " (at the bound: p %.2f; T_I_C %.3f deg %.2f mm, T_I_L %.3f deg %.2f mm, dt %.3f / %.3f ms)" % (
                f(r, "p_targets_at_bound"), f(r, "crlb_I_C_deg"), f(r, "crlb_I_C_mm"), f(r, "crlb_I_L_deg"),
                f(r, "crlb_I_L_mm"), f(r, "crlb_dt_I_C_ms"), f(r, "crlb_dt_I_L_ms"))
        print("  seed %-4s %-17s imu %.1fx %s Hz, lidar %s rings %s %.1f cm, camera %sx%s %s: %s%s" % (
            r["seed"], r["outcome"], f(r, "imu_noise_factor"), r["imu_rate_hz"], r["lidar_rings"], r["lidar_layout"],
            100 * f(r, "lidar_range_noise_m"), r["camera_width"], r["camera_height"], r["camera_distortion"],
            cause[:300], bound))
    wrong = outcomes.get("confidently_wrong", 0)
    print("\nconfidently wrong (exit 0, truth outside 3 sigma): %d" % wrong)
    # A refusal must say why (study_row.py takes the run's last error line).
    unexplained = [r["seed"] for r in rows if r["outcome"] == "refused" and not r["reason"]]
    if unexplained:
        print("refused without a reason: seeds %s" % ", ".join(unexplained))
    sys.exit(1 if wrong or unexplained else 0)


if __name__ == "__main__":
    main()
