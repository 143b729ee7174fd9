#!/usr/bin/python3
"""API tests of `rigidsweep serve`: malformed requests get a 4xx with a JSON {"error": ...} message,
library errors reach the client as their message, the server keeps answering, drags keep the
factorisation, and the listening socket is bound to 127.0.0.1 only.

    api_test.py --cli PATH --examples DIR [--work DIR]
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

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
    def __init__(self, cli, args):
        self.proc = subprocess.Popen([cli, "serve", *args, "--port", "0"], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if not line.startswith("rigidsweep serve: http://127.0.0.1:"):
            err = self.proc.stderr.read() if self.proc.poll() is not None else ""
            raise RuntimeError(f"unexpected first line {line!r} {err}")
        self.url = line.split(": ", 1)[1].strip().rstrip("/")
        self.port = int(self.url.rsplit(":", 1)[1])

    def request(self, method, path, body=None, raw=None, headers=None):
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        req = urllib.request.Request(self.url + path, data=data, method=method, headers=headers or {})
        if data is not None:
            req.add_header("Content-Type", "application/json")
        # A safety net only: ctest's TIMEOUT guards against hangs, and an untangling settle under
        # the address sanitizer on a loaded machine has taken over 60 s.
        try:
            with urllib.request.urlopen(req, timeout=600) as r:
                return r.status, json.loads(r.read() or b"null")
        except urllib.error.HTTPError as e:
            text = e.read()
            try:
                return e.code, json.loads(text)
            except ValueError:
                return e.code, {"unparsed": text.decode(errors="replace")}

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return None


def expect_error(srv, what, method, path, body=None, raw=None, status=400, contains=None):
    code, j = srv.request(method, path, body=body, raw=raw)
    ok = code == status and isinstance(j, dict) and isinstance(j.get("error"), str) and j["error"]
    if ok and contains:
        ok = contains.lower() in j["error"].lower()
    check(ok, f"{what}: expected {status} with an error message{' containing ' + repr(contains) if contains else ''}, "
              f"got {code} {j}")
    # ... and the server still answers.
    code, info = srv.request("GET", "/api/info")
    check(code == 200 and srv.proc.poll() is None, f"{what}: the server no longer answers ({code})")


def listening_addresses(port):
    """Local addresses of the sockets listening on `port` (from /proc/net/tcp and tcp6)."""
    found = []
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(name).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            local, state = f[1], f[3]
            addr, p = local.rsplit(":", 1)
            if int(p, 16) == port and state == "0A":  # LISTEN
                found.append(addr)
    return found


def on_rod_in_tube(p, tol):
    """rod_in_tube.step: a rod (r 0.4) in a tube (r 0.8), z from 0 to 2."""
    r = (p[0] ** 2 + p[1] ** 2) ** 0.5
    return min(abs(p[2]), abs(p[2] - 2.0), abs(r - 0.4), abs(r - 0.8)) <= tol


def cad_tests(a, srv, work, have_gmsh):
    """CAD files: classification and face preview as the CLI's --dry-run, then the hex mesh as the CLI's."""
    rod = os.path.join(a.examples, "cad", "rod_in_tube.step")
    boss = os.path.join(a.examples, "cad", "box_boss.step")
    if not have_gmsh:
        expect_error(srv, "a STEP file without the Gmsh module", "POST", "/api/open", body={"path": rod},
                     contains="Gmsh")
        expect_error(srv, "no CAD model open", "POST", "/api/cad/mesh", body={}, status=409)
        return
    expect_error(srv, "mesh with no CAD model open", "POST", "/api/cad/mesh", body={}, status=409, contains="CAD")
    dry_report = os.path.join(work, "rod_dry.json")
    r = subprocess.run([a.cli, "sweep", rod, "--dry-run", "--report", dry_report], capture_output=True, text=True,
                       timeout=120)
    check(r.returncode == 0, f"rigidsweep sweep --dry-run rod_in_tube: {r.returncode} {r.stderr}")
    dry = json.load(open(dry_report))
    cli_report = os.path.join(work, "rod_report.json")
    r = subprocess.run([a.cli, "sweep", rod, "-o", os.path.join(work, "rod.msh"), "--report", cli_report, "-q"],
                       capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, f"rigidsweep sweep rod_in_tube: {r.returncode} {r.stderr}")
    cli = json.load(open(cli_report))

    code, j = srv.request("POST", "/api/open", body={"path": rod})
    check(code == 200 and j.get("kind") == "cad", f"open rod_in_tube.step: {code} {j.get('error')}")
    if code != 200:
        return
    c = j["cad"]
    check(c["classification"] == dry, "the classification is the CLI's --dry-run report")
    vols = c["volumes"]
    check(len(vols) == 2 and all(v["sweepable"] for v in vols), f"2 sweepable volumes: {vols}")
    for v, d in zip(vols, dry["volumes"]):
        check((v["volume"], v["source"], v["target"], v["linking"], v["layers"]) ==
              (d["volume"], d["source"], d["target"], d["linking"], d["layers"]),
              f"volume {v['volume']}: source/target/linking/layers as --dry-run: {v} vs {d}")
    lo, hi = c["bbox"]["min"], c["bbox"]["max"]
    tol = 1e-6 * c["model_size"]
    check(all(abs(x - y) < 1e-5 for x, y in zip(lo + hi, [-0.8, -0.8, 0, 0.8, 0.8, 2])), f"bounding box {lo} {hi}")
    faces = {f["face"]: f for f in c["faces"]}
    check(sorted(faces) == sorted(f["face"] for f in dry["faces"]), "a triangulation for every face")
    for tag, f in faces.items():
        pts, tris = f["points"], f["triangles"]
        n = len(pts) // 3
        check(len(tris) >= 3 and len(tris) % 3 == 0 and all(0 <= k < n for k in tris),
              f"face {tag}: {len(tris) // 3} triangles into {n} points")
        used = sorted(set(tris))
        bad = [k for k in used if not on_rod_in_tube(pts[3 * k:3 * k + 3], tol)
               or not all(lo[i] - tol <= pts[3 * k + i] <= hi[i] + tol for i in range(3))]
        check(not bad, f"face {tag}: every triangle point on the model and in its box ({len(bad)} not)")
        roles = {r["volume"]: r["role"] for r in f["roles"]}
        for v in vols:
            want = ("source" if tag == v["source"] else "target" if tag == v["target"]
                    else "linking" if tag in v["linking"] else None)
            check(roles.get(v["volume"]) == want, f"face {tag} in volume {v['volume']}: {roles} (want {want})")
    code, info = srv.request("GET", "/api/info")
    check(code == 200 and info["mode"] == "cad" and info["has_cad"] and not info["has_sweep"], f"info: {info}")
    expect_error(srv, "the sweep view before Mesh", "GET", "/api/sweep", status=409, contains="Mesh")
    expect_error(srv, "mesh with an unknown key", "POST", "/api/cad/mesh", body={"size": 1}, contains="size")

    code, j = srv.request("POST", "/api/cad/mesh", body={})
    check(code == 200 and j.get("kind") == "sweep", f"mesh rod_in_tube: {code} {j.get('error')}")
    if code == 200:
        s = j["sweep"]
        n_hex = len(s["hexes"]) // 8
        check(n_hex == cli["hexes"]["hexes"] and len(s["scaled_jacobian"]) == n_hex,
              f"hexes as the CLI's: {n_hex} vs {cli['hexes']['hexes']}")
        check([(v["volume"], v["hexes"]) for v in s["report"]["volumes"]] ==
              [(v["volume"], v["hexes"]) for v in cli["volumes"]], "hexes per volume as the CLI's")
        check(s["n_inverted"] == 0 and s["worst"][0]["id"] == cli["quality"]["worst"][0]["id"],
              f"worst hex as the CLI's: {s['worst'][0]} vs {cli['quality']['worst'][0]}")
        check(len(s["outlines"]["source"]) == 3 and len(s["outlines"]["target"]) == 3, "source and target outlines")
        code, again = srv.request("GET", "/api/sweep")
        check(code == 200 and len(again["hexes"]) == len(s["hexes"]), "GET /api/sweep after Mesh")
    code, info = srv.request("GET", "/api/info")
    check(code == 200 and info["mode"] == "sweep" and info["has_cad"], f"info after Mesh: {info}")

    # A spec with "geometry" opens the same way, with its own choices.
    spec = os.path.join(work, "rod_spec.json")
    with open(spec, "w") as f:
        json.dump({"geometry": {"file": os.path.abspath(rod)}, "layers": 7}, f)
    code, j = srv.request("POST", "/api/open", body={"path": spec})
    check(code == 200 and j.get("kind") == "cad" and [v["layers"] for v in j["cad"]["volumes"]] == [7, 7],
          f"open a geometry spec: {code} {j.get('error')}")

    # A volume that cannot be swept: shown, with the reason naming the face; Mesh refuses it.
    code, j = srv.request("POST", "/api/open", body={"path": boss})
    check(code == 200 and j.get("kind") == "cad", f"open box_boss.step: {code} {j.get('error')}")
    if code == 200:
        v = j["cad"]["volumes"][0]
        check(not v["sweepable"] and "face " in v["reason"], f"box_boss: not sweepable, the reason names a face: {v}")
        check(all(f["roles"][0]["role"] == "unsweepable" and f["triangles"] for f in j["cad"]["faces"]),
              "box_boss: every face shown as not sweepable")
    expect_error(srv, "mesh box_boss", "POST", "/api/cad/mesh", body={}, contains="cannot be swept")
    code, j = srv.request("GET", "/api/cad")
    check(code == 200 and not j["volumes"][0]["sweepable"], "box_boss is still open after the refused Mesh")
    bad_step = os.path.join(work, "corrupt.step")
    with open(bad_step, "w") as f:
        f.write("ISO-10303-21;\nthis is not STEP\n")
    code, j = srv.request("POST", "/api/open", body={"path": bad_step})
    check(code in (400, 422) and "corrupt.step" in j.get("error", ""), f"a corrupt STEP file: {code} {j}")
    code, j = srv.request("GET", "/api/cad")
    check(code == 200 and j["name"].endswith("box_boss.step"), "a failed open leaves the CAD model as it was")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--examples", required=True)
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    if not os.access(a.cli, os.X_OK):
        print(f"no executable {a.cli}")
        return 1
    help_text = subprocess.run([a.cli, "--help"], capture_output=True, text=True).stdout
    if "serve" not in help_text:
        print("this build has no `serve` (cpp-httplib missing): skipped")
        return 77
    work = a.work or tempfile.mkdtemp(prefix="rs_serve_api_")
    os.makedirs(work, exist_ok=True)
    bar = os.path.join(a.examples, "bar.obj")

    # A bad input file on the command line: a clear error and a non-zero exit, no server.
    r = subprocess.run([a.cli, "serve", os.path.join(work, "missing.obj"), "--port", "0"], capture_output=True,
                       text=True, timeout=30)
    check(r.returncode == 3 and "no such file" in r.stderr, f"missing input: exit {r.returncode}, {r.stderr!r}")
    r = subprocess.run([a.cli, "serve", bar, "--port", "70000"], capture_output=True, text=True, timeout=30)
    check(r.returncode == 1 and "--port" in r.stderr, f"bad port: exit {r.returncode}, {r.stderr!r}")

    srv = Server(a.cli, [bar])
    try:
        addrs = listening_addresses(srv.port)
        check(addrs and all(x == "0100007F" for x in addrs), f"listens on 127.0.0.1 only: {addrs}")

        code, info = srv.request("GET", "/api/info")
        check(code == 200 and info["mode"] == "deform" and info["has_mesh"], f"info: {code} {info}")
        code, mesh = srv.request("GET", "/api/mesh")
        n = mesh["n_vertices"]
        check(code == 200 and n == len(mesh["points"]) // 2 and n > 0, "mesh: points")
        code, page = 0, b""
        with urllib.request.urlopen(srv.url + "/", timeout=30) as resp:
            code, page = resp.status, resp.read()
        check(code == 200 and b"rigidsweep" in page, "the page is served")

        # Malformed bodies and wrong types.
        expect_error(srv, "bad JSON", "POST", "/api/open", raw=b'{"path": ')
        expect_error(srv, "not an object", "POST", "/api/open", raw=b"[1, 2]", contains="object")
        expect_error(srv, "not UTF-8", "POST", "/api/open", raw=b'{"path": "\xff\xfe"}')
        expect_error(srv, "wrong type", "POST", "/api/open", body={"path": 5}, contains="string")
        expect_error(srv, "unknown key", "POST", "/api/open", body={"path": bar, "colour": 1}, contains="colour")
        expect_error(srv, "missing key", "POST", "/api/open", body={}, contains="path")
        expect_error(srv, "missing file", "POST", "/api/open", body={"path": os.path.join(work, "nope.obj")},
                     contains="no such file")
        bad_mesh = os.path.join(work, "bad.obj")
        with open(bad_mesh, "w") as f:
            f.write("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
        expect_error(srv, "bad mesh file (library error)", "POST", "/api/open", body={"path": bad_mesh},
                     contains="bad.obj")
        bad_spec = os.path.join(work, "bad_spec.json")
        with open(bad_spec, "w") as f:
            json.dump({"source": {"mesh": os.path.join(a.examples, "disk_ogrid.msh")},
                       "target": {"loops": [[[0, 0], [1, 0]]]}, "path": {"type": "extrude", "length": 1}}, f)
        expect_error(srv, "impossible target (library error)", "POST", "/api/open", body={"path": bad_spec},
                     contains="bad_spec.json")
        expect_error(srv, "no handles yet", "POST", "/api/drag", body={"targets": []}, contains="handle")
        expect_error(srv, "vertices not an array", "POST", "/api/handles", body={"vertices": "0"})
        expect_error(srv, "vertex not an integer", "POST", "/api/handles", body={"vertices": [1.5]})
        expect_error(srv, "negative vertex", "POST", "/api/handles", body={"vertices": [-1]}, contains="range")
        expect_error(srv, "out-of-range vertex", "POST", "/api/handles", body={"vertices": [0, n]}, contains="range")
        expect_error(srv, "huge vertex", "POST", "/api/handles", body={"vertices": [2 ** 63 - 1]}, contains="range")
        expect_error(srv, "repeated vertex", "POST", "/api/handles", body={"vertices": [3, 3]}, contains="twice")
        expect_error(srv, "target count", "POST", "/api/handles", body={"vertices": [0, 1], "targets": [[0, 0]]})
        expect_error(srv, "unknown endpoint", "GET", "/api/nothing", status=404)
        code, j = srv.request("GET", "/api/info", headers={"Host": "evil.example:80"})
        check(code == 403 and "error" in j, f"foreign Host header refused: {code} {j}")

        # A valid handle set: two vertices, one factorisation.
        pts = mesh["points"]
        corner = min(range(n), key=lambda v: pts[2 * v] + pts[2 * v + 1])
        far = max(range(n), key=lambda v: pts[2 * v] + pts[2 * v + 1])
        code, st = srv.request("POST", "/api/handles", body={"vertices": [corner, far]})
        check(code == 200 and len(st["handles"]) == 2 and st["factorizations"] == 1, f"handles: {code} {st}")
        f0 = st["factorizations"]
        expect_error(srv, "targets count", "POST", "/api/drag", body={"targets": [[0, 0]]}, contains="2 handles")
        expect_error(srv, "target not a pair", "POST", "/api/drag", body={"targets": [[0, 0], [1]]})
        expect_error(srv, "target not numbers", "POST", "/api/drag", body={"targets": [[0, 0], [1, "a"]]})
        expect_error(srv, "target not finite", "POST", "/api/drag", raw=b'{"targets": [[0, 0], [1, 1e999]]}')
        expect_error(srv, "bad method", "POST", "/api/options", body={"method": "magic"}, contains="magic")
        expect_error(srv, "bad omega", "POST", "/api/options", body={"omega": -1.0}, contains="omega")
        expect_error(srv, "omega not a number", "POST", "/api/options", body={"omega": "big"})
        expect_error(srv, "save nothing", "POST", "/api/save", body={})
        expect_error(srv, "save to a missing folder", "POST", "/api/save",
                     body={"mesh": os.path.join(work, "no", "dir", "x.obj")})
        expect_error(srv, "save as svg", "POST", "/api/save", body={"mesh": os.path.join(work, "x.svg")})

        # Drags: positions move, the handles sit exactly on their targets, no refactorisation.
        x0, y0 = pts[2 * corner], pts[2 * corner + 1]
        xf, yf = pts[2 * far], pts[2 * far + 1]
        for k in range(1, 6):
            t = [[x0, y0], [xf - 0.1 * k, yf + 0.2 * k]]
            code, st = srv.request("POST", "/api/drag", body={"targets": t})
            check(code == 200, f"drag {k}: {code} {st}")
        code, st = srv.request("POST", "/api/settle", body={"targets": t})
        check(code == 200 and st["result"]["converged"], f"settle: {code}")
        p = st["positions"]
        check(abs(p[2 * far] - t[1][0]) <= 1e-9 and abs(p[2 * far + 1] - t[1][1]) <= 1e-9,
              f"the dragged handle sits on its target: {p[2 * far]}, {p[2 * far + 1]} vs {t[1]}")
        moved = sum(1 for v in range(n) if abs(p[2 * v] - pts[2 * v]) + abs(p[2 * v + 1] - pts[2 * v + 1]) > 1e-3)
        check(moved > n // 4, f"the mesh follows the handle ({moved} of {n} vertices moved)")
        check(st["factorizations"] == f0, f"drags do not refactorise ({f0} -> {st['factorizations']})")
        check(st["result"]["inverted_count"] == 0, "no inverted element")

        # A method change refactorises once, then drags reuse it.
        code, st = srv.request("POST", "/api/options", body={"method": "arap"})
        check(code == 200 and st["method"] == "arap" and st["factorizations"] == f0 + 1,
              f"method change: {code} {st.get('factorizations')}")
        code, st2 = srv.request("POST", "/api/drag", body={"targets": [[x0, y0], [xf, yf + 0.5]]})
        check(code == 200 and st2["factorizations"] == f0 + 1, "arap drag reuses the new factor")

        # Save: the handle file is read back by the CLI's reader (`rigidsweep deform --handles`).
        out_mesh, out_handles = os.path.join(work, "saved.obj"), os.path.join(work, "saved_handles.json")
        code, j = srv.request("POST", "/api/save", body={"mesh": out_mesh, "handles": out_handles})
        check(code == 200 and os.path.exists(out_mesh) and os.path.exists(out_handles), f"save: {code} {j}")
        r = subprocess.run([a.cli, "deform", bar, "--handles", out_handles, "-o", os.path.join(work, "re.obj"), "-q"],
                           capture_output=True, text=True, timeout=120)
        check(r.returncode == 0, f"the saved handle file deforms with the CLI: {r.returncode} {r.stderr}")
        hf = json.load(open(out_handles))
        check(hf["options"]["method"] == "arap" and len(hf["handles"]) == 2, f"saved handle file: {hf}")

        # Opening the saved handle file onto the mesh restores the handles.
        code, j = srv.request("POST", "/api/open", body={"path": out_handles})
        check(code == 200 and j["kind"] == "handles" and len(j["state"]["handles"]) == 2, f"open handles: {code}")

        # A sweep spec opens, with its worst elements.
        spec = os.path.join(a.examples, "sweep_circle_to_square.json")
        code, j = srv.request("POST", "/api/open", body={"path": spec})
        check(code == 200 and j["kind"] == "sweep" and j["sweep"]["worst"], f"open sweep: {code}")
        if code == 200:
            s = j["sweep"]
            check(len(s["hexes"]) == 8 * len(s["scaled_jacobian"]), "one scaled Jacobian per hex")
            check(min(x for x in s["scaled_jacobian"]) == s["worst"][0]["scaled_jacobian"], "worst is the minimum")
        code, info = srv.request("GET", "/api/info")
        check(code == 200 and info["mode"] == "sweep", "mode after the sweep")

        cad_tests(a, srv, work, info.get("gmsh", False))
    finally:
        rc = srv.stop()
    check(rc == 0, f"SIGTERM stops the server with exit 0 (got {rc})")

    if info.get("gmsh", False):
        # A STEP file as INPUT: the server starts with it open, in the CAD view.
        rod = os.path.join(a.examples, "cad", "rod_in_tube.step")
        srv = Server(a.cli, [rod])
        try:
            code, info = srv.request("GET", "/api/info")
            check(code == 200 and info["mode"] == "cad" and info["has_cad"], f"serve rod_in_tube.step: {info}")
            code, j = srv.request("GET", "/api/cad")
            check(code == 200 and len(j.get("volumes", [])) == 2, f"GET /api/cad: {code}")
        finally:
            rc = srv.stop()
        check(rc == 0, f"SIGTERM stops the CAD server with exit 0 (got {rc})")
    print(f"serve api: {passed} passed, {len(failures)} failed")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
