#!/usr/bin/python3
"""Seed corpora for the libFuzzer targets of fuzz/ (tools/fuzz.sh calls it).

Usage: tools/fuzz_seeds.py OUT_DIR

Writes OUT_DIR/<target>/ for every target: small inputs taken from the
tests' data and formats (real PCD scans cut to a few points, bags written by
python3-rosbag with each chunk compression, the malformed-input corpus'
YAML, the shipped rig example, PNG and JPEG payloads), each a few KB, so
that the fuzzers start from every branch of a parser quickly.
"""
import os
import struct
import sys
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def png(width, height, gray=True, color_type=None, depth=8, filters=(0,)):
    color_type = (0 if gray else 2) if color_type is None else color_type
    row_bytes = width * {0: 1, 2: 3, 4: 2, 6: 4}[color_type] * depth // 8
    # Any bytes are valid filtered data, so each row may name any filter.
    raw = b"".join(bytes([filters[y % len(filters)]]) + bytes((x * 37 + y * 11) & 255 for x in range(row_bytes))
                   for y in range(height))
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    ihdr = struct.pack(">IIBBBBB", width, height, depth, color_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


# A baseline JPEG of 8x8 gray pixels, written by OpenCV (cv::imencode, quality 90).
def jpeg_from_tests():
    path = os.path.join(ROOT, "tests/data/real/opencv_stereo_chessboard")
    for name in sorted(os.listdir(path)) if os.path.isdir(path) else []:
        if name.endswith((".jpg", ".jpeg")):
            data = open(os.path.join(path, name), "rb").read()
            # Header segments up to the first scan plus a little of it: the
            # size peek and the decoder's error paths start from here.
            sos = data.find(b"\xff\xda")
            return data[: sos + 600] + b"\xff\xd9" if sos > 0 else data[:4000]
    return None


def lzf_literal(data):
    """LZF with literal runs only (valid input for any LZF decompressor)."""
    out = bytearray()
    for i in range(0, len(data), 32):
        run = data[i:i + 32]
        out.append(len(run) - 1)
        out += run
    return bytes(out)


def pcd_seeds(out):
    real = [
        "tests/data/real/nebula_vlp16_scan/1673400472138016708.pcd",
        "tests/data/real/opencalib_lidar64_ins/top_center_lidar/2021-10-26-16-21-29-468.pcd",
    ]
    for k, rel in enumerate(real):
        data = open(os.path.join(ROOT, rel), "rb").read()
        header_end = data.index(b"DATA ")
        header_end = data.index(b"\n", header_end) + 1
        header = data[:header_end].decode()
        lines = header.splitlines()
        get = lambda key: next(l.split()[1:] for l in lines if l.startswith(key))
        sizes = [int(s) for s in get("SIZE")]
        counts = [int(c) for c in get("COUNT")]
        step = sum(s * c for s, c in zip(sizes, counts))
        body = data[header_end:]
        n = 6
        if "binary_compressed" in lines[-1]:
            csize, usize = struct.unpack("<II", body[:8])
            # Decompress with a tiny LZF decoder, then keep n points per field.
            soa = lzf_decompress(body[8:8 + csize], usize)
            points = usize // step
            cols, at = [], 0
            for s, c in zip(sizes, counts):
                cols.append(soa[at:at + points * s * c][: n * s * c])
                at += points * s * c
            aos = b"".join(b"".join(col[i * s * c:(i + 1) * s * c] for col, s, c in zip(cols, sizes, counts))
                           for i in range(n))
        else:
            aos = body[: n * step]
        def hdr(kind):
            text = []
            for l in lines:
                if l.startswith(("WIDTH", "POINTS")):
                    text.append(l.split()[0] + " %d" % n)
                elif l.startswith("DATA"):
                    text.append("DATA " + kind)
                else:
                    text.append(l)
            return ("\n".join(text) + "\n").encode()
        write(f"{out}/pcd_fuzzer/real{k}_binary.pcd", hdr("binary") + aos)
        soa = b"".join(b"".join(aos[i * step + off:i * step + off + s * c] for i in range(n))
                       for off, s, c in offsets(sizes, counts))
        comp = lzf_literal(soa)
        write(f"{out}/pcd_fuzzer/real{k}_compressed.pcd",
              hdr("binary_compressed") + struct.pack("<II", len(comp), len(soa)) + comp)
    write(f"{out}/pcd_fuzzer/ascii.pcd",
          "VERSION 0.7\nFIELDS x y z intensity t\nSIZE 4 4 4 4 4\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n"
          "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
          "1 2 3 10 0\n4 5 6 20 50000\n7 8 9 30 100000\n")


def offsets(sizes, counts):
    at = 0
    for s, c in zip(sizes, counts):
        yield at, s, c
        at += s * c


def lzf_decompress(data, size):
    out = bytearray()
    i = 0
    while i < len(data) and len(out) < size:
        ctrl = data[i]
        i += 1
        if ctrl < 32:
            out += data[i:i + ctrl + 1]
            i += ctrl + 1
        else:
            length = ctrl >> 5
            ref = len(out) - ((ctrl & 0x1F) << 8) - 1
            if length == 7:
                length += data[i]
                i += 1
            ref -= data[i]
            i += 1
            for _ in range(length + 2):
                out.append(out[ref])
                ref += 1
    return bytes(out)


def bag_seeds(out):
    import rosbag
    import rospy
    from sensor_msgs.msg import Imu, PointCloud2, PointField, Image, CompressedImage
    for compression in ("none", "bz2", "lz4"):
        path = f"{out}/bag_fuzzer/{compression}.bag"
        os.makedirs(os.path.dirname(path), exist_ok=True)
        bag = rosbag.Bag(path, "w", compression=compression)
        for k in range(3):
            t = rospy.Time(1, 10000000 * (k + 1))
            imu = Imu()
            imu.header.stamp = t
            imu.linear_acceleration.z = 9.81
            bag.write("/imu", imu, t)
            cloud = PointCloud2()
            cloud.header.stamp = t
            cloud.header.frame_id = "os"
            cloud.height, cloud.width = 1, 2
            cloud.fields = [PointField("x", 0, 7, 1), PointField("y", 4, 7, 1), PointField("z", 8, 7, 1),
                            PointField("t", 12, 6, 1), PointField("ring", 16, 4, 1)]
            cloud.point_step, cloud.row_step = 18, 36
            cloud.data = struct.pack("<fffIH", 1, 2, 3, 0, 0) + struct.pack("<fffIH", 4, 5, 6, 50000, 1)
            bag.write("/points", cloud, t)
            img = Image()
            img.header.stamp = t
            img.height, img.width, img.encoding, img.step = 2, 3, "mono8", 3
            img.data = bytes(range(6))
            bag.write("/cam0/image_raw", img, t)
            comp = CompressedImage()
            comp.header.stamp = t
            comp.format = "png"
            comp.data = png(4, 3)
            bag.write("/cam1/image_raw/compressed", comp, t)
        bag.close()


def cdr_header(stamp_sec, nanosec, frame_id):
    """Little-endian CDR: encapsulation, std_msgs/msg/Header; alignment is
    relative to the end of the encapsulation (4 bytes)."""
    b = bytearray(b"\x00\x01\x00\x00") + struct.pack("<iI", stamp_sec, nanosec)
    f = frame_id.encode() + b"\x00"
    b += struct.pack("<I", len(f)) + f
    return b


def cdr_align(b, n):
    while (len(b) - 4) % n:
        b.append(0)
    return b


def ros2_messages(k):
    """Imu, PointCloud2, Image and CompressedImage of step k, in CDR."""
    imu = cdr_align(cdr_header(1, 10000000 * (k + 1), "imu"), 8)
    imu += struct.pack("<4d", 0, 0, 0, 1) + struct.pack("<9d", -1, *[0] * 8)
    imu += struct.pack("<3d", 0.1, 0.2, 0.3) + struct.pack("<9d", *[0] * 9)
    imu += struct.pack("<3d", 0, 0, 9.81) + struct.pack("<9d", *[0] * 9)
    cloud = cdr_align(cdr_header(1, 10000000 * (k + 1), "os"), 4)
    cloud += struct.pack("<III", 1, 2, 5)
    for name, off, dt in (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("t", 12, 6), ("ring", 16, 4)):
        cdr_align(cloud, 4)
        n = name.encode() + b"\x00"
        cloud += struct.pack("<I", len(n)) + n
        cdr_align(cloud, 4)
        cloud += struct.pack("<IBxxxI", off, dt, 1)
    cloud += b"\x00"
    cdr_align(cloud, 4)
    data = struct.pack("<fffIH", 1, 2, 3, 0, 0) + struct.pack("<fffIH", 4, 5, 6, 50000, 1)
    cloud += struct.pack("<II", 18, 36) + struct.pack("<I", len(data)) + data + b"\x01"
    img = cdr_header(1, 10000000 * (k + 1), "cam")
    cdr_align(img, 4)
    img += struct.pack("<II", 2, 3) + struct.pack("<I", 6) + b"mono8\x00"
    img += b"\x00"
    cdr_align(img, 4)
    img += struct.pack("<I", 3) + struct.pack("<I", 6) + bytes(range(6))
    comp = cdr_header(1, 10000000 * (k + 1), "cam")
    cdr_align(comp, 4)
    comp += struct.pack("<I", 4) + b"png\x00"
    p = png(4, 3)
    comp += struct.pack("<I", len(p)) + p
    return [bytes(imu), bytes(cloud), bytes(img), bytes(comp)]


def ros2_seeds(out):
    import sqlite3
    for i, m in enumerate(ros2_messages(0)):
        write(f"{out}/ros2_message_fuzzer/{i}.bin", bytes([i]) + m)
    path = f"{out}/rosbag2_fuzzer/small.db3"
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if os.path.exists(path):
        os.remove(path)
    db = sqlite3.connect(path)
    db.executescript(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
        "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
        "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
        "data BLOB NOT NULL);")
    types = ["sensor_msgs/msg/Imu", "sensor_msgs/msg/PointCloud2", "sensor_msgs/msg/Image",
             "sensor_msgs/msg/CompressedImage"]
    names = ["/imu", "/points", "/cam0/image_raw", "/cam1/image_raw/compressed"]
    for i, (n, t) in enumerate(zip(names, types)):
        db.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '')", (i + 1, n, t))
    for k in range(3):
        for i, m in enumerate(ros2_messages(k)):
            db.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
                       (i + 1, 1000000000 + 10000000 * (k + 1), m))
    db.commit()
    db.close()


