// Usage: node foxglove_client.mjs ws://HOST:PORT TOPIC [TOPIC...]
// The reference client (@foxglove/ws-protocol FoxgloveClient over `ws`) waits until every TOPIC is
// advertised, subscribes to each, decodes the first message of each with @foxglove/rosmsg2-serialization
// from the ros2msg schema the server sent, unsubscribes and prints one JSON object on stdout.
// Byte arrays are summarised ({length, head, sum}); 64-bit integers are printed as strings.
import wsProtocol from "@foxglove/ws-protocol";  // CommonJS packages: default import
import rosmsg from "@foxglove/rosmsg";
import rosmsg2 from "@foxglove/rosmsg2-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol, { parse } = rosmsg, { MessageReader } = rosmsg2;

const [url, ...topics] = process.argv.slice(2);
const timeoutMs = 30000;
const out = { subprotocol: "", serverInfo: null, channels: {}, messages: {}, timestamps: {}, statuses: [], times: [] };
const channelsByTopic = new Map(), readers = new Map(), topicOfSub = new Map();

function summary(key, value) {
  if (value instanceof Uint8Array || value instanceof Int8Array)
    return { length: value.length, head: [...value.subarray(0, 8)], sum: value.reduce((a, b) => a + b, 0) };
  if (ArrayBuffer.isView(value) && !(value instanceof DataView)) return [...value];
  return typeof value === "bigint" ? value.toString() : value;
}

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const timer = setTimeout(() => finish(`timeout: advertised ${[...channelsByTopic.keys()]}, got ${Object.keys(out.messages)}`), timeoutMs);

function finish(error) {
  clearTimeout(timer);
  if (error) out.error = error;
  console.log(JSON.stringify(out, summary));
  client.close();
  process.exit(error ? 1 : 0);
}

client.on("open", () => { out.subprotocol = ws.protocol; });
client.on("error", (e) => finish(`client error: ${e?.message ?? e}`));
client.on("serverInfo", (info) => { out.serverInfo = info; });
client.on("status", (s) => out.statuses.push(s));
client.on("time", ({ timestamp }) => { if (out.times.length < 1000) out.times.push(timestamp); });
client.on("advertise", (channels) => {
  for (const c of channels) {
    if (!topics.includes(c.topic) || channelsByTopic.has(c.topic)) continue;
    channelsByTopic.set(c.topic, c);
    out.channels[c.topic] = { id: c.id, encoding: c.encoding, schemaName: c.schemaName, schemaEncoding: c.schemaEncoding };
    readers.set(c.topic, new MessageReader(parse(c.schema, { ros2: true })));
    topicOfSub.set(client.subscribe(c.id), c.topic);
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const topic = topicOfSub.get(subscriptionId);
  if (topic === undefined || topic in out.messages) return;
  out.messages[topic] = readers.get(topic).readMessage(data);
  out.timestamps[topic] = timestamp;
  client.unsubscribe(subscriptionId);
  if (topics.every((t) => t in out.messages)) finish();
});
