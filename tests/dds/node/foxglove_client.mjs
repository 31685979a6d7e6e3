// A Foxglove client (npm @foxglove/ws-protocol's FoxgloveClient, over ws) against the bridge: it
// subscribes to every channel the server advertises but the ones clients publish, decodes each
// message with @foxglove/rosmsg2-serialization from the channel's advertised schema, publishes one
// mri_msgs/msg/Goal through clientPublish (encoded from the same schema text), counts the server's
// time frames, and prints one JSON object.
// Usage: node foxglove_client.mjs <port> <namespace> <seconds>
import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol";
const { FoxgloveClient } = wsProtocol;
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";

const [port, ns, seconds] = process.argv.slice(2);
const out = { serverInfo: null, channels: 0, topics: {}, times: 0, errors: [], statuses: [], published: false };
const defs = (schema) => parse(schema.replace(/^MSG: ([\w]+)\/msg\/([\w]+)$/gm, "MSG: $1/$2"), { ros2: true });
function plain(v) {
  if (typeof v === "bigint") return Number(v);
  if (ArrayBuffer.isView(v) || Array.isArray(v)) return v.length > 8 ? { length: v.length } : Array.from(v, plain);
  if (v !== null && typeof v === "object") return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, plain(x)]));
  return v;
}

const ws = new WebSocket(`ws://127.0.0.1:${port}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const bySub = new Map();
let goalChannel = null;
client.on("serverInfo", (info) => (out.serverInfo = { name: info.name, capabilities: info.capabilities, supportedEncodings: info.supportedEncodings }));
client.on("status", (s) => out.statuses.push(s.message));
client.on("error", (e) => out.errors.push(String(e)));
client.on("time", () => out.times++);
client.on("advertise", (channels) => {
  out.channels += channels.length;
  out.subprotocol = ws.protocol;
  for (const ch of channels) {
    if (ch.topic === `${ns}/planning/goal`) goalChannel = ch;
    if (ch.topic.endsWith("/planning/goal") || ch.topic.endsWith("/control/mode") || ch.topic.endsWith("/map/command")) continue;
    let reader = null;
    try {
      reader = new MessageReader(defs(ch.schema));
    } catch (e) {
      out.errors.push(`${ch.topic}: ${e.message}`);
    }
    const sub = client.subscribe(ch.id);
    bySub.set(sub, { topic: ch.topic, reader, encoding: ch.encoding, schemaEncoding: ch.schemaEncoding, schemaName: ch.schemaName });
  }
  if (goalChannel && !out.published) {
    const writer = new MessageWriter(defs(goalChannel.schema));
    const id = client.advertise({ topic: goalChannel.topic, encoding: "cdr", schemaName: goalChannel.schemaName });
    const goal = { header: { stamp: { sec: 0, nanosec: 0 }, frame_id: "world" }, goal_id: 77, action: 1, position: { x: 1.25, y: -0.5, z: 1.0 } };
    setTimeout(() => {
      client.sendMessage(id, writer.writeMessage(goal));
      out.published = true;
    }, 200);
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const s = bySub.get(subscriptionId);
  if (!s) return;
  const t = (out.topics[s.topic] ??= { count: 0, decodeErrors: 0, first: null, encoding: s.encoding, schemaEncoding: s.schemaEncoding, schemaName: s.schemaName });
  t.count++;
  t.timestamp = Number(timestamp);
  if (!s.reader || t.first) return;
  try {
    t.first = plain(s.reader.readMessage(data));
  } catch (e) {
    t.decodeErrors++;
    out.errors.push(`${s.topic}: ${e.message}`);
  }
});
setTimeout(() => {
  console.log(JSON.stringify(out));
  client.close();
  process.exit(0);
}, Number(seconds) * 1000);