def mcap_seeds(out):
    """The MCAP files of tests/data/mcap (Foxglove's writer: zstd chunks,
    plain chunks, no chunks)."""
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "mcap")
    for name in sorted(os.listdir(src)):
        if name.endswith(".mcap"):
            with open(os.path.join(src, name), "rb") as f:
                write(f"{out}/mcap_fuzzer/{name}", f.read())


def mcap_chunk_seeds(out):
    """mcap_chunk_fuzzer's input: a compression byte (0 none, 1 zstd, 2 lz4),
    then Message records on the harness's channels 1-3 (/imu, /points, /cam)
    carrying valid CDR."""
    records = b""
    for k in range(3):
        for channel, m in enumerate(ros2_messages(k)[:3], start=1):
            t = 1000000000 + 10000000 * (k + 1)
            body = struct.pack("<HIQQ", channel, k, t, t) + m
            records += struct.pack("<BQ", 0x05, len(body)) + body
    for c in range(3):
        write(f"{out}/mcap_chunk_fuzzer/seed_{c}", bytes([c]) + records)


def folder_seeds(out):
    # FuzzedDataProvider: strings from the front, each ended by a backslash
    # and another byte; the presence flags from the back, last file first.
    imu = "t_ns,wx,wy,wz,ax,ay,az\n1000000000,0.001,-0.002,0.0003,0.01,0.02,9.81\n" \
          "1005000000,0.001,-0.002,0.0003,0.01,0.02,9.81\n"
    scan = "x,y,z,intensity,ring,dt_ns\n1,2,3,10,0,0\n4,5,6,20,1,50000\n"
    stamps = "t_ns,file\n1000000000,000000.png\n"
    seed = (imu + "\\n" + scan + "\\n" + stamps).encode() + b"\x01\x01\x01"
    write(f"{out}/folder_fuzzer/all.bin", seed)
    write(f"{out}/folder_fuzzer/imu_only.bin", (imu + "\\n\\n").encode() + b"\x00\x00\x01")


