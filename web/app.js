// The page of `rigidsweep serve` (docs/SERVE.md): it only draws; the server solves. The deform
// view is a 2-D canvas; the sweep view (sweep.js, three.js) is loaded only when a sweep is opened.
const $ = (id) => document.getElementById(id);

// State the browser test reads (tests/serve/e2e_test.py).
const rs = (window.rigidsweep = {
  info: null, mesh: null, state: null, lastTargets: null, lastError: null, updates: 0, sweep: null, cad: null,
  idle: () => chain,
});

let chain = Promise.resolve();  // API calls of the deform view run one after another

async function api(path, body) {
  const init = body === undefined ? {} : {
    method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
  };
  const res = await fetch(path, init);
  let j;
  try { j = await res.json(); } catch { j = { error: `HTTP ${res.status} with no JSON body` }; }
  if (!res.ok) {
    const e = new Error(j.error || `HTTP ${res.status}`);
    e.status = res.status;
    throw e;
  }
  return j;
}

function showError(message) {
  rs.lastError = message;
  $('error').textContent = message;
  $('error').classList.add('shown');
}
function clearError() { $('error').classList.remove('shown'); }
function status(text) { $('status').textContent = text; }

function showView(which) {
  for (const v of ['deform', 'sweep', 'cad', 'empty']) $(`${v}-view`).classList.toggle('hidden', v !== which);
  for (const v of ['deform', 'sweep', 'cad']) $(`${v}-panel`).classList.toggle('hidden', which !== v);
  $('back-to-cad').classList.toggle('hidden', !rs.cad);
  if (which === 'deform') resizeCanvas();
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined) return '-';
  if (typeof v !== 'number') return String(v);
  if (v !== 0 && (Math.abs(v) < 1e-3 || Math.abs(v) >= 1e5)) return v.toExponential(3);
  return Number(v.toPrecision(digits)).toString();
}

// ---- deform view ------------------------------------------------------------------------------

const canvas = $('deform-canvas');
const ctx = canvas.getContext('2d');
const view = { scale: 1, cx: 0, cy: 0, width: 1, height: 1 };
let mesh = null;        // {points: [x0, y0, ...], faces: [[a, b, c(, d)], ...]}
let positions = null;   // current positions, flat
let handles = [];       // [{vertex, target: [x, y], group}]
let nextGroup = 0;
let inverted = new Set();
let drag = null;        // {group, start: [x, y], from: [[x, y] per handle]}
let box = null;         // {a: [px, py], b: [px, py]}

function fitView() {
  let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  for (let i = 0; i < mesh.points.length; i += 2) {
    lo = [Math.min(lo[0], mesh.points[i]), Math.min(lo[1], mesh.points[i + 1])];
    hi = [Math.max(hi[0], mesh.points[i]), Math.max(hi[1], mesh.points[i + 1])];
  }
  view.cx = (lo[0] + hi[0]) / 2;
  view.cy = (lo[1] + hi[1]) / 2;
  // Room around the mesh to drag into.
  const w = Math.max(hi[0] - lo[0], 1e-12) * 1.8, h = Math.max(hi[1] - lo[1], 1e-12) * 1.8;
  view.scale = Math.min(view.width / w, view.height / h);
}

function resizeCanvas() {
  const r = canvas.getBoundingClientRect();
  if (r.width === 0) return;
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.round(r.width * dpr);
  canvas.height = Math.round(r.height * dpr);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  const first = view.width === 1;
  view.width = r.width;
  view.height = r.height;
  if (mesh && first) fitView();
  draw();
}
window.addEventListener('resize', () => { if (mesh) { resizeCanvas(); } });

const toScreen = (x, y) => [view.width / 2 + (x - view.cx) * view.scale, view.height / 2 - (y - view.cy) * view.scale];
const toMesh = (px, py) => [view.cx + (px - view.width / 2) / view.scale, view.cy - (py - view.height / 2) / view.scale];
rs.toScreen = toScreen;
rs.toMesh = toMesh;
rs.vertexScreen = (v) => toScreen(positions[2 * v], positions[2 * v + 1]);

