// Browser end-to-end test of `rigidsweep serve` with Debian's chromium driven by playwright-core
// (headless, no network): deform a bundled mesh with two handles, then open a bundled sweep and
// compare its listed worst element with `rigidsweep quality`; with the Gmsh module, open a STEP
// file (faces coloured by role, the volume list as --dry-run's), a volume that cannot be swept, and
// mesh the STEP as the CLI does. Screenshots go to --artifacts.
//   node e2e.mjs --cli PATH --source DIR --artifacts DIR
// Exit 0 pass, 77 skip (no playwright-core, chromium or 3-D view in this build), 1 fail.
import { spawn, spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import readline from 'node:readline';

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
  return acc;
}, []));
const cli = args.cli, source = args.source, artifacts = args.artifacts;
const examples = path.join(source, 'examples');
const CHROMIUM = '/usr/bin/chromium';
const skip = (why) => { console.log(`e2e skipped: ${why}`); process.exit(77); };

const require = createRequire(path.join(source, 'web', 'package.json'));
let chromium;
try { ({ chromium } = require('playwright-core')); } catch { skip('web/node_modules/playwright-core is missing (run scripts/deps)'); }
if (!fs.existsSync(CHROMIUM)) skip(`${CHROMIUM} is missing (apt-get install chromium)`);
fs.mkdirSync(artifacts, { recursive: true });

let passed = 0;
const failures = [];
function check(cond, what) {
  if (cond) passed += 1;
  else { failures.push(what); console.log(`FAIL: ${what}`); }
}

function startServer(input) {
  return new Promise((resolve, reject) => {
    const proc = spawn(cli, ['serve', input, '--port', '0'], { stdio: ['ignore', 'pipe', 'pipe'] });
    let err = '';
    proc.stderr.on('data', (d) => { err += d; });
    const rl = readline.createInterface({ input: proc.stdout });
    const timer = setTimeout(() => reject(new Error(`no URL from the server: ${err}`)), 30000);
    rl.once('line', (line) => {
      clearTimeout(timer);
      const m = /^rigidsweep serve: (http:\/\/127\.0\.0\.1:\d+)\/$/.exec(line);
      if (!m) reject(new Error(`unexpected first line ${JSON.stringify(line)}`));
      else resolve({ proc, url: m[1], stderr: () => err });
    });
    proc.once('exit', (code) => reject(new Error(`the server exited (${code}): ${err}`)));
  });
}