def image_seeds(out):
    # Consumed from the back: compressed?, format index, expected size?
    write(f"{out}/image_fuzzer/png_gray.bin", png(5, 4) + b"\x00\x00\x01")
    write(f"{out}/image_fuzzer/png_colour.bin", png(4, 4, gray=False) + b"\x00\x00\x01")
    jpeg = jpeg_from_tests()
    if jpeg:
        write(f"{out}/image_fuzzer/jpeg.bin", jpeg + b"\x00\x01\x01")
    write(f"{out}/image_fuzzer/raw.bin", bytes(range(64)) + b"\x00\x03\x04\x04\x01\x00")


def png_seeds(out):
    # Every colour type the fast decoder handles, at both depths, rows with
    # all five filters; and one it hands to OpenCV (gray + alpha).
    for color_type in (0, 2, 6):
        for depth in (8, 16):
            write(f"{out}/png_fuzzer/ct{color_type}_{depth}.png",
                  png(7, 6, color_type=color_type, depth=depth, filters=(0, 1, 2, 3, 4)))
    write(f"{out}/png_fuzzer/ct4_8.png", png(5, 3, color_type=4, filters=(4,)))


def pointcloud_seeds(out):
    write(f"{out}/pointcloud_fuzzer/zeros.bin", bytes(64))
    write(f"{out}/pointcloud_fuzzer/ramp.bin", bytes(range(256)))


