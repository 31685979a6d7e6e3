// The npm roslib client against the gateway, op by op: rosapi through roslib's own calls, a service
// that does not exist, two Topic objects on one topic, CBOR and cbor-raw (decoded by roslib's cbor2),
// fragments (reassembled by roslib), ROS 2 type names, and rosauth through ros.authenticate().
//   node roslib_conformance.mjs <port> <namespace> <token>
// The drone publishes robot/odometry with pose.position.x = 1.25. Prints one JSON object of what it saw.
import { createHash } from 'node:crypto';
import { Ros, Topic, Service } from 'roslib';

const [port, ns, token] = process.argv.slice(2);
const fail = (why) => { console.error(`roslib conformance: ${why}`); process.exit(1); };
setTimeout(() => fail('timed out'), 40000);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const url = `ws://127.0.0.1:${port}/?token=${encodeURIComponent(token)}`;
const odomName = `${ns}/robot/odometry`;
const seen = {};

const connect = (u) => new Promise((resolve, reject) => {
  const ros = new Ros({ url: u });
  ros.on('connection', () => resolve(ros));
  ros.on('error', (e) => reject(new Error(`connection error ${e}`)));
});
const call = (f, ...args) => new Promise((resolve) => f(...args, (r) => resolve({ ok: r }), (e) => resolve({ error: String(e) })));

// Reads pose.pose.position.x from an Odometry's CDR (little endian, after the 4-byte encapsulation).
function cdrOdometryX(bytes) {
  const b = Buffer.from(bytes);
  let at = 4;
  const align = (n) => { at = 4 + Math.ceil((at - 4) / n) * n; };
  at += 8;                                        // header.stamp: int32 sec, uint32 nanosec
  align(4); at += 4 + b.readUInt32LE(at);         // header.frame_id
  align(4); at += 4 + b.readUInt32LE(at);         // child_frame_id
  align(8);
  return { encapsulation: [...b.subarray(0, 4)], x: b.readDoubleLE(at) };
}

const ros = await connect(url);
seen.connected_with_encoded_token = true;

const topics = await call(ros.getTopics.bind(ros));
seen.topics_has_odometry = !!topics.ok && topics.ok.topics.includes(odomName);
seen.odometry_type_listed = topics.ok ? topics.ok.types[topics.ok.topics.indexOf(odomName)] : null;
seen.topics_for_type = (await call(ros.getTopicsForType.bind(ros), 'nav_msgs/msg/Odometry')).ok;
seen.topics_for_ros1_type = (await call(ros.getTopicsForType.bind(ros), 'nav_msgs/Odometry')).ok;
seen.topic_type = (await call(ros.getTopicType.bind(ros), odomName)).ok;
seen.nodes = (await call(ros.getNodes.bind(ros))).ok;
seen.services = (await call(ros.getServices.bind(ros))).ok;
const missing = new Service({ ros, name: '/no/such_service', serviceType: 'std_srvs/srv/Trigger' });
seen.missing_service = await call(missing.callService.bind(missing), {});
const time = new Service({ ros, name: '/rosapi/get_time', serviceType: 'rosapi/srv/GetTime' });
seen.get_time = (await call(time.callService.bind(time), {})).ok;

// Two Topic objects on one topic, in the ROS 2 spelling of the type: both get every message, and
// unsubscribing one leaves the other.
const counts = { a: 0, b: 0, cbor: 0, raw: 0, frag: 0 };
const a = new Topic({ ros, name: odomName, messageType: 'nav_msgs/msg/Odometry' });
const b = new Topic({ ros, name: odomName, messageType: 'nav_msgs/msg/Odometry', throttle_rate: 0 });
a.subscribe(() => { counts.a++; });
const onB = () => { counts.b++; };
b.subscribe(onB);
await sleep(1500);
seen.both_topics = { a: counts.a, b: counts.b };
// The later subscription ends; the first one must go on.
b.unsubscribe(onB);
await sleep(300);
const aAt = counts.a, bAt = counts.b;
await sleep(1500);
seen.after_unsubscribe = { a: counts.a - aAt, b: counts.b - bAt };
a.unsubscribe();

// CBOR and cbor-raw, decoded by roslib (cbor2) on its own connection each.
const rosCbor = await connect(url);
let cborX = null;
new Topic({ ros: rosCbor, name: odomName, messageType: 'nav_msgs/msg/Odometry', compression: 'cbor' })
  .subscribe((m) => { counts.cbor++; cborX = m.pose.pose.position.x; });
const rosRaw = await connect(url);
let raw = null;
new Topic({ ros: rosRaw, name: odomName, messageType: 'nav_msgs/msg/Odometry', compression: 'cbor-raw' })
  .subscribe((m) => { counts.raw++; raw = m; });
// Fragments: a subscribe with fragment_size, sent raw through roslib; roslib reassembles.
const rosFrag = await connect(url);
let fragX = null;
rosFrag.on(odomName, (m) => { counts.frag++; fragX = m.msg.pose.pose.position.x; });
rosFrag.callOnConnection({ op: 'subscribe', id: 'frag-1', topic: odomName, type: 'nav_msgs/Odometry', fragment_size: 64 });
await sleep(1500);
seen.cbor = { count: counts.cbor, x: cborX };
seen.cbor_raw = raw ? { count: counts.raw, secs: raw.secs, bytes_is_binary: raw.bytes instanceof Uint8Array, ...cdrOdometryX(raw.bytes) } : null;
seen.fragments = { count: counts.frag, x: fragX };

// rosauth: a connection without the token in its URL authenticates with a MAC made from it.
const rosauth = async (secret) => {
  const r = await connect(`ws://127.0.0.1:${port}/`);
  const t = Math.floor(Date.now() / 1000), end = t + 60;
  const mac = createHash('sha512').update(`${secret}127.0.0.1127.0.0.1r4nd${t}user${end}`).digest('hex');
  r.authenticate(mac, '127.0.0.1', '127.0.0.1', 'r4nd', t, 'user', end);
  const closed = new Promise((resolve) => r.on('close', () => resolve('closed')));
  const answer = call(r.getTopics.bind(r)).then((x) => (x.ok ? 'topics' : 'failed'));
  const outcome = await Promise.race([answer, closed, sleep(3000).then(() => 'no answer')]);
  r.close();
  return outcome;
};
seen.rosauth_right_mac = await rosauth(token);
seen.rosauth_wrong_mac = await rosauth(token + 'x');

console.log(JSON.stringify(seen));
process.exit(0);
