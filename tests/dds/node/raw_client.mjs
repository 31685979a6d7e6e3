// A raw WebSocket client (npm ws, npm cbor2) against the gateway: tokens that nearly match, a publish
// before auth, JSON in binary frames, CBOR from the client, fragments from the client, set_level,
// integer ids, and a partial message.
//   node raw_client.mjs <port> <namespace> <token>
// Prints one JSON object of what it saw.
import WebSocket from 'ws';
import { encode } from 'cbor2';

const [port, ns, token] = process.argv.slice(2);
const fail = (why) => { console.error(`raw client: ${why}`); process.exit(1); };
setTimeout(() => fail('timed out'), 40000);
const seen = {};

// Opens a connection and collects what it receives (text frames parsed; binary frames as hex).
function open(query) {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(`ws://127.0.0.1:${port}/${query}`);
    const got = [];
    let closed = false;
    ws.on('message', (data, binary) => got.push(binary ? { binary: Buffer.from(data).toString('hex') } : JSON.parse(data.toString())));
    ws.on('close', () => { closed = true; });
    ws.on('open', () => resolve({ ws, got, closed: () => closed }));
    ws.on('error', reject);
  });
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(c, pred, ms = 3000) {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    const m = c.got.find(pred);
    if (m) return m;
    if (c.closed()) break;
    await sleep(20);
  }
  return c.got.find(pred) || null;
}
const topicsCall = (id) => JSON.stringify({ op: 'call_service', service: '/rosapi/topics', id });
const isResponse = (id) => (m) => m.op === 'service_response' && m.id === id;

// Tokens that nearly match are refused: the first op gets "authenticate first" and the connection closes.
const enc = encodeURIComponent(token);
const near = {
  longer: `?token=${token}abc`,
  longer_encoded: `?token=${enc}abc`,
  other_name: `?notoken=${token}`,
  other_name_encoded: `?notoken=${enc}`,
  in_another_value: `?x=token=${token}`,
  prefix: `?token=${enc.slice(0, -3)}`,
  empty: '?token=',
  case: `?token=${encodeURIComponent(token.toUpperCase())}`,
};
seen.near_miss = {};
for (const [name, query] of Object.entries(near)) {
  const c = await open(query);
  c.ws.send(topicsCall('q'));
  const r = await until(c, (m) => m.op === 'status' || m.op === 'service_response');
  await sleep(200);
  seen.near_miss[name] = { reply: r ? `${r.op}:${r.level || ''}` : null, closed: c.closed() };
  c.ws.terminate();
}
// The raw token (unencoded + / =) and the encoded one both pass.
for (const [name, query] of [['raw', `?token=${token}`], ['encoded', `?token=${encodeURIComponent(token)}`]]) {
  const c = await open(query);
  c.ws.send(topicsCall('ok'));
  seen[`token_${name}`] = !!(await until(c, isResponse('ok')));
  c.ws.terminate();
}
// A publish before auth is refused and closes the connection; nothing of it reaches DDS (the test
// watches headset/force and planning/goal).
{
  const c = await open('');
  c.ws.send(JSON.stringify({ op: 'publish', topic: `${ns}/headset/goal`, msg: { header: { frame_id: 'world' }, pose: { position: { x: 9, y: 9, z: 1 } } } }));
  const r = await until(c, (m) => m.op === 'status');
  await sleep(300);
  seen.publish_before_auth = { reply: r ? r.msg : null, closed: c.closed() };
  c.ws.terminate();
}

const c = await open(`?token=${encodeURIComponent(token)}`);
// JSON text in a binary frame (as ROS#'s WebSocketSharp sends every op).
c.ws.send(Buffer.from(topicsCall('bin')), { binary: true });
seen.json_in_binary = !!(await until(c, isResponse('bin')));
// CBOR from the client, with an integer id that must come back as an integer.
c.ws.send(encode({ op: 'call_service', service: 'rosapi/topic_type', args: { topic: `${ns}/robot/odometry` }, id: 5 }), { binary: true });
const cb = await until(c, (m) => m.op === 'service_response' && m.id === 5);
seen.cbor_from_client = cb ? cb.values.type : null;
// An integer id on an error comes back as an integer too.
c.ws.send(JSON.stringify({ op: 'subscribe', topic: '/nothing/here', id: 42 }));
const err = await until(c, (m) => m.op === 'status' && m.id === 42);
seen.integer_id_on_error = err ? typeof err.id : null;
// A message in three fragments from the client.
const whole = JSON.stringify({ op: 'call_service', service: '/rosapi/topic_type', args: { topic: `${ns}/map/voxels` }, id: 'f1' });
const n = 3, size = Math.ceil(whole.length / n);
for (let i = n - 1; i >= 0; --i) c.ws.send(JSON.stringify({ op: 'fragment', id: 'frag-a', data: whole.slice(i * size, (i + 1) * size), num: i, total: n }));
const fr = await until(c, isResponse('f1'));
seen.fragments_from_client = fr ? fr.values.type : null;
// set_level: a warning is not sent at the default level (error), and is once the client asks.
c.ws.send(JSON.stringify({ op: 'unsubscribe', topic: '/never/subscribed', id: 'w1' }));
await sleep(300);
seen.warning_at_default_level = c.got.some((m) => m.op === 'status' && m.id === 'w1');
c.ws.send(JSON.stringify({ op: 'set_level', level: 'warning' }));
c.ws.send(JSON.stringify({ op: 'unsubscribe', topic: '/never/subscribed', id: 'w2' }));
seen.warning_after_set_level = !!(await until(c, (m) => m.op === 'status' && m.id === 'w2' && m.level === 'warning'));
// A partial goal (no header, no orientation, no z): completed with defaults and a warning, not refused.
c.ws.send(JSON.stringify({ op: 'publish', id: 'p1', topic: `${ns}/headset/goal`, msg: { pose: { position: { x: 2.5, y: -1 } } } }));
const partial = await until(c, (m) => m.op === 'status' && m.id === 'p1');
seen.partial_message = partial ? { level: partial.level, msg: partial.msg } : null;
await sleep(300);
c.ws.close();
console.log(JSON.stringify(seen));
process.exit(0);