POSE = "\n".join("  - [%s]" % ", ".join("1.0" if i == j else "0.0" for j in range(4)) for i in range(4))
GT = f"""T_I_L:
{POSE}
T_I_C:
{POSE}
board:
  T_W_B:
{POSE}
dt_I_C_s: 0.0
dt_I_L_s: 0.0
gravity_W: [0, 0, -9.81]
imu:
  initial_gyro_bias: [0, 0, 0]
  initial_accel_bias: [0, 0, 0]
"""


def yaml_seeds(out):
    # The malformed-input corpus' valid base files and its malformed YAML
    # cases (tests/data/malformed), the shipped rig example.
    corpus = os.path.join(ROOT, "tests/data/malformed")
    for target, prefix in (("camchain", "camchain"), ("imu", "imu"), ("target", "target"), ("rig", "rig")):
        for name in sorted(os.listdir(corpus)) + [f"base/{prefix}.yaml"]:
            if name.startswith(prefix) and name.endswith(".yaml") or name == f"base/{prefix}.yaml":
                data = open(os.path.join(corpus, name), "rb").read()
                if len(data) <= 65536:
                    write(f"{out}/{target}_yaml_fuzzer/{os.path.basename(name)}", data)
    write(f"{out}/rig_yaml_fuzzer/rig.example.yaml", open(os.path.join(ROOT, "configs/rig.example.yaml")).read())
    write(f"{out}/ground_truth_yaml_fuzzer/gt.yaml", GT)
    header = "t_ns,px,py,pz,qx,qy,qz,qw,vx,vy,vz,bgx,bgy,bgz,bax,bay,baz\n"
    rows = "".join("%d,0.%d,0,1.3,0,0,0.6,0.8,1,0,0,0.002,-0.003,0.0015,0.05,-0.04,0.08\n" % (1700000000000000000 + 2500000 * k, k)
                   for k in range(4))
    write(f"{out}/truth_trajectory_fuzzer/gt_trajectory.csv", "# truth\n" + header + rows)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    pcd_seeds(out)
    bag_seeds(out)
    ros2_seeds(out)
    mcap_seeds(out)
    mcap_chunk_seeds(out)
    folder_seeds(out)
    image_seeds(out)
    png_seeds(out)
    pointcloud_seeds(out)
    yaml_seeds(out)


if __name__ == "__main__":
    main()
