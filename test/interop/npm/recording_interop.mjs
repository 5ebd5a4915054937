// Independent MCAP readers and writers against ours.
//
//   node recording_interop.mjs <build>/npm/node_modules <dir>
//
// <dir> holds what `recording_interop write` made: ours_{zstd,lz4,none}.mcap (recordings made by our
// Recorder component) and ours.json (every published message: topic, type, CDR bytes as hex, a few field
// values). This script
//   1. reads every record of each recording with McapStreamReader from @mcap/core, CRCs validated
//      (chunks decompressed by @mcap/support's handlers), and checks the record counts;
//   2. opens it with McapIndexedReader (summary, chunk and message indexes), checks profile ros2, schema
//      encoding ros2msg, message encoding cdr, the offered_qos_profiles metadata, the statistics, and reads
//      every message with CRC validation: its bytes must be what was published; it decodes it with
//      MessageReader of @foxglove/rosmsg2-serialization from the schema text stored in the file (parsed by
//      @foxglove/rosmsg), compares the field values of ours.json, and re-encodes it with MessageWriter: the
//      bytes must be identical (every field decoded, none lost);
//   3. writes MCAP files with @mcap/core's McapWriter the way other tools do (js_*.mcap: chunked zstd,
//      unchunked, chunked without any summary or index; each with a schemaless JSON channel, an
//      attachment and a metadata record) and js_expect.json, for `recording_interop check`.
// Any difference: a message saying what, exit 1. Missing packages: exit 1 too.
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const PACKAGES = ["@mcap/core", "@mcap/support", "@foxglove/rosmsg", "@foxglove/rosmsg2-serialization", "@foxglove/wasm-zstd"];
const RECORDINGS = ["ours_zstd.mcap", "ours_lz4.mcap", "ours_none.mcap"];

function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exit(1);
}

function loadPackages(nodeModules) {
  const buildDir = path.dirname(path.dirname(nodeModules));
  const setupHint =
    `run \`scripts/setup.sh ${buildDir}\` from the source root (it installs the npm packages of ` +
    `test/interop/npm/package-lock.json into ${path.dirname(nodeModules)})`;
  for (const name of PACKAGES) {
    if (!fs.existsSync(path.join(nodeModules, name, "package.json"))) {
      fail(`npm package ${name} is not installed in ${nodeModules}: ${setupHint}`);
    }
  }
  const here = path.dirname(fileURLToPath(import.meta.url));
  const lockSrc = path.join(here, "package-lock.json");
  const lockBuild = path.join(path.dirname(nodeModules), "package-lock.json");
  if (!fs.existsSync(lockBuild) || fs.readFileSync(lockSrc, "utf8") !== fs.readFileSync(lockBuild, "utf8")) {
    fail(`the npm packages in ${path.dirname(nodeModules)} are not those of ${lockSrc}: ${setupHint}`);
  }
  const require = createRequire(import.meta.url);
  const mods = {};
  for (const name of PACKAGES) {
    const dir = path.join(nodeModules, name);
    const version = JSON.parse(fs.readFileSync(path.join(dir, "package.json"), "utf8")).version;
    console.log(`using ${name} ${version}`);
    mods[name] = require(dir);
  }
  return mods;
}

const hex = (bytes) => Buffer.from(bytes.buffer, bytes.byteOffset, bytes.byteLength).toString("hex");
const equalBytes = (a, b) => a.byteLength === b.byteLength && Buffer.compare(Buffer.from(a), Buffer.from(b)) === 0;

/// The value at "a.b[2].c" (also "data.length") in a decoded message.
function at(obj, p) {
  let v = obj;
  for (const part of p.replace(/\[(\d+)\]/g, ".$1").split(".")) {
    if (v === undefined || v === null) return undefined;
    v = v[part];
  }
  return v;
}

// ---- 1 + 2: our recordings ------------------------------------------------------------------------

