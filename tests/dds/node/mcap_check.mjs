// An independent reader of the project's MCAP files: @mcap/core (Foxglove's own reader) reads the
// file, indexed through its summary or streamed from its start, checking every CRC; each channel's
// messages are decoded with @foxglove/rosmsg2-serialization from the schema text the file carries.
// Usage: node mcap_check.mjs <file.mcap> indexed|stream
// Prints one JSON object: the header, the statistics, the channels, per topic the count, the decode
// errors and the first and last messages decoded (arrays longer than 8 shortened to their length).
import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

const [file, mode] = process.argv.slice(2);
await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (buf, size) => zstd.decompress(buf, Number(size)),
  lz4: (buf, size) => lz4(buf, Number(size)),
};

function plain(v) {
  if (typeof v === "bigint") return Number(v);
  if (ArrayBuffer.isView(v) || Array.isArray(v)) {
    if (v.length > 8) return { length: v.length };
    return Array.from(v, plain);
  }
  if (v !== null && typeof v === "object") return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, plain(x)]));
  return v;
}

const out = { mode, channels: [], topics: {}, errors: [] };
const readers = new Map();
function channel(ch, schema) {
  if (readers.has(ch.id)) return;
  out.channels.push({ id: ch.id, topic: ch.topic, messageEncoding: ch.messageEncoding, schemaName: schema?.name,
                      schemaEncoding: schema?.encoding, qos: ch.metadata.get("offered_qos_profiles") ?? null });
  let reader = null;
  try {
    // ros2msg names its dependencies pkg/msg/Type; the parser resolves fields against pkg/Type.
    const text = new TextDecoder().decode(schema.data).replace(/^MSG: ([\w]+)\/msg\/([\w]+)$/gm, "MSG: $1/$2");
    reader = new MessageReader(parse(text, { ros2: true }));
  } catch (e) {
    out.errors.push(`${ch.topic}: schema ${schema?.name}: ${e.message}`);
  }
  readers.set(ch.id, { topic: ch.topic, reader });
  out.topics[ch.topic] = { count: 0, decodeErrors: 0, first: null, last: null, logTimes: [] };
}
function message(m) {
  const r = readers.get(m.channelId);
  if (!r) return out.errors.push(`message on undeclared channel ${m.channelId}`);
  const t = out.topics[r.topic];
  t.count++;
  if (t.logTimes.length < 3) t.logTimes.push(Number(m.logTime));
  if (!r.reader) return;
  try {
    const decoded = plain(r.reader.readMessage(m.data));
    if (t.first === null) t.first = decoded;
    t.last = decoded;
  } catch (e) {
    if (t.decodeErrors++ === 0) out.errors.push(`${r.topic}: ${e.message}`);
  }
}

try {
  if (mode === "indexed") {
    const handle = await open(file, "r");
    const readable = {
      size: async () => BigInt((await handle.stat()).size),
      read: async (offset, length) => {
        const buf = new Uint8Array(Number(length));
        await handle.read(buf, 0, Number(length), Number(offset));
        return buf;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    out.header = reader.header;
    out.statistics = plain(reader.statistics ?? null);
    if (out.statistics) out.statistics.channelMessageCounts = Object.fromEntries([...reader.statistics.channelMessageCounts].map(([k, v]) => [k, Number(v)]));
    out.chunks = reader.chunkIndexes.length;
    for (const ch of reader.channelsById.values()) channel(ch, reader.schemasById.get(ch.schemaId));
    for await (const m of reader.readMessages({ validateCrcs: true })) message(m);
    out.metadata = [];
    for await (const md of reader.readMetadata()) out.metadata.push({ name: md.name, values: Object.fromEntries(md.metadata) });
    await handle.close();
  } else {
    const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    reader.append(readFileSync(file));
    const schemas = new Map();
    out.metadata = [];
    for (let rec; (rec = reader.nextRecord()); ) {
      if (rec.type === "Header") out.header = { profile: rec.profile, library: rec.library };
      else if (rec.type === "Schema") schemas.set(rec.id, rec);
      else if (rec.type === "Channel") channel(rec, schemas.get(rec.schemaId));
      else if (rec.type === "Message") message(rec);
      else if (rec.type === "Metadata") out.metadata.push({ name: rec.name, values: Object.fromEntries(rec.metadata) });
      else if (rec.type === "Statistics") out.statistics = plain({ messageCount: rec.messageCount, chunkCount: rec.chunkCount });
    }
    out.complete = reader.done();
    out.unparsedBytes = reader.bytesRemaining();
  }
} catch (e) {
  out.errors.push(String(e.message ?? e));
}
console.log(JSON.stringify(out));
