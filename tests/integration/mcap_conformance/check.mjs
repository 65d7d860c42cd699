// Reads a coop_mcap recording with the official MCAP TypeScript library (@mcap/core) and
// compares it with what our reader found (the JSON of `coop_mcap_dump --json`).
//
// usage: node check.mjs MODULES_DIR complete|unfinished FILE.mcap EXPECTED.json [--min N]
//   complete:   McapIndexedReader accepts the summary; channels, schemas, statistics and every
//               message (payload bytes included) equal ours; the data-section CRC is recomputed
//               with @foxglove/crc; McapStreamReader reads the same messages in file order and
//               reaches the footer. Every omgidl schema is parsed, and every CDR message
//               decoded, by Foxglove's own omgidl parser and deserializer (what the Foxglove app
//               uses); a decoded header.seq must equal the message's sequence.
//   unfinished: McapIndexedReader refuses the file (no footer); McapStreamReader reads it without
//               an error and yields a prefix of our messages (at least N of them).
import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";
import { createRequire } from "node:module";
import { join } from "node:path";

const [modulesDir, mode, file, expectedFile, ...rest] = process.argv.slice(2);
if (!modulesDir || !["complete", "unfinished"].includes(mode) || !file || !expectedFile) {
  console.error("usage: node check.mjs MODULES_DIR complete|unfinished FILE EXPECTED [--min N]");
  process.exit(2);
}
const minMessages = rest[0] === "--min" ? Number(rest[1]) : 0;
const require = createRequire(join(modulesDir, "package.json"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { crc32 } = require("@foxglove/crc");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");

const expected = JSON.parse(readFileSync(expectedFile, "utf8"));
const bytes = new Uint8Array(readFileSync(file));
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};
const hex = (data) => Buffer.from(data.buffer, data.byteOffset, data.byteLength).toString("hex");
const key = (m) => `${m.channelId}|${m.sequence}|${m.logTime}|${m.publishTime}|${hex(m.data)}`;
const expectedKey = (m) =>
  `${m.channel_id}|${m.sequence}|${m.log_time}|${m.publish_time}|${m.data}`;
const expectedKeys = expected.messages.map(expectedKey);

function readStream() {
  const reader = new McapStreamReader();
  const messages = [];
  const channels = new Map();
  let error;
  try {
    // Feed in pieces, as a network or file stream would.
    for (let off = 0; off < bytes.length; off += 4096) {
      reader.append(bytes.subarray(off, Math.min(off + 4096, bytes.length)));
      for (let rec; (rec = reader.nextRecord()); ) {
        if (rec.type === "Message") messages.push(rec);
        if (rec.type === "Channel") channels.set(rec.id, rec);
      }
    }
  } catch (e) {
    error = e;
  }
  return { messages, channels, error, done: reader.done() };
}

async function readIndexed() {
  const handle = await open(file, "r");
  const readable = {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, size) => {
      const buf = Buffer.alloc(Number(size));
      await handle.read(buf, 0, Number(size), Number(offset));
      return new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength);
    },
  };
  try {
    const reader = await McapIndexedReader.Initialize({ readable });
    const messages = [];
    for await (const m of reader.readMessages()) messages.push(m);
    return { reader, messages };
  } finally {
    await handle.close();
  }
}

