// Reads an MCAP file written by craned with the reference TypeScript reader
// (@mcap/core, zstd through fzstd) and checks it against what craned's own
// reader counted (mcap_sample --expect FILE.json):
//   * the indexed reader opens it (summary CRC checked by @mcap/core); the
//     data section CRC of Data End matches the bytes (@foxglove/crc);
//   * schemas (id, name, encoding, data) and channels (id, topic, schema id,
//     message encoding, metadata) are the ones craned lists;
//   * the Statistics record, the messages read through the chunk and message
//     indexes (chunk CRCs checked) and the messages of a linear stream read
//     all count what craned counts, per topic;
//   * every message is JSON that parses, each channel's sequence increases,
//     and foxglove.LaserScan messages have Foxglove's fields;
//   * the attachments (when EXPECT.json lists them): a compressed one
//     ("application/zstd", described by a "craned.attachment" metadata
//     record) decoded by fzstd to the size its metadata and craned give,
//     with the SHA-256 (node:crypto) its metadata gives.
//
//   node check.mjs FILE.mcap EXPECT.json
// Prints one JSON object; exit 0 when everything matches, 1 when not, 2 on
// bad arguments.
import { createHash } from "node:crypto";
import { readFile } from "node:fs/promises";

import { crc32 } from "@foxglove/crc";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress } from "fzstd";

const [file, expectFile] = process.argv.slice(2);
if (!file || !expectFile) {
  console.error("usage: node check.mjs FILE.mcap EXPECT.json");
  process.exit(2);
}

const bytes = new Uint8Array(await readFile(file));
const expected = JSON.parse(await readFile(expectFile, "utf8"));
const problems = [];
const fail = (what) => problems.push(what);

const decompressHandlers = {
  zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))),
};
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
};

const sameJson = (a, b) => JSON.stringify(a) === JSON.stringify(b);
const sortedEntries = (map) => Object.fromEntries([...map.entries()].sort());

const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });

// Data section CRC (the reader keeps it; @mcap/core does not check it).
const dataCrc = crc32(bytes.subarray(0, Number(reader.dataEndOffset)));
if (reader.dataSectionCrc === undefined) fail("Data End has no CRC");
else if (dataCrc !== reader.dataSectionCrc) {
  fail(`data section CRC ${dataCrc} != Data End's ${reader.dataSectionCrc}`);
}
if (dataCrc !== expected.data_section_crc) {
  fail(`data section CRC ${dataCrc} != craned's ${expected.data_section_crc}`);
}
if (reader.header.library !== expected.library) {
  fail(`library "${reader.header.library}" != "${expected.library}"`);
}

// Schemas and channels.
const schemas = [...reader.schemasById.values()]
  .sort((a, b) => a.id - b.id)
  .map((s) => ({ id: s.id, name: s.name, encoding: s.encoding, data: new TextDecoder().decode(s.data) }));
if (!sameJson(schemas, expected.schemas)) {
  fail(`schemas differ: ${JSON.stringify(schemas)} vs ${JSON.stringify(expected.schemas)}`);
}
for (const s of schemas) {
  try {
    const parsed = JSON.parse(s.data);
    if (parsed.type !== "object") fail(`schema ${s.name}: type is not "object"`);
  } catch (e) {
    fail(`schema ${s.name}: not JSON (${e.message})`);
  }
}
const channels = [...reader.channelsById.values()]
  .sort((a, b) => a.id - b.id)
  .map((c) => ({
    id: c.id,
    topic: c.topic,
    schema_id: c.schemaId,
    message_encoding: c.messageEncoding,
    metadata: sortedEntries(c.metadata),
  }));
if (!sameJson(channels, expected.channels)) {
  fail(`channels differ: ${JSON.stringify(channels)} vs ${JSON.stringify(expected.channels)}`);
}
const topicOf = new Map([...reader.channelsById.values()].map((c) => [c.id, c.topic]));
const schemaOf = new Map(
  [...reader.channelsById.values()].map((c) => [c.id, reader.schemasById.get(c.schemaId)?.name]),
);

// Statistics.
const stats = reader.statistics;
if (!stats) fail("no Statistics record");
else {
  if (Number(stats.messageCount) !== expected.message_count) {
    fail(`Statistics message_count ${stats.messageCount} != ${expected.message_count}`);
  }
  const perTopic = {};
  for (const [id, n] of stats.channelMessageCounts) perTopic[topicOf.get(id)] = Number(n);
  if (!sameJson(Object.fromEntries(Object.entries(perTopic).sort()), expected.messages_per_topic)) {
    fail(`Statistics per channel ${JSON.stringify(perTopic)}`);
  }
  if (stats.chunkCount !== reader.chunkIndexes.length) {
    fail(`Statistics chunk_count ${stats.chunkCount} != ${reader.chunkIndexes.length} chunk indexes`);
  }
}

