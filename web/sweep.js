// Sweep view (docs/SERVE.md): the hexes coloured by scaled Jacobian (three.js), a layer slider,
// the worst elements (click to highlight), the source and target outlines, the stage report.
const $ = (id) => document.getElementById(id);

// Faces of a hex in Exodus side order (include/rigidsweep/mesh/hex_mesh.hpp).
const HEX_FACES = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [0, 4, 7, 3], [0, 3, 2, 1], [4, 5, 6, 7]];
const HEX_EDGES = [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];
const STOPS = [[0, [0xd7, 0x19, 0x1c]], [0.25, [0xfd, 0xae, 0x61]], [0.5, [0xff, 0xff, 0xbf]],
  [0.75, [0xa6, 0xd9, 0x6a]], [1, [0x1a, 0x96, 0x41]]];

/// Scaled Jacobian -> RGB in [0, 1]: red at or below 0, green at 1.
export function sjColour(sj) {
  const t = sj === null ? 0 : Math.min(1, Math.max(0, sj));
  for (let i = 1; i < STOPS.length; ++i) {
    if (t <= STOPS[i][0]) {
      const [t0, c0] = STOPS[i - 1], [t1, c1] = STOPS[i];
      const a = (t - t0) / (t1 - t0);
      return c0.map((c, k) => (c + a * (c1[k] - c)) / 255);
    }
  }
  return STOPS[STOPS.length - 1][1].map((c) => c / 255);
}

const fmt = (v) => (v === null || v === undefined ? '-' : typeof v === 'number' ? Number(v.toPrecision(4)).toString() : String(v));

function fillPanel(data, select) {
  $('sweep-name').textContent = data.name;
  $('sweep-size').textContent = `${data.hexes.length / 8} hexes, ${data.nodes.length / 3} nodes, ${data.n_layers} layers; ` +
    `min SJ ${fmt(data.min_scaled_jacobian)}, inverted ${data.n_inverted}`;
  const tbody = $('worst-list');
  tbody.innerHTML = '';
  $('worst-detail').textContent = '';  // a selection of the mesh shown before
  for (const w of data.worst) {
    const tr = document.createElement('tr');
    tr.dataset.id = w.id;
    tr.innerHTML = `<td>${w.id}</td><td>${w.layer}</td><td>${fmt(w.scaled_jacobian)}</td>`;
    tr.addEventListener('click', () => select(w.id));
    tbody.appendChild(tr);
  }
  const stages = $('stage-list');
  stages.innerHTML = '';
  const r = data.report;
  const row = (name, s) => {
    const tr = document.createElement('tr');
    tr.innerHTML = `<td style="text-align:left">${name}</td><td>${s.method}</td><td>${s.iterations}</td>` +
      `<td>${s.inverted_before_untangle}${s.untangled ? ' → untangled' : ''}</td><td>${fmt(s.min_planar_scaled_jacobian)}</td>`;
    stages.appendChild(tr);
  };
  if (r.projection) row('projection', r.projection);
  for (const v of r.volumes || []) if (v.projection) row(`projection, volume ${v.volume} ${v.name}`, v.projection);
  for (const l of (r.layers && r.layers.interior) || []) row(`layer ${l.layer}`, l);
  $('sweep-report').textContent = JSON.stringify(r, null, 2);
}

