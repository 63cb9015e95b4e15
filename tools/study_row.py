#!/usr/bin/python3
"""One CSV row of the random-rig study from a job folder (tools/study_job.sh).

Usage: study_row.py DIR SIM_EXIT CALIBRATE_EXIT [--header]
Columns: the drawn rig (random_rig.yaml), the outcome, the smoothed errors
against the truth (rotation deg, translation mm, offsets ms), the 1-sigma of
each, the 14-DoF NEES of [T_I_C, T_I_L, dt_I_C, dt_I_L] and whether every DoF
lies inside 3 sigma, the calibrate wall time, and the refusal reason; and
from the information bound at the truth (results.yaml's crlb: block, written
when the truth's trajectory is beside gt.yaml) the bound's 1-sigma of the same
quantities and p_targets_at_bound, the probability that an estimator at the
bound meets all the study's targets on this rig (errors drawn from the bound's
per-DoF normals, the quantities taken as independent).

Outcomes: calibrated (exit 0, truth inside 3 sigma), confidently_wrong (exit 0,
truth outside 3 sigma: the failure the study exists to find), suspect (exit 3:
results written with quality warnings), refused (exit 1, with the reason),
simulate_failed.
"""
import math
import os
import sys

import numpy as np
import yaml

RIG_KEYS = ["seed", "imu_noise_factor", "imu_rate_hz", "lidar_rings", "lidar_layout", "lidar_rate_hz",
            "lidar_range_noise_m", "camera_width", "camera_height", "camera_rate_hz", "camera_hfov_deg",
            "camera_distortion", "board_cols", "board_rows", "board_spacing_m", "board_distance_m",
            "lever_arm_L_m", "lever_arm_C_m", "true_dt_I_C_ms", "true_dt_I_L_ms", "duration_s"]
RESULT_KEYS = ["outcome", "exit_code", "wall_s",
               "err_I_C_deg", "err_I_C_mm", "err_I_L_deg", "err_I_L_mm", "err_dt_I_C_ms", "err_dt_I_L_ms",
               "sigma_I_C_deg", "sigma_I_C_mm", "sigma_I_L_deg", "sigma_I_L_mm", "sigma_dt_I_C_ms",
               "sigma_dt_I_L_ms", "nees14", "inside_3sigma", "crlb_I_C_deg", "crlb_I_C_mm", "crlb_I_L_deg",
               "crlb_I_L_mm", "crlb_dt_I_C_ms", "crlb_dt_I_L_ms", "p_targets_at_bound", "quality_warnings", "reason"]

# The study's targets (issue 10), by the suffix of the err_* columns:
# smoothed T_I_C within 0.02 deg / 1 mm, T_I_L within 0.05 deg / 3 mm, the
# offsets within 0.02 / 0.2 ms. study_summary.py reads them from here.
TARGETS = {"I_C_deg": 0.02, "I_C_mm": 1.0, "I_L_deg": 0.05, "I_L_mm": 3.0, "dt_I_C_ms": 0.02, "dt_I_L_ms": 0.2}
# The same, as (first, last + 1, target, is_rotation) over the 14 DoF of
# covariance_with_offsets, and (index, target ms) for the offsets.
TARGET_DEG_MM = [(0, 3, TARGETS["I_C_deg"], True), (3, 6, TARGETS["I_C_mm"], False),
                 (6, 9, TARGETS["I_L_deg"], True), (9, 12, TARGETS["I_L_mm"], False)]
TARGET_DT_MS = [(12, TARGETS["dt_I_C_ms"]), (13, TARGETS["dt_I_L_ms"])]


def rot(m):
    return np.array(m, dtype=float)[:3, :3]


def log_so3(R):
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    th = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-9:
        return 0.5 * w
    return th / (2 * math.sin(th)) * w


def tangent_error(est, truth):
    """Minus(truth, est) = [Log(R_est^T R_true); t_true - t_est] (lie.h)."""
    E, T = np.array(est, dtype=float), np.array(truth, dtype=float)
    return np.concatenate([log_so3(E[:3, :3].T @ T[:3, :3]), T[:3, 3] - E[:3, 3]])


def p_targets_at_bound(sigma):
    """P(every target met) for errors ~ N(0, diag(sigma^2)) in the 14 DoF of
    covariance_with_offsets (rad, m, s): Monte Carlo for the norms of the
    3-DoF blocks, the normal's CDF for the offsets; a fixed seed keeps the row
    reproducible."""
    rng = np.random.default_rng(12345)
    p = 1.0
    for a, b, target, is_rotation in TARGET_DEG_MM:
        draws = rng.standard_normal((200000, 3)) * sigma[a:b]
        norms = np.linalg.norm(draws, axis=1) * (math.degrees(1) if is_rotation else 1e3)
        p *= float(np.mean(norms <= target))
    for i, target in TARGET_DT_MS:
        s = 1e3 * sigma[i]
        p *= 1.0 if s == 0 else math.erf(target / (s * math.sqrt(2)))
    return p


