#!/usr/bin/env python3
"""How much of the range noise's cross term a voxel-plane cell's scatter holds.

A LiDAR point is p = u (r + e), with e ~ N(0, sigma^2) along its ray u. Taken
one point at a time, the noise adds sigma^2 u u^T to the scatter; its
cross term sigma^2 (t.u)(n.u) between an in-plane direction t and the normal
n tilts a PCA normal (and correlates the rotation Jacobian p x n with the
point-to-plane residual). But the scan matcher bins points by their *noisy*
positions. Where a plane is sampled evenly across a cell, the noisy in-plane
coordinate t.p is then independent of e (a uniform t shifted by e (t.u) is
still uniform), and the cross term is absent from the cell's scatter.

This script measures it. It places a LiDAR 5 m from a wall tilted 50 degrees,
samples the wall with rings (or uniformly), adds range noise, bins the points
in 0.3 m cells (ScanMatcherOptions::plane_cell_m) by their noisy positions,
and regresses the cells' observed cross term cov(t.p, e n.u) on the full one
sigma^2 mean((t.u)(n.u)). A slope of 1 means the cells hold the whole term
(subtracting sigma^2 mean(u u^T) from a cell's scatter would then be
right); 0 means none of it.

Usage: tools/ray_noise_cells.py [--sweeps N] [--seed S]
Needs numpy; a few seconds on one core.
"""
import argparse

import numpy as np


def cross_term_slope(rng, sigma, rings, uniform, sweeps, distance_m=5.0, tilt_deg=50.0, cell_m=0.3,
                     columns=2048, half_fov_deg=22.5, min_points=20):
    th = np.radians(tilt_deg)
    n = np.array([np.cos(th), np.sin(th), 0.0])
    tangents = [np.array([-np.sin(th), np.cos(th), 0.0]), np.array([0.0, 0.0, 1.0])]
    half_fov = np.radians(half_fov_deg)
    num = np.zeros(2)
    den = np.zeros(2)
    for _ in range(sweeps):
        m = rings * columns
        if uniform:
            el = rng.uniform(-half_fov, half_fov, m)
            az = rng.uniform(-np.pi, np.pi, m)
        else:
            el = np.repeat(np.linspace(-half_fov, half_fov, rings), columns)
            az = np.tile(np.linspace(-np.pi, np.pi, columns, endpoint=False), rings)
            az = az + rng.uniform(0, 2 * np.pi / columns)
        u = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], 1)
        cos_incidence = u @ n
        keep = cos_incidence > 0.2  # rays that hit the wall at less than 78 degrees
        u = u[keep]
        r = distance_m / cos_incidence[keep]
        e = sigma * rng.standard_normal(r.size)
        p = u * (r + e)[:, None]
        k = np.floor(p / cell_m).astype(np.int64) + 5000
        key = k[:, 0] * 100000000 + k[:, 1] * 10000 + k[:, 2]
        _, cell, count = np.unique(key, return_inverse=True, return_counts=True)
        used = count >= min_points
        b = e * (u @ n)  # the noise across the wall
        for j, t in enumerate(tangents):
            a = p @ t
            sa, sb, sab = np.bincount(cell, a), np.bincount(cell, b), np.bincount(cell, a * b)
            observed = sab - sa * sb / count  # count x the cell's cov(t.p, e n.u)
            full = np.bincount(cell, sigma**2 * (u @ t) * (u @ n))  # count x sigma^2 mean((t.u)(n.u))
            num[j] += (observed[used] * full[used]).sum()
            den[j] += (full[used] ** 2).sum()
    return num / den


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sweeps", type=int, default=10)
    ap.add_argument("--seed", type=int, default=2)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    print("sigma_m rings sampling slope_t1(horizontal) slope_t2(vertical)")
    for sigma in (0.01, 0.03, 0.06):
        for rings, uniform in ((128, True), (128, False), (64, False), (16, False)):
            s = cross_term_slope(rng, sigma, rings, uniform, args.sweeps)
            print(f"{sigma:.2f} {rings:4d} {'uniform' if uniform else 'rings':8s} {s[0]:+.3f} {s[1]:+.3f}")


if __name__ == "__main__":
    main()
