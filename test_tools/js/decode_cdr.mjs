#!/usr/bin/env node
// Decode ROS 2 CDR messages the way Foxglove does for a live connection: the channel's ros2msg
// schema parsed with @foxglove/rosmsg parse(text, {ros2: true}) and each message read with
// @foxglove/rosmsg2-serialization's MessageReader (what Foxglove runs on the messages of a
// Foxglove WebSocket channel with schemaEncoding "ros2msg" and encoding "cdr").
//
//   node decode_cdr.mjs < request.json
//
// request.json: {"channels": [{"topic", "schemaName", "schema", "messages": [BASE64, ...]}]}
// Prints {"TOPIC": {"decoded": [...], "failed": N, "first_error": TEXT|null}} on stdout, the
// decoded messages as decode_mcap.mjs writes them (BigInt beyond 2^53 as strings, typed arrays
// as arrays, non-finite floats as {"$float": ...}). Exit 1 when the request cannot be read.

import { readFileSync } from "node:fs";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

import { plain } from "./plain.mjs";

let request;
try {
  request = JSON.parse(readFileSync(0, "utf8"));
} catch (err) {
  process.stderr.write(`decode_cdr: cannot read the request: ${err}\n`);
  process.exit(1);
}
const out = {};
for (const ch of request.channels) {
  const entry = { decoded: [], failed: 0, first_error: null };
  let reader;
  try {
    reader = new MessageReader(parse(ch.schema, { ros2: true }));
  } catch (err) {
    entry.failed = ch.messages.length;
    entry.first_error = `schema: ${err}`;
    out[ch.topic] = entry;
    continue;
  }
  for (const b64 of ch.messages) {
    try {
      entry.decoded.push(plain(reader.readMessage(Buffer.from(b64, "base64"))));
    } catch (err) {
      entry.failed += 1;
      entry.first_error ??= String(err);
    }
  }
  out[ch.topic] = entry;
}
process.stdout.write(JSON.stringify(out));
