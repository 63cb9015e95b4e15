#!/usr/bin/python3
"""Writes the malformed-input corpus of this folder (run it from anywhere).

Usage: tests/data/malformed/make_corpus.py

Each case is one file or folder beside this script, listed in MANIFEST.tsv
with the flag it is given as (--bag, --cam, --imu, --target, --rig), the
commands it is run through, and a fragment that the error message must hold
(tests/malformed_corpus_test.py runs them). base/ holds the valid inputs the
other flags get. Everything is derived from a valid recording written with
Debian's python3-rosbag, so the corpus can be rewritten byte for byte.
"""
import math
import os
import shutil
import struct
import zlib

import rosbag
import rospy
from sensor_msgs.msg import CompressedImage, Image, Imu, PointCloud2, PointField
from std_msgs.msg import String

HERE = os.path.dirname(os.path.abspath(__file__))
ROWS = []  # (name, flag, commands, expected)
ALL = "info,detect,calibrate"
# The camera modes stop at "no board in any frame" (the corpus' frames are
# blank) before they read the LiDAR: LiDAR defects run the LiDAR-IMU mode.
LIDAR = "info,detect,calibrate/lidar-imu"


def case(name, flag, commands, expected):
    ROWS.append((name, flag, commands, expected))


def write(rel, data):
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    return path


def png(width, height):
    raw = b"".join(b"\0" + bytes((x * 16 + y * 8) & 255 for x in range(width)) for y in range(height))
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


W, H = 16, 12  # the base camera's resolution
T0 = 1000  # s


def stamp(k, rate):
    return rospy.Time.from_sec(T0 + k / rate)


def imu_msg(t, accel=(0.0, 0.0, 9.81), gyro=(0.0, 0.0, 0.0)):
    m = Imu()
    m.header.stamp = t
    m.header.frame_id = "imu"
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = gyro
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = accel
    return m


FIELDS = [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("t", 16, 6), ("ring", 20, 4)]


