// Writes tests/data/mcap/*.mcap with Foxglove's own MCAP writer (@mcap/core,
// MIT), so that rosbag2/MCAP tests read files from a writer other than
// lvicalib's. Run once, with the npm packages it needs:
//   npm install @mcap/core@2.2.2 @foxglove/wasm-zstd && node tools/write_mcap_fixtures.mjs DIR
// Each file holds /imu (3 sensor_msgs/msg/Imu), /points (2 PointCloud2 of
// two points, x y z float32, t uint32 ns, ring uint16) and /cam (2 mono8
// Image of 3x2), in little-endian CDR packed by hand below.
import { McapWriter } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";
import { writeFile } from "node:fs/promises";

class Buffer {
  constructor() { this.bytes = []; }
  align(n) { while ((this.bytes.length - 4) % n) this.bytes.push(0); }
  u8(v) { this.bytes.push(v & 255); }
  raw(a) { for (const b of a) this.bytes.push(b); }
  num(v, n, kind) {
    this.align(n);
    const dv = new DataView(new ArrayBuffer(n));
    if (kind === "f64") dv.setFloat64(0, v, true);
    else if (kind === "f32") dv.setFloat32(0, v, true);
    else if (kind === "i32") dv.setInt32(0, v, true);
    else if (kind === "u16") dv.setUint16(0, v, true);
    else dv.setUint32(0, v, true);
    this.raw(new Uint8Array(dv.buffer));
  }
  str(s) { const b = new TextEncoder().encode(s); this.num(b.length + 1, 4, "u32"); this.raw(b); this.u8(0); }
  bytesSeq(a) { this.num(a.length, 4, "u32"); this.raw(a); }
  header(sec, nsec, frame) { this.raw([0, 1, 0, 0]); this.num(sec, 4, "i32"); this.num(nsec, 4, "u32"); this.str(frame); }
  done() { return new Uint8Array(this.bytes); }
}

function imu(k) {
  const b = new Buffer();
  b.header(1700000000, 10000000 * k, "imu");
  for (const v of [0, 0, 0, 1, -1, 0, 0, 0, 0, 0, 0, 0, 0]) b.num(v, 8, "f64");
  for (const v of [0.1 * k, -0.2, 0.3]) b.num(v, 8, "f64");
  for (let i = 0; i < 9; i++) b.num(0, 8, "f64");
  for (const v of [0.01, 0.02, 9.81]) b.num(v, 8, "f64");
  for (let i = 0; i < 9; i++) b.num(0, 8, "f64");
  return b.done();
}

function cloud(k) {
  const b = new Buffer();
  b.header(1700000000, 10000000 * k + 5000000, "lidar");
  b.num(1, 4, "u32"); b.num(2, 4, "u32");
  const fields = [["x", 0, 7], ["y", 4, 7], ["z", 8, 7], ["t", 12, 6], ["ring", 16, 4]];
  b.num(fields.length, 4, "u32");
  for (const [name, off, type] of fields) { b.str(name); b.num(off, 4, "u32"); b.u8(type); b.num(1, 4, "u32"); }
  b.u8(0);
  b.num(18, 4, "u32"); b.num(36, 4, "u32");
  const pts = new Buffer();
  pts.bytes = [];
  const dv = new DataView(new ArrayBuffer(36));
  for (let i = 0; i < 2; i++) {
    dv.setFloat32(18 * i, 1 + i + k, true); dv.setFloat32(18 * i + 4, 2, true); dv.setFloat32(18 * i + 8, 3, true);
    dv.setUint32(18 * i + 12, 50000 * i, true); dv.setUint16(18 * i + 16, i, true);
  }
  b.bytesSeq(new Uint8Array(dv.buffer));
  b.u8(1);
  return b.done();
}

function image(k) {
  const b = new Buffer();
  b.header(1700000000, 10000000 * k + 2000000, "cam");
  b.num(2, 4, "u32"); b.num(3, 4, "u32"); b.str("mono8"); b.u8(0); b.num(3, 4, "u32");
  b.bytesSeq(new Uint8Array([k, 1, 2, 3, 4, 5]));
  return b.done();
}

async function write(path, options) {
  const chunks = [];
  const writable = { position: () => BigInt(chunks.reduce((n, c) => n + c.length, 0)), write: async (c) => { chunks.push(c.slice()); } };
  const w = new McapWriter({ writable, ...options });
  await w.start({ profile: "ros2", library: "@mcap/core 2.2.2 (tools/write_mcap_fixtures.mjs)" });
  const ids = {};
  for (const [topic, type] of [["/imu", "sensor_msgs/msg/Imu"], ["/points", "sensor_msgs/msg/PointCloud2"], ["/cam", "sensor_msgs/msg/Image"]]) {
    const schemaId = await w.registerSchema({ name: type, encoding: "ros2msg", data: new Uint8Array() });
    ids[topic] = await w.registerChannel({ topic, schemaId, messageEncoding: "cdr", metadata: new Map() });
  }
  let seq = 0;
  for (let k = 1; k <= 3; k++) {
    const t = 1700000000000000000n + BigInt(10000000 * k);
    await w.addMessage({ channelId: ids["/imu"], sequence: seq++, logTime: t, publishTime: t, data: imu(k) });
    if (k <= 2) {
      await w.addMessage({ channelId: ids["/cam"], sequence: seq++, logTime: t + 2000000n, publishTime: t, data: image(k) });
      await w.addMessage({ channelId: ids["/points"], sequence: seq++, logTime: t + 5000000n, publishTime: t, data: cloud(k) });
    }
  }
  await w.end();
  const total = chunks.reduce((n, c) => n + c.length, 0);
  const out = new Uint8Array(total);
  let at = 0;
  for (const c of chunks) { out.set(c, at); at += c.length; }
  await writeFile(path, out);
}

const dir = process.argv[2] ?? "tests/data/mcap";
await zstd.isLoaded;
await write(`${dir}/foxglove_zstd.mcap`, {
  chunkSize: 200,  // several chunks
  compressChunk: (data) => ({ compression: "zstd", compressedData: zstd.compress(data) }),
});
await write(`${dir}/foxglove_none.mcap`, { chunkSize: 1 << 20 });
// No chunks, no summary (a minimal writer, or a recording whose summary was lost).
await write(`${dir}/foxglove_unchunked.mcap`, { useChunks: false, useStatistics: false, useChunkIndex: false,
                                               useMessageIndex: false, useSummaryOffsets: false, repeatSchemas: false,
                                               repeatChannels: false });
