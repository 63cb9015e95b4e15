#!/usr/bin/python3
"""The CSV rows of one noise draw of tools/consistency.sh, from its folder.

Usage: consistency_row.py DIR SEED SIM_EXIT CALIBRATE_EXIT | --header
One row per mode and estimator of the draw's results.yaml (calibrate
--compare-individual --ground-truth): joint, camera_imu and lidar_imu, each
filtered and smoothed, and the chain of the two individual ones (T_C_L only).
Columns: the NEES that calibrate wrote against the truth (all DoF estimated,
and the extrinsics alone) with their DoF counts, the error and the 1-sigma of
the composed T_C_L, and, per DoF of [T_I_C (rad, m); T_I_L; dt_I_C; dt_I_L (s)],
the error (truth - estimate) in its sigmas (z*, empty where not estimated) and
in its units (e*), and the information bound at the truth's 1-sigma (b*,
results.yaml crlb; a filtered row gets its mode's smoothed bound, the
problem being the same). A draw that was not calibrated gives one row saying
why.
"""
import math
import sys

import yaml

DOF = ["I_C_rx", "I_C_ry", "I_C_rz", "I_C_x", "I_C_y", "I_C_z",
       "I_L_rx", "I_L_ry", "I_L_rz", "I_L_x", "I_L_y", "I_L_z", "dt_I_C", "dt_I_L"]
COLUMNS = (["seed", "outcome", "mode", "estimator", "nees", "dof", "nees_extrinsics", "dof_extrinsics",
            "err_C_L_deg", "err_C_L_mm", "sigma_C_L_deg", "sigma_C_L_mm"] +
           ["z_" + d for d in DOF] + ["e_" + d for d in DOF] + ["b_" + d for d in DOF] + ["reason"])


def last_error(path):
    try:
        lines = [l[len("error: "):].strip() for l in open(path, errors="replace") if l.startswith("error: ")]
    except OSError:
        return ""
    return lines[-1] if lines else ""


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def solution_row(base, mode, estimator, s, bound_of=None):
    row = dict(base, mode=mode, estimator=estimator)
    truth = s.get("error_vs_truth") or {}
    nees = truth.get("nees") or {}
    row.update(nees=nees.get("value", ""), dof=nees.get("dof", ""), nees_extrinsics=nees.get("extrinsics", ""),
               dof_extrinsics=nees.get("extrinsics_dof", ""))
    if "C_L" in truth and "sigma_C_L" in s:
        row["err_C_L_deg"], row["err_C_L_mm"] = truth["C_L"][0], 1e3 * truth["C_L"][1]
        sig = s["sigma_C_L"]
        row["sigma_C_L_deg"], row["sigma_C_L_mm"] = norm(sig[:3]), 1e3 * norm(sig[3:])
    z = truth.get("normalized_error") or []
    P = s.get("covariance_with_offsets") or []
    of_mode = {"camera_imu": set(range(6)) | {12}, "lidar_imu": set(range(6, 12)) | {13}}.get(mode, set(range(14)))
    for i, d in enumerate(DOF):
        if i in of_mode and i < len(z) and i < len(P) and P[i][i] > 0:
            row["z_" + d] = z[i]
            row["e_" + d] = z[i] * math.sqrt(P[i][i])
    crlb = (bound_of or s).get("crlb") or {}
    if crlb.get("ok"):
        for i, d in enumerate(DOF):
            if i in of_mode and crlb["sigma"][i] > 0:
                row["b_" + d] = crlb["sigma"][i]
    return row


def main():
    if sys.argv[1:] == ["--header"]:
        print(",".join(COLUMNS))
        return
    d, seed, sim_rc, cal_rc = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    base = {k: "" for k in COLUMNS}
    base["seed"] = seed
    rows = []
    if sim_rc != 0:
        rows.append(dict(base, outcome="simulate_failed", reason=last_error(d + "/simulate.log")))
    elif cal_rc not in (0, 3):
        rows.append(dict(base, outcome="refused", reason=last_error(d + "/calibrate.log")))
    else:
        y = yaml.safe_load(open(d + "/calib/results.yaml"))
        base["outcome"] = "ok" if cal_rc == 0 else "suspect"
        warnings = y.get("quality_warnings") or []
        base["reason"] = warnings[0] if warnings else ""
        rows.append(solution_row(base, "joint", "filtered", y["filtered"], y.get("smoothed")))
        if y.get("smoothed"):
            rows.append(solution_row(base, "joint", "smoothed", y["smoothed"]))
        ind = y.get("individual") or {}
        for mode in ("camera_imu", "lidar_imu"):
            if mode in ind:
                rows.append(solution_row(base, mode, "filtered", ind[mode], ind.get(mode + "_smoothed")))
            if mode + "_smoothed" in ind:
                rows.append(solution_row(base, mode, "smoothed", ind[mode + "_smoothed"]))
        for key, estimator in (("chained", "filtered"), ("chained_smoothed", "smoothed")):
            if key in ind:
                rows.append(solution_row(base, "chain", estimator, ind[key]))
    for r in rows:
        out = []
        for k in COLUMNS:
            v = r[k]
            v = "%.9g" % v if isinstance(v, float) else str(v)
            v = v.replace('"', "'")
            out.append('"%s"' % v if ("," in v or " " in v) else v)
        print(",".join(out))


if __name__ == "__main__":
    main()
