#!/usr/bin/env node
// Decode every message of an MCAP file the way Foxglove does for ROS 2 bags: @mcap/core's indexed
// reader (zstd and lz4 chunks through Foxglove's wasm decompressors), each ros2msg schema parsed
// with @foxglove/rosmsg parse(text, {ros2: true}) and each CDR message read with
// @foxglove/rosmsg2-serialization's MessageReader.
//
//   node decode_mcap.mjs FILE.mcap [--samples N]
//
// Prints one JSON object on stdout:
//   {"file", "profile", "library_versions", "chunks", "compressions", "message_count",
//    "statistics_message_count",
//    "topics": {TOPIC: {"schema", "schema_encoding", "message_encoding", "count", "decoded",
//                       "failed", "trailing_bytes", "schema_error", "first_error", "samples"}}}
// "count" is the messages read from the file, "decoded" those MessageReader read, "failed" the
// rest; "schema_error" is the parse error of the topic's schema (then every message fails with
// it); "trailing_bytes" counts messages decoded with bytes left over (CDR ignores them, so this
// is reported, not counted as a failure); "samples" are the first N decoded messages (default 3)
// as JSON: 64-bit integers as numbers (strings beyond 2^53), typed arrays as plain arrays and
// non-finite floats as {"$float": "NaN" | "Infinity" | "-Infinity"}.
// Exit status: 0 when the file was read (whatever failed to decode), 1 when it could not be
// opened or read, 2 on bad arguments.

import { readFileSync } from "node:fs";
import { readFile } from "node:fs/promises";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import decompressLZ4 from "@foxglove/wasm-lz4";
import * as zstd from "@foxglove/wasm-zstd";
import { McapIndexedReader } from "@mcap/core";

import { plain } from "./plain.mjs";

function usage(message) {
  process.stderr.write(`decode_mcap: ${message}\n`);
  process.stderr.write("usage: node decode_mcap.mjs FILE.mcap [--samples N]\n");
  process.exit(2);
}

function parseArgs(argv) {
  let file;
  let samples = 3;
  for (let i = 0; i < argv.length; i++) {
    const arg = argv[i];
    if (arg === "--samples") {
      samples = Number(argv[++i]);
      if (!Number.isInteger(samples) || samples < 0) usage("--samples needs a count");
    } else if (arg.startsWith("-")) {
      usage(`unknown option ${arg}`);
    } else if (file === undefined) {
      file = arg;
    } else {
      usage("one file only");
    }
  }
  if (file === undefined) usage("no file given");
  return { file, samples };
}

function errorText(err) {
  return err instanceof Error ? `${err.name}: ${err.message}` : String(err);
}

function version(pkg) {
  try {
    const url = new URL(`./node_modules/${pkg}/package.json`, import.meta.url);
    return JSON.parse(readFileSync(url, "utf8")).version;
  } catch {
    return null;
  }
}

async function main() {
  const { file, samples } = parseArgs(process.argv.slice(2));
  let data;
  try {
    data = await readFile(file);
  } catch (err) {
    process.stderr.write(`decode_mcap: ${file}: ${errorText(err)}\n`);
    process.exit(1);
  }
  await zstd.isLoaded;
  await decompressLZ4.isLoaded;
  const readable = {
    size: async () => BigInt(data.byteLength),
    read: async (offset, size) => data.subarray(Number(offset), Number(offset + size)),
  };
  const reader = await McapIndexedReader.Initialize({
    readable,
    decompressHandlers: {
      zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
      lz4: (buffer, size) => decompressLZ4(buffer, Number(size)),
    },
  });

  // One decoder per channel, built as Foxglove builds it: from the schema text alone.
  const decoders = new Map();
  const topics = {};
  for (const [id, channel] of reader.channelsById) {
    const schema = reader.schemasById.get(channel.schemaId);
    const entry = topics[channel.topic] ?? {
      schema: schema?.name ?? null,
      schema_encoding: schema?.encoding ?? null,
      message_encoding: channel.messageEncoding,
      count: 0, decoded: 0, failed: 0, trailing_bytes: 0,
      schema_error: null, first_error: null, samples: [],
    };
    topics[channel.topic] = entry;
    let decoder;
    try {
      if (schema === undefined) throw new Error(`channel ${id} has no schema ${channel.schemaId}`);
      if (schema.encoding !== "ros2msg") throw new Error(`schema encoding ${schema.encoding}`);
      if (channel.messageEncoding !== "cdr") {
        throw new Error(`message encoding ${channel.messageEncoding}`);
      }
      const text = new TextDecoder().decode(schema.data);
      decoder = new MessageReader(parse(text, { ros2: true }));
    } catch (err) {
      entry.schema_error ??= errorText(err);
      decoder = err;
    }
    decoders.set(id, decoder);
  }

  let messageCount = 0;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    messageCount++;
    const entry = topics[reader.channelsById.get(message.channelId).topic];
    const decoder = decoders.get(message.channelId);
    entry.count++;
    try {
      if (!(decoder instanceof MessageReader)) throw decoder;
      const decoded = decoder.readMessage(message.data);
      if (decoder.lastReadHadTrailingBytes()) entry.trailing_bytes++;
      entry.decoded++;
      if (entry.samples.length < samples) entry.samples.push(plain(decoded));
    } catch (err) {
      entry.failed++;
      entry.first_error ??= errorText(err);
    }
  }

  const out = {
    file,
    profile: reader.header.profile,
    library_versions: Object.fromEntries(["@foxglove/rosmsg", "@foxglove/rosmsg2-serialization",
      "@mcap/core", "@foxglove/wasm-zstd", "@foxglove/wasm-lz4"].map((p) => [p, version(p)])),
    chunks: reader.chunkIndexes.length,
    compressions: [...new Set(reader.chunkIndexes.map((c) => c.compression))].sort(),
    message_count: messageCount,
    statistics_message_count: reader.statistics ? plain(reader.statistics.messageCount) : null,
    topics,
  };
  process.stdout.write(`${JSON.stringify(out, null, 1)}\n`);
}

main().catch((err) => {
  process.stderr.write(`decode_mcap: ${errorText(err)}\n${err?.stack ?? ""}\n`);
  process.exit(1);
});
