// The graspd viewer: lists and uploads meshes, plans on one with the streamed endpoint and
// draws the mesh, the support plane and each planned grasp (the gripper's closed boxes as
// the planner checked them, the pad contacts with their normals and friction cones, the
// approach direction). It talks only to this server's REST API (/v1/...), with the API key
// typed into the page (kept in sessionStorage, never sent anywhere else). Units: the API's
// metres; the page shows millimetres.
import * as THREE from '/ui/three.min.js';

const $ = (id) => document.getElementById(id);
const MM = 1000;
const fmt = (x, digits = 2) => (typeof x === 'number' ? x.toFixed(digits) : String(x));
const mm = (x, digits = 1) => `${fmt(x * MM, digits)} mm`;

// ---------------------------------------------------------------------------------------
// The API
// ---------------------------------------------------------------------------------------

/** An API error: the problem document's title and detail (RFC 9457), or the status. */
class ApiError extends Error {
  constructor(status, problem) {
    const what = problem && (problem.detail || problem.title);
    super(what ? `${problem.title || status}: ${problem.detail || ''}`.trim() : `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

function headers(extra = {}) {
  const h = { ...extra };
  const key = $('api-key').value.trim();
  if (key) h.Authorization = `Bearer ${key}`;
  return h;
}

async function api(path, options = {}) {
  const response = await fetch(path, { ...options, headers: headers(options.headers) });
  if (!response.ok) {
    let problem = null;
    try { problem = await response.json(); } catch { /* not a problem document */ }
    throw new ApiError(response.status, problem);
  }
  return response;
}

// ---------------------------------------------------------------------------------------
// The 3-D view (object frame: metres, up = -gravity = +z)
// ---------------------------------------------------------------------------------------

const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false });
renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf0f0ee);
const camera = new THREE.PerspectiveCamera(40, 1, 0.001, 100);
camera.up.set(0, 0, 1);
camera.position.set(0.3, -0.3, 0.25);
const controls = new THREE.OrbitControls(camera, canvas);
controls.enableDamping = true;
const objectGroup = new THREE.Group();   // the mesh and the support plane
const graspGroup = new THREE.Group();    // one child group per planned grasp
scene.add(objectGroup, graspGroup);

let frames = 0;  // frames drawn, read by the frame-rate benchmark
function resize() {
  const { clientWidth: w, clientHeight: h } = canvas.parentElement;
  if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
  }
}
function animate() {
  resize();
  controls.update();
  renderer.render(scene, camera);
  frames += 1;
  requestAnimationFrame(animate);
}
requestAnimationFrame(animate);

function clear(group) {
  for (const child of [...group.children]) {
    group.remove(child);
    child.traverse((o) => {
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    });
  }
}

/**
 * The first mesh primitive of a GLB file (glTF 2.0 §4.4): its f32 positions and its triangle
 * indices, as graspd's `/geometry` writes them (no node transform is applied: graspd's object
 * node is in the object frame).
 */
function parseGlb(buffer) {
  const view = new DataView(buffer);
  if (view.getUint32(0, true) !== 0x46546c67) throw new Error('not a GLB file');
  const jsonLength = view.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 20, jsonLength)));
  const binStart = 20 + jsonLength + 8;
  const accessor = (k) => {
    const a = json.accessors[k];
    const bv = json.bufferViews[a.bufferView];
    const offset = binStart + (bv.byteOffset || 0) + (a.byteOffset || 0);
    const width = { SCALAR: 1, VEC3: 3 }[a.type];
    const Kind = { 5126: Float32Array, 5125: Uint32Array, 5123: Uint16Array }[a.componentType];
    return new Kind(buffer.slice(offset, offset + a.count * width * Kind.BYTES_PER_ELEMENT));
  };
  const primitive = json.meshes[0].primitives[0];
  return { positions: accessor(primitive.attributes.POSITION), indices: accessor(primitive.indices) };
}

let objectRadius = 0.1;
let objectCentre = new THREE.Vector3();

function showObject(glb) {
  clear(objectGroup);
  clear(graspGroup);
  const { positions, indices } = parseGlb(glb);
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setIndex(new THREE.BufferAttribute(indices, 1));
  geometry.computeVertexNormals();
  geometry.computeBoundingSphere();
  // Lighting baked into vertex colours (a fixed key light and a sky-ground fill, in the
  // object frame) and drawn unlit: the cheapest shading, which keeps a software renderer
  // (no GPU) near interactive rates on scans of tens of thousands of triangles.
  const base = new THREE.Color(0xcdbf9a);
  const normals = geometry.getAttribute('normal');
  const colours = new Float32Array(normals.count * 3);
  const key = new THREE.Vector3(0.45, -0.6, 0.65).normalize();
  const n = new THREE.Vector3();
  for (let i = 0; i < normals.count; i += 1) {
    n.fromBufferAttribute(normals, i);
    const light = 0.28 + 0.12 * n.z + 0.7 * Math.max(0, n.dot(key));
    colours[3 * i] = base.r * light;
    colours[3 * i + 1] = base.g * light;
    colours[3 * i + 2] = base.b * light;
  }
  geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
  const material = new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide });
  objectGroup.add(new THREE.Mesh(geometry, material));
  objectRadius = Math.max(geometry.boundingSphere.radius, 1e-3);
  objectCentre = geometry.boundingSphere.center.clone();
  controls.target.copy(objectCentre);
  camera.position.copy(objectCentre).add(new THREE.Vector3(1.6, -2.2, 1.4).multiplyScalar(objectRadius * 2.4));
  camera.near = objectRadius / 100;
  camera.far = objectRadius * 200;
  camera.updateProjectionMatrix();
}

function showSupportPlane(plane) {
  for (const old of objectGroup.children.filter((c) => c.userData.supportPlane)) objectGroup.remove(old);
  if (!plane || !plane.custom) return;
  const { point, normal } = plane.custom;
  const size = objectRadius * 3;
  const geometry = new THREE.PlaneGeometry(size, size);
  // Opaque (nothing the planner returns is below the table): no blending to pay for.
  const material = new THREE.MeshBasicMaterial({ color: 0xd3dfd3, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
  const mesh = new THREE.Mesh(geometry, material);
  const n = new THREE.Vector3(...normal).normalize();
  // The plane's centre is the object's centre dropped onto it.
  const p = new THREE.Vector3(...point);
  const centre = objectCentre.clone().sub(n.clone().multiplyScalar(objectCentre.clone().sub(p).dot(n)));
  mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), n);
  mesh.position.copy(centre);
  mesh.userData.supportPlane = true;
  const grid = new THREE.GridHelper(size, 12, 0x557755, 0x88aa88);
  grid.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), n);
  grid.position.copy(centre);
  grid.userData.supportPlane = true;
  objectGroup.add(mesh, grid);
}

const PART_COLOURS = { finger0: 0xd04a30, finger1: 0x3366cc, palm: 0x888888 };

/** One planned grasp: its boxes at the tip pose, its contacts, normals, cones and approach. */
function graspObject(g, mu) {
  const group = new THREE.Group();
  group.userData.rank = g.rank;
  const pose = new THREE.Matrix4();
  pose.set(...g.tip_pose.flat());  // row-major, as the API gives it
  const tip = new THREE.Group();
  tip.matrixAutoUpdate = false;
  tip.matrix.copy(pose);
  for (const b of g.gripper_boxes) {
    const [hx, hy, hz] = b.half_extents;
    const geometry = new THREE.BoxGeometry(2 * hx, 2 * hy, 2 * hz);
    // Unlit and see-through (the outlines give the shape): the boxes cover much of the view,
    // and their fill is what a software renderer spends its frames on.
    const material = new THREE.MeshBasicMaterial({ color: PART_COLOURS[b.part], transparent: true, opacity: 0.45, depthWrite: false });
    const box = new THREE.Mesh(geometry, material);
    box.position.set(...b.centre);
    box.userData.rank = g.rank;
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geometry), new THREE.LineBasicMaterial({ color: 0x222222 }));
    edges.position.copy(box.position);
    edges.userData.edges = true;
    edges.userData.rank = g.rank;
    tip.add(box, edges);
  }
  group.add(tip);
  const scale = objectRadius;
  const halfAngle = Math.atan(mu);
  g.contacts.forEach((c, k) => {
    const point = new THREE.Vector3(...c);
    const normal = new THREE.Vector3(...g.normals[k]).normalize();
    const dot = new THREE.Mesh(new THREE.SphereGeometry(scale * 0.03, 12, 8), new THREE.MeshBasicMaterial({ color: 0x14b814 }));
    dot.position.copy(point);
    group.add(dot);
    group.add(new THREE.ArrowHelper(normal, point, scale * 0.35, 0x14b814, scale * 0.08, scale * 0.04));
    // The friction cone: apex at the contact, around the normal, half-angle atan(mu).
    const height = scale * 0.3;
    const cone = new THREE.Mesh(
      new THREE.ConeGeometry(height * Math.tan(halfAngle), height, 24, 1, true),
      new THREE.MeshBasicMaterial({ color: 0x14b814, transparent: true, opacity: 0.18, side: THREE.DoubleSide, depthWrite: false }),
    );
    // ConeGeometry's apex is at +y/2; turn -y onto the normal, then move the apex to the point.
    cone.quaternion.setFromUnitVectors(new THREE.Vector3(0, -1, 0), normal);
    cone.position.copy(point).add(normal.clone().multiplyScalar(height / 2));
    group.add(cone);
  });
  const approach = new THREE.Vector3(...g.approach_direction).normalize();
  const centre = new THREE.Vector3(...g.position);
  const length = scale * 1.2;
  group.add(new THREE.ArrowHelper(approach, centre.clone().sub(approach.clone().multiplyScalar(length)), length, 0xaa22aa, scale * 0.1, scale * 0.05));
  return group;
}

/**
 * The chosen grasp drawn in full (filled boxes, outlines, cones); the others as outlines only
 * (filled transparent boxes overlap across the view, and overdraw is what costs frames in a
 * software renderer).
 */
function setHighlight(rank) {
  for (const group of graspGroup.children) {
    const on = rank === null || group.userData.rank === rank;
    group.traverse((o) => {
      if (o.userData.edges) o.material.color.set(on ? 0x222222 : 0x999999);
      else if (o.isMesh && (o.geometry.type === 'BoxGeometry' || o.geometry.type === 'ConeGeometry')) o.visible = on;
    });
  }
}

// Clicking a gripper box chooses its grasp.
const raycaster = new THREE.Raycaster();
let pointerDown = null;
canvas.addEventListener('pointerdown', (e) => { pointerDown = [e.clientX, e.clientY]; });
canvas.addEventListener('pointerup', (e) => {
  if (!pointerDown || Math.hypot(e.clientX - pointerDown[0], e.clientY - pointerDown[1]) > 4) return;
  const r = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObjects(graspGroup.children, true).find((h) => h.object.userData.rank);
  if (hit) selectGrasp(hit.object.userData.rank);
});

// ---------------------------------------------------------------------------------------
// Meshes: the list (paged), upload (picker and drag-and-drop), the report
// ---------------------------------------------------------------------------------------

const state = { mesh: null, nextPage: '', grasps: [], summary: null, request: null, selected: null, plan: null };

function showError(id, error) {
  const el = $(id);
  if (!error) { el.hidden = true; el.textContent = ''; return; }
  el.hidden = false;
  el.textContent = error.message || String(error);
}

async function loadMeshes(more = false) {
  const params = new URLSearchParams({ page_size: '50' });
  if (more && state.nextPage) params.set('page_token', state.nextPage);
  try {
    const page = await (await api(`/v1/meshes?${params}`)).json();
    const list = $('mesh-list');
    if (!more) list.textContent = '';
    for (const m of page.meshes) list.append(meshItem(m));
    state.nextPage = page.next_page_token;
    $('mesh-more').hidden = !page.next_page_token;
    showError('upload-error', null);
    // The first mesh is open from the start: one click on "Plan grasps" plans it.
    if (!state.mesh && page.meshes.length) openMesh(page.meshes[0]);
  } catch (e) {
    showError('upload-error', e);
  }
}

function meshItem(m) {
  const li = document.createElement('li');
  li.dataset.id = m.id;
  li.dataset.name = m.name;
  li.innerHTML = '<span></span> <small></small>';
  li.firstChild.textContent = m.name || m.id.slice(0, 8);
  li.lastChild.textContent = `${m.report.triangles} triangles · ${m.id.slice(0, 8)}`;
  li.addEventListener('click', () => openMesh(m));
  return li;
}

async function openMesh(m) {
  state.mesh = m;
  for (const li of $('mesh-list').children) li.classList.toggle('selected', li.dataset.id === m.id);
  $('mesh-panel').hidden = false;
  $('mesh-title').textContent = m.name || m.id;
  const r = m.report;
  const e = r.bounding_box.extents || [0, 1, 2].map((i) => r.bounding_box.max[i] - r.bounding_box.min[i]);
  fields($('mesh-report'), [
    ['id', m.id],
    ['format, units', `${m.format}, ${m.units}`],
    ['triangles', r.triangles],
    ['components', r.components],
    ['watertight', r.watertight ? 'yes' : 'no'],
    ['size', e.map((x) => fmt(x * MM, 1)).join(' × ') + ' mm'],
    ['volume', `${fmt(r.volume * 1e6, 2)} cm³`],
  ]);
  const warnings = $('mesh-warnings');
  warnings.textContent = '';
  for (const w of r.warnings) {
    const li = document.createElement('li');
    li.textContent = w;
    warnings.append(li);
  }
  resetPlan();
  // Planning waits for the mesh on screen (drawing it clears the grasps of the one before).
  $('plan-button').disabled = true;
  $('score-button').disabled = false;
  try {
    const glb = await (await api(`/v1/meshes/${m.id}/geometry`)).arrayBuffer();
    if (state.mesh !== m) return;  // another mesh was chosen meanwhile
    showObject(glb);
    document.body.dataset.meshShown = m.id;
    $('plan-button').disabled = false;
  } catch (err) {
    showError('plan-error', err);
  }
}

function fields(dl, rows) {
  dl.textContent = '';
  for (const [k, v] of rows) {
    const dt = document.createElement('dt');
    const dd = document.createElement('dd');
    dt.textContent = k;
    dd.textContent = v;
    dd.dataset.field = k;
    dl.append(dt, dd);
  }
}

async function upload(file) {
  if (!file) return;
  showError('upload-error', null);
  const params = new URLSearchParams({ name: file.name, units: $('upload-units').value, format: $('upload-format').value });
  try {
    const info = await (await api(`/v1/meshes?${params}`, { method: 'POST', body: file, headers: { 'Content-Type': 'application/octet-stream' } })).json();
    await loadMeshes();
    await openMesh(info);
  } catch (e) {
    showError('upload-error', e);
  }
}

$('upload-file').addEventListener('change', (e) => upload(e.target.files[0]));
$('mesh-more').addEventListener('click', () => loadMeshes(true));
for (const zone of [$('drop-zone'), $('view')]) {
  zone.addEventListener('dragover', (e) => { e.preventDefault(); zone.classList.add('over'); });
  zone.addEventListener('dragleave', () => zone.classList.remove('over'));
  zone.addEventListener('drop', (e) => {
    e.preventDefault();
    zone.classList.remove('over');
    upload(e.dataTransfer.files[0]);
  });
}

// ---------------------------------------------------------------------------------------
// Planning: the request from the form, the NDJSON stream, the grasp list and detail
// ---------------------------------------------------------------------------------------

// The gripper's dimensions the form can override (shown in mm; N for the force).
const GRIPPER_FIELDS = [
  ['min_opening', 'min opening (mm)', MM], ['max_opening', 'max opening (mm)', MM],
  ['finger_length', 'finger length (mm)', MM], ['finger_width', 'finger width (mm)', MM],
  ['finger_thickness', 'finger thickness (mm)', MM], ['contact_depth', 'contact depth (mm)', MM],
  ['palm_width', 'palm width (mm)', MM], ['palm_thickness', 'palm thickness (mm)', MM],
  ['palm_depth', 'palm depth (mm)', MM], ['max_grip_force', 'grip force (N)', 1],
];
for (const [name, label] of GRIPPER_FIELDS) {
  const l = document.createElement('label');
  l.textContent = label;
  const input = document.createElement('input');
  input.type = 'number';
  input.step = 'any';
  input.min = '0';
  input.id = `gripper-${name}`;
  l.append(input);
  $('gripper-fields').append(l);
}

/** The plan request of the form: what the page sends, and what a test can send itself. */
function planRequest() {
  const preset = $('gripper-preset').value;
  const overrides = {};
  for (const [name, , scale] of GRIPPER_FIELDS) {
    const v = $(`gripper-${name}`).value;
    if (v !== '') overrides[name] = Number(v) / scale;
  }
  return {
    gripper: Object.keys(overrides).length ? { name: preset, ...overrides } : preset,
    candidates: Number($('plan-candidates').value) || 1000,
    top: Number($('plan-top').value) || 5,
    seed: Number($('plan-seed').value) || 0,
    support_plane: $('plan-table').checked ? 'auto' : 'none',
    score: { mu: Number($('plan-mu').value) },
  };
}
window.graspdPlanRequest = planRequest;

function resetPlan() {
  clear(graspGroup);
  state.grasps = [];
  state.summary = null;
  state.selected = null;
  $('grasp-list').textContent = '';
  $('plan-status').textContent = '';
  $('plan-progress').value = 0;
  $('detail').hidden = true;
  $('download-json').disabled = true;
  $('download-glb').disabled = true;
  showError('plan-error', null);
  delete document.body.dataset.planState;
}

const PHASES = { sampled: 'sampling candidates', scored: 'scoring candidates', approach_searched: 'searching approaches' };

async function plan() {
  if (!state.mesh) return;
  if (state.plan) state.plan.abort();
  resetPlan();
  const request = planRequest();
  state.request = request;
  const mu = request.score.mu;
  const abort = new AbortController();
  state.plan = abort;
  document.body.dataset.planState = 'running';
  $('plan-button').disabled = true;
  try {
    const response = await api(`/v1/meshes/${state.mesh.id}/plan`, {
      method: 'POST',
      body: JSON.stringify(request),
      headers: { 'Content-Type': 'application/json', Accept: 'application/x-ndjson' },
      signal: abort.signal,
    });
    const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
    let buffered = '';
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buffered += value;
      let nl;
      while ((nl = buffered.indexOf('\n')) >= 0) {
        const line = buffered.slice(0, nl).trim();
        buffered = buffered.slice(nl + 1);
        if (line) onPlanEvent(JSON.parse(line), mu);
      }
    }
    document.body.dataset.planState = state.summary ? 'done' : 'failed';
  } catch (e) {
    if (e.name !== 'AbortError') {
      showError('plan-error', e);
      document.body.dataset.planState = 'failed';
    }
  } finally {
    $('plan-button').disabled = false;
  }
}

function onPlanEvent(e, mu) {
  if (e.error) throw new ApiError(e.error.status, e.error);
  if (e.event === 'progress') {
    $('plan-progress').max = Math.max(e.total, 1);
    $('plan-progress').value = Math.min(e.done, e.total);
    $('plan-status').textContent = `${PHASES[e.phase] || e.phase}: ${e.done} of ${e.total}`;
  } else if (e.event === 'grasp') {
    state.grasps.push(e);
    graspGroup.add(graspObject(e, mu));
    $('grasp-list').append(graspItem(e));
    if (state.selected === null) selectGrasp(e.rank);
    else setHighlight(state.selected);
  } else if (e.event === 'summary') {
    state.summary = e;
    showSupportPlane(e.support_plane);
    const s = e.stats;
    $('plan-progress').value = $('plan-progress').max;
    $('plan-status').textContent = `${e.grasps} grasps ranked by ${e.metric} in ${fmt(s.total_s * 1000, 0)} ms (${s.sampled.kept} candidates, ${s.approach_searched} approach searches)`;
    for (const w of e.warnings || []) $('plan-status').textContent += `\n⚠ ${w}`;
    if (e.grasps === 0) showError('plan-error', { message: `No grasps (${e.reason}): ${e.message || ''}` });
    for (const [name, , scale] of GRIPPER_FIELDS) {
      const v = e.gripper[name];
      $(`gripper-${name}`).placeholder = v == null ? '' : fmt(v * scale, name === 'max_grip_force' ? 0 : 1);
    }
    $('download-json').disabled = false;
    $('download-glb').disabled = false;
  }
}

function graspItem(g) {
  const li = document.createElement('li');
  li.dataset.rank = g.rank;
  li.dataset.score = g.score;
  const flags = g.failed_checks.length ? ` · fails ${g.failed_checks.join(', ')}` : '';
  li.innerHTML = '<b></b> <span></span> <small></small>';
  li.children[0].textContent = `#${g.rank}`;
  li.children[1].textContent = `score ${fmt(g.score, 3)}`;
  li.children[2].textContent = `opening ${mm(g.opening)}${flags}`;
  li.addEventListener('click', () => selectGrasp(g.rank));
  return li;
}

function selectGrasp(rank) {
  const g = state.grasps.find((x) => x.rank === rank);
  if (!g) return;
  state.selected = rank;
  for (const li of $('grasp-list').children) li.classList.toggle('selected', Number(li.dataset.rank) === rank);
  setHighlight(rank);
  $('detail').hidden = false;
  $('detail-title').textContent = `Grasp #${g.rank}`;
  const [qx, qy, qz, qw] = g.quaternion;
  fields($('detail-fields'), [
    ['score', fmt(g.score, 4)],
    ['position', g.position.map((x) => fmt(x * MM, 2)).join(', ') + ' mm'],
    ['quaternion', `x ${fmt(qx, 4)}, y ${fmt(qy, 4)}, z ${fmt(qz, 4)}, w ${fmt(qw, 4)}`],
    ['opening', mm(g.opening, 2)],
    ['closed width', mm(g.pad_faces[1] - g.pad_faces[0], 2)],
    ['contact distance', mm(g.contact_distance, 2)],
    ['approach', g.approach_direction.map((x) => fmt(x, 3)).join(', ')],
    ['clearance margin', `${fmt(g.clearance_margin, 3)} rad`],
    ['valid approaches', `${fmt(g.valid_fraction * 100, 0)} %`],
    ['failed checks', g.failed_checks.join(', ') || 'none'],
  ]);
  const m = g.metrics;
  const p = (r) => (r ? `${fmt(r.p, 3)} [${fmt(r.ci95[0], 3)}, ${fmt(r.ci95[1], 3)}] of ${r.samples}` : '—');
  fields($('detail-scores'), [
    ['lift probability', p(m.lift_probability)],
    ['robust force closure', p(m.robust_force_closure)],
    ['force closure', m.force_closure == null ? '—' : String(m.force_closure)],
    ['gravity resistance', m.gravity_resistance == null ? '—' : `${fmt(m.gravity_resistance, 3)} N (lower is better)`],
    ['Ferrari-Canny', m.ferrari_canny == null ? '—' : fmt(m.ferrari_canny, 4)],
  ]);
  // The whole score, arrays of numbers kept on one line.
  $('detail-metrics').textContent = JSON.stringify(m, null, 1).replace(/\[[-\d.eE,\s]*\]/g, (a) => a.replace(/\s+/g, ' '));
  $('detail-pose').textContent = g.tip_pose.map((row) => row.map((x) => fmt(x, 4).padStart(8)).join(' ')).join('\n');
  document.body.dataset.selectedGrasp = String(rank);
}

document.addEventListener('keydown', (e) => {
  if (e.target.closest('input, textarea, select') || !state.grasps.length) return;
  const k = state.grasps.findIndex((g) => g.rank === state.selected);
  if (e.key === 'ArrowDown' || e.key === 'j') selectGrasp(state.grasps[Math.min(k + 1, state.grasps.length - 1)].rank);
  else if (e.key === 'ArrowUp' || e.key === 'k') selectGrasp(state.grasps[Math.max(k - 1, 0)].rank);
  else return;
  e.preventDefault();
});

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

$('plan-button').addEventListener('click', plan);
$('download-json').addEventListener('click', () => {
  const body = JSON.stringify({ grasps: state.grasps.map(({ event, ...g }) => g), summary: (({ event, ...s }) => s)(state.summary) }, null, 2);
  download(`plan-${state.mesh.id}.json`, new Blob([body], { type: 'application/json' }));
});
$('download-glb').addEventListener('click', async () => {
  try {
    const response = await api(`/v1/meshes/${state.mesh.id}/plan`, {
      method: 'POST',
      body: JSON.stringify(state.request),
      headers: { 'Content-Type': 'application/json', Accept: 'model/gltf-binary' },
    });
    download(`plan-${state.mesh.id}.glb`, await response.blob());
  } catch (e) {
    showError('plan-error', e);
  }
});

// ---------------------------------------------------------------------------------------
// Scoring a pasted or uploaded grasp list
// ---------------------------------------------------------------------------------------

$('score-file').addEventListener('change', async (e) => {
  const file = e.target.files[0];
  if (file) $('score-input').value = await file.text();
});
$('score-button').addEventListener('click', async () => {
  showError('score-error', null);
  $('score-output').textContent = '';
  let body;
  try {
    body = JSON.parse($('score-input').value);
  } catch (e) {
    showError('score-error', new Error(`not JSON: ${e.message}`));
    return;
  }
  if (Array.isArray(body)) body = { grasps: body };
  try {
    const response = await api(`/v1/meshes/${state.mesh.id}/score`, {
      method: 'POST',
      body: JSON.stringify(body),
      headers: { 'Content-Type': 'application/json' },
    });
    const { results } = await response.json();
    $('score-output').textContent = JSON.stringify(results, null, 1);
    document.body.dataset.scored = String(results.length);
  } catch (e) {
    showError('score-error', e);
  }
});

// ---------------------------------------------------------------------------------------
// Start: the key from this tab's session, then the mesh list
// ---------------------------------------------------------------------------------------

$('api-key').value = sessionStorage.getItem('graspd-api-key') || '';
$('api-key').addEventListener('change', () => {
  sessionStorage.setItem('graspd-api-key', $('api-key').value.trim());
  loadMeshes();
});
window.graspdFrames = () => frames;
// Draws a frame now: a caller that copies the canvas in the same task reads that frame (the
// drawing buffer is not preserved between frames).
window.graspdRender = () => renderer.render(scene, camera);
window.graspdOrbit = (radians) => {
  // Turns the camera about the up axis through the target (the frame-rate benchmark's orbit).
  const offset = camera.position.clone().sub(controls.target);
  offset.applyAxisAngle(new THREE.Vector3(0, 0, 1), radians);
  camera.position.copy(controls.target).add(offset);
};
loadMeshes();
