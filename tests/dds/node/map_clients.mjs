// Extra headset-like clients that only watch the shared map, for load: each subscribes to the voxels
// and the mesh through its own WebSocket and counts what it gets until SIGTERM.
//   node map_clients.mjs <port> <namespace> <clients>
import { Ros, Topic } from 'roslib';

const [port, ns, count] = process.argv.slice(2);
const n = Number(count || 10);
const received = new Array(n).fill(0);
let connected = 0;
function client(i) {
  const ros = new Ros({ url: `ws://127.0.0.1:${port}` });
  ros.on('connection', () => {
    connected += 1;
    for (const [name, type] of [['map/voxels', 'sensor_msgs/PointCloud2'], ['map/mesh', 'mri_msgs/Mesh']]) {
      new Topic({ ros, name: `${ns}/${name}`, messageType: type }).subscribe(() => { received[i] += 1; });
    }
  });
  ros.on('error', () => {});
  ros.on('close', () => setTimeout(() => client(i), 500));  // the gateway is not up yet, or restarted
}
for (let i = 0; i < n; ++i) client(i);
process.on('SIGTERM', () => {
  console.log(`map_clients: ${connected} connections, messages per client: ${received.join(' ')}`);
  process.exit(0);
});
