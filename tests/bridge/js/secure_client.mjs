// Usage: node secure_client.mjs URL CA_FILE[,CLIENT_CERT,CLIENT_KEY]|- MODE [...]
//   connect                               connect, wait for serverInfo, close
//   publish TOPIC TYPE HEX COUNT RATE_HZ  advertise a client channel (cdr) and send COUNT copies of the
//                                         payload HEX at RATE_HZ (0: back to back), then wait 1 s
//   call SERVICE HEX                      wait until SERVICE is advertised, call it with the CDR payload
//                                         HEX, decode the response with the advertised response schema
//   callid ID ENCODING HEX                call service id ID (advertised or not) in ENCODING at once,
//                                         print the failure or the response's call id
//   callflood SERVICE HEX COUNT RATE_HZ   wait until SERVICE is advertised, send COUNT calls of HEX at
//                                         RATE_HZ, wait 2 s, print how many got a response or a failure
//   graph                                 subscribe to the connection graph, print its first update
//   get NAMES                             getParameters of the comma-separated NAMES ("" = all)
//   set JSON                              setParameters of the JSON array [{name, value[, type]}]
//   updates NAMES COUNT READY_FILE        subscribeParameterUpdates of NAMES ("" = all), create READY_FILE
//                                         once subscribed, print after COUNT updates
// The reference client (@foxglove/ws-protocol FoxgloveClient over `ws`, wss:// with CA_FILE as the only
// trusted root). Prints one JSON object: {opened, serverInfo, statuses, sent, services, response,
// failure, graph, parameters, updates, error}.
import fs from "node:fs";
import rosmsg from "@foxglove/rosmsg";
import rosmsg2 from "@foxglove/rosmsg2-serialization";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const [url, caFile, mode, ...args] = process.argv.slice(2);
const out = { opened: false, serverInfo: null, statuses: [], sent: 0 };
const [ca, clientCert, clientKey] = caFile.split(",");
const options = caFile === "-" ? {} : { ca: fs.readFileSync(ca) };
if (clientCert) Object.assign(options, { cert: fs.readFileSync(clientCert), key: fs.readFileSync(clientKey) });
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], options);
const client = new FoxgloveClient({ ws });
const timer = setTimeout(() => finish("timeout"), 30000);

function finish(error) {
  clearTimeout(timer);
  if (error) out.error = error;
  console.log(JSON.stringify(out));
  try { client.close(); } catch {}
  process.exit(0);
}

ws.on("unexpected-response", (_req, res) => finish(`HTTP ${res.statusCode}`));
client.on("error", (e) => finish(`client error: ${e?.message ?? e}`));
client.on("close", () => finish(out.opened ? undefined : "closed before open"));
client.on("status", (s) => { if (out.statuses.length < 100) out.statuses.push(s); });
client.on("open", () => { out.opened = true; });
const services = new Map();
client.on("advertiseServices", (list) => {
  for (const s of list) services.set(s.name, s);
  out.services = [...services.keys()];
  if (mode === "call" || mode === "callflood") maybeCall();
});
let called = false;
async function flood(s, hex, count, rate) {
  out.responses = 0;
  out.failures = 0;
  client.on("serviceCallResponse", () => { ++out.responses; });
  client.on("serviceCallFailure", () => { ++out.failures; });
  const data = Uint8Array.from(Buffer.from(hex, "hex"));
  const period = Number(rate) > 0 ? 1000 / Number(rate) : 0;
  const t0 = Date.now();
  for (let i = 0; i < Number(count); ++i) {
    client.sendServiceCallRequest({ serviceId: s.id, callId: i, encoding: "cdr", data });
    ++out.sent;
    const due = t0 + (i + 1) * period;
    if (period > 0 && Date.now() < due && i % 10 === 9) await new Promise((r) => setTimeout(r, due - Date.now()));
  }
  setTimeout(() => finish(), 2000);
}
function maybeCall() {
  const [name, hex] = args;
  const s = services.get(name);
  if (called || !s || !out.serverInfo) return;
  called = true;
  if (mode === "callflood") return flood(s, hex, args[2], args[3]);
  const data = Uint8Array.from(Buffer.from(hex, "hex"));
  client.sendServiceCallRequest({ serviceId: s.id, callId: 7, encoding: "cdr", data });
  client.on("serviceCallResponse", (r) => {
    const schema = s.response?.schema ?? s.responseSchema;
    const reader = new rosmsg2.MessageReader(rosmsg.parse(schema, { ros2: true }));
    const bytes = new Uint8Array(r.data.buffer, r.data.byteOffset, r.data.byteLength);
    out.response = { callId: r.callId, encoding: r.encoding, message: reader.readMessage(bytes) };
    finish();
  });
  client.on("serviceCallFailure", (f) => { out.failure = f; finish(); });
}
client.on("connectionGraphUpdate", (g) => { out.graph = g; if (mode === "graph") finish(); });
client.on("parameterValues", (p) => {
  if (mode !== "updates") {
    out.parameters = p;
    return finish();
  }
  if (p.id !== undefined) return;  // an answer, not an update
  (out.updates ??= []).push(p.parameters);
  if (out.updates.length >= Number(args[1])) finish();
});
client.on("serverInfo", async (info) => {
  out.serverInfo = info;
  if (mode === "connect") return finish();
  if (mode === "call" || mode === "callflood") return maybeCall();
  if (mode === "callid") {
    client.on("serviceCallResponse", (r) => { out.response = { callId: r.callId }; finish(); });
    client.on("serviceCallFailure", (f) => { out.failure = f; finish(); });
    const data = Uint8Array.from(Buffer.from(args[2], "hex"));
    return client.sendServiceCallRequest({ serviceId: Number(args[0]), callId: 9, encoding: args[1], data });
  }
  if (mode === "graph") return client.subscribeConnectionGraph();
  if (mode === "get") return client.getParameters(args[0] ? args[0].split(",") : [], "g1");
  if (mode === "set") return client.setParameters(JSON.parse(args[0]), "s1");
  if (mode === "updates") {
    client.subscribeParameterUpdates(args[0] ? args[0].split(",") : []);
    return fs.writeFileSync(args[2], "");
  }
  const [topic, type, hex, count, rate] = args;
  const id = client.advertise({ topic, encoding: "cdr", schemaName: type });
  const data = Uint8Array.from(Buffer.from(hex, "hex"));
  const period = Number(rate) > 0 ? 1000 / Number(rate) : 0;
  const t0 = Date.now();
  for (let i = 0; i < Number(count); ++i) {
    client.sendMessage(id, data);
    ++out.sent;
    const due = t0 + (i + 1) * period;
    if (period > 0 && Date.now() < due && i % 10 === 9) await new Promise((r) => setTimeout(r, due - Date.now()));
  }
  setTimeout(() => finish(), 1000);
});
