// Usage: node parse_schemas.mjs SCHEMAS.json   ({"pkg/msg/Type": "ros2msg text", ...})
// Parses each schema as Foxglove does (@foxglove/rosmsg parse, ros2) and builds a rosmsg2 MessageReader;
// prints {"pkg/msg/Type": "ok" | "error text"} as JSON.
import { readFile } from "node:fs/promises";
import rosmsg from "@foxglove/rosmsg";
import rosmsg2 from "@foxglove/rosmsg2-serialization";

const schemas = JSON.parse(await readFile(process.argv[2], "utf8"));
const result = {};
for (const [type, text] of Object.entries(schemas)) {
  try {
    new rosmsg2.MessageReader(rosmsg.parse(text, { ros2: true }));
    result[type] = "ok";
  } catch (e) {
    result[type] = String(e?.message ?? e);
  }
}
console.log(JSON.stringify(result));