if (mode === "complete") {
  const { reader, messages } = await readIndexed();
  check(reader.header.profile === expected.profile, `header profile '${reader.header.profile}'`);
  check(reader.channelsById.size === expected.channels.length, "channel count");
  for (const c of expected.channels) {
    const t = reader.channelsById.get(c.id);
    check(t && t.topic === c.topic, `channel ${c.id} topic`);
    check(t && t.messageEncoding === c.message_encoding, `channel ${c.id} message encoding`);
    check(t && t.schemaId === c.schema_id, `channel ${c.id} schema id`);
    const n = reader.statistics?.channelMessageCounts.get(c.id) ?? 0n;
    check(n === BigInt(c.count), `channel ${c.id} (${c.topic}): ${n} messages, expected ${c.count}`);
  }
  check(reader.schemasById.size === expected.schemas.length, "schema count");
  for (const s of expected.schemas) {
    const t = reader.schemasById.get(s.id);
    check(t && t.name === s.name, `schema ${s.id} name`);
    check(t && t.encoding === s.encoding, `schema ${s.id} encoding '${t?.encoding}'`);
    check(t && t.data.byteLength === s.data_length, `schema ${s.id} data length`);
  }
  check(reader.statistics?.messageCount === BigInt(expected.message_count), "statistics count");
  check(reader.chunkIndexes.length === expected.chunk_count, "chunk index count");
  check(messages.length === expected.messages.length,
        `indexed reader: ${messages.length} messages, expected ${expected.messages.length}`);
  const indexedKeys = messages.map(key).sort();
  const sortedExpected = [...expectedKeys].sort();
  check(indexedKeys.every((k, i) => k === sortedExpected[i]), "indexed reader: message contents");
  if (reader.dataSectionCrc !== undefined) {
    const crc = crc32(bytes.subarray(0, Number(reader.dataEndOffset)));
    check(crc === reader.dataSectionCrc, `data section CRC ${crc} != ${reader.dataSectionCrc}`);
  }
  const decoders = new Map();
  for (const s of reader.schemasById.values()) {
    if (s.encoding !== "omgidl") continue;
    try {
      decoders.set(s.id, new MessageReader(s.name, parseIDL(new TextDecoder().decode(s.data))));
    } catch (e) {
      check(false, `Foxglove omgidl parser refused schema ${s.name}: ${e.message}`);
    }
  }
  let decoded = 0;
  const badTopics = new Set();
  for (const m of messages) {
    const channel = reader.channelsById.get(m.channelId);
    const decoder = decoders.get(channel.schemaId);
    if (channel.messageEncoding !== "cdr" || !decoder || badTopics.has(channel.topic)) continue;
    try {
      const sample = decoder.readMessage(m.data);
      if (sample?.header?.seq !== undefined &&
          (BigInt(sample.header.seq) & 0xffffffffn) !== BigInt(m.sequence)) {
        throw new Error(`header.seq ${sample.header.seq} != sequence ${m.sequence}`);
      }
      ++decoded;
    } catch (e) {
      badTopics.add(channel.topic);
      check(false, `Foxglove CDR decoder failed on ${channel.topic}: ${e.message}`);
    }
  }
  const stream = readStream();
  check(!stream.error, `stream reader threw: ${stream.error}`);
  check(stream.done, "stream reader did not reach the footer");
  check(stream.messages.length === expectedKeys.length, "stream reader: message count");
  check(stream.messages.every((m, i) => key(m) === expectedKeys[i]),
        "stream reader: messages differ from ours (in file order)");
  if (failures.length === 0) {
    console.log(`ok: ${file}: indexed and stream readers read ${messages.length} messages on ` +
                `${reader.channelsById.size} channels, ${reader.chunkIndexes.length} chunks, ` +
                `schema encodings ${[...new Set([...reader.schemasById.values()].map((s) => s.encoding))]}; ` +
                `${decoders.size} omgidl schemas parsed and ${decoded} CDR messages decoded by ` +
                `Foxglove's omgidl deserializer`);
  }
} else {
  let indexedError;
  try {
    await readIndexed();
  } catch (e) {
    indexedError = e;
  }
  check(indexedError !== undefined, "McapIndexedReader accepted a file without a footer");
  const stream = readStream();
  check(!stream.error, `stream reader threw: ${stream.error}`);
  check(!stream.done, "stream reader claims the unfinished file is complete");
  check(stream.messages.length <= expectedKeys.length, "stream reader: more messages than ours");
  check(stream.messages.every((m, i) => key(m) === expectedKeys[i]),
        "stream reader: messages are not a prefix of ours");
  check(stream.messages.length >= minMessages,
        `stream reader: ${stream.messages.length} messages, expected at least ${minMessages}`);
  if (failures.length === 0) {
    console.log(`ok: ${file}: indexed reader refused it (${indexedError.message}); stream reader ` +
                `read ${stream.messages.length} of our ${expectedKeys.length} messages, no error`);
  }
}

if (failures.length > 0) {
  for (const f of failures) console.error(`FAIL: ${file}: ${f}`);
  process.exit(1);
}
