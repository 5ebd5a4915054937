// An independent ROS 2 CDR implementation reads and writes our messages.
//
//   node rosmsg2_interop.mjs <build>/npm/node_modules <dir>
//
// <dir> holds what `npm_interop_messages write` made: <name>.cdr (our PubSubType's payload) and
// <name>.json (the values). For each message this script
//   1. decodes <name>.cdr with MessageReader from @foxglove/rosmsg2-serialization, using the ROS 2
//      definitions of @foxglove/rosmsg-msgs-common, and compares every field with the JSON (walking
//      the definition, so float32 compares with Math.fround, typed arrays with arrays, and every
//      field of the definition must be in both);
//   2. for PointCloud2, reads x, y, z, intensity, ring, time out of `data` as a ROS consumer does
//      (offsets and datatypes from the decoded `fields`) and compares them with the JSON;
//   3. encodes the JSON values with MessageWriter (what a ROS 2 node would send us), checks the bytes
//      are identical to ours and writes them to <name>.from_js.cdr for `npm_interop_messages check`.
// Any difference: the path of the first differing field, exit 1. Missing packages: exit 1 too.
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const DISTRO = "ros2jazzy"; // the definitions of these types are the same in humble, iron, jazzy
// Every message this test must see: missing output is a failure, never a skip.
const MESSAGES = [
  ["point_cloud2", "sensor_msgs/msg/PointCloud2"],
  ["image", "sensor_msgs/msg/Image"],
  ["camera_info", "sensor_msgs/msg/CameraInfo"],
  ["imu", "sensor_msgs/msg/Imu"],
  ["tf_message", "tf2_msgs/msg/TFMessage"],
];
const PACKAGES = ["@foxglove/rosmsg2-serialization", "@foxglove/rosmsg-msgs-common"];

class Mismatch extends Error {} // a check failed: message says what
class FieldMismatch extends Mismatch {} // a value differs: message starts with the field's path

function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exit(1);
}

// ---- the npm packages, from the build tree (never from the source tree) ------------------------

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
  // The install must be the one the committed lockfile describes.
  const here = path.dirname(fileURLToPath(import.meta.url));
  const lockSrc = path.join(here, "package-lock.json");
  const lockBuild = path.join(path.dirname(nodeModules), "package-lock.json");
  if (!fs.existsSync(lockBuild) || fs.readFileSync(lockSrc, "utf8") !== fs.readFileSync(lockBuild, "utf8")) {
    fail(`the npm packages in ${path.dirname(nodeModules)} are not those of ${lockSrc}: ${setupHint}`);
  }
  // Absolute paths: an ESM import ignores NODE_PATH, and a bare name could find another copy.
  const require = createRequire(import.meta.url);
  const mods = {};
  for (const name of PACKAGES) {
    const dir = path.join(nodeModules, name);
    const version = JSON.parse(fs.readFileSync(path.join(dir, "package.json"), "utf8")).version;
    console.log(`using ${name} ${version} (${dir})`);
    mods[name] = require(dir);
  }
  return mods;
}

// ---- definitions --------------------------------------------------------------------------------

// [root, ...every complex type it uses], the list MessageReader/MessageWriter take.
function definitionsFor(all, rosType) {
  const out = [];
  const seen = new Set();
  const visit = (name) => {
    if (seen.has(name)) return;
    seen.add(name);
    const def = all[name];
    if (def == undefined) throw new Error(`no ${DISTRO} definition for ${name}`);
    out.push(def);
    for (const field of def.definitions) {
      if (field.isComplex === true) visit(field.type);
    }
  };
  visit(rosType);
  return out;
}

// ---- comparison, guided by the definition ------------------------------------------------------

function samePrimitive(type, decoded, expected) {
  switch (type) {
    case "float32":
      return typeof expected === "number" && Object.is(decoded, Math.fround(expected));
    case "float64":
      return typeof expected === "number" && Object.is(decoded, expected);
    case "int64":
    case "uint64":
      return typeof decoded === "bigint" && Number.isSafeInteger(expected) && decoded === BigInt(expected);
    case "bool":
      return typeof expected === "boolean" && decoded === expected;
    default:
      return decoded === expected; // integers, strings
  }
}

function show(v) {
  return typeof v === "bigint" ? `${v}n` : JSON.stringify(v);
}

