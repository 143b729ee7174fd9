#!/usr/bin/python3
"""Browser end-to-end test of `rigidsweep serve`: Debian's chromium, headless and offline, driven by
Debian's python3-selenium through chromium-driver. Deforms a bundled mesh with two handles, then
opens a bundled sweep and compares its listed worst element with `rigidsweep quality`; with the
Gmsh module, opens a STEP file (faces coloured by role, the volume list as --dry-run's), a volume
that cannot be swept, and meshes the STEP as the CLI does. Screenshots go to --artifacts.

    e2e_test.py --cli PATH --source DIR --artifacts DIR

Exit 0 pass, 77 skip (no chromium, chromedriver or selenium, or no 3-D view in this build), 1 fail.
"""
import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


def skip(why):
    print(f"e2e skipped: {why}", flush=True)
    sys.exit(77)


failures = []
passed = 0


def check(cond, what):
    global passed
    if cond:
        passed += 1
    else:
        failures.append(what)
        print(f"FAIL: {what}", flush=True)


class Server:
    def __init__(self, cli, input_path):
        self.proc = subprocess.Popen([cli, "serve", input_path, "--port", "0"], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        first = []
        reader = threading.Thread(target=lambda: first.append(self.proc.stdout.readline()), daemon=True)
        reader.start()
        reader.join(30)
        line = first[0] if first else ""
        prefix = "rigidsweep serve: http://127.0.0.1:"
        if not line.startswith(prefix) or not line.strip().endswith("/"):
            self.proc.kill()
            raise RuntimeError(f"unexpected first line {line!r}: {self.proc.stderr.read()}")
        self.url = line.split(": ", 1)[1].strip().rstrip("/")

    def get(self, path):
        with urllib.request.urlopen(self.url + path, timeout=600) as r:  # ctest's TIMEOUT guards hangs
            return r.status, json.loads(r.read())

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return None


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True)


# The sweep view has drawn (or found no WebGL).
SWEEP_DRAWN = "window.rigidsweep.sweep && (window.rigidsweep.sweep.rendered > 0 || !window.rigidsweep.sweep.webgl)"

