#!/usr/bin/env node
// Reads an MCAP file the way Foxglove does and prints a JSON summary to stdout.
//
//   node decode_mcap.mjs RUN.mcap [PREFIX]   (PREFIX: the planner's topic prefix, /uav_manip_planner)
//
// - @mcap/core's indexed reader (summary, chunk indexes, zstd chunks via fzstd);
// - every channel's schema parsed with @foxglove/rosmsg `parse(text, {ros2: true})`;
// - every message decoded with @foxglove/rosmsg2-serialization's MessageReader.
// Exits 1 with a message on stderr on any failure (unreadable file, wrong
// encoding, schema that does not parse, message that does not decode).
import { open } from "node:fs/promises";
import process from "node:process";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";

function fail(message) {
  process.stderr.write(`decode_mcap: ${message}\n`);
  process.exit(1);
}

// Times are nanoseconds as BigInt (a clock's time now is above 2^53 ns), written into the JSON as
// exact integer literals (toJson).
function stampNs(stamp) {
  return BigInt(stamp.sec) * 1000000000n + BigInt(stamp.nanosec);
}

function toJson(value) {
  return JSON.stringify(value, (_key, v) => (typeof v === "bigint" ? `__bigint__${v}` : v), 1)
    .replace(/"__bigint__(-?[0-9]+)"/g, "$1");
}

async function main() {
  const path = process.argv[2];
  const prefix = process.argv[3] || "/uav_manip_planner";
  if (!path) {
    fail("usage: node decode_mcap.mjs FILE.mcap");
  }
  const handle = await open(path, "r");
  try {
    const size = BigInt((await handle.stat()).size);
    const readable = {
      size: async () => size,
      read: async (offset, length) => {
        const buffer = new Uint8Array(Number(length));
        const { bytesRead } = await handle.read(buffer, 0, Number(length), Number(offset));
        if (bytesRead !== Number(length)) {
          throw new Error(`short read at ${offset}: ${bytesRead} of ${length} bytes`);
        }
        return buffer;
      },
    };
    const reader = await McapIndexedReader.Initialize({
      readable,
      decompressHandlers: {
        zstd: (buffer, decompressedSize) => {
          const out = zstdDecompress(buffer);
          if (BigInt(out.length) !== decompressedSize) {
            throw new Error(`zstd chunk: ${out.length} bytes, expected ${decompressedSize}`);
          }
          return out;
        },
      },
    });

    const summary = {
      file: path,
      profile: reader.header.profile,
      library: reader.header.library,
      compressions: [...new Set(reader.chunkIndexes.map((c) => c.compression))],
      chunk_count: reader.chunkIndexes.length,
      statistics_message_count: reader.statistics ? Number(reader.statistics.messageCount) : null,
      metadata: {},
      topics: {},
      message_count: 0,
      object_path: null,
      object_poses: [],
      status: null,
      environment_texts: [],
      state_marker_types: [],
      tf: [],
      tf_static: [],
      trajectory: null,
    };

    const readers = new Map();
    for (const [id, channel] of reader.channelsById) {
      const schema = reader.schemasById.get(channel.schemaId);
      if (!schema) {
        fail(`channel ${channel.topic} has no schema`);
      }
      if (schema.encoding !== "ros2msg") {
        fail(`channel ${channel.topic}: schema encoding ${schema.encoding}, expected ros2msg`);
      }
      if (channel.messageEncoding !== "cdr") {
        fail(`channel ${channel.topic}: message encoding ${channel.messageEncoding}, expected cdr`);
      }
      const text = new TextDecoder().decode(schema.data);
      let definitions;
      try {
        definitions = parse(text, { ros2: true });
      } catch (error) {
        fail(`schema ${schema.name} of ${channel.topic} does not parse: ${error.message}`);
      }
      readers.set(id, new MessageReader(definitions));
      summary.topics[channel.topic] = {
        schema: schema.name,
        schema_encoding: schema.encoding,
        message_encoding: channel.messageEncoding,
        definitions: definitions.length,
        metadata: Object.fromEntries(channel.metadata),
        count: 0,
        first_log_time: null,
        last_log_time: null,
        log_times_increasing: true,
        header_stamps_equal_log_times: null,
        trailing_bytes: false,
      };
    }

    for await (const record of reader.readMetadata()) {
      summary.metadata[record.name] = Object.fromEntries(record.metadata);
    }

    for await (const message of reader.readMessages()) {
      const channel = reader.channelsById.get(message.channelId);
      const topic = summary.topics[channel.topic];
      let decoded;
      const messageReader = readers.get(message.channelId);
      try {
        decoded = messageReader.readMessage(message.data);
      } catch (error) {
        fail(`message ${topic.count} on ${channel.topic} does not decode: ${error.message}`);
      }
      if (messageReader.lastReadHadTrailingBytes()) {
        topic.trailing_bytes = true;
      }
      const logTime = message.logTime;
      if (topic.last_log_time !== null && !(logTime > topic.last_log_time)) {
        topic.log_times_increasing = false;
      }
      if (topic.first_log_time === null) {
        topic.first_log_time = logTime;
      }
      topic.last_log_time = logTime;
      topic.count += 1;
      summary.message_count += 1;

      if (decoded && decoded.header && decoded.header.stamp) {
        const same = stampNs(decoded.header.stamp) === logTime;
        topic.header_stamps_equal_log_times = (topic.header_stamps_equal_log_times ?? true) && same;
      }
      if (channel.topic === `${prefix}/object_path`) {
        summary.object_path = decoded.poses.map((p) => ({
          stamp: stampNs(p.header.stamp),
          frame_id: p.header.frame_id,
          position: [p.pose.position.x, p.pose.position.y, p.pose.position.z],
          orientation: [p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w],
        }));
      } else if (channel.topic === `${prefix}/object_pose`) {
        const p = decoded.pose;
        summary.object_poses.push([p.position.x, p.position.y, p.position.z,
          p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]);
      } else if (channel.topic === `${prefix}/status`) {
        summary.status = decoded;
      } else if (channel.topic === `${prefix}/environment_markers`) {
        summary.environment_texts = decoded.markers.filter((m) => m.type === 9).map((m) => m.text);
      } else if (channel.topic === `${prefix}/state_markers`) {
        summary.state_marker_types.push(decoded.markers.map((m) => m.type));
      } else if (channel.topic === "/tf" || channel.topic === "/tf_static") {
        (channel.topic === "/tf" ? summary.tf : summary.tf_static).push({
          log_time: logTime,
          transforms: decoded.transforms.map((t) => ({
            stamp: stampNs(t.header.stamp),
            parent: t.header.frame_id,
            child: t.child_frame_id,
            translation: [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
            rotation: [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
              t.transform.rotation.w],
          })),
        });
      } else if (channel.topic === `${prefix}/drone_trajectory`) {
        summary.trajectory = {
          joint_names: decoded.joint_names,
          points: decoded.points.map((p) => ({
            time_from_start: stampNs(p.time_from_start),
            translations: p.transforms.map((t) => [t.translation.x, t.translation.y, t.translation.z]),
          })),
        };
      }
    }
    if (summary.statistics_message_count !== null && summary.statistics_message_count !== summary.message_count) {
      fail(`statistics say ${summary.statistics_message_count} messages, read ${summary.message_count}`);
    }
    process.stdout.write(toJson(summary) + "\n");
  } finally {
    await handle.close();
  }
}

main().catch((error) => fail(error && error.stack ? error.stack : String(error)));
