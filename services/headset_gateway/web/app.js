// The MRI headset page. It speaks rosbridge v2 to the gateway that serves it, shows the shared map
// (voxels coloured by who saw them), the drone (orange cube), the world frame (red and white
// cylinder), the planned path, the goal and the force, and lets the person pinch and drag the white
// interaction cube with the mouse, or with a controller in WebXR.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { VRButton } from 'three/addons/webxr/VRButton.js';

const params = new URLSearchParams(location.search);
const ns = params.get('ns') || '/mri';
const token = params.get('token');
const topic = (rel) => `${ns}/${rel}`;

// ---------------------------------------------------------------------------------------- scene
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.xr.enabled = true;
document.body.appendChild(renderer.domElement);
if ('xr' in navigator) document.body.appendChild(VRButton.createButton(renderer));

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2026);
const camera = new THREE.PerspectiveCamera(60, window.innerWidth / window.innerHeight, 0.05, 100);
camera.position.set(-3, 5, 6);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(2, 0, 0);
controls.update();
scene.add(new THREE.HemisphereLight(0xffffff, 0x444455, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.0);
sun.position.set(3, 10, 4);
scene.add(sun);
scene.add(new THREE.GridHelper(20, 40, 0x555566, 0x33363d));

// W is z-up, three.js is y-up: everything of W lives under this group.
const world = new THREE.Group();
world.rotation.x = -Math.PI / 2;
scene.add(world);

// The world frame: a red and white cylinder at the origin.
const frame = new THREE.Group();
for (let i = 0; i < 4; ++i) {
  const band = new THREE.Mesh(new THREE.CylinderGeometry(0.08, 0.08, 0.1, 24),
                              new THREE.MeshStandardMaterial({ color: i % 2 ? 0xffffff : 0xd02020 }));
  band.rotation.x = Math.PI / 2;
  band.position.z = 0.05 + 0.1 * i;
  frame.add(band);
}
world.add(frame);

const drone = new THREE.Mesh(new THREE.BoxGeometry(0.3, 0.3, 0.12), new THREE.MeshStandardMaterial({ color: 0xff8c1a }));
world.add(drone);
const cube = new THREE.Mesh(new THREE.BoxGeometry(0.16, 0.16, 0.16),
                            new THREE.MeshStandardMaterial({ color: 0xffffff, emissive: 0x222222 }));
cube.position.set(0, 0, 0.8);
world.add(cube);
const goalMarker = new THREE.Mesh(new THREE.TorusGeometry(0.2, 0.03, 8, 32), new THREE.MeshStandardMaterial({ color: 0xe02020 }));
goalMarker.visible = false;
world.add(goalMarker);
const forceArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.01, 0x33dd66);
world.add(forceArrow);
const pathLine = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x40a0ff }));
world.add(pathLine);
const voxelGeometry = new THREE.BoxGeometry(0.05, 0.05, 0.05);
const voxelMaterial = new THREE.MeshLambertMaterial();
let voxels = null;
const sourceColor = [new THREE.Color(0x888888), new THREE.Color(0xe1e1e1), new THREE.Color(0x50aaff), new THREE.Color(0x6ed278)];

// ---------------------------------------------------------------------------------------- rosbridge
const status = { connected: false, odometry: 0, voxels: 0, force: [0, 0, 0], planner: '', error: '' };
window.mri = { status, cubeScreenPosition, scene };
let ws;
function send(obj) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(obj)); }
function publish(rel, msg) { send({ op: 'publish', topic: topic(rel), msg }); }
function connect() {
  ws = new WebSocket(`ws://${location.host}/${token ? '?token=' + encodeURIComponent(token) : ''}`);
  ws.onopen = () => {
    status.connected = true;
    send({ op: 'advertise', topic: topic('headset/marker'), type: 'geometry_msgs/PoseStamped' });
    send({ op: 'advertise', topic: topic('headset/pinch'), type: 'std_msgs/Bool' });
    send({ op: 'subscribe', topic: topic('robot/odometry'), type: 'nav_msgs/Odometry', throttle_rate: 33 });
    send({ op: 'subscribe', topic: topic('map/voxels'), type: 'sensor_msgs/PointCloud2', throttle_rate: 1000 });
    send({ op: 'subscribe', topic: topic('map/mesh'), type: 'mri_msgs/Mesh', throttle_rate: 2000 });
    send({ op: 'subscribe', topic: topic('planning/path'), type: 'nav_msgs/Path' });
    send({ op: 'subscribe', topic: topic('planning/status'), type: 'mri_msgs/PlannerStatus' });
    send({ op: 'subscribe', topic: topic('headset/force'), type: 'mri_msgs/VirtualForce', throttle_rate: 50 });
  };
  ws.onclose = () => { status.connected = false; setTimeout(connect, 1000); };
  ws.onmessage = (event) => {
    const m = JSON.parse(event.data);
    if (m.op === 'status') { status.error = m.msg; return; }
    if (m.op !== 'publish') return;
    if (m.topic === topic('robot/odometry')) onOdometry(m.msg);
    else if (m.topic === topic('map/voxels')) onVoxels(m.msg);
    else if (m.topic === topic('map/mesh')) onMesh(m.msg);
    else if (m.topic === topic('planning/path')) onPath(m.msg);
    else if (m.topic === topic('planning/status')) status.planner = `${['idle', 'planning', 'following', 'reached', 'failed', 'paused'][m.msg.state]} ${m.msg.detail}`;
    else if (m.topic === topic('headset/force')) onForce(m.msg);
  };
}

