// CAD view (docs/SERVE.md, "CAD files"): every face of the model, coarsely triangulated by the
// server (preview_cad), coloured by its role in its volume (source, target, linking; a volume that
// cannot be swept in a warning colour, with the reason in the list), before anything is meshed.
const $ = (id) => document.getElementById(id);

export const ROLE_COLOURS = {
  source: 0x1e63c8, target: 0xd81b60, linking: 0x7cb342, unsweepable: 0xff8f00, other: 0x9e9e9e,
};

/// The role a face is drawn with: in the volume shown, or (all volumes) in the first sweepable
/// volume that has it; a face only of volumes that cannot be swept is "unsweepable".
export function faceRole(face, volume) {
  if (volume !== null && volume !== undefined) {
    const r = face.roles.find((x) => x.volume === volume);
    return r ? r.role : null;  // null: not a face of that volume (hidden)
  }
  const sweepable = face.roles.find((x) => x.role !== 'unsweepable');
  return sweepable ? sweepable.role : (face.roles.length ? 'unsweepable' : 'other');
}

function fillPanel(data, state, show) {
  $('cad-name').textContent = data.name;
  const nt = data.faces.reduce((n, f) => n + f.triangles.length / 3, 0);
  $('cad-size').textContent = `${data.volumes.length} volume${data.volumes.length === 1 ? '' : 's'}, ` +
    `${data.faces.length} faces (${nt} display triangles); element size ${Number(data.size.toPrecision(4))}`;
  const select = $('cad-show');
  select.innerHTML = '<option value="">all volumes</option>';
  for (const v of data.volumes) {
    const o = document.createElement('option');
    o.value = String(v.volume);
    o.textContent = `${v.volume} ${v.name}${v.sweepable ? '' : ' (not sweepable)'}`;
    select.appendChild(o);
  }
  const tbody = $('cad-volumes');
  tbody.innerHTML = '';
  const warnings = [];
  for (const v of data.volumes) {
    const tr = document.createElement('tr');
    tr.dataset.volume = v.volume;
    const name = document.createElement('td');
    name.className = 'vol';
    name.textContent = `${v.volume} ${v.name}`;
    tr.appendChild(name);
    if (v.sweepable) {
      for (const text of [v.source, v.target, v.linking.join(' '), v.layers]) {
        const td = document.createElement('td');
        td.textContent = String(text);
        tr.appendChild(td);
      }
    } else {
      const td = document.createElement('td');
      td.colSpan = 4;
      td.className = 'reason';
      td.textContent = `not sweepable: ${v.reason}`;
      tr.appendChild(td);
      warnings.push(`volume ${v.volume} ('${v.name}') cannot be swept: ${v.reason}`);
    }
    tr.addEventListener('click', () => show(state.shown === v.volume ? null : v.volume));
    tbody.appendChild(tr);
  }
  $('cad-warning').textContent = warnings.join('\n');
  $('cad-mesh-button').disabled = data.sweepable_volumes === 0;
  $('cad-mesh-status').textContent = data.sweepable_volumes === 0 ? 'no volume can be swept' : '';
}

