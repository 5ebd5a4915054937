// A Foxglove client on @foxglove/ws-protocol (with the `ws` WebSocket) against our bridge.
//
//   node foxglove_client.mjs <build>/npm/node_modules <port> <count>
//
// Connects to ws://127.0.0.1:<port> with subprotocol foxglove.websocket.v1, requires serverInfo and an
// advertisement of /imu/data with encoding cdr, schemaEncoding ros2msg and the sensor_msgs/msg/Imu schema,
// subscribes to it, decodes <count> messages with @foxglove/rosmsg2-serialization from the advertised schema
// and prints each as one JSON line ({"frame_id", "z", "cov4", "timestamp"}) for foxglove_interop to compare
// with what it published; then "done" and exit 0. Anything else: FAIL and exit 1 (20 s at most).
import { createRequire } from "node:module";
import fs from "node:fs";
import path from "node:path";

const [nodeModules, port, countText] = process.argv.slice(2);
const fail = (m) => {
  console.log(`FAIL: ${m}`);
  process.exit(1);
};
if (!nodeModules || !port) fail("usage: node foxglove_client.mjs <node_modules> <port> <count>");
const count = Number(countText ?? 5);
for (const name of ["@foxglove/ws-protocol", "ws", "@foxglove/rosmsg", "@foxglove/rosmsg2-serialization"]) {
  if (!fs.existsSync(path.join(nodeModules, name, "package.json"))) {
    fail(`npm package ${name} is not installed in ${nodeModules}: run scripts/setup.sh <build>`);
  }
}
const require = createRequire(import.meta.url);
const { FoxgloveClient } = require(path.join(nodeModules, "@foxglove/ws-protocol"));
const { WebSocket } = require(path.join(nodeModules, "ws"));
const { parse } = require(path.join(nodeModules, "@foxglove/rosmsg"));
const { MessageReader } = require(path.join(nodeModules, "@foxglove/rosmsg2-serialization"));

setTimeout(() => fail("timed out after 20 s"), 20000).unref();
const client = new FoxgloveClient({ ws: new WebSocket(`ws://127.0.0.1:${port}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
let info = undefined;
let reader = undefined;
let subscription = undefined;
let received = 0;
client.on("error", (e) => fail(`client error: ${e?.message ?? e}`));
client.on("serverInfo", (m) => {
  info = m;
  console.log(`serverInfo: ${m.name}, capabilities ${JSON.stringify(m.capabilities)}`);
});
client.on("advertise", (channels) => {
  if (!info) fail("advertise before serverInfo");
  for (const ch of channels) {
    if (ch.topic !== "/imu/data") continue;
    if (ch.encoding !== "cdr" || ch.schemaEncoding !== "ros2msg" || ch.schemaName !== "sensor_msgs/msg/Imu") {
      fail(`/imu/data advertised as ${JSON.stringify({ encoding: ch.encoding, schemaEncoding: ch.schemaEncoding, schemaName: ch.schemaName })}`);
    }
    if (!ch.schema.includes("\nMSG: std_msgs/msg/Header\n")) fail("the Imu schema lacks its Header definition");
    reader = new MessageReader(parse(ch.schema, { ros2: true }));
    subscription = client.subscribe(ch.id);
    console.log(`subscribed to /imu/data (channel ${ch.id}, subscription ${subscription})`);
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  if (subscriptionId !== subscription) fail(`a message for subscription ${subscriptionId}`);
  const m = reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  console.log(JSON.stringify({ frame_id: m.header.frame_id, z: m.linear_acceleration.z, cov4: m.orientation_covariance[4],
                               timestamp: timestamp.toString() }));
  if (++received === count) {
    console.log("done");
    client.close();
    process.exit(0);
  }
});
