// Decode every message of MCAP files with Foxglove's own libraries, as Foxglove's app does:
// @mcap/core reads the records (chunks decompressed by @mcap/support's handlers),
// @foxglove/rosmsg parses each channel's ros2msg schema text and
// @foxglove/rosmsg2-serialization reads the CDR payloads with it.
//   node tests/js/decode_bag.mjs BAG/*.mcap
// prints {"counts": {topic: n}, "failures": n, "frames": [...], "sums": {topic: s},
// "first": {topic: message}, "last": {topic: message}} and exits 1 on a failure: per topic,
// the sum of every finite number of every message (booleans left out) and its first and last
// messages in file order (64-bit integers as numbers, typed arrays as arrays, NaN as null), so
// that a test can compare what Foxglove's libraries read with what another decoder reads.
import { readFile } from "node:fs/promises";
import { McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const decompressHandlers = await loadDecompressHandlers();
const counts = {};
const sums = {};
const first = {};
const last = {};
const frames = new Set();

// The sum of every finite number in a decoded value.
function total(value) {
  if (typeof value === "number") return Number.isFinite(value) ? value : 0;
  if (typeof value === "bigint") return Number(value);
  if (ArrayBuffer.isView(value)) return Array.prototype.reduce.call(value, (a, v) => a + total(v), 0);
  if (Array.isArray(value)) return value.reduce((a, v) => a + total(v), 0);
  if (value !== null && typeof value === "object") {
    return Object.values(value).reduce((a, v) => a + total(v), 0);
  }
  return 0;
}

const plain = (_key, value) =>
  typeof value === "bigint" ? Number(value) : ArrayBuffer.isView(value) ? Array.from(value) : value;
let failures = 0;
for (const file of process.argv.slice(2)) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(new Uint8Array(await readFile(file)));
  const schemas = new Map();
  const channels = new Map();
  for (let record; (record = reader.nextRecord()); ) {
    if (record.type === "Schema") {
      schemas.set(record.id, record);
    } else if (record.type === "Channel") {
      const schema = schemas.get(record.schemaId);
      if (record.messageEncoding !== "cdr" || schema?.encoding !== "ros2msg") {
        failures += 1;
        console.error(`${record.topic}: ${record.messageEncoding} / ${schema?.encoding}`);
        continue;
      }
      const text = new TextDecoder().decode(schema.data);
      const definitions = parseMessageDefinition(text, { ros2: true });
      channels.set(record.id, { topic: record.topic, reader: new MessageReader(definitions) });
    } else if (record.type === "Message") {
      const channel = channels.get(record.channelId);
      try {
        const message = channel.reader.readMessage(record.data);
        counts[channel.topic] = (counts[channel.topic] ?? 0) + 1;
        sums[channel.topic] = (sums[channel.topic] ?? 0) + total(message);
        first[channel.topic] ??= JSON.parse(JSON.stringify(message, plain));
        last[channel.topic] = message;
        for (const t of message.transforms ?? []) {
          frames.add(`${t.header.frame_id}->${t.child_frame_id}`);
        }
      } catch (error) {
        failures += 1;
        console.error(`${channel?.topic}: ${error}`);
      }
    }
  }
}
for (const topic of Object.keys(last)) last[topic] = JSON.parse(JSON.stringify(last[topic], plain));
console.log(JSON.stringify({ counts, failures, frames: [...frames].sort(), sums, first, last }));
// exitCode, not process.exit(): that would cut a piped stdout at 64-128 KiB.
process.exitCode = failures ? 1 : 0;
