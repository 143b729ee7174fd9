#!/usr/bin/python3
"""`rigidsweep serve`'s settle never shows an inverted element (docs/SERVE.md): on the Gmsh quad disk of
tests/apps/quad_disk.py, a settle whose deformation inverts quads answers an untangled state (checked
here with its own corner crosses) and says so in result.untangle; --no-untangle shows the raw result;
drags are never untangled; an impossible settle keeps the raw result and names the element.

    settle_untangle_test.py --cli PATH --work DIR   (exit 0 pass, 77 skip, 1 fail)
"""
import argparse
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "apps"))
import quad_disk as qd  # noqa: E402
from api_test import Server  # noqa: E402

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print(f"FAIL: {what}", flush=True)


def points(st):
    p = st["positions"]
    return [(p[2 * i], p[2 * i + 1]) for i in range(len(p) // 2)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    if "serve" not in subprocess.run([a.cli, "--help"], capture_output=True, text=True).stdout:
        print("this build has no `serve`: skipped")
        return 77
    try:
        import gmsh  # noqa: F401
        import meshio  # noqa: F401
    except ImportError as e:
        print(f"skipped: {e}")
        return 77
    work = a.work or tempfile.mkdtemp(prefix="rs_serve_untangle_")
    os.makedirs(work, exist_ok=True)
    disk = os.path.join(work, "disk.msh")
    qd.make_disk(disk)
    rest, faces = qd.read_mesh(disk)
    diag = qd.bbox_diagonal(rest)

    def settle(args, case):
        """(state after the settle, the state after a drag to the same targets from the rest shape)."""
        srv = Server(a.cli, [disk, *args])
        try:
            code, mesh = srv.request("GET", "/api/mesh")
            check(code == 200 and mesh["n_vertices"] == len(rest), f"mesh: {code}")
            t = qd.handle_targets(case, rest)
            h = list(t)
            code, st = srv.request("POST", "/api/handles", body={"vertices": h})
            check(code == 200 and st["result"]["inverted_count"] == 0, f"handles at rest: {code}")
            code, dragged = srv.request("POST", "/api/drag", body={"targets": [t[v] for v in h]})
            check(code == 200, f"drag: {code} {dragged}")
            check(dragged["result"]["untangle"] is None or dragged["result"]["untangle"] == {"enabled": False},
                  f"a drag was untangled: {dragged['result']['untangle']}")
            code, st = srv.request("POST", "/api/settle", body={"targets": [t[v] for v in h]})
            check(code == 200, f"settle: {code} {st}")
            pts = points(st)
            err = max(((pts[v][0] - p[0]) ** 2 + (pts[v][1] - p[1]) ** 2) ** 0.5 for v, p in t.items())
            check(err < 1e-9 * diag, f"{case} {args}: handle error {err}")
            return st, pts
        finally:
            srv.stop()

    # The raw settle inverts quads (otherwise the case tests nothing) ...
    raw, raw_pts = settle(["--no-untangle"], "turn120")
    raw_bad = qd.inverted(rest, faces, raw_pts)
    check(len(raw_bad) > 0, "the raw settle has no inverted element: the case tests nothing")
    check(raw["result"]["inverted_count"] == len(raw_bad), f"raw: {raw['result']['inverted_count']} vs {len(raw_bad)}")
    check(raw["result"]["untangle"] == {"enabled": False}, f"raw untangle: {raw['result']['untangle']}")

    # ... the default one does not, and says what it did.
    st, pts = settle([], "turn120")
    bad = qd.inverted(rest, faces, pts)
    check(bad == [], f"{len(bad)} inverted elements after the settle: {bad[:20]}")
    u = st["result"]["untangle"]
    check(u and u["attempted"] and u["success"] and u["inverted_after"] == 0, f"untangle: {u}")
    check(u and u["inverted_before"] == len(raw_bad), f"untangle inverted_before {u and u['inverted_before']}, "
                                                      f"raw had {len(raw_bad)}")
    check(st["result"]["inverted_count"] == 0 and st["result"]["inverted_elements"] == [], "state: inverted")

    # Impossible: the raw result stays (its inversions shown), the message names the element.
    st, pts = settle([], "overlap120")
    u = st["result"]["untangle"]
    check(u and u["attempted"] and not u["success"] and u["element"] >= 0, f"impossible: {u}")
    check(u and f"no valid result (element {u['element']})" in u["message"], f"message: {u and u['message']}")
    check(st["result"]["inverted_count"] == len(qd.inverted(rest, faces, pts)) > 0, "impossible: inverted count")

    print("ok" if not failures else f"{len(failures)} failures")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