async function readOurs(mods, dir, decompressHandlers) {
  const { McapStreamReader, McapIndexedReader } = mods["@mcap/core"];
  const { parse } = mods["@foxglove/rosmsg"];
  const { MessageReader, MessageWriter } = mods["@foxglove/rosmsg2-serialization"];
  const expected = JSON.parse(fs.readFileSync(path.join(dir, "ours.json"), "utf8")).messages;
  const perTopic = new Map();
  for (const m of expected) {
    if (!perTopic.has(m.topic)) perTopic.set(m.topic, []);
    perTopic.get(m.topic).push(m);
  }
  let schemaText = undefined; // sensor_msgs/msg/Imu, reused by the writer part
  for (const name of RECORDINGS) {
    const file = path.join(dir, name);
    if (!fs.existsSync(file)) fail(`${file} is missing (recording_interop write makes it)`);
    const bytes = new Uint8Array(fs.readFileSync(file));

    // 1. Every record, streamed, CRCs validated.
    const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    stream.append(bytes);
    const counts = {};
    try {
      for (let r; (r = stream.nextRecord()); ) counts[r.type] = (counts[r.type] ?? 0) + 1;
    } catch (e) {
      fail(`${name}: McapStreamReader: ${e.message}`);
    }
    if (!stream.done()) fail(`${name}: McapStreamReader did not reach the Footer`);
    for (const [type, n] of [["Header", 1], ["DataEnd", 1], ["Statistics", 1], ["Footer", 1], ["Message", expected.length]]) {
      if (counts[type] !== n) fail(`${name}: ${counts[type] ?? 0} ${type} records, expected ${n} (${JSON.stringify(counts)})`);
    }
    for (const type of ["Schema", "Channel", "MessageIndex", "ChunkIndex", "SummaryOffset"]) {
      if (!(counts[type] > 0)) fail(`${name}: no ${type} record (${JSON.stringify(counts)})`);
    }
    console.log(`${name}: McapStreamReader read ${Object.values(counts).reduce((a, b) => a + b, 0)} records, CRCs valid: ${JSON.stringify(counts)}`);

    // 2. Indexed: summary, statistics, every message with CRC validation, decoded from the stored schema.
    const readable = {
      size: async () => BigInt(bytes.byteLength),
      read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
    };
    let reader;
    try {
      reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    } catch (e) {
      fail(`${name}: McapIndexedReader: ${e.message}`);
    }
    if (reader.header.profile !== "ros2") fail(`${name}: profile '${reader.header.profile}', expected ros2`);
    if (reader.statistics?.messageCount !== BigInt(expected.length)) {
      fail(`${name}: statistics say ${reader.statistics?.messageCount} messages, expected ${expected.length}`);
    }
    const codecs = new Map();
    for (const [id, ch] of reader.channelsById) {
      const schema = reader.schemasById.get(ch.schemaId);
      if (!schema) fail(`${name}: channel ${ch.topic} has no schema`);
      if (schema.encoding !== "ros2msg") fail(`${name}: ${ch.topic}: schema encoding '${schema.encoding}'`);
      if (ch.messageEncoding !== "cdr") fail(`${name}: ${ch.topic}: message encoding '${ch.messageEncoding}'`);
      const qos = ch.metadata.get("offered_qos_profiles");
      if (!qos || !/^- history: [12]\n  depth: \d+\n  reliability: [12]\n  durability: [12]\n/.test(qos)) {
        fail(`${name}: ${ch.topic}: offered_qos_profiles missing or not rosbag2's form: ${JSON.stringify(qos)}`);
      }
      const text = new TextDecoder().decode(schema.data);
      if (schema.name === "sensor_msgs/msg/Imu") schemaText = text;
      let defs;
      try {
        defs = parse(text, { ros2: true });
      } catch (e) {
        fail(`${name}: the ${schema.name} schema does not parse: ${e.message}`);
      }
      codecs.set(id, { topic: ch.topic, type: schema.name, reader: new MessageReader(defs), writer: new MessageWriter(defs) });
    }
    const seen = new Map();
    let total = 0;
    for await (const m of reader.readMessages({ validateCrcs: true })) {
      const c = codecs.get(m.channelId);
      const k = seen.get(c.topic) ?? 0;
      seen.set(c.topic, k + 1);
      const want = perTopic.get(c.topic)?.[k];
      if (!want) fail(`${name}: unexpected message ${k} on ${c.topic}`);
      const where = `${name}: ${c.topic} message ${k}`;
      if (c.type !== want.type) fail(`${where}: type ${c.type}, published as ${want.type}`);
      if (hex(m.data) !== want.cdr) fail(`${where}: bytes differ from what was published`);
      let decoded;
      try {
        decoded = c.reader.readMessage(m.data);
      } catch (e) {
        fail(`${where}: does not decode: ${e.message}`);
      }
      for (const [p, v] of Object.entries(want.checks)) {
        const got = at(decoded, p);
        if (got !== v) fail(`${where}: ${p} decoded ${got}, published ${v}`);
      }
      const again = c.writer.writeMessage(decoded);
      if (!equalBytes(again, m.data)) fail(`${where}: re-encoded ${again.byteLength} bytes differ from the ${m.data.byteLength} recorded`);
      ++total;
    }
    for (const [topic, list] of perTopic) {
      if ((seen.get(topic) ?? 0) !== list.length) fail(`${name}: ${seen.get(topic) ?? 0} messages on ${topic}, published ${list.length}`);
    }
    console.log(`${name}: McapIndexedReader: ${total} messages on ${codecs.size} channels, CRCs valid, every one decoded from the stored schema, field values and bytes as published`);
  }
  return schemaText;
}

// ---- 3: files written by @mcap/core -----------------------------------------------------------------