function compareField(defs, field, decoded, expected, where) {
  if (field.isArray === true) {
    const isList = (v) => Array.isArray(v) || ArrayBuffer.isView(v);
    if (!isList(decoded) || !Array.isArray(expected)) {
      throw new FieldMismatch(`${where}: not an array (decoded ${typeof decoded}, JSON ${typeof expected})`);
    }
    if (decoded.length !== expected.length) {
      throw new FieldMismatch(`${where}: length ${decoded.length} decoded, ${expected.length} expected`);
    }
    if (field.arrayLength != undefined && decoded.length !== field.arrayLength) {
      throw new FieldMismatch(`${where}: fixed array of ${field.arrayLength}, decoded ${decoded.length}`);
    }
    for (let i = 0; i < expected.length; i++) {
      compareElement(defs, field, decoded[i], expected[i], `${where}[${i}]`);
    }
  } else {
    compareElement(defs, field, decoded, expected, where);
  }
}

function compareElement(defs, field, decoded, expected, where) {
  if (field.isComplex === true) {
    compareMessage(defs, field.type, decoded, expected, where);
  } else if (field.type === "time" || field.type === "duration") {
    // rosmsg-msgs-common gives builtin_interfaces/Time as the primitive `time`, which this reader
    // returns as { sec, nsec }; on the wire and in ROS 2 it is { sec: int32, nanosec: uint32 }.
    const keys = expected != null && typeof expected === "object" ? Object.keys(expected).sort().join(",") : "";
    if (keys !== "nanosec,sec" || decoded?.sec !== expected.sec || decoded?.nsec !== expected.nanosec) {
      throw new FieldMismatch(`${where}: decoded ${show(decoded)}, expected ${show(expected)}`);
    }
  } else if (!samePrimitive(field.type, decoded, expected)) {
    throw new FieldMismatch(`${where} (${field.type}): decoded ${show(decoded)}, expected ${show(expected)}`);
  }
}

function compareMessage(defs, typeName, decoded, expected, where) {
  const fields = defs.get(typeName).filter((f) => f.isConstant !== true);
  if (decoded == null || typeof decoded !== "object" || expected == null || typeof expected !== "object") {
    throw new FieldMismatch(`${where}: expected a ${typeName} object`);
  }
  const names = new Set(fields.map((f) => f.name));
  for (const key of Object.keys(expected)) {
    if (!names.has(key)) throw new FieldMismatch(`${where}.${key}: in the JSON but not a field of ${typeName}`);
  }
  for (const key of Object.keys(decoded)) {
    if (!names.has(key)) throw new FieldMismatch(`${where}.${key}: decoded but not a field of ${typeName}`);
  }
  for (const field of fields) {
    const at = `${where}.${field.name}`;
    if (!(field.name in expected)) throw new FieldMismatch(`${at}: missing in the JSON`);
    if (!(field.name in decoded)) throw new FieldMismatch(`${at}: missing in the decoded message`);
    compareField(defs, field, decoded[field.name], expected[field.name], at);
  }
}

// PointField datatypes (sensor_msgs/PointField constants) as DataView reads, little-endian.
const POINT_FIELD_READERS = {
  1: (v, o) => v.getInt8(o),
  2: (v, o) => v.getUint8(o),
  3: (v, o) => v.getInt16(o, true),
  4: (v, o) => v.getUint16(o, true),
  5: (v, o) => v.getInt32(o, true),
  6: (v, o) => v.getUint32(o, true),
  7: (v, o) => v.getFloat32(o, true),
  8: (v, o) => v.getFloat64(o, true),
};

function comparePoints(cloud, expectedPoints, where) {
  if (cloud.is_bigendian) throw new FieldMismatch(`${where}.is_bigendian: big-endian cloud`);
  const view = new DataView(cloud.data.buffer, cloud.data.byteOffset, cloud.data.byteLength);
  const count = cloud.width * cloud.height;
  const rowsFit = cloud.row_step === cloud.width * cloud.point_step;
  if (!rowsFit || cloud.data.byteLength !== cloud.row_step * cloud.height) {
    throw new FieldMismatch(`${where}: data is ${cloud.data.byteLength} bytes, not height * row_step`);
  }
  const names = Object.keys(expectedPoints);
  for (const name of names) {
    const field = cloud.fields.find((f) => f.name === name);
    if (field == undefined) throw new FieldMismatch(`${where}.fields: no field "${name}"`);
    const read = POINT_FIELD_READERS[field.datatype];
    if (read == undefined) throw new FieldMismatch(`${where}.fields[${name}]: datatype ${field.datatype}`);
    const values = expectedPoints[name];
    if (values.length !== count) {
      throw new FieldMismatch(`${where}.points.${name}: ${values.length} values, ${count} points`);
    }
    for (let i = 0; i < count; i++) {
      const got = read(view, i * cloud.point_step + field.offset);
      const want = field.datatype === 7 ? Math.fround(values[i]) : values[i];
      if (!Object.is(got, want)) {
        throw new FieldMismatch(`${where}.points.${name}[${i}]: decoded ${got}, expected ${values[i]}`);
      }
    }
  }
  if (cloud.fields.length !== names.length) {
    throw new FieldMismatch(`${where}.fields: ${cloud.fields.length} fields, expected ${names.join(", ")}`);
  }
  return names;
}