// Messages through the indexes (log-time order), CRCs checked.
const laserFields = ["timestamp", "frame_id", "pose", "start_angle", "end_angle", "ranges", "intensities"];
const indexed = {};
const lastSequence = new Map();
let previousTime = -1n;
for await (const m of reader.readMessages({ validateCrcs: true })) {
  const topic = topicOf.get(m.channelId);
  indexed[topic] = (indexed[topic] ?? 0) + 1;
  const t = BigInt(m.logTime);
  if (t < previousTime) fail(`readMessages went back in time at ${t}`);
  previousTime = t;
  const last = lastSequence.get(m.channelId);
  if (last !== undefined && m.sequence <= last) fail(`${topic}: sequence ${m.sequence} after ${last}`);
  lastSequence.set(m.channelId, m.sequence);
  let value;
  try {
    value = JSON.parse(new TextDecoder().decode(m.data));
  } catch (e) {
    fail(`${topic} at ${t}: not JSON (${e.message})`);
    continue;
  }
  if (schemaOf.get(m.channelId) === "foxglove.LaserScan") {
    for (const f of laserFields) if (!(f in value)) fail(`${topic} at ${t}: no ${f}`);
  }
}
const sortObj = (o) => Object.fromEntries(Object.entries(o).sort());
if (!sameJson(sortObj(indexed), expected.messages_per_topic)) {
  fail(`indexed read ${JSON.stringify(indexed)} != ${JSON.stringify(expected.messages_per_topic)}`);
}

// The same file as a stream, record by record.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const streamed = {};
const streamTopics = new Map();
const recordTypes = {};
const attachments = [];
const described = new Map();
for (let r; (r = stream.nextRecord()); ) {
  recordTypes[r.type] = (recordTypes[r.type] ?? 0) + 1;
  if (r.type === "Metadata" && r.name === "craned.attachment") {
    described.set(r.metadata.get("attachment"), r.metadata);
  }
  if (r.type === "Attachment") attachments.push(r);
  if (r.type === "Channel") streamTopics.set(r.id, r.topic);
  if (r.type === "Message") {
    const topic = streamTopics.get(r.channelId);
    streamed[topic] = (streamed[topic] ?? 0) + 1;
  }
}
if (!stream.done()) fail("the stream reader did not reach the footer");
if (!sameJson(sortObj(streamed), expected.messages_per_topic)) {
  fail(`stream read ${JSON.stringify(streamed)} != ${JSON.stringify(expected.messages_per_topic)}`);
}

// The attachments, decoded by this reader.
const attachmentsRead = [];
for (const a of attachments) {
  const meta = described.get(a.name);
  let content = a.data;
  const compressed = a.mediaType === "application/zstd";
  if (compressed) {
    try {
      content = decompress(a.data);
    } catch (e) {
      fail(`attachment ${a.name}: fzstd: ${e.message}`);
      continue;
    }
  }
  const sha256 = createHash("sha256").update(content).digest("hex");
  const entry = {
    stored_name: a.name,
    name: compressed ? meta?.get("name") ?? a.name.replace(/\.zst$/, "") : a.name,
    media_type: compressed ? meta?.get("media_type") ?? "application/octet-stream" : a.mediaType,
    compressed,
    size: content.length,
    sha256: compressed ? meta?.get("sha256") ?? "" : "",
  };
  if (compressed && meta && Number(meta.get("size")) !== content.length) {
    fail(`attachment ${a.name}: ${content.length} bytes decoded, its metadata says ${meta.get("size")}`);
  }
  if (entry.sha256 !== "" && entry.sha256 !== sha256) {
    fail(`attachment ${a.name}: SHA-256 ${sha256}, its metadata says ${entry.sha256}`);
  }
  attachmentsRead.push(entry);
}
if (expected.attachments !== undefined && !sameJson(attachmentsRead, expected.attachments)) {
  fail(`attachments ${JSON.stringify(attachmentsRead)} != craned's ${JSON.stringify(expected.attachments)}`);
}

const result = {
  file,
  ok: problems.length === 0,
  compression: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
  chunks: reader.chunkIndexes.length,
  messages: Object.values(indexed).reduce((a, b) => a + b, 0),
  messages_per_topic: sortObj(indexed),
  record_types: sortObj(recordTypes),
  attachments: attachmentsRead.map((a) => `${a.stored_name} -> ${a.name} (${a.size} bytes)`),
  problems,
};
console.log(JSON.stringify(result));
process.exit(problems.length === 0 ? 0 : 1);