function draw() {
  if (!mesh) return;
  ctx.clearRect(0, 0, view.width, view.height);
  const p = positions;
  // Inverted elements filled red, then every edge in one path.
  ctx.fillStyle = '#e53935';
  for (const f of inverted) {
    const face = mesh.faces[f];
    ctx.beginPath();
    face.forEach((v, k) => { const [x, y] = toScreen(p[2 * v], p[2 * v + 1]); k ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.closePath();
    ctx.fill();
  }
  ctx.strokeStyle = '#3b5b7a';
  ctx.lineWidth = 0.6;
  ctx.beginPath();
  for (const face of mesh.faces) {
    face.forEach((v, k) => { const [x, y] = toScreen(p[2 * v], p[2 * v + 1]); k ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.closePath();
  }
  ctx.stroke();
  for (const h of handles) {
    const [x, y] = toScreen(h.target[0], h.target[1]);
    ctx.beginPath();
    ctx.arc(x, y, 4, 0, 2 * Math.PI);
    ctx.fillStyle = drag && drag.group === h.group ? '#ff6f00' : '#fb8c00';
    ctx.fill();
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 1;
    ctx.stroke();
  }
  if (box) {
    ctx.strokeStyle = '#1565c0';
    ctx.setLineDash([4, 3]);
    ctx.strokeRect(box.a[0], box.a[1], box.b[0] - box.a[0], box.b[1] - box.a[1]);
    ctx.setLineDash([]);
  }
}

function nearestVertex(px, py, radius = 8) {
  let best = -1, bestD = radius * radius;
  for (let v = 0; v < positions.length / 2; ++v) {
    const [x, y] = toScreen(positions[2 * v], positions[2 * v + 1]);
    const d = (x - px) ** 2 + (y - py) ** 2;
    if (d <= bestD) { bestD = d; best = v; }
  }
  return best;
}

function showFigures(j) {
  const r = j.result;
  $('handle-count').textContent = handles.length;
  $('factorizations').textContent = j.factorizations;
  if (!r) {
    for (const id of ['inverted', 'untangled', 'energy', 'iterations', 'stop-reason']) $(id).textContent = '-';
    $('inverted').className = 'figure';
    return;
  }
  $('inverted').textContent = r.inverted_count;
  $('inverted').className = r.inverted_count > 0 ? 'figure bad' : 'figure good';
  // What the settle's untangling did (null after a drag: drags are never untangled).
  const u = r.untangle;
  if (!u) $('untangled').textContent = '-';
  else if (u.enabled === false) $('untangled').textContent = 'off';
  else if (!u.attempted) $('untangled').textContent = 'not needed';
  else $('untangled').textContent = u.success ? `${u.inverted_before} → 0` : 'impossible';
  $('untangled').className = u && u.attempted && !u.success ? 'figure bad' : 'figure';
  $('untangled').title = u && u.message ? u.message : '';
  $('energy').textContent = fmt(r.energy);
  $('iterations').textContent = r.iterations + (r.converged ? '' : ' (not converged)');
  $('stop-reason').textContent = r.stop_reason;
}

function applyState(j) {
  rs.state = j;
  rs.updates += 1;
  positions = j.positions;
  const groups = new Map(handles.map((h) => [h.vertex, h.group]));
  handles = j.handles.map((h) => ({ vertex: h.vertex, target: h.target, group: groups.get(h.vertex) ?? nextGroup++ }));
  inverted = new Set(j.result ? j.result.inverted_elements : []);
  $('method').value = j.method;
  if (document.activeElement !== $('omega')) $('omega').value = j.omega;
  showFigures(j);
  draw();
}

// Runs `fn` after the calls before it; errors go to the page, the state stays as it was.
function queue(fn) {
  chain = chain.then(fn).catch((e) => showError(e.message));
  return chain;
}

async function call(path, body) {
  const t0 = performance.now();
  const j = await api(path, body);
  applyState(j);
  if (j.server_ms !== undefined) $('timing').textContent = `${fmt(j.server_ms, 3)} / ${fmt(performance.now() - t0, 3)}`;
  const u = j.result && j.result.untangle;
  if (u && u.attempted && !u.success) showError(u.message);  // the raw result is shown, its inversions red
  else clearError();
  return j;
}

function setHandles(list) {
  const before = handles;
  handles = list;  // shown at once; the server's answer confirms it (groups survive applyState)
  draw();
  const body = { vertices: list.map((h) => h.vertex), targets: list.map((h) => h.target) };
  return queue(async () => {
    try { await call('/api/handles', body); } catch (e) { handles = before; draw(); throw e; }
  });
}

let queuedDrag = null;
function dragTo(targets) {
  rs.lastTargets = targets;
  if (queuedDrag) { queuedDrag.targets = targets; return; }  // coalesce moves the server has not seen
  queuedDrag = { targets };
  queue(async () => {
    const q = queuedDrag;
    queuedDrag = null;
    if (q) await call('/api/drag', { targets: q.targets });
  });
}

function release(targets) {
  rs.lastTargets = targets;
  if (queuedDrag) queuedDrag.targets = targets;
  return queue(() => call('/api/settle', { targets }));
}

function mousePos(e) {
  const r = canvas.getBoundingClientRect();
  return [e.clientX - r.left, e.clientY - r.top];
}

canvas.addEventListener('mousedown', (e) => {
  if (!mesh) return;
  const [px, py] = mousePos(e);
  if (e.shiftKey) { box = { a: [px, py], b: [px, py] }; return; }
  const v = nearestVertex(px, py);
  if (v < 0) return;
  const h = handles.find((x) => x.vertex === v);
  if (e.altKey) {
    if (h) setHandles(handles.filter((x) => x !== h).map((x) => ({ ...x })));
    return;
  }
  if (h) {
    const members = handles.filter((x) => x.group === h.group);
    drag = { group: h.group, start: toMesh(px, py), members: members.map((x) => x.vertex), from: members.map((x) => x.target.slice()) };
    draw();
    return;
  }
  setHandles([...handles, { vertex: v, target: [positions[2 * v], positions[2 * v + 1]], group: nextGroup++ }]);
});

function dragTargets(px, py) {
  const [x, y] = toMesh(px, py);
  const d = [x - drag.start[0], y - drag.start[1]];
  const moved = new Map(drag.members.map((v, i) => [v, [drag.from[i][0] + d[0], drag.from[i][1] + d[1]]]));
  return handles.map((h) => moved.get(h.vertex) ?? h.target);
}

canvas.addEventListener('mousemove', (e) => {
  const [px, py] = mousePos(e);
  if (box) { box.b = [px, py]; draw(); return; }
  if (!drag) return;
  const t = dragTargets(px, py);
  handles.forEach((h, i) => { h.target = t[i]; });
  draw();
  dragTo(t);
});

window.addEventListener('mouseup', (e) => {
  const [px, py] = mousePos(e);
  if (box) {
    const x0 = Math.min(box.a[0], px), x1 = Math.max(box.a[0], px), y0 = Math.min(box.a[1], py), y1 = Math.max(box.a[1], py);
    box = null;
    const have = new Set(handles.map((h) => h.vertex));
    const group = nextGroup++;
    const added = [];
    for (let v = 0; v < positions.length / 2; ++v) {
      const [x, y] = toScreen(positions[2 * v], positions[2 * v + 1]);
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1 && !have.has(v))
        added.push({ vertex: v, target: [positions[2 * v], positions[2 * v + 1]], group });
    }
    draw();
    if (added.length) setHandles([...handles, ...added]);
    return;
  }
  if (!drag) return;
  const t = dragTargets(px, py);
  rs.dropped = { vertices: drag.members, targets: drag.members.map((v) => t[handles.findIndex((h) => h.vertex === v)]), mouse: toMesh(px, py) };
  drag = null;
  release(t);
});

function initDeform(m) {
  mesh = m;
  rs.mesh = m;
  positions = m.state.positions;
  handles = [];
  view.width = 1;  // refit on the next resize
  $('mesh-name').textContent = m.name;
  $('mesh-size').textContent = `${m.n_vertices} vertices, ${m.n_faces} elements`;
  showView('deform');
  applyState(m.state);
}

$('clear-handles').addEventListener('click', () => setHandles([]));
$('apply-options').addEventListener('click', () => {
  const omega = Number($('omega').value);
  queue(() => call('/api/options', { method: $('method').value, omega }));
});
$('save-button').addEventListener('click', () => queue(async () => {
  const body = {};
  if ($('save-mesh').value) body.mesh = $('save-mesh').value;
  if ($('save-handles').value) body.handles = $('save-handles').value;
  const j = await api('/api/save', body);
  $('saved').textContent = `wrote ${j.written.join(', ')}`;
  clearError();
}));

// ---- opening files ------------------------------------------------------------------------------

async function showSweep(data) {
  showView('sweep');
  const { showSweepView } = await import('/sweep.js');
  rs.sweep = await showSweepView(data, rs.info.three);
}

// A CAD model: its faces coloured by role, then "Mesh" sweeps it into the sweep view.
async function showCad(data) {
  rs.cad = data;
  showView('cad');
  const { showCadView } = await import('/cad.js');
  rs.cadView = await showCadView(data, rs.info.three);
}

async function meshCad() {
  $('cad-mesh-button').disabled = true;
  $('cad-mesh-status').textContent = 'meshing …';
  status('meshing the CAD model …');
  try {
    const j = await api('/api/cad/mesh', {});
    clearError();
    status(`meshed ${rs.cad.name}`);
    rs.cad.meshed = true;
    await showSweep(j.sweep);
  } catch (e) {
    status('');
    showError(e.message);
  } finally {
    $('cad-mesh-button').disabled = !rs.cad || rs.cad.sweepable_volumes === 0;
    $('cad-mesh-status').textContent = '';
  }
}
rs.meshCad = meshCad;
$('cad-mesh-button').addEventListener('click', meshCad);
$('back-to-cad').addEventListener('click', async () => {
  try { await showCad(await api('/api/cad')); } catch (e) { showError(e.message); }
});

async function open(path) {
  status(`opening ${path} …`);
  try {
    const j = await api('/api/open', { path });
    clearError();
    if (j.kind === 'mesh') initDeform(j.mesh);
    else if (j.kind === 'cad') await showCad(j.cad);
    else if (j.kind === 'sweep') { rs.cad = null; await showSweep(j.sweep); }
    else if (j.kind === 'handles') { showView('deform'); handles = []; applyState(j.state); }
    status(`opened ${path}`);
  } catch (e) {
    status('');
    showError(e.message);
  }
}
rs.open = open;

$('open-button').addEventListener('click', () => open($('open-path').value.trim()));
$('open-path').addEventListener('keydown', (e) => { if (e.key === 'Enter') open($('open-path').value.trim()); });

async function start() {
  try {
    rs.info = await api('/api/info');
    for (const m of rs.info.methods) {
      const o = document.createElement('option');
      o.value = o.textContent = m;
      $('method').appendChild(o);
    }
    if (rs.info.mode === 'deform') initDeform(await api('/api/mesh'));
    else if (rs.info.mode === 'cad') await showCad(await api('/api/cad'));
    else if (rs.info.mode === 'sweep') {
      if (rs.info.has_cad) rs.cad = await api('/api/cad');
      await showSweep(await api('/api/sweep'));
    }
    rs.ready = true;
  } catch (e) {
    showError(e.message);
    rs.ready = true;
  }
}
start();