export async function showCadView(data, haveThree) {
  const state = { data, shown: null, roles: {}, rendered: 0, webgl: false };
  let scene = null;
  const show = (volume) => {
    state.shown = volume;
    $('cad-show').value = volume === null ? '' : String(volume);
    for (const tr of $('cad-volumes').children) tr.classList.toggle('selected', Number(tr.dataset.volume) === volume);
    state.roles = {};
    for (const f of data.faces) state.roles[f.face] = faceRole(f, volume);
    if (scene) scene.rebuild();
  };
  fillPanel(data, state, show);
  $('cad-show').onchange = () => show($('cad-show').value === '' ? null : Number($('cad-show').value));
  $('cad-see-through').checked = data.volumes.length > 1;
  show(null);

  if (!haveThree) {
    $('cad-no-three').classList.remove('hidden');
    return state;
  }
  const THREE = await import('three');
  const { OrbitControls } = await import('/vendor/three/examples/jsm/controls/OrbitControls.js');
  const holder = $('cad-canvas-holder');
  holder.innerHTML = '';
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    $('cad-no-three').textContent = `WebGL is not available in this browser (${e.message}): the faces cannot be drawn.`;
    $('cad-no-three').classList.remove('hidden');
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

  const lo = data.bbox.min, hi = data.bbox.max;
  const centre = lo.map((l, k) => (l + hi[k]) / 2);
  const size = Math.max(...hi.map((h, k) => h - lo[k]), 1e-9);
  const camera = new THREE.PerspectiveCamera(40, 1, size / 100, size * 100);
  camera.position.set(size * 1.3, -size * 1.6, size * 1.2);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 0, 0);

  // One mesh and one outline (the triangulation's boundary: the face's curves) per face.
  const faces = data.faces.map((f) => {
    const pos = new Float32Array(f.points.length);
    for (let i = 0; i < f.points.length; ++i) pos[i] = f.points[i] - centre[i % 3];
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    g.setIndex(f.triangles);
    g.computeVertexNormals();
    const material = new THREE.MeshLambertMaterial({
      side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    });
    const mesh = new THREE.Mesh(g, material);
    mesh.userData.face = f.face;
    const uses = new Map();
    for (let t = 0; t < f.triangles.length; t += 3)
      for (let k = 0; k < 3; ++k) {
        const a = f.triangles[t + k], b = f.triangles[t + (k + 1) % 3];
        const key = a < b ? `${a},${b}` : `${b},${a}`;
        uses.set(key, (uses.get(key) || 0) + 1);
      }
    const edge = [];
    for (const [key, n] of uses) {
      if (n !== 1) continue;
      for (const v of key.split(',').map(Number)) edge.push(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]);
    }
    const e = new THREE.BufferGeometry();
    e.setAttribute('position', new THREE.Float32BufferAttribute(edge, 3));
    const outline = new THREE.LineSegments(e, new THREE.LineBasicMaterial({ color: 0x222222 }));
    world.add(mesh);
    world.add(outline);
    return { face: f, mesh, outline };
  });

  const render = () => { renderer.render(world, camera); state.rendered += 1; };
  const rebuild = () => {
    const seeThrough = $('cad-see-through').checked;
    for (const x of faces) {
      const role = state.roles[x.face.face];
      x.mesh.visible = x.outline.visible = role !== null;
      if (role === null) continue;
      x.mesh.material.color.setHex(ROLE_COLOURS[role] ?? ROLE_COLOURS.other);
      // See-through: the sides only, so that the caps inside (a rod in a tube) show in their colours.
      const clear = seeThrough && role !== 'source' && role !== 'target';
      x.mesh.material.transparent = clear;
      x.mesh.material.opacity = clear ? 0.35 : 1;
      x.mesh.material.depthWrite = !clear;
      x.mesh.material.needsUpdate = true;
    }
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
  $('cad-see-through').onchange = rebuild;
  window.addEventListener('resize', () => { if (holder.isConnected && holder.getBoundingClientRect().width) resize(); });

  // Click a face: its tag, name, type and role.
  const ray = new THREE.Raycaster();
  renderer.domElement.addEventListener('click', (ev) => {
    const r = renderer.domElement.getBoundingClientRect();
    ray.setFromCamera(new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1), camera);
    const hit = ray.intersectObjects(faces.filter((x) => x.mesh.visible).map((x) => x.mesh))[0];
    if (!hit) return;
    const f = data.faces.find((x) => x.face === hit.object.userData.face);
    const roles = f.roles.map((x) => `${x.role} of volume ${x.volume}`).join(', ');
    $('cad-face-detail').textContent = `face ${f.face} '${f.name}' (${f.type}): ${roles || 'no volume'}`;
  });

  scene = { rebuild };
  resize();
  rebuild();
  return state;
}
