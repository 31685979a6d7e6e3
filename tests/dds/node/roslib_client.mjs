// The real roslib client (npm roslib) against the gateway, as a headset app would use it.
//   node roslib_client.mjs <port> <namespace>
// Subscribes to the drone's odometry, lists topics through rosapi, then pinches and holds the
// marker 0.5 m ahead of the drone for two seconds, places a goal and asks for APVI. Prints what it saw.
import { Ros, Topic, Service } from 'roslib';

const [port, ns] = process.argv.slice(2);
const ros = new Ros({ url: `ws://127.0.0.1:${port}` });
const fail = (why) => { console.error(`roslib client: ${why}`); process.exit(1); };
setTimeout(() => fail('timed out'), 20000);
ros.on('error', (e) => fail(`connection error ${e}`));
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

ros.on('connection', async () => {
  console.log('connected');
  const odometry = new Topic({ ros, name: `${ns}/robot/odometry`, messageType: 'nav_msgs/Odometry', throttle_rate: 50 });
  const first = await new Promise((resolve) => odometry.subscribe((m) => resolve(m)));
  odometry.unsubscribe();
  console.log(`odometry x=${first.pose.pose.position.x}`);
  const topics = new Service({ ros, name: '/rosapi/topics', serviceType: 'rosapi/Topics' });
  const list = await new Promise((resolve, reject) => topics.callService({}, resolve, reject));
  console.log(`topics ${list.topics.length} include odometry ${list.topics.includes(`${ns}/robot/odometry`)}`);
  const marker = new Topic({ ros, name: `${ns}/headset/marker`, messageType: 'geometry_msgs/PoseStamped' });
  const pinch = new Topic({ ros, name: `${ns}/headset/pinch`, messageType: 'std_msgs/Bool' });
  const goal = new Topic({ ros, name: `${ns}/headset/goal`, messageType: 'geometry_msgs/PoseStamped' });
  const mode = new Topic({ ros, name: `${ns}/headset/mode`, messageType: 'mri_msgs/InteractionMode' });
  pinch.publish({ data: true });
  const p = first.pose.pose.position;
  for (let i = 0; i < 120; ++i) {
    marker.publish({ header: { frame_id: 'world' }, pose: { position: { x: p.x + 0.5, y: p.y, z: p.z }, orientation: { x: 0, y: 0, z: 0, w: 1 } } });
    await sleep(16);
  }
  goal.publish({ header: { frame_id: 'world' }, pose: { position: { x: 3, y: 1, z: 0.8 }, orientation: { x: 0, y: 0, z: 0, w: 1 } } });
  mode.publish({ mode: 1, damping_function: 1 });
  await sleep(500);
  console.log('done');
  ros.close();
  process.exit(0);
});
