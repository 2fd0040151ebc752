// Independent MCAP reader for the tests: @mcap/core under Node, CRCs checked.
// Usage: node read_mcap.mjs FILE.mcap  ->  prints {"topics": {topic: count}, "records": n} as JSON.
import { readFileSync } from "node:fs";
import { McapStreamReader } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";

await zstd.isLoaded;
const reader = new McapStreamReader({
  validateCrcs: true,
  decompressHandlers: { zstd: (data, size) => zstd.decompress(data, Number(size)) },
});
reader.append(readFileSync(process.argv[2]));
const channels = new Map();
const topics = {};
let records = 0;
let footer = false;
for (let record; (record = reader.nextRecord()); ) {
  records += 1;
  if (record.type === "Channel") channels.set(record.id, record.topic);
  if (record.type === "Message") {
    const topic = channels.get(record.channelId);
    topics[topic] = (topics[topic] ?? 0) + 1;
  }
  if (record.type === "Footer") footer = true;
}
if (!reader.done() || !footer) throw new Error("file ended before its footer");
console.log(JSON.stringify({ topics, records }));