def reason_of(log_path):
    if not os.path.exists(log_path):
        return ""
    last = ""
    for line in open(log_path, errors="replace"):
        # The terminal's "error: ..." lines; glog's own "E2026... file.cc:N] ..."
        # with --logtostderr.
        if line.startswith("error: "):
            last = line[len("error: "):].strip()
        elif line.startswith("E2") and "] " in line:
            last = line.split("] ", 1)[1].strip()
    return last


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--header":
        print(",".join(RIG_KEYS + RESULT_KEYS))
        return
    d, sim_rc, cal_rc = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    row = {k: "" for k in RIG_KEYS + RESULT_KEYS}
    rig_path = os.path.join(d, "sim", "random_rig.yaml")
    if os.path.exists(rig_path):
        rig = yaml.safe_load(open(rig_path))
        for k in ["seed", "imu_noise_factor", "imu_rate_hz", "lidar_rings", "lidar_layout", "lidar_rate_hz",
                  "lidar_range_noise_m", "camera_rate_hz", "camera_hfov_deg", "camera_distortion",
                  "lever_arm_L_m", "lever_arm_C_m", "duration_s"]:
            row[k] = rig.get(k, "")
        row["camera_width"], row["camera_height"] = rig["camera_resolution"]
        b = rig["board"]
        row["board_cols"], row["board_rows"] = b["cols"], b["rows"]
        row["board_spacing_m"], row["board_distance_m"] = b["spacing_m"], b["distance_m"]
        row["true_dt_I_C_ms"], row["true_dt_I_L_ms"] = 1e3 * rig["dt_I_C_s"], 1e3 * rig["dt_I_L_s"]
    row["exit_code"] = cal_rc
    wall = os.path.join(d, "calibrate_wall_s")
    if os.path.exists(wall):
        row["wall_s"] = open(wall).read().strip()
    results = os.path.join(d, "calib", "results.yaml")
    if sim_rc != 0:
        row["outcome"] = "simulate_failed"
        row["reason"] = reason_of(os.path.join(d, "simulate.log"))
    elif cal_rc not in (0, 3) or not os.path.exists(results):
        row["outcome"] = "refused"
        row["reason"] = reason_of(os.path.join(d, "calibrate.log"))
    else:
        y = yaml.safe_load(open(results))
        gt = yaml.safe_load(open(os.path.join(d, "sim", "gt.yaml")))
        s = y.get("smoothed") or y["filtered"]
        e = np.concatenate([tangent_error(s["T_I_C"], gt["T_I_C"]), tangent_error(s["T_I_L"], gt["T_I_L"]),
                            [s["dt_I_C_s"] - gt["dt_I_C_s"], s["dt_I_L_s"] - gt["dt_I_L_s"]]])
        P = np.array(s["covariance_with_offsets"], dtype=float)
        sig = np.sqrt(np.maximum(np.diag(P), 0))
        row["err_I_C_deg"] = math.degrees(np.linalg.norm(e[0:3]))
        row["err_I_C_mm"] = 1e3 * np.linalg.norm(e[3:6])
        row["err_I_L_deg"] = math.degrees(np.linalg.norm(e[6:9]))
        row["err_I_L_mm"] = 1e3 * np.linalg.norm(e[9:12])
        row["err_dt_I_C_ms"], row["err_dt_I_L_ms"] = 1e3 * e[12], 1e3 * e[13]
        row["sigma_I_C_deg"] = math.degrees(np.linalg.norm(sig[0:3]))
        row["sigma_I_C_mm"] = 1e3 * np.linalg.norm(sig[3:6])
        row["sigma_I_L_deg"] = math.degrees(np.linalg.norm(sig[6:9]))
        row["sigma_I_L_mm"] = 1e3 * np.linalg.norm(sig[9:12])
        row["sigma_dt_I_C_ms"], row["sigma_dt_I_L_ms"] = 1e3 * sig[12], 1e3 * sig[13]
        used = sig > 0
        try:
            row["nees14"] = float(e[used] @ np.linalg.solve(P[np.ix_(used, used)], e[used]))
        except np.linalg.LinAlgError:
            row["nees14"] = float("inf")
        inside = bool(np.all(np.abs(e[used]) <= 3 * sig[used]))
        row["inside_3sigma"] = inside
        crlb = s.get("crlb") or {}
        if crlb.get("ok") and len(crlb.get("sigma") or []) == 14:
            b = np.array(crlb["sigma"], dtype=float)
            row["crlb_I_C_deg"] = math.degrees(np.linalg.norm(b[0:3]))
            row["crlb_I_C_mm"] = 1e3 * np.linalg.norm(b[3:6])
            row["crlb_I_L_deg"] = math.degrees(np.linalg.norm(b[6:9]))
            row["crlb_I_L_mm"] = 1e3 * np.linalg.norm(b[9:12])
            row["crlb_dt_I_C_ms"], row["crlb_dt_I_L_ms"] = 1e3 * b[12], 1e3 * b[13]
            row["p_targets_at_bound"] = p_targets_at_bound(b)
        row["quality_warnings"] = len(y.get("quality_warnings") or [])
        if cal_rc == 3:
            row["outcome"] = "suspect"
            row["reason"] = (y.get("quality_warnings") or [""])[0]
        else:
            row["outcome"] = "calibrated" if inside else "confidently_wrong"
    out = []
    for k in RIG_KEYS + RESULT_KEYS:
        v = row[k]
        if isinstance(v, float):
            v = "%.6g" % v
        v = str(v).replace('"', "'")
        out.append('"%s"' % v if ("," in v or " " in v) else v)
    print(",".join(out))


if __name__ == "__main__":
    main()