let dragging = false;
function onOdometry(msg) {
  const p = msg.pose.pose.position, q = msg.pose.pose.orientation;
  drone.position.set(p.x, p.y, p.z);
  drone.quaternion.set(q.x, q.y, q.z, q.w);
  if (status.odometry === 0 && !dragging) cube.position.set(p.x, p.y, p.z);  // the cube starts on the drone
  status.odometry++;
}
// map/voxels arrive as changes since the last copy: points with source 0 are removals.
const voxelSet = new Map();
function onVoxels(msg) {
  const bytes = Uint8Array.from(atob(msg.data), (c) => c.charCodeAt(0));
  const view = new DataView(bytes.buffer);
  const n = msg.width * msg.height, step = msg.point_step;
  for (let i = 0; i < n; ++i) {
    const o = i * step;
    const x = view.getFloat32(o, true), y = view.getFloat32(o + 4, true), z = view.getFloat32(o + 8, true);
    const source = step >= 16 ? view.getUint32(o + 12, true) & 3 : 1;
    const key = `${x.toFixed(3)},${y.toFixed(3)},${z.toFixed(3)}`;
    if (source === 0) voxelSet.delete(key);
    else voxelSet.set(key, [x, y, z, source]);
  }
  if (voxels) { world.remove(voxels); voxels.dispose(); }
  voxels = new THREE.InstancedMesh(voxelGeometry, voxelMaterial, Math.max(voxelSet.size, 1));
  const m = new THREE.Matrix4();
  let i = 0;
  for (const [x, y, z, source] of voxelSet.values()) {
    m.makeTranslation(x, y, z);
    voxels.setMatrixAt(i, m);
    voxels.setColorAt(i, sourceColor[source]);
    ++i;
  }
  voxels.count = voxelSet.size;
  world.add(voxels);
  status.voxels = voxelSet.size;
}
let mesh = null;
function onMesh(msg) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(msg.vertices, 3));
  if (msg.normals.length === msg.vertices.length) g.setAttribute('normal', new THREE.Float32BufferAttribute(msg.normals, 3));
  const rgb = Uint8Array.from(atob(msg.colors), (c) => c.charCodeAt(0));
  if (rgb.length === msg.vertices.length) g.setAttribute('color', new THREE.Uint8BufferAttribute(rgb, 3, true));
  g.setIndex(msg.triangles);
  if (mesh) { world.remove(mesh); mesh.geometry.dispose(); }
  mesh = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ vertexColors: true, transparent: true, opacity: 0.7, side: THREE.DoubleSide }));
  world.add(mesh);
  status.triangles = msg.triangles.length / 3;
}
function onPath(msg) {
  const pts = msg.poses.map((p) => new THREE.Vector3(p.pose.position.x, p.pose.position.y, p.pose.position.z));
  pathLine.geometry.dispose();
  pathLine.geometry = new THREE.BufferGeometry().setFromPoints(pts);
}
function onForce(msg) {
  const f = new THREE.Vector3(msg.force.x, msg.force.y, msg.force.z);
  status.force = [f.x, f.y, f.z];
  forceArrow.position.copy(drone.position);
  const len = f.length();
  forceArrow.visible = len > 0.05;
  if (len > 0.05) { forceArrow.setDirection(f.clone().normalize()); forceArrow.setLength(0.05 * len + 0.05); }
}