class MemoryWritable {
  constructor() {
    this.parts = [];
    this.pos = 0n;
  }
  async write(buffer) {
    this.parts.push(Buffer.from(buffer));
    this.pos += BigInt(buffer.byteLength);
  }
  position() {
    return this.pos;
  }
}

async function writeTheirs(mods, dir, imuSchema) {
  const { McapWriter } = mods["@mcap/core"];
  const { parse } = mods["@foxglove/rosmsg"];
  const { MessageWriter } = mods["@foxglove/rosmsg2-serialization"];
  const zstd = mods["@foxglove/wasm-zstd"];
  await zstd.isLoaded;
  const imuWriter = new MessageWriter(parse(imuSchema, { ros2: true }));
  const variants = [
    { name: "js_chunked_zstd.mcap", summary: true, compression: "zstd",
      options: { useChunks: true, chunkSize: 400, compressChunk: (d) => ({ compression: "zstd", compressedData: zstd.compress(d, 3) }) } },
    { name: "js_unchunked.mcap", summary: true, compression: null, options: { useChunks: false } },
    { name: "js_no_summary.mcap", summary: false, compression: "",
      options: { useChunks: true, chunkSize: 300, useStatistics: false, useSummaryOffsets: false, useChunkIndex: false,
                 useMessageIndex: false, useAttachmentIndex: false, useMetadataIndex: false, repeatSchemas: false,
                 repeatChannels: false } },
  ];
  const expect = { files: [] };
  for (const v of variants) {
    const sink = new MemoryWritable();
    const w = new McapWriter({ writable: sink, ...v.options });
    await w.start({ profile: "ros2", library: "@mcap/core (cornfusion interop test)" });
    const schemaId = await w.registerSchema({ name: "sensor_msgs/msg/Imu", encoding: "ros2msg", data: new TextEncoder().encode(imuSchema) });
    const imu = await w.registerChannel({ schemaId, topic: "/imu/data", messageEncoding: "cdr", metadata: new Map() });
    const notes = await w.registerChannel({ schemaId: 0, topic: "/notes", messageEncoding: "json", metadata: new Map([["origin", "js"]]) });
    const imuValues = [];
    for (let i = 0; i < 12; ++i) {
      const t = BigInt(2_000_000_000 + i * 10_000_000);
      const cov = Array.from({ length: 9 }, (_, j) => i * 0.125 + j * 0.0078125);
      const msg = {
        header: { stamp: { sec: 100 + i, nsec: 1000 * i }, frame_id: `imu_${i}` },
        orientation: { x: 0, y: 0, z: Math.sin(i), w: Math.cos(i) },
        orientation_covariance: cov,
        angular_velocity: { x: i, y: -i, z: 0.5 },
        angular_velocity_covariance: cov,
        linear_acceleration: { x: 0, y: 0, z: 9.75 + i / 64 },
        linear_acceleration_covariance: cov,
      };
      await w.addMessage({ channelId: imu, sequence: i, logTime: t, publishTime: t, data: imuWriter.writeMessage(msg) });
      imuValues.push({ frame_id: msg.header.frame_id, sec: 100 + i, nanosec: 1000 * i, orientation_z: msg.orientation.z,
                       orientation_covariance: cov, linear_acceleration_z: msg.linear_acceleration.z });
      if (i % 3 === 0) {
        await w.addMessage({ channelId: notes, sequence: i / 3, logTime: t + 1n, publishTime: t + 1n,
                             data: new TextEncoder().encode(JSON.stringify({ note: `step ${i}` })) });
      }
    }
    await w.addAttachment({ name: "calibration.yaml", logTime: 2_000_000_000n, createTime: 1_000_000_000n,
                            mediaType: "text/yaml", data: new TextEncoder().encode("k: [1, 0, 0]\n") });
    await w.addMetadata({ name: "robot", metadata: new Map([["serial", "42"], ["site", "field 1"]]) });
    await w.end();
    fs.writeFileSync(path.join(dir, v.name), Buffer.concat(sink.parts));
    expect.files.push({ name: v.name, messages: 16, topics: { "/imu/data": 12, "/notes": 4 }, attachments: 1, metadata: 1,
                        summary: v.summary, compression: v.compression, imu: imuValues });
    console.log(`wrote ${v.name} with @mcap/core's McapWriter (${sink.pos} bytes)`);
  }
  fs.writeFileSync(path.join(dir, "js_expect.json"), JSON.stringify(expect, null, 1));
}

const [nodeModules, dir] = process.argv.slice(2);
if (!nodeModules || !dir) fail("usage: node recording_interop.mjs <node_modules> <dir>");
const mods = loadPackages(path.resolve(nodeModules));
const decompressHandlers = await mods["@mcap/support"].loadDecompressHandlers();
const imuSchema = await readOurs(mods, dir, decompressHandlers);
if (!imuSchema) fail("no sensor_msgs/msg/Imu schema in our recordings");
await writeTheirs(mods, dir, imuSchema);
console.log("OK");