const server = await startServer(path.join(examples, 'bar.obj'));
const info = await (await fetch(`${server.url}/api/info`)).json();
if (!info.three) { server.proc.kill('SIGTERM'); skip('this build has no 3-D view (web/node_modules was missing at configure time)'); }

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'rs-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: CHROMIUM,
  headless: true,
  viewport: { width: 1280, height: 800 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
});
const consoleErrors = [];
try {
  const page = context.pages()[0] || await context.newPage();
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  // The 4xx answers the test provokes are logged by the browser as failed loads: not script errors.
  page.on('console', (m) => { if (m.type() === 'error' && !/Failed to load resource/.test(m.text())) consoleErrors.push(m.text()); });
  // Nothing but the server: any other request would be a dependency on the network.
  const foreign = [];
  await page.route('**/*', (route) => {
    if (route.request().url().startsWith(server.url)) route.continue();
    else { foreign.push(route.request().url()); route.abort(); }
  });

  await page.goto(`${server.url}/`);
  await page.waitForFunction(() => window.rigidsweep && window.rigidsweep.ready && window.rigidsweep.mesh);
  const mesh = await page.evaluate(() => window.rigidsweep.mesh);
  const n = mesh.n_vertices;
  const pts = mesh.points;
  let corner = 0, far = 0;
  for (let v = 0; v < n; ++v) {
    if (pts[2 * v] + pts[2 * v + 1] < pts[2 * corner] + pts[2 * corner + 1]) corner = v;
    if (pts[2 * v] + pts[2 * v + 1] > pts[2 * far] + pts[2 * far + 1]) far = v;
  }
  const box = await page.locator('#deform-canvas').boundingBox();
  const screenOf = async (v) => {
    const [x, y] = await page.evaluate((w) => window.rigidsweep.vertexScreen(w), v);
    return [box.x + x, box.y + y];
  };

  // Two handles by clicking their vertices.
  for (const [k, v] of [[1, corner], [2, far]]) {
    const [x, y] = await screenOf(v);
    await page.mouse.click(x, y);
    await page.waitForFunction((want) => window.rigidsweep.state && window.rigidsweep.state.handles.length === want, k);
  }
  await page.evaluate(() => window.rigidsweep.idle());
  let st = await page.evaluate(() => window.rigidsweep.state);
  check(st.handles.map((h) => h.vertex).join() === [corner, far].join(), `handles are ${corner}, ${far}`);
  const factorsBefore = st.factorizations;

  // Drag the far one up and to the left in small steps, then drop it.
  const [x0, y0] = await screenOf(far);
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  const dx = -90, dy = -160;
  for (let k = 1; k <= 12; ++k) await page.mouse.move(x0 + (dx * k) / 12, y0 + (dy * k) / 12);
  await page.mouse.up();
  await page.evaluate(() => window.rigidsweep.idle());
  st = await page.evaluate(() => window.rigidsweep.state);
  const dropped = await page.evaluate(() => window.rigidsweep.dropped);
  const dropMouse = await page.evaluate(([px, py]) => window.rigidsweep.toMesh(px, py), [x0 + dx - box.x, y0 + dy - box.y]);
  const p = st.positions;

  // The handle sits where it was dropped.
  const ti = dropped.vertices.indexOf(far);
  const target = dropped.targets[ti];
  check(ti >= 0 && Math.abs(p[2 * far] - target[0]) <= 1e-9 && Math.abs(p[2 * far + 1] - target[1]) <= 1e-9,
    `dragged handle at its target: (${p[2 * far]}, ${p[2 * far + 1]}) vs (${target})`);
  const scale = await page.evaluate(() => { const a = window.rigidsweep.toMesh(0, 0), b = window.rigidsweep.toMesh(1, 0); return b[0] - a[0]; });
  check(Math.hypot(target[0] - dropMouse[0], target[1] - dropMouse[1]) <= 2 * scale,
    `the target is where the mouse let go: (${target}) vs (${dropMouse})`);
  check(Math.abs(p[2 * corner] - pts[2 * corner]) <= 1e-9 && Math.abs(p[2 * corner + 1] - pts[2 * corner + 1]) <= 1e-9,
    'the other handle stayed');
  // The mesh followed: most vertices moved, and the server agrees with the page.
  let moved = 0;
  for (let v = 0; v < n; ++v) if (Math.hypot(p[2 * v] - pts[2 * v], p[2 * v + 1] - pts[2 * v + 1]) > 1e-3) moved += 1;
  check(moved > n / 4, `the mesh follows the drag (${moved} of ${n} vertices moved)`);
  const serverState = await (await fetch(`${server.url}/api/state`)).json();
  check(serverState.positions.every((x, i) => x === p[i]), 'the page shows the server\'s positions');
  check(st.result && st.result.inverted_count === 0, `no element inverted (${st.result && st.result.inverted_count})`);
  check(await page.locator('#inverted').textContent() === '0', 'the page shows 0 inverted');
  check(st.factorizations === factorsBefore, `the drag kept the factorisation (${factorsBefore} -> ${st.factorizations})`);
  check(st.result.converged, 'the release solve converged');
  await page.screenshot({ path: path.join(artifacts, 'deform.png') });

  // An error is shown in the page, and the server keeps running.
  await page.fill('#open-path', path.join(examples, 'no_such_mesh.obj'));
  await page.click('#open-button');
  await page.waitForFunction(() => document.getElementById('error').classList.contains('shown'));
  const errText = await page.locator('#error').textContent();
  check(/no such file/.test(errText), `the page shows the library's message: ${errText}`);
  await page.screenshot({ path: path.join(artifacts, 'error.png') });
  check((await fetch(`${server.url}/api/info`)).ok, 'the server still answers after the error');

  // The sweep view: its worst element is the one `rigidsweep quality` names.
  const spec = path.join(examples, 'sweep_circle_to_square.json');
  await page.fill('#open-path', spec);
  await page.click('#open-button');
  await page.waitForFunction(() => window.rigidsweep.sweep && window.rigidsweep.sweep.rendered > 0 || (window.rigidsweep.sweep && !window.rigidsweep.sweep.webgl), null, { timeout: 60000 });
  const sweep = await page.evaluate(() => ({ webgl: window.rigidsweep.sweep.webgl, worst: window.rigidsweep.sweep.data.worst }));
  check(sweep.webgl, 'WebGL works (SwiftShader) and the hexes were drawn');
  const rows = await page.locator('#worst-list tr').evaluateAll((trs) => trs.map((tr) => Number(tr.dataset.id)));
  const work = fs.mkdtempSync(path.join(os.tmpdir(), 'rs-e2e-'));
  const hexes = path.join(work, 'hexes.msh'), report = path.join(work, 'quality.json');
  const sw = spawnSync(cli, ['sweep', spec, '-o', hexes, '-q'], { encoding: 'utf8' });
  check(sw.status === 0, `rigidsweep sweep: ${sw.stderr}`);
  const q = spawnSync(cli, ['quality', hexes, '--report', report, '-q'], { encoding: 'utf8' });
  check(q.status === 0, `rigidsweep quality: ${q.stderr}`);
  const qr = JSON.parse(fs.readFileSync(report, 'utf8'));
  const qWorst = qr.worst.map((w) => w.id);
  check(rows.length > 0 && rows[0] === qWorst[0], `the listed worst element ${rows[0]} is quality's ${qWorst[0]}`);
  check(rows.join() === qWorst.join(), `the listed worst elements are quality's (${rows} vs ${qWorst})`);
  check(Math.abs(sweep.worst[0].scaled_jacobian - qr.worst[0].scaled_jacobian) <= 1e-9,
    `same scaled Jacobian (${sweep.worst[0].scaled_jacobian} vs ${qr.worst[0].scaled_jacobian})`);
  await page.locator('#worst-list tr').first().click();
  const selected = await page.evaluate(() => window.rigidsweep.sweep.selected);
  check(selected === qWorst[0], `clicking the row highlights hex ${qWorst[0]} (${selected})`);
  check(await page.locator('#worst-list tr.selected').count() === 1, 'one row is marked');
  await page.waitForTimeout(200);
  await page.screenshot({ path: path.join(artifacts, 'sweep.png') });

  // A CAD model: faces coloured by role before meshing, a refused volume with its reason, then Mesh.
  if (info.gmsh) {
    const pixels = () => page.evaluate(() => {
      const c = document.querySelector('#cad-canvas-holder canvas');
      const t = document.createElement('canvas');
      t.width = c.width; t.height = c.height;
      const g = t.getContext('2d');
      g.drawImage(c, 0, 0);
      const d = g.getImageData(0, 0, t.width, t.height).data;
      const n = { blue: 0, magenta: 0, green: 0, orange: 0 };
      for (let i = 0; i < d.length; i += 4) {
        // By hue (the lights wash the colours out): source 215°, target 340°, linking 90°, warning 35°.
        const [r, gg, b] = [d[i] / 255, d[i + 1] / 255, d[i + 2] / 255];
        const hi = Math.max(r, gg, b), lo = Math.min(r, gg, b);
        if (hi - lo < 0.12) continue;
        let h = hi === r ? ((gg - b) / (hi - lo)) % 6 : hi === gg ? (b - r) / (hi - lo) + 2 : (r - gg) / (hi - lo) + 4;
        h = (h * 60 + 360) % 360;
        if (h >= 195 && h < 250) n.blue += 1;
        else if (h >= 310 || h < 5) n.magenta += 1;
        else if (h >= 65 && h < 130) n.green += 1;
        else if (h >= 20 && h < 50) n.orange += 1;
      }
      return n;
    });
    const openCad = async (file) => {
      await page.evaluate(() => { window.rigidsweep.cadView = null; });
      await page.fill('#open-path', file);
      await page.click('#open-button');
      await page.waitForFunction(() => window.rigidsweep.cadView && (window.rigidsweep.cadView.rendered > 0 || !window.rigidsweep.cadView.webgl), null, { timeout: 60000 });
      return page.evaluate(() => ({ webgl: window.rigidsweep.cadView.webgl, roles: window.rigidsweep.cadView.roles, cad: window.rigidsweep.cad }));
    };
    const rod = path.join(examples, 'cad', 'rod_in_tube.step');
    const dryReport = path.join(work, 'rod_dry.json');
    const dry = spawnSync(cli, ['sweep', rod, '--dry-run', '--report', dryReport], { encoding: 'utf8' });
    check(dry.status === 0, `rigidsweep sweep --dry-run: ${dry.stderr}`);
    const cls = JSON.parse(fs.readFileSync(dryReport, 'utf8'));
    let v = await openCad(rod);
    check(v.webgl, 'the CAD faces were drawn');
    const cells = await page.locator('#cad-volumes tr').evaluateAll((trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    const want = cls.volumes.map((x) => [`${x.volume} ${x.name}`, String(x.source), String(x.target), x.linking.join(' '), String(x.layers)]);
    check(JSON.stringify(cells) === JSON.stringify(want), `the volume list is --dry-run's: ${JSON.stringify(cells)} vs ${JSON.stringify(want)}`);
    for (const x of cls.volumes) {
      check(v.roles[x.source] === 'source' || v.roles[x.source] === 'target', `face ${x.source} drawn as a cap`);
      for (const l of x.linking) check(v.roles[l] === 'linking', `face ${l} drawn as linking`);
    }
    let px = await pixels();
    check(px.magenta > 500 && px.green > 500, `target (magenta) and linking (green) faces on the screen: ${JSON.stringify(px)}`);
    await page.selectOption('#cad-show', String(cls.volumes[0].volume));  // the rod alone
    px = await pixels();
    check(px.green > 200 && px.magenta > 200, `the rod alone: ${JSON.stringify(px)}`);
    await page.click('#cad-see-through');  // opaque sides
    px = await pixels();
    check(px.green > 200 && px.blue + px.magenta > 200, `the rod alone, opaque (one cap shows): ${JSON.stringify(px)}`);
    await page.click('#cad-see-through');
    await page.screenshot({ path: path.join(artifacts, 'cad.png') });
    await page.selectOption('#cad-show', '');

    v = await openCad(path.join(examples, 'cad', 'box_boss.step'));
    const reasonText = await page.locator('#cad-volumes td.reason').textContent();
    check(/not sweepable: .*face \d+/.test(reasonText), `box_boss: the reason is listed: ${reasonText}`);
    check(await page.locator('#cad-mesh-button').isDisabled(), 'box_boss: Mesh is disabled');
    px = await pixels();
    check(px.orange > 1000, `box_boss drawn in the warning colour: ${JSON.stringify(px)}`);
    await page.screenshot({ path: path.join(artifacts, 'cad_box_boss.png') });

    await openCad(rod);
    await page.evaluate(() => { window.rigidsweep.sweep = null; });
    await page.click('#cad-mesh-button');
    await page.waitForFunction(() => window.rigidsweep.sweep && (window.rigidsweep.sweep.rendered > 0 || !window.rigidsweep.sweep.webgl), null, { timeout: 120000 });
    const nHex = await page.evaluate(() => window.rigidsweep.sweep.data.hexes.length / 8);
    const rodReport = path.join(work, 'rod_report.json');
    const rs2 = spawnSync(cli, ['sweep', rod, '-o', path.join(work, 'rod.msh'), '--report', rodReport, '-q'], { encoding: 'utf8' });
    check(rs2.status === 0, `rigidsweep sweep rod_in_tube: ${rs2.stderr}`);
    const cliHex = JSON.parse(fs.readFileSync(rodReport, 'utf8')).hexes.hexes;
    check(nHex === cliHex, `Mesh shows the CLI's hexes (${nHex} vs ${cliHex})`);
    check(await page.locator('#back-to-cad').isVisible(), 'the sweep view offers the way back to the faces');
    await page.waitForTimeout(200);
    await page.screenshot({ path: path.join(artifacts, 'cad_mesh.png') });
  }

  check(foreign.length === 0, `no request left the server (${foreign})`);
  check(consoleErrors.length === 0, `no script errors in the page: ${consoleErrors.join(' | ')}`);
} catch (e) {
  failures.push(`exception: ${e.stack || e}`);
  console.log(`FAIL: ${e.stack || e}`);
} finally {
  await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
  server.proc.kill('SIGTERM');
}
const code = await new Promise((resolve) => {
  if (server.proc.exitCode !== null) resolve(server.proc.exitCode);
  else server.proc.once('exit', (c) => resolve(c));
});
check(code === 0, `the server stops with exit 0 on SIGTERM (${code})`);
console.log(`screenshots in ${artifacts}`);
console.log(`serve e2e: ${passed} passed, ${failures.length} failed`);
process.exit(failures.length ? 1 : 0);