def cloud_msg(t, fields=FIELDS, point_step=24, n=64, data=None):
    m = PointCloud2()
    m.header.stamp = t
    m.header.frame_id = "os_sensor"
    m.height, m.width = 1, n
    m.fields = [PointField(name, off, dt, 1) for name, off, dt in fields]
    m.point_step, m.row_step = point_step, point_step * n
    if data is None:
        data = b"".join(struct.pack("<ffffIHxx", 2.0 + 0.01 * i, 0.5 * (i % 8), 0.3 * (i // 8), 10.0,
                                    i * 1000000, i % 8) for i in range(n))
    m.data = data
    m.is_dense = True
    return m


def image_msg(t, encoding="mono8", width=W, height=H, step=None, data=None):
    m = Image()
    m.header.stamp = t
    m.header.frame_id = "cam0"
    m.height, m.width, m.encoding = height, width, encoding
    m.step = width if step is None else step
    m.data = bytes((i * 7) & 255 for i in range(m.step * height)) if data is None else data
    return m


def compressed_msg(t, data, fmt="png"):
    m = CompressedImage()
    m.header.stamp = t
    m.header.frame_id = "cam0"
    m.format = fmt
    m.data = data
    return m


def raw(msg_class, serialized):
    return (msg_class._type, serialized, msg_class._md5sum, msg_class)


def serialize(msg):
    import io
    buf = io.BytesIO()
    msg.serialize(buf)
    return buf.getvalue()


def base_imu():
    """2 s at 200 Hz: 0.8 s still, then a turn about a tilted axis, so that
    calibrate gets past its still start and reads the camera and LiDAR."""
    out = []
    for k in range(400):
        t = k / 200.0
        w = 0.0 if t < 0.8 else 0.5 * math.sin(2 * math.pi * (t - 0.8))
        out.append(imu_msg(stamp(k, 200.0), gyro=(0.6 * w, 0.3 * w, w)))
    return out


def write_bag(rel, imu=None, clouds=None, images=None, extra=None, compression="bz2", camera="/cam0/image_raw"):
    """imu, clouds, images: lists of messages (or raw tuples) in time order.
    bz2 keeps the corpus small (the IMU stream repeats itself)."""
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    imu = base_imu() if imu is None else imu
    clouds = [cloud_msg(stamp(k, 10.0)) for k in range(20)] if clouds is None else clouds
    images = [image_msg(stamp(k, 20.0)) for k in range(40)] if images is None else images
    with rosbag.Bag(path, "w", compression=compression) as bag:
        items = [("/imu", m) for m in imu] + [("/points", m) for m in clouds] + [(camera, m) for m in images]
        items += extra or []
        def time_of(item):
            return item[2] if len(item) > 2 else item[1].header.stamp
        for item in sorted(items, key=lambda it: time_of(it).to_nsec()):
            topic, m, t = item[0], item[1], max(time_of(item), rospy.Time(1))
            bag.write(topic, m, t, raw=isinstance(m, tuple))
    return path


CAMCHAIN = """cam0:
  camera_model: pinhole
  intrinsics: [20.0, 20.0, 8.0, 6.0]
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  rostopic: {topic}
  resolution: [16, 12]
"""
IMU = """accelerometer_noise_density: 1.86e-03
accelerometer_random_walk: 4.33e-04
gyroscope_noise_density: 1.87e-04
gyroscope_random_walk: 2.66e-05
rostopic: /imu
update_rate: 200.0
"""
TARGET = """target_type: 'checkerboard'
targetCols: 6
targetRows: 7
rowSpacingMeters: 0.06
colSpacingMeters: 0.06
"""
RIG = """camchain: camchain.yaml
imu: imu.yaml
target: target.yaml
lidar:
  topic: {lidar}
  time_field: auto
  min_range_m: 0.5
  max_range_m: 120.0
board_extent_m: [-0.14, 0.44, -0.14, 0.50]
gravity_m_s2: 9.81
priors:
  T_I_L:
    rpy_deg: [0.0, 0.0, 0.0]
    xyz_m: [0.0, 0.0, 0.1]
    sigma_rpy_deg: [10, 10, 10]
    sigma_xyz_m: [0.2, 0.2, 0.2]
"""


def base():
    write("base/camchain.yaml", CAMCHAIN.format(topic="/cam0/image_raw"))
    write("base/camchain_folder.yaml", CAMCHAIN.format(topic="/cam0"))
    write("base/imu.yaml", IMU)
    write("base/target.yaml", TARGET)
    write("base/rig.yaml", RIG.format(lidar="/points"))
    write("base/rig_folder.yaml", RIG.format(lidar="/lidar").replace("camchain.yaml", "camchain_folder.yaml"))
    write_bag("base/recording.bag")


def top_level_records(data):
    """The records of a bag 2.0 file: op, header fields, where the data starts."""
    out, at = [], 13
    while at + 4 <= len(data):
        header_len = struct.unpack("<I", data[at:at + 4])[0]
        header, fields, i = data[at + 4:at + 4 + header_len], {}, 0
        while i < len(header):
            n = struct.unpack("<I", header[i:i + 4])[0]
            name, _, value = header[i + 4:i + 4 + n].partition(b"=")
            fields[name.decode()] = value
            i += 4 + n
        data_len_at = at + 4 + header_len
        data_len = struct.unpack("<I", data[data_len_at:data_len_at + 4])[0]
        out.append({"op": fields["op"][0], "fields": fields, "data_at": data_len_at + 4})
        at = data_len_at + 4 + data_len
    return out


def bags():
    good = open(write_bag("bag_valid_for_surgery.bag", compression="none"), "rb").read()
    os.remove(os.path.join(HERE, "bag_valid_for_surgery.bag"))
    write("bag_empty.bag", b"")
    case("bag_empty.bag", "bag", ALL, "bag_empty.bag")
    write("bag_text.bag", "this is not a bag\n")
    case("bag_text.bag", "bag", ALL, "bag_text.bag")
    write("bag_version_1_2.bag", b"#ROSBAG V1.2\n" + good[13:])
    case("bag_version_1_2.bag", "bag", ALL, "bag_version_1_2.bag")
    for pct in (2, 30, 70, 98):
        name = f"bag_truncated_{pct}.bag"
        write(name, good[: len(good) * pct // 100])
        case(name, "bag", ALL, name)
    # The index records at the end overwritten with zeros.
    write("bag_zeroed_index.bag", good[: len(good) * 9 // 10] + bytes(len(good) - len(good) * 9 // 10))
    case("bag_zeroed_index.bag", "bag", ALL, "bag_zeroed_index.bag")
    # The file header record's index position pointing past the end.
    at = good.index(b"index_pos=") + len(b"index_pos=")
    write("bag_index_past_end.bag", good[:at] + struct.pack("<Q", len(good) * 10) + good[at + 8:])
    case("bag_index_past_end.bag", "bag", ALL, "bag_index_past_end.bag")
    # Inside the first (uncompressed) chunk: rosbag trusts these lengths and
    # offsets (the fuzzer: a heap-buffer-overflow read in rosbag).
    records = top_level_records(good)
    chunk = next(r for r in records if r["op"] == 5)
    inner = chunk["data_at"] + 4 + struct.unpack("<I", good[chunk["data_at"]:chunk["data_at"] + 4])[0]
    write("bag_inner_record_past_chunk.bag", good[:inner] + struct.pack("<I", 0x7FFFFFF0) + good[inner + 4:])
    case("bag_inner_record_past_chunk.bag", "bag", ALL, "past the chunk's end")
    index = next(r for r in records if r["op"] == 4)
    entry = index["data_at"] + 8  # the first entry's offset, after its time
    write("bag_index_entry_offset.bag", good[:entry] + struct.pack("<I", 3) + good[entry + 4:])
    case("bag_index_entry_offset.bag", "bag", ALL, "where no record starts")
    for compression in ("bz2", "lz4"):
        name = f"bag_corrupt_{compression}_chunk.bag"
        src = open(write_bag(name, compression=compression), "rb").read()
        start = src.index(b"compression=" + compression.encode())
        # Garble the compressed bytes after the first chunk's header.
        mid = start + 200
        write(name, src[:mid] + bytes(b ^ 0x5A for b in src[mid:mid + 400]) + src[mid + 400:])
        case(name, "bag", ALL, name)
    # Inside a compressed chunk (the fuzzer, 2026-12-22: an lz4 bag whose
    # index entry pointed into the middle of a record made rosbag parse
    # message bytes as a header, a heap-buffer-overflow read in
    # ros::Header::parse).
    lz4 = open(write_bag("bag_lz4_for_surgery.bag", compression="lz4"), "rb").read()
    os.remove(os.path.join(HERE, "bag_lz4_for_surgery.bag"))
    lz4_records = top_level_records(lz4)
    index = next(r for r in lz4_records if r["op"] == 4)
    entry = index["data_at"] + 8
    write("bag_lz4_index_entry_offset.bag", lz4[:entry] + struct.pack("<I", 3) + lz4[entry + 4:])
    case("bag_lz4_index_entry_offset.bag", "bag", ALL, "where no record starts")
    # The first chunk's stated uncompressed size one byte short.
    at = lz4.index(b"size=") + len(b"size=")
    size = struct.unpack("<I", lz4[at:at + 4])[0]
    write("bag_lz4_chunk_size_short.bag", lz4[:at] + struct.pack("<I", size - 1) + lz4[at + 4:])
    case("bag_lz4_chunk_size_short.bag", "bag", ALL, "does not decompress to its stated")
    # The first chunk stating a gibibyte (the fuzzer, 2026-12-24: the readers
    # allocated a chunk's stated size before inflating it). lz4 cannot hold
    # it at all; bz2 could, so the bz2 chunk is inflated until it ends short.
    gib = (1 << 30) - 1
    write("bag_lz4_chunk_states_a_gibibyte.bag", lz4[:at] + struct.pack("<I", gib) + lz4[at + 4:])
    case("bag_lz4_chunk_states_a_gibibyte.bag", "bag", ALL, "bytes of lz4 can hold")
    bz2 = open(write_bag("bag_bz2_for_surgery.bag", compression="bz2"), "rb").read()
    os.remove(os.path.join(HERE, "bag_bz2_for_surgery.bag"))
    at = bz2.index(b"size=") + len(b"size=")
    write("bag_bz2_chunk_states_a_gibibyte.bag", bz2[:at] + struct.pack("<I", gib) + bz2[at + 4:])
    case("bag_bz2_chunk_states_a_gibibyte.bag", "bag", ALL, "a bz2 chunk says 1073741823 bytes")
    write_bag("bag_no_imu_topic.bag", imu=[])
    case("bag_no_imu_topic.bag", "bag", "detect,calibrate", "'/imu'")
    # /imu carries PointCloud2.
    write_bag("bag_imu_wrong_type.bag", imu=[], extra=[("/imu", cloud_msg(stamp(0, 1.0)))])
    case("bag_imu_wrong_type.bag", "bag", "info,detect,calibrate", "'/imu'")
    write_bag("bag_camera_is_string.bag", images=[],
              extra=[("/cam0/image_raw", String(data="frame"), stamp(0, 1.0))])
    case("bag_camera_is_string.bag", "bag", "detect,calibrate", "'/cam0/image_raw'")


def clouds():
    t = [stamp(k, 10.0) for k in range(20)]
    no_x = [(n, o, d) for n, o, d in FIELDS if n != "x"]
    write_bag("cloud_no_x_field.bag", clouds=[cloud_msg(s, fields=no_x) for s in t])
    case("cloud_no_x_field.bag", "bag", LIDAR, "no 'x' field")
    no_t = [(n, o, d) for n, o, d in FIELDS if n != "t"]
    write_bag("cloud_no_time_field.bag", clouds=[cloud_msg(s, fields=no_t) for s in t])
    case("cloud_no_time_field.bag", "bag", LIDAR, "'/points'")
    write_bag("cloud_point_step_0.bag", clouds=[cloud_msg(s, point_step=0) for s in t])
    case("cloud_point_step_0.bag", "bag", LIDAR, "point_step is 0")
    overlap = [("x", 0, 7), ("y", 2, 7), ("z", 8, 7), ("t", 16, 6)]
    write_bag("cloud_overlapping_fields.bag", clouds=[cloud_msg(s, fields=overlap) for s in t])
    case("cloud_overlapping_fields.bag", "bag", LIDAR, "overlap")
    dup = FIELDS + [("x", 12, 7)]
    write_bag("cloud_duplicate_x.bag", clouds=[cloud_msg(s, fields=dup) for s in t])
    case("cloud_duplicate_x.bag", "bag", LIDAR, "listed twice")
    as_int = [(n, o, 4 if n == "x" else d) for n, o, d in FIELDS]
    write_bag("cloud_x_is_uint16.bag", clouds=[cloud_msg(s, fields=as_int) for s in t])
    case("cloud_x_is_uint16.bag", "bag", LIDAR, "should be float32 or float64")
    past = [(n, 40 if n == "ring" else o, d) for n, o, d in FIELDS]
    write_bag("cloud_field_past_point_step.bag", clouds=[cloud_msg(s, fields=past) for s in t])
    case("cloud_field_past_point_step.bag", "bag", LIDAR, "runs past point_step")
    # Every cloud's data 10 bytes short of width * point_step.
    short = []
    for s in t:
        m = cloud_msg(s)
        m.data = m.data[:-10]
        short.append(m)
    write_bag("cloud_data_short.bag", clouds=short)
    case("cloud_data_short.bag", "bag", "detect,calibrate/lidar-imu", "'/points'")
    # The data array's length prefix says 0xF0000000 bytes.
    huge = []
    for s in t:
        b = serialize(cloud_msg(s, n=2))
        at = len(b) - 1 - 48 - 4  # is_dense (1), data (2 x 24), its length (4)
        assert struct.unpack("<I", b[at:at + 4])[0] == 48
        huge.append(raw(PointCloud2, b[:at] + struct.pack("<I", 0xF0000000) + b[at + 4:]))
    write_bag("cloud_length_prefix_3_75GB.bag", clouds=[],
              extra=[("/points", m, s) for m, s in zip(huge, t)])
    case("cloud_length_prefix_3_75GB.bag", "bag", "detect,calibrate/lidar-imu", "'/points'")
    nan = struct.pack("<f", float("nan"))
    nan_data = b"".join(nan * 4 + struct.pack("<IHxx", i, 0) for i in range(64))
    write_bag("cloud_all_nan.bag", clouds=[cloud_msg(s, data=nan_data) for s in t])
    case("cloud_all_nan.bag", "bag", "detect,calibrate/lidar-imu", "'/points'")


def images():
    t = [stamp(k, 20.0) for k in range(40)]
    write_bag("image_unknown_encoding.bag", images=[image_msg(s, encoding="yuv422_weird") for s in t])
    case("image_unknown_encoding.bag", "bag", "detect,calibrate", "yuv422_weird")
    write_bag("image_data_short.bag", images=[image_msg(s, data=b"\x01" * 20) for s in t])
    case("image_data_short.bag", "bag", "detect,calibrate", "'/cam0/image_raw'")
    write_bag("image_step_zero.bag", images=[image_msg(s, step=0, data=b"") for s in t])
    case("image_step_zero.bag", "bag", "detect,calibrate", "'/cam0/image_raw'")
    write_bag("image_wrong_resolution.bag", images=[image_msg(s, width=8, height=6) for s in t])
    case("image_wrong_resolution.bag", "bag", "detect,calibrate", "8x6")
    cam = "/cam0/image_raw/compressed"
    write_bag("image_compressed_garbage.bag", camera=cam,
              images=[compressed_msg(s, b"\x13\x37" * 50) for s in t])
    case("image_compressed_garbage.bag", "bag", "detect,calibrate", "no complete PNG or JPEG header")
    tiff = b"II*\x00\x08\x00\x00\x00" + bytes(64)
    write_bag("image_compressed_tiff.bag", camera=cam, images=[compressed_msg(s, tiff) for s in t])
    case("image_compressed_tiff.bag", "bag", "detect,calibrate", "no complete PNG or JPEG header")
    big = bytearray(png(W, H))
    big[16:24] = struct.pack(">II", 20000, 20000)
    write_bag("image_png_20000x20000.bag", camera=cam, images=[compressed_msg(s, bytes(big)) for s in t])
    case("image_png_20000x20000.bag", "bag", "detect,calibrate", "20000x20000")
    write_bag("image_compressed_empty.bag", camera=cam, images=[compressed_msg(s, b"") for s in t])
    case("image_compressed_empty.bag", "bag", "detect,calibrate", "empty compressed payload")
    write_bag("image_format_bmp.bag", camera=cam, images=[compressed_msg(s, png(W, H), fmt="bmp") for s in t])
    case("image_format_bmp.bag", "bag", "detect,calibrate", "compressed format 'bmp'")


def imu_streams():
    def edited(edit):
        msgs = base_imu()
        for k, m in enumerate(msgs):
            edit(k, m)
        return msgs
    nan = float("nan")
    def set_nan(k, m):
        m.linear_acceleration.x = nan
    write_bag("imu_nan.bag", imu=edited(set_nan))
    case("imu_nan.bag", "bag", "info,detect,calibrate", "'/imu'")
    def zero_accel(k, m):
        m.linear_acceleration.x = m.linear_acceleration.y = m.linear_acceleration.z = 0.0
    write_bag("imu_all_zero_accel.bag", imu=edited(zero_accel))
    case("imu_all_zero_accel.bag", "bag", "calibrate", "the accelerometer is all zero")
    def in_g(k, m):
        m.linear_acceleration.z /= 9.81
    write_bag("imu_accel_in_g.bag", imu=edited(in_g))
    case("imu_accel_in_g.bag", "bag", "calibrate", "looks like g, not m/s^2")
    def stamp_zero(k, m):
        if k == 0:
            m.header.stamp = rospy.Time(0)
    write_bag("imu_stamp_zero.bag", imu=edited(stamp_zero))
    case("imu_stamp_zero.bag", "bag", "calibrate", "'/imu'")
    def constant(k, m):
        m.header.stamp = rospy.Time(T0)
    write_bag("imu_constant_stamp.bag", imu=edited(constant))
    case("imu_constant_stamp.bag", "bag", "calibrate", "'/imu'")
    write_bag("imu_three_samples.bag", imu=base_imu()[:3])
    case("imu_three_samples.bag", "bag", "calibrate", "'/imu'")
    # IMU stamps an hour away from the camera's and the LiDAR's.
    def other_clock(k, m):
        m.header.stamp = rospy.Time.from_sec(T0 + 3600 + k / 200.0)
    write_bag("imu_other_clock.bag", imu=edited(other_clock))
    case("imu_other_clock.bag", "bag", "calibrate,calibrate/lidar-imu", "not on one clock")


def yaml_files():
    cam = CAMCHAIN.format(topic="/cam0/image_raw")
    def bad(name, text, expected, flag="cam", commands="detect,calibrate"):
        write(name, text)
        case(name, flag, commands, expected)
    bad("camchain_missing_rostopic.yaml", cam.replace("  rostopic: /cam0/image_raw\n", ""), "missing key 'cam0.rostopic'")
    bad("camchain_three_intrinsics.yaml", cam.replace("[20.0, 20.0, 8.0, 6.0]", "[20.0, 20.0, 8.0]"), "cam0.intrinsics")
    bad("camchain_coeffs_without_model.yaml", cam.replace("  distortion_model: radtan\n", ""), "distortion_model")
    bad("camchain_duplicate_key.yaml", cam + "  rostopic: /cam1/image_raw\n", "appears twice")
    bad("camchain_principal_point_outside.yaml", cam.replace("8.0, 6.0]", "80.0, 6.0]"), "principal point")
    bad("camchain_not_a_rotation.yaml", cam + "  T_cam_imu:\n  - [1, 1, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, 1]\n",
        "T_cam_imu")
    bad("camchain_syntax_error.yaml", "cam0: [1, 2\n", "YAML syntax error at line")
    bad("camchain_nan_focal.yaml", cam.replace("[20.0, 20.0", "[.nan, 20.0"), "cam0.intrinsics")
    bomb = "cam0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]\n" for i in range(1, 12))
    bad("camchain_alias_bomb.yaml", bomb.replace("cam0: &a0", "a0: &a0"), "camchain_alias_bomb.yaml")
    bad("camchain_nested_10000.yaml", "cam0: " + "[" * 10000 + "]" * 10000 + "\n", "camchain_nested_10000.yaml")
    bad("camchain_binary.yaml", bytes(range(256)) * 4, "camchain_binary.yaml")
    bad("imu_negative_noise.yaml", IMU.replace("gyroscope_noise_density: 1.87e-04", "gyroscope_noise_density: -1.87e-04"),
        "gyroscope_noise_density", flag="imu", commands="calibrate")
    bad("imu_missing_rate.yaml", IMU.replace("update_rate: 200.0\n", ""), "update_rate", flag="imu", commands="calibrate")
    bad("imu_rate_text.yaml", IMU.replace("update_rate: 200.0", "update_rate: fast"), "update_rate", flag="imu",
        commands="calibrate")
    bad("imu_duplicate_key.yaml", IMU + "rostopic: /imu1\n", "appears twice", flag="imu", commands="calibrate")
    bad("target_aprilgrid_spacing.yaml", "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 1.5\n",
        "tagSpacing", flag="target")
    bad("target_zero_spacing.yaml", TARGET.replace("rowSpacingMeters: 0.06", "rowSpacingMeters: 0"), "rowSpacingMeters",
        flag="target")
    bad("target_even_board.yaml", TARGET.replace("targetRows: 7", "targetRows: 6"), "target_even_board.yaml",
        flag="target")
    bad("target_huge_board.yaml", TARGET.replace("targetCols: 6", "targetCols: 100000"), "targetCols", flag="target")
    # The corpus' rig files sit beside base/, so they name its files.
    rig = RIG.format(lidar="/points").replace(": camchain.yaml", ": base/camchain.yaml").replace(
        ": imu.yaml", ": base/imu.yaml").replace(": target.yaml", ": base/target.yaml")
    bad("rig_unknown_key.yaml", rig + "lidar_topic: /points\n", "lidar_topic", flag="rig", commands="calibrate")
    bad("rig_bad_time_unit.yaml", rig.replace("time_field: auto", "time_field: {name: t, unit: fortnights, base: relative}"),
        "fortnights", flag="rig", commands="calibrate")
    bad("rig_negative_range.yaml", rig.replace("min_range_m: 0.5", "min_range_m: -1"), "min_range_m", flag="rig",
        commands="calibrate")
    bad("rig_missing_camchain.yaml", rig.replace("camchain: base/camchain.yaml", "camchain: nowhere.yaml"), "nowhere.yaml",
        flag="rig", commands="calibrate")


def pcd_header(fields="x y z t", size="4 4 4 4", typ="F F F U", count="1 1 1 1", points=3, data="ascii"):
    return (f"VERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {typ}\nCOUNT {count}\nWIDTH {points}\nHEIGHT 1\n"
            f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n")


def folders():
    def folder(name, pcd=None, imu=None, stamps=None, image=True):
        root = os.path.join(HERE, name)
        shutil.rmtree(root, ignore_errors=True)
        for k in range(20):
            stamp_ns = T0 * 10**9 + k * 100000000
            if pcd is None:
                write(f"{name}/lidar/{stamp_ns}.csv", "x,y,z,intensity,ring,dt_ns\n" + "".join(
                    f"{2 + 0.01 * i},{0.5 * (i % 8)},{0.3 * (i // 8)},10,{i % 8},{i * 1000000}\n"
                    for i in range(64)))
            else:
                write(f"{name}/lidar/{stamp_ns}.pcd", pcd)
        imu_text = imu if imu is not None else "t_ns,wx,wy,wz,ax,ay,az\n" + "".join(
            f"{m.header.stamp.to_nsec()},{m.angular_velocity.x},{m.angular_velocity.y},{m.angular_velocity.z},"
            f"0,0,9.81\n" for m in base_imu())
        write(f"{name}/imu.csv", imu_text)
        write(f"{name}/cam0/stamps.csv", stamps if stamps is not None else f"t_ns,file\n{T0 * 10**9},000000.png\n")
        if image:
            write(f"{name}/cam0/000000.png", png(W, H))
    ok_body = "1 2 3 0\n4 5 6 1000\n7 8 9 2000\n"
    folder("folder_pcd_no_fields", pcd=pcd_header().replace("FIELDS x y z t\n", "") + ok_body)
    case("folder_pcd_no_fields", "bag", LIDAR, "FIELDS")
    folder("folder_pcd_points_4e9", pcd=pcd_header(points=4000000000, data="binary") + "\0" * 48)
    case("folder_pcd_points_4e9", "bag", LIDAR, ".pcd")
    folder("folder_pcd_size_count_overflow",
           pcd=pcd_header(count="1 1 1 1073741824", data="binary") + "\0" * 48)
    case("folder_pcd_size_count_overflow", "bag", LIDAR, ".pcd")
    folder("folder_pcd_truncated_binary", pcd=pcd_header(data="binary") + "\0" * 20)
    case("folder_pcd_truncated_binary", "bag", LIDAR, ".pcd")
    folder("folder_pcd_bad_lzf",
           pcd=pcd_header(data="binary_compressed").encode() + struct.pack("<II", 16, 48) + b"\xff" * 16)
    case("folder_pcd_bad_lzf", "bag", LIDAR, ".pcd")
    folder("folder_pcd_ascii_text_value", pcd=pcd_header() + "1 2 3 0\n4 five 6 1000\n7 8 9 2000\n")
    case("folder_pcd_ascii_text_value", "bag", LIDAR, ".pcd")
    folder("folder_pcd_type_mismatch", pcd=pcd_header(typ="F F F X") + ok_body)
    case("folder_pcd_type_mismatch", "bag", LIDAR, ".pcd")
    folder("folder_imu_bad_header", imu="time,gx,gy,gz,ax,ay,az\n1,0,0,0,0,0,9.81\n")
    case("folder_imu_bad_header", "bag", ALL, "imu.csv")
    folder("folder_stamps_bad_header", stamps="stamp,image\n1,000000.png\n")
    case("folder_stamps_bad_header", "bag", ALL, "stamps.csv")
    folder("folder_stamps_missing_image", stamps=f"t_ns,file\n{T0 * 10**9},nowhere.png\n", image=False)
    case("folder_stamps_missing_image", "bag", "detect,calibrate", "nowhere.png")
    folder("folder_stamps_names_a_folder", stamps=f"t_ns,file\n{T0 * 10**9},.\n", image=False)
    case("folder_stamps_names_a_folder", "bag", "detect,calibrate", "is a folder, not a file")


def main():
    for entry in os.listdir(HERE):
        path = os.path.join(HERE, entry)
        if entry in ("make_corpus.py", "README.md"):
            continue
        shutil.rmtree(path) if os.path.isdir(path) else os.remove(path)
    base()
    bags()
    clouds()
    images()
    imu_streams()
    yaml_files()
    folders()
    # Paths: made by the test itself (git keeps no FIFOs or unreadable files).
    for name, flag, commands, expected in [
            ("@fifo.bag", "bag", ALL, "not a regular file"),
            ("@folder_as_camchain", "cam", "detect,calibrate", "is a folder"),
            ("@missing.bag", "bag", ALL, "no such file"),
            ("@fifo_named_pcd", "bag", LIDAR, ".pcd"),
            ("@out_is_a_file", "out", "detect,calibrate", "out_is_a_file")]:
        case(name, flag, commands, expected)
    with open(os.path.join(HERE, "MANIFEST.tsv"), "w") as f:
        f.write("# file\tgiven as\tcommands\tthe error must contain\n")
        for row in ROWS:
            f.write("\t".join(row) + "\n")
    print(f"{len(ROWS)} cases")


if __name__ == "__main__":
    main()
