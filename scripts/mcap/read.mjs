// An independent MCAP reader for skyfix's tests (@mcap/core from npm, with @foxglove/wasm-zstd and
// wasm-lz4 for compressed chunks). Reads FILE twice: through its summary and index
// (McapIndexedReader, every CRC checked), and as a stream from the first byte to the last
// (McapStreamReader), and prints one JSON object: the header, the statistics, the schemas, the
// channels, every message (topic, schema, encoding, times, data as text when it is JSON) and what
// the stream held.
//
//   node read.mjs FILE.mcap > out.json
//   node read.mjs --lines FILE.mcap      # a summary line, then one line per message:
//                                        # topic TAB schema TAB encoding TAB log_time TAB sequence TAB data
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { open, readFile } from "node:fs/promises";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

const lines = process.argv[2] === "--lines";
const file = process.argv[lines ? 3 : 2];
if (!file) {
  console.error("usage: node read.mjs FILE.mcap");
  process.exit(2);
}
await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (data, size) => zstd.decompress(data, Number(size)),
  lz4: (data, size) => lz4(data, Number(size)),
};
const big = (_k, v) => (typeof v === "bigint" ? Number(v) : v);
const text = (bytes) => new TextDecoder().decode(bytes);

const out = {};
const handle = await open(file, "r");
try {
  const size = (await handle.stat()).size;
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = new Uint8Array(Number(length));
      await handle.read(buf, 0, Number(length), Number(offset));
      return buf;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  out.header = reader.header;
  out.statistics = reader.statistics;
  out.chunks = reader.chunkIndexes.length;
  out.schemas = [...reader.schemasById.values()].map((s) => ({ id: s.id, name: s.name, encoding: s.encoding, data: text(s.data) }));
  out.channels = [...reader.channelsById.values()].map((c) => ({
    id: c.id, topic: c.topic, schemaId: c.schemaId, messageEncoding: c.messageEncoding, metadata: Object.fromEntries(c.metadata),
  }));
  out.messages = [];
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const c = reader.channelsById.get(m.channelId);
    out.messages.push({
      topic: c.topic, schema: reader.schemasById.get(c.schemaId)?.name ?? "", encoding: c.messageEncoding,
      logTime: m.logTime, publishTime: m.publishTime, sequence: m.sequence, size: m.data.length,
      data: c.messageEncoding === "json" ? JSON.parse(text(m.data)) : undefined,
    });
  }
} finally {
  await handle.close();
}
// The stream, every record from the start: a reader without the index must agree.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(await readFile(file));
const records = {};
let streamed = 0;
for (let r; (r = stream.nextRecord()); ) {
  records[r.type] = (records[r.type] ?? 0) + 1;
  if (r.type === "Message") ++streamed;
}
out.stream = { done: stream.done(), records, messages: streamed };
if (!lines) {
  console.log(JSON.stringify(out, big));
} else {
  const st = out.statistics ?? {};
  console.log(`summary messages=${st.messageCount ?? "none"} chunks=${out.chunks} schemas=${out.schemas.length} ` +
              `channels=${out.channels.length} stream_messages=${out.stream.messages} stream_done=${out.stream.done} ` +
              `read_messages=${out.messages.length}`);
  for (const m of out.messages)
    console.log([m.topic, m.schema, m.encoding, m.logTime, m.sequence, m.data === undefined ? m.size : JSON.stringify(m.data)].join("\t"));
}
