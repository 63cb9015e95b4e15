#!/usr/bin/python3
"""Runs every case of tests/data/malformed/MANIFEST.tsv through the commands
it lists (info, detect, calibrate) with the real binary.

Usage: malformed_corpus_test.py LVICALIB_BINARY [CASE_NAME ...]

Each run must: exit non-zero (not by a signal) within 30 s, print a message
holding the manifest's fragment (which names the file, topic, key or line),
and leave its --out folder absent or empty. The other inputs of each run are
the valid ones of base/. Cases named '@...' are paths made here: FIFOs,
folders given as files, a missing file, a file given as --out.
"""
import concurrent.futures
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "data", "malformed")
BASE = os.path.join(CORPUS, "base")
TIMEOUT_S = 30


def load_manifest():
    rows = []
    with open(os.path.join(CORPUS, "MANIFEST.tsv")) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            name, flag, commands, expected = line.rstrip("\n").split("\t")
            rows.append((name, flag, commands.split(","), expected))
    return rows


def special_path(name, scratch):
    """The path of an '@' case, made in `scratch`."""
    if name == "@fifo.bag":
        path = os.path.join(scratch, "fifo.bag")
        os.mkfifo(path)
        return path
    if name == "@folder_as_camchain":
        path = os.path.join(scratch, "camchain.yaml")
        os.mkdir(path)
        return path
    if name == "@missing.bag":
        return os.path.join(scratch, "missing.bag")
    if name == "@fifo_named_pcd":
        path = os.path.join(scratch, "fifo_recording")
        shutil.copytree(os.path.join(CORPUS, "folder_imu_bad_header"), path)
        shutil.copy(os.path.join(CORPUS, "folder_pcd_no_fields", "imu.csv"), os.path.join(path, "imu.csv"))
        shutil.rmtree(os.path.join(path, "lidar"))
        os.makedirs(os.path.join(path, "lidar"))
        os.mkfifo(os.path.join(path, "lidar", "1000000000000.pcd"))
        return path
    if name == "@out_is_a_file":
        path = os.path.join(scratch, "out_is_a_file")
        with open(path, "w") as f:
            f.write("a user's file\n")
        return path
    raise ValueError(f"unknown special case {name}")


def command_line(binary, command, flag, path, out):
    bag = path if flag == "bag" else os.path.join(BASE, "recording.bag")
    folder = os.path.isdir(bag)
    cam = path if flag == "cam" else os.path.join(BASE, "camchain_folder.yaml" if folder else "camchain.yaml")
    imu = path if flag == "imu" else os.path.join(BASE, "imu.yaml")
    target = path if flag == "target" else os.path.join(BASE, "target.yaml")
    lidar = "/lidar" if folder else "/points"
    out = path if flag == "out" else out
    mode = None
    if "/" in command:
        command, mode = command.split("/")
    if command == "info":
        args = ["info", "--bag", bag, "--cam", cam, "--imu", imu]
        if flag == "rig":
            args += ["--rig", path]
    elif command == "detect":
        args = ["detect", "--bag", bag, "--cam", cam, "--target", target, "--out", out,
                "--lidar-topic", lidar, "--imu", imu]
    else:
        if flag == "rig":
            # The rig names the camchain, imu and target files itself.
            args = ["calibrate", "--bag", bag, "--rig", path, "--out", out]
        else:
            rig = os.path.join(BASE, "rig_folder.yaml" if folder else "rig.yaml")
            args = ["calibrate", "--bag", bag, "--cam", cam, "--imu", imu, "--target", target,
                    "--rig", rig, "--out", out]
        if mode:
            args += ["--mode", mode]
    args += ["--rig", os.path.join(BASE, "rig_folder.yaml" if folder else "rig.yaml")] \
        if command == "detect" else []
    return [binary] + args + ["--quiet"]


def run_case(binary, row):
    name, flag, commands, expected = row
    failures = []
    with tempfile.TemporaryDirectory(prefix="malformed-") as scratch:
        path = special_path(name, scratch) if name.startswith("@") else os.path.join(CORPUS, name)
        for command in commands:
            out = os.path.join(scratch, "out-" + command.replace("/", "-"))
            argv = command_line(binary, command, flag, path, out)
            try:
                p = subprocess.run(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, timeout=TIMEOUT_S)
            except subprocess.TimeoutExpired:
                failures.append(f"{name} {command}: no answer within {TIMEOUT_S} s")
                continue
            text = p.stdout.decode(errors="replace")
            last = text.strip().splitlines()[-1] if text.strip() else "(no output)"
            sanitizer = next((l for l in text.splitlines() if "Sanitizer" in l and "ERROR" in l
                              or "runtime error:" in l), None)
            if sanitizer:  # the sanitizer build (tools/test.sh --sanitize) found something
                failures.append(f"{name} {command}: {sanitizer.strip()}")
            elif p.returncode < 0:
                failures.append(f"{name} {command}: killed by signal {-p.returncode}: {last}")
            elif p.returncode == 0:
                failures.append(f"{name} {command}: exit 0 (expected a refusal): {last}")
            elif expected not in text:
                failures.append(f"{name} {command}: the message lacks '{expected}': {last}")
            if flag != "out" and os.path.exists(out) and os.listdir(out):
                failures.append(f"{name} {command}: wrote {sorted(os.listdir(out))} to --out")
            if flag == "out" and open(path).read() != "a user's file\n":
                failures.append(f"{name} {command}: the user's file given as --out was changed")
            yield_line = f"{'FAIL' if failures and failures[-1].startswith(name + ' ' + command) else 'ok  '} " \
                         f"{command:9s} {name}: {last[:160]}"
            print(yield_line, flush=True)
    return failures


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    binary = sys.argv[1]
    rows = load_manifest()
    if len(sys.argv) > 2:
        rows = [r for r in rows if r[0] in sys.argv[2:]]
    classes = {}
    failures = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        for row, found in zip(rows, pool.map(lambda r: run_case(binary, r), rows)):
            kind = row[0].lstrip("@").split("_")[0]
            ok, total = classes.get(kind, (0, 0))
            classes[kind] = (ok + (not found), total + 1)
            failures += found
    runs = sum(len(r[2]) for r in rows)
    print(f"\n{len(rows)} cases, {runs} runs; by class (cases passed / cases):")
    for kind, (ok, total) in sorted(classes.items()):
        print(f"  {kind:10s} {ok}/{total}")
    if failures:
        print(f"\n{len(failures)} failures:")
        for f in failures:
            print("  " + f)
        sys.exit(1)


if __name__ == "__main__":
    main()