export async function showSweepView(data, haveThree) {
  const state = { data, selected: null, worst: data.worst.map((w) => w.id), rendered: 0, webgl: false };
  const slider = $('layer-slider');
  slider.max = Math.max(0, data.n_layers - 1);
  slider.value = slider.max;
  $('layer-value').textContent = slider.value;

  let scene = null;
  const select = (id) => {
    state.selected = id;
    for (const tr of $('worst-list').children) tr.classList.toggle('selected', Number(tr.dataset.id) === id);
    const w = data.worst.find((x) => x.id === id);
    const layer = data.layer.length ? data.layer[id] : 0;
    $('worst-detail').textContent = `hex ${id}, layer ${layer}, scaled Jacobian ${fmt(data.scaled_jacobian[id])}` +
      (w ? `, centroid (${w.centroid.map((c) => fmt(c)).join(', ')})` : '');
    if (scene) {
      // Show the stack up to the element's layer so that it sits on the cut face.
      slider.value = layer;
      $('layer-value').textContent = layer;
      scene.rebuild();
    }
  };
  fillPanel(data, select);

  if (!haveThree) {
    $('no-three').classList.remove('hidden');
    return state;
  }
  const THREE = await import('three');
  const { OrbitControls } = await import('/vendor/three/examples/jsm/controls/OrbitControls.js');
  const holder = $('sweep-canvas-holder');
  holder.innerHTML = '';
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    $('no-three').textContent = `WebGL is not available in this browser (${e.message}): the 3-D view cannot be drawn.`;
    $('no-three').classList.remove('hidden');
    return state;
  }
  state.webgl = true;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  holder.appendChild(renderer.domElement);
  const world = new THREE.Scene();
  world.background = new THREE.Color(0xffffff);
  // r111's legacy lighting, no output encoding: colour x (ambient + sun x cos), which puts a face
  // seen head-on at 0.9 of its colour and one seen edge-on at 0.57 (docs/SERVE.md, "three.js").
  world.add(new THREE.AmbientLight(0xffffff, 0.57));
  const sun = new THREE.DirectionalLight(0xffffff, 0.33);
  world.add(sun);

  // Centre the coordinates (float32 on the GPU).
  const n = data.nodes.length / 3;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; ++i) for (let k = 0; k < 3; ++k) {
    lo[k] = Math.min(lo[k], data.nodes[3 * i + k]);
    hi[k] = Math.max(hi[k], data.nodes[3 * i + k]);
  }
  const centre = lo.map((l, k) => (l + hi[k]) / 2);
  const size = Math.max(...hi.map((h, k) => h - lo[k]), 1e-9);
  const P = (i) => [data.nodes[3 * i] - centre[0], data.nodes[3 * i + 1] - centre[1], data.nodes[3 * i + 2] - centre[2]];

  const camera = new THREE.PerspectiveCamera(40, 1, size / 100, size * 100);
  camera.position.set(size * 1.3, -size * 1.6, size * 1.2);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 0, 0);

  const groups = { faces: null, edges: null, highlight: null, outlines: new THREE.Group() };
  world.add(groups.outlines);
  const loopLine = (points, colour) => {
    const g = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2])));
    const line = new THREE.LineLoop(g, new THREE.LineBasicMaterial({ color: colour, depthTest: false }));
    line.renderOrder = 2;
    return line;
  };
  for (const l of data.outlines.source) groups.outlines.add(loopLine(l, 0x1565c0));
  for (const l of data.outlines.target) groups.outlines.add(loopLine(l, 0xd81b60));

  let triHex = [];
  const nHex = data.hexes.length / 8;
  const render = () => { renderer.render(world, camera); state.rendered += 1; };
  const rebuild = () => {
    const upTo = Number(slider.value), only = $('layer-only').checked;
    $('layer-value').textContent = upTo;
    for (const k of ['faces', 'edges', 'highlight']) if (groups[k]) { world.remove(groups[k]); groups[k].geometry.dispose(); groups[k] = null; }
    const pos = [], col = [], edge = [];
    triHex = [];
    for (let h = 0; h < nHex; ++h) {
      const layer = data.layer.length ? data.layer[h] : 0;
      if (layer > upTo || (only && layer !== upTo)) continue;
      const v = data.hexes.slice(8 * h, 8 * h + 8);
      const c = sjColour(data.scaled_jacobian[h]);
      for (const f of HEX_FACES) {
        for (const tri of [[0, 1, 2], [0, 2, 3]]) {
          for (const k of tri) { pos.push(...P(v[f[k]])); col.push(...c); }
          triHex.push(h);
        }
      }
      for (const [a, b] of HEX_EDGES) edge.push(...P(v[a]), ...P(v[b]));
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
    g.computeVertexNormals();
    groups.faces = new THREE.Mesh(g, new THREE.MeshLambertMaterial({
      vertexColors: THREE.VertexColors, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    }));
    world.add(groups.faces);
    const e = new THREE.BufferGeometry();
    e.setAttribute('position', new THREE.Float32BufferAttribute(edge, 3));
    groups.edges = new THREE.LineSegments(e, new THREE.LineBasicMaterial({ color: 0x333333, transparent: true, opacity: 0.5 }));
    world.add(groups.edges);
    if (state.selected !== null) {
      const v = data.hexes.slice(8 * state.selected, 8 * state.selected + 8);
      const hl = [];
      for (const [a, b] of HEX_EDGES) hl.push(...P(v[a]), ...P(v[b]));
      const hg = new THREE.BufferGeometry();
      hg.setAttribute('position', new THREE.Float32BufferAttribute(hl, 3));
      groups.highlight = new THREE.LineSegments(hg, new THREE.LineBasicMaterial({ color: 0x00b8d4, depthTest: false }));
      groups.highlight.renderOrder = 3;
      world.add(groups.highlight);
    }
    groups.outlines.visible = $('show-outlines').checked;
    render();
  };
  const resize = () => {
    const r = holder.getBoundingClientRect();
    renderer.setSize(r.width, r.height);
    camera.aspect = r.width / Math.max(1, r.height);
    camera.updateProjectionMatrix();
    render();
  };
  controls.addEventListener('change', () => { sun.position.copy(camera.position); render(); });
  sun.position.copy(camera.position);
  slider.oninput = rebuild;
  $('layer-only').onchange = rebuild;
  $('show-outlines').onchange = rebuild;
  window.addEventListener('resize', resize);

  // Click on the mesh: which hex.
  const ray = new THREE.Raycaster();
  renderer.domElement.addEventListener('click', (ev) => {
    const r = renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
    ray.setFromCamera(ndc, camera);
    const hit = groups.faces ? ray.intersectObject(groups.faces)[0] : null;
    if (hit) {
      state.selected = triHex[hit.faceIndex];
      const id = state.selected;
      for (const tr of $('worst-list').children) tr.classList.toggle('selected', Number(tr.dataset.id) === id);
      $('worst-detail').textContent = `hex ${id}, layer ${data.layer[id]}, scaled Jacobian ${fmt(data.scaled_jacobian[id])}`;
      rebuild();
    }
  });

  scene = { rebuild };
  resize();
  rebuild();
  return state;
}