function firstDifferentByte(a, b) {
  let i = 0;
  while (i < a.length && i < b.length && a[i] === b[i]) i++;
  return i;
}

// ---- main ---------------------------------------------------------------------------------------

function main() {
  const [nodeModulesArg, dirArg] = process.argv.slice(2);
  if (nodeModulesArg == undefined || dirArg == undefined) {
    fail("usage: node rosmsg2_interop.mjs <build>/npm/node_modules <dir>");
  }
  const nodeModules = path.resolve(nodeModulesArg);
  const dir = path.resolve(dirArg);
  console.log(`node ${process.version}`);
  const mods = loadPackages(nodeModules);
  const { MessageReader, MessageWriter } = mods["@foxglove/rosmsg2-serialization"];
  const all = mods["@foxglove/rosmsg-msgs-common"][DISTRO];
  if (all == undefined || MessageReader == undefined || MessageWriter == undefined) {
    fail(`the installed packages lack ${DISTRO} / MessageReader / MessageWriter`);
  }

  let failures = 0;
  for (const [name, type] of MESSAGES) {
    try {
      const cdrPath = path.join(dir, `${name}.cdr`);
      const jsonPath = path.join(dir, `${name}.json`);
      if (!fs.existsSync(cdrPath) || !fs.existsSync(jsonPath)) {
        throw new Mismatch(`${cdrPath} or ${jsonPath} missing (npm_interop_messages write makes them)`);
      }
      const ours = new Uint8Array(fs.readFileSync(cdrPath));
      const doc = JSON.parse(fs.readFileSync(jsonPath, "utf8"));
      if (doc.type !== type) throw new Mismatch(`${jsonPath}: type ${doc.type}, expected ${type}`);
      const rosType = type.replace("/msg/", "/"); // rosmsg-msgs-common names: sensor_msgs/Imu
      const definitions = definitionsFor(all, rosType);
      const defs = new Map(definitions.map((d) => [d.name, d.definitions]));

      // Encapsulation: CDR_LE (XCDR1), options 0, as rmw_fastrtps and rmw_cyclonedds send it.
      const header = Array.from(ours.subarray(0, 4));
      if (header.join(",") !== "0,1,0,0") {
        throw new Mismatch(`encapsulation header ${header}, expected 0,1,0,0`);
      }

      // 1. Decode ours.
      const decoded = new MessageReader(definitions).readMessage(ours);
      compareMessage(defs, rosType, decoded, doc.message, name);
      const writer = new MessageWriter(definitions);
      const decodedSize = writer.calculateByteSize(decoded);
      if (decodedSize !== ours.length) {
        throw new Mismatch(`${ours.length} bytes from us, the decoded message takes ${decodedSize}`);
      }
      // 2. Points, as a consumer reads them.
      let extra = "";
      if (doc.points != undefined) {
        const fields = comparePoints(decoded, doc.points, name);
        extra = `, ${decoded.width * decoded.height} points x (${fields.join(", ")})`;
      } else if (rosType === "sensor_msgs/PointCloud2") {
        throw new Mismatch(`${jsonPath}: no "points" to check the cloud's data against`);
      }
      // 3. Encode the values as a ROS 2 node would and hand the bytes back to our side.
      const theirs = writer.writeMessage(doc.message);
      fs.writeFileSync(path.join(dir, `${name}.from_js.cdr`), theirs);
      if (theirs.length !== ours.length || firstDifferentByte(theirs, ours) !== ours.length) {
        throw new Mismatch(
          `MessageWriter bytes differ from ours at offset ${firstDifferentByte(theirs, ours)} ` +
            `(${theirs.length} vs ${ours.length} bytes)`,
        );
      }
      console.log(
        `ok   ${name}: ${ours.length} bytes decode to every expected field of ${rosType}${extra}; ` +
          `MessageWriter gives the same bytes`,
      );
    } catch (e) {
      failures++;
      if (e instanceof FieldMismatch) {
        console.error(`FAIL ${name}: first differing field ${e.message}`);
      } else if (e instanceof Mismatch) {
        console.error(`FAIL ${name}: ${e.message}`);
      } else {
        console.error(`FAIL ${name}: ${e.stack ?? e}`);
      }
    }
  }
  if (failures > 0) fail(`${failures} of ${MESSAGES.length} messages differ`);
  console.log(
    `all ${MESSAGES.length} messages read and written by @foxglove/rosmsg2-serialization (${DISTRO} definitions)`,
  );
}

main();