# Counts of canvas pixels by hue (the lights wash the colours out): source 215°, target 340°,
# linking 90°, warning 35°.
PIXELS_JS = """
const c = document.querySelector('#cad-canvas-holder canvas');
const t = document.createElement('canvas');
t.width = c.width; t.height = c.height;
const g = t.getContext('2d');
g.drawImage(c, 0, 0);
const d = g.getImageData(0, 0, t.width, t.height).data;
const n = { blue: 0, magenta: 0, green: 0, orange: 0 };
for (let i = 0; i < d.length; i += 4) {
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
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--artifacts", required=True)
    args = ap.parse_args()
    cli, examples, artifacts = args.cli, os.path.join(args.source, "examples"), args.artifacts

    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        from selenium.webdriver.common.actions import interaction
        from selenium.webdriver.common.actions.action_builder import ActionBuilder
        from selenium.webdriver.common.actions.pointer_input import PointerInput
        from selenium.webdriver.common.by import By
        from selenium.webdriver.support.ui import Select, WebDriverWait
    except ImportError as e:
        skip(f"selenium is missing ({e}; apt-get install python3-selenium)")
    for exe, pkg in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if not os.access(exe, os.X_OK):
            skip(f"{exe} is missing (apt-get install {pkg})")
    os.makedirs(artifacts, exist_ok=True)

    server = Server(cli, os.path.join(examples, "bar.obj"))
    _, info = server.get("/api/info")
    if not info["three"]:
        server.stop()
        skip("this build has no 3-D view (libjs-three was missing at configure time)")

    profile = tempfile.mkdtemp(prefix="rs-chromium-")
    work = tempfile.mkdtemp(prefix="rs-e2e-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    # SwiftShader (software WebGL) so that the 3-D view draws without a GPU.
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--window-size=1280,800",
              f"--user-data-dir={profile}",
              # Offline: no name resolves and every request but loopback's goes to a closed port.
              "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
              "--proxy-server=http://127.0.0.1:9"):
        opts.add_argument(a)
    # The browser's console (script errors) and its network events (every request it sends).
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = None
    console_errors, foreign, own = [], [], []

    def drain_logs():
        for e in driver.get_log("browser"):
            # The 4xx answers the test provokes are logged as failed loads: not script errors.
            if e["level"] == "SEVERE" and "Failed to load resource" not in e["message"]:
                console_errors.append(e["message"])
        for e in driver.get_log("performance"):
            msg = json.loads(e["message"])["message"]
            if msg.get("method") == "Network.requestWillBeSent":
                url = msg["params"]["request"]["url"]
                if url.startswith(server.url + "/"):
                    own.append(url)
                # Network requests only (not the browser's own chrome:// pages, data: or blob:).
                elif url.split(":", 1)[0].lower() in ("http", "https", "ws", "wss", "ftp"):
                    foreign.append(url)

    try:
        driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)
        driver.set_script_timeout(120)
        # The viewport itself 1280 x 800 at one pixel per CSS pixel (the window has borders).
        driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                               {"width": 1280, "height": 800, "deviceScaleFactor": 1, "mobile": False})
        js = driver.execute_script

        def wait_for(expr, timeout=30, *a):
            WebDriverWait(driver, timeout, poll_frequency=0.05).until(
                lambda d: d.execute_script(f"return !!({expr});", *a))

        def evaluate(expr, *a):
            """A JSON round trip, so typed arrays and doubles come back exactly."""
            return json.loads(js(f"return JSON.stringify({expr});", *a))

        def idle():
            driver.execute_async_script("window.rigidsweep.idle().then(() => arguments[arguments.length - 1](true));")

        def pointer():
            return ActionBuilder(driver, mouse=PointerInput(interaction.POINTER_MOUSE, "mouse"), duration=20)

        def click_at(x, y):
            ab = pointer()
            ab.pointer_action.move_to_location(round(x), round(y)).pointer_down().pointer_up()
            ab.perform()

        def fill(sel, text):
            el = driver.find_element(By.CSS_SELECTOR, sel)
            el.clear()
            el.send_keys(text)

        def click(sel):
            driver.find_element(By.CSS_SELECTOR, sel).click()

        def text(sel):
            return js("return document.querySelector(arguments[0]).textContent;", sel)

        def screenshot(name):
            driver.save_screenshot(os.path.join(artifacts, name))

        driver.get(f"{server.url}/")
        wait_for("window.rigidsweep && window.rigidsweep.ready && window.rigidsweep.mesh")
        mesh = evaluate("window.rigidsweep.mesh")
        n, pts = mesh["n_vertices"], mesh["points"]
        corner = far = 0
        for v in range(n):
            if pts[2 * v] + pts[2 * v + 1] < pts[2 * corner] + pts[2 * corner + 1]:
                corner = v
            if pts[2 * v] + pts[2 * v + 1] > pts[2 * far] + pts[2 * far + 1]:
                far = v
        box = evaluate("document.getElementById('deform-canvas').getBoundingClientRect()")

        def screen_of(v):
            x, y = evaluate("window.rigidsweep.vertexScreen(arguments[0])", v)
            return box["x"] + x, box["y"] + y

        # Two handles by clicking their vertices.
        for k, v in ((1, corner), (2, far)):
            click_at(*screen_of(v))
            wait_for("window.rigidsweep.state && window.rigidsweep.state.handles.length === arguments[0]", 30, k)
        idle()
        st = evaluate("window.rigidsweep.state")
        check([h["vertex"] for h in st["handles"]] == [corner, far], f"handles are {corner}, {far}")
        factors_before = st["factorizations"]

        # Drag the far one up and to the left in small steps, then drop it.
        x0, y0 = (round(c) for c in screen_of(far))
        dx, dy = -90, -160
        ab = pointer()
        ab.pointer_action.move_to_location(x0, y0).pointer_down()
        for k in range(1, 13):
            ab.pointer_action.move_to_location(round(x0 + dx * k / 12), round(y0 + dy * k / 12))
        ab.pointer_action.pointer_up()
        ab.perform()
        idle()
        st = evaluate("window.rigidsweep.state")
        dropped = evaluate("window.rigidsweep.dropped")
        drop_mouse = evaluate("window.rigidsweep.toMesh(arguments[0], arguments[1])", x0 + dx - box["x"],
                              y0 + dy - box["y"])
        p = st["positions"]

        # The handle sits where it was dropped.
        ti = dropped["vertices"].index(far) if far in dropped["vertices"] else -1
        target = dropped["targets"][ti] if ti >= 0 else [math.nan, math.nan]
        check(ti >= 0 and abs(p[2 * far] - target[0]) <= 1e-9 and abs(p[2 * far + 1] - target[1]) <= 1e-9,
              f"dragged handle at its target: ({p[2 * far]}, {p[2 * far + 1]}) vs {target}")
        scale = evaluate("(() => { const a = window.rigidsweep.toMesh(0, 0), b = window.rigidsweep.toMesh(1, 0);"
                         " return b[0] - a[0]; })()")
        check(math.hypot(target[0] - drop_mouse[0], target[1] - drop_mouse[1]) <= 2 * scale,
              f"the target is where the mouse let go: {target} vs {drop_mouse}")
        check(abs(p[2 * corner] - pts[2 * corner]) <= 1e-9 and abs(p[2 * corner + 1] - pts[2 * corner + 1]) <= 1e-9,
              "the other handle stayed")
        # The mesh followed: most vertices moved, and the server agrees with the page.
        moved = sum(1 for v in range(n) if math.hypot(p[2 * v] - pts[2 * v], p[2 * v + 1] - pts[2 * v + 1]) > 1e-3)
        check(moved > n / 4, f"the mesh follows the drag ({moved} of {n} vertices moved)")
        _, server_state = server.get("/api/state")
        check(server_state["positions"] == p, "the page shows the server's positions")
        res = st.get("result") or {}
        check(res.get("inverted_count") == 0, f"no element inverted ({res.get('inverted_count')})")
        check(text("#inverted") == "0", "the page shows 0 inverted")
        check(st["factorizations"] == factors_before,
              f"the drag kept the factorisation ({factors_before} -> {st['factorizations']})")
        check(res.get("converged") is True, "the release solve converged")
        screenshot("deform.png")

        # An error is shown in the page, and the server keeps running.
        fill("#open-path", os.path.join(examples, "no_such_mesh.obj"))
        click("#open-button")
        wait_for("document.getElementById('error').classList.contains('shown')")
        err_text = text("#error")
        check("no such file" in err_text, f"the page shows the library's message: {err_text}")
        screenshot("error.png")
        check(server.get("/api/info")[0] == 200, "the server still answers after the error")

        # The sweep view: its worst element is the one `rigidsweep quality` names.
        spec = os.path.join(examples, "sweep_circle_to_square.json")
        fill("#open-path", spec)
        click("#open-button")
        wait_for(SWEEP_DRAWN, 60)
        sweep = evaluate("({ webgl: window.rigidsweep.sweep.webgl, worst: window.rigidsweep.sweep.data.worst })")
        check(sweep["webgl"], "WebGL works (SwiftShader) and the hexes were drawn")
        rows = evaluate("[...document.querySelectorAll('#worst-list tr')].map((tr) => Number(tr.dataset.id))")
        hexes, report = os.path.join(work, "hexes.msh"), os.path.join(work, "quality.json")
        sw = run([cli, "sweep", spec, "-o", hexes, "-q"])
        check(sw.returncode == 0, f"rigidsweep sweep: {sw.stderr}")
        q = run([cli, "quality", hexes, "--report", report, "-q"])
        check(q.returncode == 0, f"rigidsweep quality: {q.stderr}")
        with open(report) as f:
            qr = json.load(f)
        q_worst = [w["id"] for w in qr["worst"]]
        check(len(rows) > 0 and rows[0] == q_worst[0], f"the listed worst element {rows[:1]} is quality's {q_worst[0]}")
        check(rows == q_worst, f"the listed worst elements are quality's ({rows} vs {q_worst})")
        check(abs(sweep["worst"][0]["scaled_jacobian"] - qr["worst"][0]["scaled_jacobian"]) <= 1e-9,
              f"same scaled Jacobian ({sweep['worst'][0]['scaled_jacobian']} vs {qr['worst'][0]['scaled_jacobian']})")
        driver.find_elements(By.CSS_SELECTOR, "#worst-list tr")[0].click()
        selected = evaluate("window.rigidsweep.sweep.selected")
        check(selected == q_worst[0], f"clicking the row highlights hex {q_worst[0]} ({selected})")
        check(len(driver.find_elements(By.CSS_SELECTOR, "#worst-list tr.selected")) == 1, "one row is marked")
        time.sleep(0.2)
        screenshot("sweep.png")
        drain_logs()

        # A CAD model: faces coloured by role before meshing, a refused volume with its reason, then Mesh.
        if info["gmsh"]:
            def pixels():
                return js(PIXELS_JS)

            def open_cad(path):
                js("window.rigidsweep.cadView = null;")
                fill("#open-path", path)
                click("#open-button")
                wait_for("window.rigidsweep.cadView && (window.rigidsweep.cadView.rendered > 0 || "
                         "!window.rigidsweep.cadView.webgl)", 60)
                return evaluate("({ webgl: window.rigidsweep.cadView.webgl, roles: window.rigidsweep.cadView.roles })")

            rod = os.path.join(examples, "cad", "rod_in_tube.step")
            dry_report = os.path.join(work, "rod_dry.json")
            dry = run([cli, "sweep", rod, "--dry-run", "--report", dry_report])
            check(dry.returncode == 0, f"rigidsweep sweep --dry-run: {dry.stderr}")
            with open(dry_report) as f:
                cls = json.load(f)
            v = open_cad(rod)
            check(v["webgl"], "the CAD faces were drawn")
            cells = evaluate("[...document.querySelectorAll('#cad-volumes tr')]"
                             ".map((tr) => [...tr.children].map((td) => td.textContent))")
            want = [[f"{x['volume']} {x['name']}", str(x["source"]), str(x["target"]),
                     " ".join(str(i) for i in x["linking"]), str(x["layers"])] for x in cls["volumes"]]
            check(cells == want, f"the volume list is --dry-run's: {cells} vs {want}")
            roles = v["roles"]  # face tag (as a string: a JSON key) -> role
            for x in cls["volumes"]:
                check(roles.get(str(x["source"])) in ("source", "target"), f"face {x['source']} drawn as a cap")
                for f_ in x["linking"]:
                    check(roles.get(str(f_)) == "linking", f"face {f_} drawn as linking")
            px = pixels()
            check(px["magenta"] > 500 and px["green"] > 500,
                  f"target (magenta) and linking (green) faces on the screen: {px}")
            Select(driver.find_element(By.CSS_SELECTOR, "#cad-show")).select_by_value(str(cls["volumes"][0]["volume"]))
            px = pixels()  # the rod alone
            check(px["green"] > 200 and px["magenta"] > 200, f"the rod alone: {px}")
            click("#cad-see-through")  # opaque sides
            px = pixels()
            check(px["green"] > 200 and px["blue"] + px["magenta"] > 200,
                  f"the rod alone, opaque (one cap shows): {px}")
            click("#cad-see-through")
            screenshot("cad.png")
            Select(driver.find_element(By.CSS_SELECTOR, "#cad-show")).select_by_value("")

            open_cad(os.path.join(examples, "cad", "box_boss.step"))
            reason = text("#cad-volumes td.reason")
            check(re.search(r"not sweepable: .*face \d+", reason) is not None,
                  f"box_boss: the reason is listed: {reason}")
            check(not driver.find_element(By.CSS_SELECTOR, "#cad-mesh-button").is_enabled(),
                  "box_boss: Mesh is disabled")
            px = pixels()
            check(px["orange"] > 1000, f"box_boss drawn in the warning colour: {px}")
            screenshot("cad_box_boss.png")

            open_cad(rod)
            js("window.rigidsweep.sweep = null;")
            click("#cad-mesh-button")
            wait_for(SWEEP_DRAWN, 120)
            n_hex = evaluate("window.rigidsweep.sweep.data.hexes.length / 8")
            rod_report = os.path.join(work, "rod_report.json")
            rs2 = run([cli, "sweep", rod, "-o", os.path.join(work, "rod.msh"), "--report", rod_report, "-q"])
            check(rs2.returncode == 0, f"rigidsweep sweep rod_in_tube: {rs2.stderr}")
            with open(rod_report) as f:
                cli_hex = json.load(f)["hexes"]["hexes"]
            check(n_hex == cli_hex, f"Mesh shows the CLI's hexes ({n_hex} vs {cli_hex})")
            check(driver.find_element(By.CSS_SELECTOR, "#back-to-cad").is_displayed(),
                  "the sweep view offers the way back to the faces")
            time.sleep(0.2)
            screenshot("cad_mesh.png")

        drain_logs()
        # The network log saw the page's own requests (so an empty foreign list means something).
        check(any(u.endswith("/vendor/three/examples/jsm/controls/OrbitControls.js") for u in own),
              f"the network log has the page's requests ({len(own)})")
        check(not foreign, f"no request left the server ({foreign})")
        check(not console_errors, f"no script errors in the page: {' | '.join(console_errors)}")
    except Exception as e:  # noqa: BLE001 -- any failure of the browser run is a test failure
        import traceback
        failures.append(f"exception: {e!r}")
        print(f"FAIL: {traceback.format_exc()}", flush=True)
    finally:
        if driver is not None:
            driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
        shutil.rmtree(work, ignore_errors=True)
        code = server.stop()
    check(code == 0, f"the server stops with exit 0 on SIGTERM ({code})")
    print(f"screenshots in {artifacts}")
    print(f"serve e2e: {passed} passed, {len(failures)} failed", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
