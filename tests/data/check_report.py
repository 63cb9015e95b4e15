#!/usr/bin/env python3
"""Checks the report `lvicalib calibrate` wrote in a results folder, the way
a reader meets it, and against the run's own numbers:

  report.html: opened from disk by Debian's headless chromium with no
    console message, its screenshot not blank, and every image embedded
    (data: URIs, nothing fetched: it opens offline);
  report.pdf: pdfinfo (poppler-utils) reads it with PAGES pages;
  the figures: each figure's number, computed by the writer from the data
    it plotted, matches results.yaml (residual RMS per family, the smoothed
    values drawn in the convergence plots) or report_data/ (the corners
    drawn), and the overlays' board points lie on the camera's board plane
    within the LiDAR's range noise RANGE_NOISE_M.

Prints one line per check and exits 1 on the first failure, naming it.

Usage: check_report.py FOLDER PAGES RANGE_NOISE_M
"""
import html.parser
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

import yaml


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


class Figures(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.figures = {}
        self.images = []
        self.links = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure":
            self.figures[a.get("id")] = a
        if tag == "img":
            self.images.append(a.get("src", ""))
        for key in ("href", "src"):
            if key in a and tag not in ("img",):
                self.links.append(a[key])


def png_pixels(path):
    """The RGB(A) rows of an 8-bit PNG (what chromium writes), unfiltered."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail(path + ": not a PNG")
    pos, idat, width, height, channels = 8, b"", 0, 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
            if depth != 8 or color not in (2, 6):
                fail("%s: PNG depth %d colour type %d not handled" % (path, depth, color))
            channels = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return width, height, channels, rows


def close(name, got, want, rel):
    if not abs(got - want) <= rel * max(abs(want), 1e-12):
        fail("%s: the report drew %.9g, results.yaml has %.9g" % (name, got, want))
    print("ok %s: %.6g (results: %.6g)" % (name, got, want))


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    folder, pages, range_noise = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    page = os.path.join(folder, "report.html")
    res = yaml.safe_load(open(os.path.join(folder, "results.yaml")))
    parser = Figures()
    parser.feed(open(page, encoding="utf-8").read())
    figs = parser.figures

    # Self-contained: every image is embedded, nothing is fetched.
    if not parser.images or any(not s.startswith("data:image/") for s in parser.images):
        fail("an image is not embedded: %s" % [s[:40] for s in parser.images if not s.startswith("data:")])
    if any(l.startswith(("http:", "https:", "//")) for l in parser.links):
        fail("the page links outside: %s" % parser.links)
    print("ok %d figures, every image embedded" % len(parser.images))

    # The PDF.
    info = subprocess.run(["pdfinfo", os.path.join(folder, "report.pdf")], capture_output=True, text=True)
    if info.returncode != 0:
        fail("pdfinfo: " + info.stderr)
    got = [int(l.split()[1]) for l in info.stdout.splitlines() if l.startswith("Pages:")]
    if got != [pages]:
        fail("pdfinfo reads %s pages, the writer said %d" % (got, pages))
    if not len(figs) + 2 <= pages <= len(figs) + 6:
        fail("%d pages for %d figures (expected a page per figure, the answer and the inputs)" % (pages, len(figs)))
    print("ok report.pdf: %d pages" % pages)

    # Numbers drawn against results.yaml.
    sm = res["smoothed"]
    rms = sm["residual_rms"]
    close("corner RMS", float(figs["residuals-corners"]["data-value"]), rms["pixels"], 1e-3)
    close("plane angle RMS", float(figs["residuals-planes"]["data-value"]), rms["plane_angle_deg"], 1e-3)
    # results.yaml's RMS may count the first sweep too (its pose against
    # itself, residual 0, has no factor): then the drawn RMS is sqrt((n+1)/n)
    # of it, n the residuals drawn.
    n = sum(1 for l in open(os.path.join(folder, "report_data", "scan_poses.csv")) if l[:1].isdigit())
    drawn = float(figs["residuals-scan-poses"]["data-value"])
    want = rms["pose_rotation_deg"]
    if not (1 - 1e-3) * want <= drawn <= (1 + 1e-3) * want * ((n + 1) / n) ** 0.5:
        fail("scan-pose rotation RMS: the report drew %.6g over %d sweeps, results.yaml has %.6g" % (drawn, n, want))
    print("ok scan-pose rotation RMS: %.6g over %d sweeps (results: %.6g)" % (drawn, n, want))
    close("smoothed T_I_L z drawn", float(figs["convergence-I_L"]["data-value"]), sm["rpy_xyz_I_L"][5], 1e-9)
    close("smoothed T_I_C z drawn", float(figs["convergence-I_C"]["data-value"]), sm["rpy_xyz_I_C"][5], 1e-9)
    close("smoothed dt_I_L drawn", float(figs["convergence-offsets"]["data-value"]), sm["dt_I_L_s"], 1e-9)
    # The IMU plot's still start: the mean of the bins inside it is the
    # still start's mean rate. The bins at its ends hold samples from either
    # side: 0.02 deg/s is a few of a consumer gyro's 20 ms bins' noise over
    # the hundred bins of a still start.
    still = res["still_start"]
    want = sum(v * v for v in still["gyro_mean_radps"]) ** 0.5 * 57.29577951308232
    got = float(figs["excitation-imu"]["data-value"])
    if abs(got - want) > 0.02:
        fail("still start rate: the report drew %.4f deg/s, results.yaml has %.4f deg/s" % (got, want))
    print("ok still start mean rate: %.4f deg/s (results: %.4f deg/s)" % (got, want))
    # The information directions: the weakest above the threshold exactly
    # when results.yaml names weak directions.
    weakest = float(figs["observability"]["data-value"])
    if (weakest > 1) != bool(sm["weak_directions"]):
        fail("weakest direction %.3g thresholds, results.yaml weak_directions %s" % (weakest, sm["weak_directions"]))
    print("ok weakest direction %.3g thresholds, %d weak in results.yaml" % (weakest, len(sm["weak_directions"])))
    corners = sum(1 for l in open(os.path.join(folder, "report_data", "corners.csv")) if l[:1].isdigit())
    close("corners drawn", float(figs["coverage-corners"]["data-value"]), corners, 0)
    # The overlays: the board points on the camera's plane.
    overlays = [k for k in figs if k.startswith("overlay-")]
    if len(overlays) < 2:
        fail("%d overlays, expected sweeps spread over the recording" % len(overlays))
    for k in overlays:
        board = float(figs[k]["data-value"])
        if not 0.5 * 1e3 * range_noise <= board <= 2.0 * 1e3 * range_noise:
            fail("%s: board points %.2f mm RMS from the camera's plane, the LiDAR's noise is %.1f mm" %
                 (k, board, 1e3 * range_noise))
        print("ok %s: board points %.2f mm RMS from the camera's plane (noise %.1f mm)" % (k, board, 1e3 * range_noise))
    for name in sorted(os.listdir(os.path.join(folder, "report_data"))):
        if not (name.startswith("overlay_") and name.endswith(".csv")):
            continue
        d = [float(l.split(",")[3]) for l in open(os.path.join(folder, "report_data", name))
             if l[:1].isdigit() and l.rstrip("\n").split(",")[3] != ""]
        mean = sum(d) / max(1, len(d))
        if len(d) < 50 or abs(mean) > 0.5 * 1e3 * range_noise:
            fail("%s: %d board points, mean distance %.2f mm" % (name, len(d), mean))
        print("ok %s: %d board points, mean distance %.2f mm" % (name, len(d), mean))

    # Chromium: loads the page from disk with no console message, and draws it.
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        fail("chromium is not installed (tools/install_deps.sh installs it)")
    with tempfile.TemporaryDirectory() as tmp:
        shot = os.path.join(tmp, "shot.png")
        run = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                              "--user-data-dir=" + os.path.join(tmp, "profile"), "--window-size=1000,1600",
                              "--enable-logging=stderr", "--v=0", "--screenshot=" + shot,
                              "file://" + os.path.abspath(page)],
                             capture_output=True, text=True, timeout=180, stdin=subprocess.DEVNULL)
        console = [l for l in run.stderr.splitlines() if ":CONSOLE" in l]
        if console:
            fail("chromium's console: " + "; ".join(console))
        if run.returncode != 0 or not os.path.exists(shot):
            fail("chromium failed (%d): %s" % (run.returncode, run.stderr[-2000:]))
        w, h, ch, rows = png_pixels(shot)
        dark = colours = 0
        seen = set()
        for line in rows[::4]:
            for x in range(0, w * ch, 4 * ch):
                px = tuple(line[x:x + 3])
                seen.add(px)
                dark += sum(px) < 600
                colours = len(seen)
        share = dark / float(len(rows[::4]) * len(range(0, w * ch, 4 * ch)))
        if share < 0.03 or colours < 20:
            fail("the screenshot is blank: %.1f%% of it drawn, %d colours" % (100 * share, colours))
        print("ok chromium: no console message; screenshot %dx%d, %.1f%% drawn, %d colours" % (w, h, 100 * share,
                                                                                               colours))


if __name__ == "__main__":
    main()
