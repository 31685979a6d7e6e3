// Reads the pipeline's message schemas (mri msgs json) with Foxglove's own .msg parser, and checks
// that each one, as that parser understands it, has the REP-2011 type hash the build computed from
// the IDL: the .msg text and the IDL describe the same fields, in the same order, of the same types.
// Usage: node msg_schemas.mjs <path to the mri binary>
import { execFileSync } from "node:child_process";
import { createHash } from "node:crypto";
import { parse } from "@foxglove/rosmsg";

const mri = process.argv[2];
const { types } = JSON.parse(execFileSync(mri, ["msgs", "json"], { encoding: "utf8", maxBuffer: 64 << 20 }));

// type_description_interfaces/FieldType ids.
const IDS = { int8: 2, uint8: 3, int16: 4, uint16: 5, int32: 6, uint32: 7, int64: 8, uint64: 9, float32: 10, float64: 11,
              char: 13, bool: 15, byte: 16, string: 17, wstring: 18 };
const TIME = "builtin_interfaces/msg/Time";
const DURATION = "builtin_interfaces/msg/Duration";
const full = (name) => (name.split("/").length === 2 ? name.replace("/", "/msg/") : name);

// Python's json.dumps(separators=(", ", ": ")), as rosidl hashes it.
function py(v) {
  if (Array.isArray(v)) return "[" + v.map(py).join(", ") + "]";
  if (v !== null && typeof v === "object") return "{" + Object.entries(v).map(([k, x]) => JSON.stringify(k) + ": " + py(x)).join(", ") + "}";
  return JSON.stringify(v);
}

function fieldType(d) {
  let id, nested = "", stringCapacity = 0;
  if (d.type === "time") { id = 1; nested = TIME; }
  else if (d.type === "duration") { id = 1; nested = DURATION; }
  else if (d.isComplex) { id = 1; nested = full(d.type); }
  else if (d.type === "string" && d.upperBound !== undefined) { id = 21; stringCapacity = d.upperBound; }
  else id = IDS[d.type];
  if (id === undefined) throw new Error(`no type id for ${d.type}`);
  let capacity = 0;
  if (d.isArray && d.arrayLength !== undefined) { id += 48; capacity = d.arrayLength; }
  else if (d.isArray && d.arrayUpperBound !== undefined) { id += 96; capacity = d.arrayUpperBound; }
  else if (d.isArray) id += 144;
  return { type_id: id, capacity, string_capacity: stringCapacity, nested_type_name: nested };
}

let failures = 0;
for (const t of types) {
  // The parser resolves a field's pkg/Type against a definition named pkg/Type; ros2msg names the
  // definitions pkg/msg/Type. Only the names of the dependency sections are rewritten.
  const text = t.schema.replace(/^MSG: ([\w]+)\/msg\/([\w]+)$/gm, "MSG: $1/$2");
  const defs = parse(text, { ros2: true });
  const byName = new Map();
  defs.forEach((d, i) => byName.set(i === 0 ? t.ros_name : full(d.name), d));
  const describe = (name) => {
    // The parser reads builtin_interfaces' Time and Duration as primitives: their fields, as rosidl has them.
    if ((name === TIME || name === DURATION) && !byName.has(name)) return { type_name: name, fields: [
      { name: "sec", type: fieldType({ type: "int32" }) }, { name: "nanosec", type: fieldType({ type: "uint32" }) }] };
    return { type_name: name, fields: byName.get(name).definitions.filter((d) => !d.isConstant).map((d) => ({ name: d.name, type: fieldType(d) })) };
  };
  const refs = new Set();
  const walk = (name) => {
    for (const f of describe(name).fields)
      if (f.type.nested_type_name && !refs.has(f.type.nested_type_name)) { refs.add(f.type.nested_type_name); walk(f.type.nested_type_name); }
  };
  walk(t.ros_name);
  const body = { type_description: describe(t.ros_name), referenced_type_descriptions: [...refs].sort().map(describe) };
  const hash = "RIHS01_" + createHash("sha256").update(py(body)).digest("hex");
  if (hash !== t.type_hash) {
    console.error(`${t.ros_name}: the .msg reads as ${hash}, the IDL says ${t.type_hash}`);
    failures++;
  }
}
console.log(`${types.length} schemas read by @foxglove/rosmsg; ${types.length - failures} agree with the IDL`);
process.exit(failures === 0 && types.length > 0 ? 0 : 1);
