// Decode every message of MCAP files with Foxglove's own libraries, as Foxglove's app does:
// @mcap/core reads the records (chunks decompressed by @mcap/support's handlers),
// @foxglove/rosmsg parses each channel's ros2msg schema text and
// @foxglove/rosmsg2-serialization reads the CDR payloads with it.
//   node tests/js/decode_bag.mjs BAG/*.mcap
// prints {"counts": {topic: n}, "failures": n, "frames": [...]} and exits 1 on a failure.
import { readFile } from "node:fs/promises";
import { McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse as parseMessageDefinition } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const decompressHandlers = await loadDecompressHandlers();
const counts = {};
const frames = new Set();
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
console.log(JSON.stringify({ counts, failures, frames: [...frames].sort() }));
process.exit(failures ? 1 : 0);