// ---------------------------------------------------------------------------------------- interaction
const raycaster = new THREE.Raycaster();
const pointer = new THREE.Vector2();
let placingGoal = false;
function cubeScreenPosition() {
  const p = cube.getWorldPosition(new THREE.Vector3()).project(camera);
  return { x: (p.x + 1) / 2 * window.innerWidth, y: (1 - p.y) / 2 * window.innerHeight };
}
function pointerRay(event) {
  pointer.set(event.clientX / window.innerWidth * 2 - 1, -(event.clientY / window.innerHeight) * 2 + 1);
  raycaster.setFromCamera(pointer, camera);
}
// Where the pointer meets the horizontal plane (of W) at height z, in W.
function pointOnPlane(z) {
  const plane = new THREE.Plane(new THREE.Vector3(0, 1, 0), -z);  // three.js y = W's z
  const hit = new THREE.Vector3();
  if (!raycaster.ray.intersectPlane(plane, hit)) return null;
  return world.worldToLocal(hit);
}
renderer.domElement.addEventListener('pointerdown', (event) => {
  pointerRay(event);
  if (placingGoal) {
    const g = pointOnPlane(cube.position.z);
    if (g) {
      goalMarker.position.copy(g);
      goalMarker.visible = true;
      publish('headset/goal', pose(g));
    }
    placingGoal = false;
    document.getElementById('goal').classList.remove('on');
    return;
  }
  if (raycaster.intersectObject(cube).length) {
    dragging = true;
    controls.enabled = false;
    publish('headset/pinch', { data: true });
  }
});
renderer.domElement.addEventListener('pointermove', (event) => {
  if (!dragging) return;
  pointerRay(event);
  const p = pointOnPlane(cube.position.z);
  if (p) cube.position.copy(p);
});
window.addEventListener('pointerup', () => {
  if (!dragging) return;
  dragging = false;
  controls.enabled = true;
  publish('headset/pinch', { data: false });
});
// WebXR: squeezing or selecting with a controller near the cube pinches it; it follows the controller.
for (let i = 0; i < 2; ++i) {
  const controller = renderer.xr.getController(i);
  scene.add(controller);
  const grip = { held: false };
  controller.addEventListener('selectstart', () => {
    const at = world.worldToLocal(controller.getWorldPosition(new THREE.Vector3()));
    if (at.distanceTo(cube.position) < 0.25) {
      grip.held = true;
      dragging = true;
      publish('headset/pinch', { data: true });
    }
  });
  controller.addEventListener('selectend', () => {
    if (!grip.held) return;
    grip.held = false;
    dragging = false;
    publish('headset/pinch', { data: false });
  });
  renderer.xr.addEventListener('sessionstart', () => { controller.userData.grip = grip; });
  setInterval(() => {
    if (grip.held) cube.position.copy(world.worldToLocal(controller.getWorldPosition(new THREE.Vector3())));
  }, 16);
}
function pose(p) {
  return { header: { frame_id: 'world' }, pose: { position: { x: p.x, y: p.y, z: p.z }, orientation: { x: 0, y: 0, z: 0, w: 1 } } };
}
// The marker streams at 30 Hz while connected, pinched or not (the gateway filters it).
setInterval(() => publish('headset/marker', pose(cube.position)), 33);

// The damping function the person picked (255: the admittance's configured one).
const mode = (m) => {
  publish('headset/mode', { mode: m, damping_function: Number(document.getElementById('damping').value) });
  document.getElementById('fpvi').classList.toggle('on', m === 0);
  document.getElementById('apvi').classList.toggle('on', m === 1);
};
document.getElementById('fpvi').onclick = () => mode(0);
document.getElementById('apvi').onclick = () => mode(1);
document.getElementById('damping').onchange = () => { if (document.getElementById('apvi').classList.contains('on')) mode(1); };
document.getElementById('goal').onclick = () => { placingGoal = true; document.getElementById('goal').classList.add('on'); };
document.getElementById('cancel').onclick = () => { publish('headset/cancel_goal', {}); goalMarker.visible = false; };
document.getElementById('clear').onclick = () => publish('headset/clear_map', {});

window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});
const statusEl = document.getElementById('status');
renderer.setAnimationLoop(() => {
  statusEl.textContent = `${status.connected ? 'connected' : 'disconnected'}  odometry ${status.odometry}  voxels ${status.voxels}` +
    `  force ${status.force.map((v) => v.toFixed(1)).join(' ')} N  ${status.planner}${status.error ? '\n' + status.error : ''}`;
  renderer.render(scene, camera);
});
connect();
