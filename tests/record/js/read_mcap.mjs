// Usage: node read_mcap.mjs FILE.mcap [--stream-only]   (--stream-only: for files cut short, no footer)
// Reads FILE with @mcap/core's McapIndexedReader and McapStreamReader; prints per-reader channel topics,
// schema names, encodings, message counts and Metadata records (name -> keys, serialized_metadata length)
// as JSON on stdout.
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import * as fzstd from "fzstd";
import lz4js from "lz4js";

const decompressHandlers = {
  zstd: (buf) => fzstd.decompress(buf),
  lz4: (buf) => Uint8Array.from(lz4js.decompress(buf)),
};

const bytes = new Uint8Array(await readFile(process.argv[2]));

function describe(channels, schemas, counts) {
  return [...channels.values()].sort((a, b) => a.id - b.id).map((c) => ({
    id: c.id,
    topic: c.topic,
    messageEncoding: c.messageEncoding,
    schemaName: schemas.get(c.schemaId)?.name ?? "",
    schemaEncoding: schemas.get(c.schemaId)?.encoding ?? "",
    schemaLength: schemas.get(c.schemaId)?.data.length ?? 0,
    qos: c.metadata.get("offered_qos_profiles") ?? "",
    messages: counts.get(c.id) ?? 0,
  }));
}

function describeMetadata(m) {
  return { keys: [...m.metadata.keys()].sort(), serializedLength: (m.metadata.get("serialized_metadata") ?? "").length };
}

async function indexed() {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const counts = new Map();
  let last = -1n, ordered = true, firstBytes = [];
  for await (const m of reader.readMessages()) {
    counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
    if (m.logTime < last) ordered = false;
    last = m.logTime;
    if (firstBytes.length === 0) firstBytes = [...m.data.subarray(0, 4)];
  }
  const metadata = {};
  for await (const m of reader.readMetadata({ name: "rosbag2" })) metadata[m.name] = describeMetadata(m);
  return {
    metadata,
    metadataIndexCount: reader.metadataIndexes.length,
    profile: reader.header.profile,
    channels: describe(reader.channelsById, reader.schemasById, counts),
    statisticsMessageCount: Number(reader.statistics?.messageCount ?? -1n),
    chunkCount: reader.chunkIndexes.length,
    ordered,
    firstBytes,
  };
}

function stream() {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const channels = new Map(), schemas = new Map(), counts = new Map(), metadata = {};
  let profile = "", footer = false;
  for (let rec; (rec = reader.nextRecord()); ) {
    if (rec.type === "Header") profile = rec.profile;
    else if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") channels.set(rec.id, rec);
    else if (rec.type === "Message") counts.set(rec.channelId, (counts.get(rec.channelId) ?? 0) + 1);
    else if (rec.type === "Metadata") metadata[rec.name] = describeMetadata(rec);
    else if (rec.type === "Footer") footer = true;
  }
  return { profile, footer, done: reader.done(), metadata, channels: describe(channels, schemas, counts) };
}

if (process.argv[3] === "--stream-only") console.log(JSON.stringify({ stream: stream() }));
else console.log(JSON.stringify({ indexed: await indexed(), stream: stream() }));
