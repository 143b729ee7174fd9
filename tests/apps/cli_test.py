#!/usr/bin/python3
"""End-to-end checks of the `rigidsweep` command line (run by ctest, see CMakeLists.txt here).

    cli_test.py --cli PATH/TO/rigidsweep --examples PATH/TO/examples CASE

Each CASE runs the built CLI in a fresh temporary folder and checks exit codes, messages, the
files it writes (read back) and that nothing is left behind when it fails.
"""
import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

CASES = {}
SKIP = 77  # ctest SKIP_RETURN_CODE


def case(fn):
    CASES[fn.__name__] = fn
    return fn


class Ctx:
    def __init__(self, cli, examples, tmp):
        self.cli, self.examples, self.tmp = cli, examples, tmp

    def ex(self, name):
        return os.path.join(self.examples, name)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def write(self, name, text, mode="w"):
        with open(self.path(name), mode) as f:
            f.write(text)
        return self.path(name)

    def run(self, *args, timeout=120):
        p = subprocess.run([self.cli, *args], cwd=self.tmp, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr


def check(cond, what):
    if not cond:
        raise AssertionError(what)


def read_obj(path):
    pts, faces = [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                pts.append((float(t[1]), float(t[2])))
            elif t[0] == "f":
                faces.append(tuple(int(s.split("/")[0]) - 1 for s in t[1:]))
    return pts, faces


def read_msh_points(path):
    import contextlib
    import io
    import meshio
    with contextlib.redirect_stdout(io.StringIO()):  # meshio prints a blank line
        m = meshio.read(path)
    return [(float(p[0]), float(p[1])) for p in m.points]


def signed_area(face, pts):
    a = 0.0
    for k in range(len(face)):
        (x0, y0), (x1, y1) = pts[face[k]], pts[face[(k + 1) % len(face)]]
        a += x0 * y1 - x1 * y0
    return 0.5 * a


def out_dir_files(ctx, out):
    return sorted(os.listdir(out))


def expect_failure(ctx, args, code, *messages, outdir=None):
    """Runs, checks the exit code, that stderr names each message part, and that `outdir` is empty."""
    rc, out, err = ctx.run(*args)
    check(rc == code, f"exit code {rc}, expected {code}; stderr: {err!r}")
    check(err.startswith("rigidsweep: "), f"stderr does not start with 'rigidsweep: ': {err!r}")
    for m in messages:
        check(m in err, f"stderr lacks {m!r}: {err!r}")
    check("internal error" not in err, f"an internal error: {err!r}")
    if outdir is not None:
        left = os.listdir(outdir)
        check(left == [], f"files left behind after a failure: {left}")
    return err


BEND_ARGS = ["--handles", None, "-o", None]


# ---- successful runs --------------------------------------------------------------------------
@case
def help(ctx):
    rc, out, err = ctx.run("--help")
    check(rc == 0, f"--help exit {rc}")
    for word in ("deform", "sweep", "quality", "Exit codes", "as rigidly as possible"):
        check(word in out, f"--help lacks {word!r}")
    rc, out, err = ctx.run("deform", "--help")
    check(rc == 0, f"deform --help exit {rc}")
    for word in ("--handles", "--output", "--report", "--svg", "--method", "--omega", "--iterations",
                 "--tolerance", "--energy-tolerance", "--constraints", "--soft-weight", "--reference",
                 "--formulation", "--weights", "--initial", "--quiet", "--fail-on-inverted"):
        check(word in out, f"deform --help lacks {word}")
    rc, out, err = ctx.run("--version")
    check(rc == 0 and out.startswith("rigidsweep "), f"--version: {rc} {out!r}")
    # The tool runs with OpenMP's passive wait unless the user chose a policy or a spin count
    # (apps/main.cpp re-executes itself; docs/BENCHMARKS.md "Threads on a busy machine").
    for extra, want in (({}, "wait policy passive"), ({"OMP_WAIT_POLICY": "active"}, "wait policy active"),
                        ({"GOMP_SPINCOUNT": "300000"}, "wait policy libgomp's default, GOMP_SPINCOUNT 300000")):
        env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
        env.update(extra)
        p = subprocess.run([ctx.cli, "--version"], capture_output=True, text=True, env=env, timeout=60)
        if "OpenMP: no" in p.stdout:
            break
        check(p.returncode == 0 and want in p.stdout, f"--version with {extra or 'no OpenMP variables'}: {p.stdout!r}")
    rc, out, err = ctx.run()
    check(rc == 1 and "Usage" in err, f"no arguments: exit {rc}, stderr {err[:200]!r}")
    expect_failure(ctx, ["defrom"], 1, "unknown subcommand 'defrom'", "deform")


@case
def deform_bar(ctx):
    os.mkdir(ctx.path("out"))
    rc, out, err = ctx.run("deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"),
                           "-o", "out/bent.obj", "--report", "out/bent.json", "--svg", "out/bent.svg")
    check(rc == 0, f"exit {rc}: {err}")
    check(sorted(os.listdir(ctx.path("out"))) == ["bent.json", "bent.obj", "bent.svg"],
          f"outputs: {os.listdir(ctx.path('out'))}")
    for word in ("iterations", "energy", "inverted", "handle error", "area ratio", "time"):
        check(word in out, f"summary lacks {word!r}: {out}")
    check("\r" not in err, "a progress line was written to a pipe")

    rest, rest_faces = read_obj(ctx.ex("bar.obj"))
    pts, faces = read_obj(ctx.path("out/bent.obj"))
    check(len(pts) == len(rest) == 451, f"{len(pts)} vertices")
    check(faces == rest_faces, "faces changed (order and connectivity must be preserved)")
    check(all(math.isfinite(x) and math.isfinite(y) for x, y in pts), "non-finite output")
    check(all(signed_area(f, pts) > 0 for f in faces), "an inverted triangle in the output")

    # Handles met: the left end stays, the right end is the rigid image given in the file.
    spec = json.load(open(ctx.ex("bar_bend90.json")))["handles"][1]
    a = math.radians(spec["rotate_deg"])
    (cx, cy), (tx, ty) = spec["about"], spec["translate"]
    n_right = 0
    for (x0, y0), (x, y) in zip(rest, pts):
        if x0 < 0.05:
            check(abs(x - x0) < 1e-9 and abs(y - y0) < 1e-9, f"left end moved: {(x0, y0)} -> {(x, y)}")
        elif x0 > 3.95:
            dx, dy = x0 - cx, y0 - cy
            ex = cx + math.cos(a) * dx - math.sin(a) * dy + tx
            ey = cy + math.sin(a) * dx + math.cos(a) * dy + ty
            check(math.hypot(x - ex, y - ey) < 1e-9, f"right end vertex {(x0, y0)} -> {(x, y)}, expected {(ex, ey)}")
            n_right += 1
    check(n_right == 11, f"{n_right} right-end vertices")

    report = json.load(open(ctx.path("out/bent.json")))
    for key in ("mesh", "handles", "method", "options", "iterations", "energy", "energy_history", "converged",
                "stop_reason", "inverted_count", "inverted_elements", "max_handle_error", "area_ratio_min",
                "area_ratio_max", "times"):
        check(key in report, f"report lacks {key!r}")
    check(report["mesh"]["vertices"] == 451 and report["mesh"]["faces"] == 800, f"counts {report['mesh']}")
    check(report["handles"] == 22, f"handles {report['handles']}")
    check(report["inverted_count"] == 0 and report["inverted_elements"] == [], "inverted elements reported")
    check(report["max_handle_error"] < 1e-9, f"handle error {report['max_handle_error']}")
    check(0.9 < report["area_ratio_min"] <= report["area_ratio_max"] < 1.1,
          f"area ratio [{report['area_ratio_min']}, {report['area_ratio_max']}]")
    hist = report["energy_history"]
    check(len(hist) >= 1 and abs(hist[-1] - report["energy"]) <= 1e-12 * max(1.0, abs(report["energy"])),
          "energy is not the last of the history")
    check(report["times"]["total_seconds"] >= report["times"]["solve_seconds"] >= 0, f"times {report['times']}")

    svg = open(ctx.path("out/bent.svg")).read()
    check("<svg" in svg and svg.rstrip().endswith("</svg>"), "the SVG is not a complete SVG document")


@case
def threads_same_bits(ctx):
    """The output does not depend on the thread count, and --threads / OMP_NUM_THREADS reach the run
    (the report's times.threads)."""
    big_bar(ctx, nx=400, ny=100)  # 40,000 quads: 10 chunks of 4096, so the element loops do split
    shutil.copy(ctx.ex("bar_bend90.json"), ctx.path("h.json"))
    env0 = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    outs = {}
    # Local/global in either form, and Newton (auto's solver here; it converges in about 12).
    for form, solver, its in (("direct", "local-global", 25), ("local-global", "local-global", 25),
                              ("direct", "newton", 8)):
        for t in (1, 2):
            out = f"o_{form}_{solver}_{t}.vtu"
            p = subprocess.run([ctx.cli, "--threads", str(t), "deform", "big.obj", "--handles", "h.json", "-o", out,
                                "--report", f"{out}.json", "--formulation", form, "--solver", solver, "-q",
                                "--iterations", str(its)],
                               cwd=ctx.tmp, capture_output=True, text=True, env=env0, timeout=300)
            check(p.returncode == 0, f"--threads {t} {form}: exit {p.returncode}: {p.stderr}")
            rep = json.load(open(ctx.path(f"{out}.json")))
            if "OpenMP: no" not in ctx.run("--version")[1]:
                check(rep["times"]["threads"] == t, f"--threads {t}: the run used {rep['times'].get('threads')}")
            check(rep["iterations"] == its and rep["solver_used"] == solver,
                  f"{form} {solver}: {rep['iterations']} iterations of {rep['solver_used']}, {its} wanted")
            outs[(form, solver, t)] = open(ctx.path(out), "rb").read()
        check(outs[(form, solver, 1)] == outs[(form, solver, 2)],
              f"{form} {solver}: 1 and 2 threads wrote different meshes")
    p = subprocess.run([ctx.cli, "deform", "big.obj", "--handles", "h.json", "-o", "e.obj", "--report", "e.json",
                        "-q", "--iterations", "2"],
                       cwd=ctx.tmp, capture_output=True, text=True, env={**env0, "OMP_NUM_THREADS": "1"}, timeout=300)
    check(p.returncode == 0 and json.load(open(ctx.path("e.json")))["times"]["threads"] == 1,
          f"OMP_NUM_THREADS=1: exit {p.returncode} {p.stderr}")
    for env, want in ((env0, "(all cores: OpenMP's default)"), ({**env0, "OMP_NUM_THREADS": "2"}, "2 threads (OMP_NUM_THREADS)")):
        p = subprocess.run([ctx.cli, "--version"], capture_output=True, text=True, env=env, timeout=60)
        if "OpenMP: no" in p.stdout:
            break
        check(p.returncode == 0 and want in p.stdout, f"--version: {p.stdout!r}")
    rc, out, err = ctx.run("--threads", "2", "--version")
    check(rc == 0 and ("2 threads (--threads)" in out or "OpenMP: no" in out), f"--threads 2 --version: {out!r}")
    expect_failure(ctx, ["--threads", "0", "deform", "big.obj", "--handles", "h.json", "-o", "x.obj"], 1,
                   "--threads", "not in range")


@case
def deform_formats_and_options(ctx):
    """Output by extension (read back with meshio); an "options" object; flags override it."""
    import contextlib
    import io
    import meshio
    handles = json.load(open(ctx.ex("bar_bend90.json")))
    handles["options"] = {"method": "arap", "iterations": 3}
    ctx.write("h.json", json.dumps(handles))
    rest, _ = read_obj(ctx.ex("bar_quads.obj"))
    for ext in ("msh", "vtk", "vtu", "off"):
        rc, out, err = ctx.run("deform", ctx.ex("bar_quads.obj"), "--handles", "h.json", "-o", f"o.{ext}",
                               "--report", f"r_{ext}.json", "--iterations", "5")
        check(rc == 0, f".{ext}: exit {rc}: {err}")
        if ext != "off":
            with contextlib.redirect_stdout(io.StringIO()):
                m = meshio.read(ctx.path(f"o.{ext}"))
            check(len(m.points) == len(rest), f".{ext}: {len(m.points)} points")
            check(sum(len(c.data) for c in m.cells if c.type == "quad") == 400, f".{ext}: quads")
        r = json.load(open(ctx.path(f"r_{ext}.json")))
        check(r["method"] == "arap", f"the file's option was not applied: {r['method']}")
        check(r["options"]["max_iterations"] == 5, f"--iterations did not override the file: {r['options']}")
        check(r["iterations"] <= 5, f"{r['iterations']} iterations run")


@case
def baseline_methods(ctx):
    """Every --method runs through the CLI (docs/BASELINES.md); `projection: "igarashi"` and
    `--projection siiv` run a sweep."""
    rest, faces = read_obj(ctx.ex("bar.obj"))
    results = {}
    for method in ("paper", "siiv", "arap", "igarashi", "affine", "laplace"):
        rc, out, err = ctx.run("deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"), "-o", f"{method}.obj",
                               "--report", f"{method}.json", "--method", method, "--quiet")
        check(rc == 0, f"--method {method}: exit {rc}: {err}")
        r = json.load(open(ctx.path(f"{method}.json")))
        check(r["method"] == method, f"--method {method}: the report says {r['method']}")
        if method != "affine":  # the affine map fits the handles in the least-squares sense only
            check(r["max_handle_error"] < 1e-9, f"{method}: handle error {r['max_handle_error']}")
        results[method] = read_obj(ctx.path(f"{method}.obj"))[0]
    # Igarashi's step 2 keeps element areas closer to the rest than step 1 (= siiv on triangles).
    def worst_log_ratio(pts):
        return max(abs(math.log(signed_area(f, pts) / signed_area(f, rest))) for f in faces)
    check(all(signed_area(f, results["igarashi"]) > 0 for f in faces), "igarashi: an inverted triangle")
    check(worst_log_ratio(results["igarashi"]) < worst_log_ratio(results["siiv"]),
          "igarashi does not keep the areas better than siiv")

    spec = json.load(open(ctx.ex("sweep_circle_to_square.json")))
    spec["source"]["mesh"] = ctx.ex(spec["source"]["mesh"])
    spec["projection"] = "igarashi"
    ctx.write("spec.json", json.dumps(spec))
    for extra, want in (([], "igarashi"), (["--projection", "siiv"], "siiv")):
        rc, out, err = ctx.run("sweep", "spec.json", "-o", "hex.msh", "--report", "sweep.json", *extra)
        check(rc == 0, f"sweep {extra}: exit {rc}: {err}")
        r = json.load(open(ctx.path("sweep.json")))
        check(r["projection"]["method"] == want, f"sweep {extra}: projection {r['projection']['method']}")


@case
def deform_examples(ctx):
    """Every bundled example deforms with no inverted element."""
    for mesh, handles in (("bar.obj", "bar_bend180.json"), ("bar_quads.obj", "bar_bend90.json"),
                          ("figure.msh", "figure_wave.json"), ("disk_quads.msh", "disk_quads_twist.json"),
                          ("plate_holes.msh", "plate_holes_shear.json")):
        rc, out, err = ctx.run("deform", ctx.ex(mesh), "--handles", ctx.ex(handles), "-o", "o.msh",
                               "--report", "r.json", "--quiet")
        check(rc == 0, f"{mesh}: exit {rc}: {err}")
        check(out == "", f"--quiet printed: {out!r}")
        r = json.load(open(ctx.path("r.json")))
        check(r["inverted_count"] == 0, f"{mesh} + {handles}: {r['inverted_count']} inverted elements")
        check(r["max_handle_error"] <= 1e-9 * r["mesh"]["bbox_diagonal"], f"{mesh}: handle error")
        if mesh == "disk_quads.msh":
            # The rim is fixed by vertex handles (0-based file order): it must not move, which also
            # checks that reading and writing .msh keep the vertex order.
            rest, out = read_msh_points(ctx.ex(mesh)), read_msh_points(ctx.path("o.msh"))
            check(len(rest) == len(out), "vertex count changed")
            rim = [i for i, (x, y) in enumerate(rest) if x * x + y * y > 1 - 1e-9]
            check(len(rim) == 36, f"{len(rim)} rim vertices")
            for i in rim:
                check(math.dist(rest[i], out[i]) < 1e-12, f"rim vertex {i} moved: {rest[i]} -> {out[i]}")
            inner = [i for i, (x, y) in enumerate(rest) if x * x + y * y < 0.25 ** 2]
            check(any(math.dist(rest[i], out[i]) > 0.01 for i in inner), "the centre did not turn")


@case
def clockwise_mesh_is_flipped_with_a_note(ctx):
    pts, faces = read_obj(ctx.ex("bar.obj"))
    ctx.write("cw.obj", "".join(f"v {x!r} {y!r} 0\n" for x, y in pts)
              + "".join("f " + " ".join(str(v + 1) for v in reversed(f)) + "\n" for f in faces))
    rc, out, err = ctx.run("deform", "cw.obj", "--handles", ctx.ex("bar_bend90.json"), "-o", "o.obj",
                           "--report", "r.json")
    check(rc == 0, f"exit {rc}: {err}")
    check("rigidsweep: note: cw.obj:" in err, f"no note about the orientation: {err!r}")
    r = json.load(open(ctx.path("r.json")))
    check(r["mesh"]["flipped_faces"] == len(faces), f"flipped {r['mesh']['flipped_faces']}")
    check(r["inverted_count"] == 0, "inverted elements after flipping")
    out_pts, out_faces = read_obj(ctx.path("o.obj"))
    check(all(signed_area(f, out_pts) > 0 for f in out_faces), "output not counter-clockwise")
    rc, out, err = ctx.run("deform", "cw.obj", "--handles", ctx.ex("bar_bend90.json"), "-o", "o.obj", "-q")
    check(rc == 0 and "note" not in err, f"--quiet still printed notes: {err!r}")


def write_flip_case(ctx):
    # Two unit squares; all but one vertex are handles and the right square is mirrored over x = 1:
    # every method must invert at least one triangle.
    ctx.write("sq.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
                        "f 1 2 3\nf 1 3 4\nf 2 5 6\nf 2 6 3\n")
    ctx.write("flip.json", json.dumps({"handles": [
        {"vertex": 0, "position": [0, 0]}, {"vertex": 2, "position": [1, 1]}, {"vertex": 3, "position": [0, 1]},
        {"vertex": 4, "position": [-1, 0]}, {"vertex": 5, "position": [-1, 1]}]}))


@case
def inverted_warns_and_writes(ctx):
    write_flip_case(ctx)
    rc, out, err = ctx.run("deform", "sq.obj", "--handles", "flip.json", "-o", "o.obj", "--report", "r.json",
                           "--no-untangle")
    check(rc == 0, f"exit {rc}: {err}")
    check("warning" in err and "inverted" in err, f"no warning: {err!r}")
    r = json.load(open(ctx.path("r.json")))
    check(r["inverted_count"] >= 1 and len(r["inverted_elements"]) == r["inverted_count"], f"report {r}")
    pts, faces = read_obj(ctx.path("o.obj"))
    negative = [i for i, f in enumerate(faces) if signed_area(f, pts) <= 0]
    check(negative == r["inverted_elements"], f"inverted ids {r['inverted_elements']} vs output {negative}")
    for i in negative:
        check(str(i) in err, f"warning does not list element {i}: {err!r}")


@case
def inverted_fail_flag(ctx):
    write_flip_case(ctx)
    os.mkdir(ctx.path("out"))
    expect_failure(ctx, ["deform", "sq.obj", "--handles", "flip.json", "-o", "out/o.obj", "--report", "out/r.json",
                         "--svg", "out/p.svg", "--fail-on-inverted", "--no-untangle"], 2, "inverted",
                   "nothing was written",
                   outdir=ctx.path("out"))


# ---- malformed input: message, exit code, nothing written -------------------------------------
def bar_args(ctx, mesh=None, handles=None, out="out/o.obj", *extra):
    return ["deform", mesh or ctx.ex("bar.obj"), "--handles", handles or ctx.ex("bar_bend90.json"), "-o", out,
            "--report", "out/r.json", *extra]


@case
def missing_files(ctx):
    os.mkdir(ctx.path("out"))
    expect_failure(ctx, bar_args(ctx, mesh="nope.obj"), 3, "nope.obj", outdir=ctx.path("out"))
    expect_failure(ctx, bar_args(ctx, handles="nope.json"), 3, "nope.json", outdir=ctx.path("out"))


@case
def bad_mesh(ctx):
    os.mkdir(ctx.path("out"))
    ctx.write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    expect_failure(ctx, bar_args(ctx, mesh="range.obj"), 1, "range.obj:4", outdir=ctx.path("out"))
    ctx.write("garbage.obj", "v 0 0 zero\n")
    expect_failure(ctx, bar_args(ctx, mesh="garbage.obj"), 1, "garbage.obj:1", outdir=ctx.path("out"))
    ctx.write("binary.msh", b"\x00\x01\x02\xff" * 64, "wb")
    expect_failure(ctx, bar_args(ctx, mesh="binary.msh"), 1, "binary.msh", outdir=ctx.path("out"))
    ctx.write("empty.off", "")
    expect_failure(ctx, bar_args(ctx, mesh="empty.off"), 1, "empty.off", outdir=ctx.path("out"))
    ctx.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")  # zero area
    expect_failure(ctx, bar_args(ctx, mesh="flat.obj"), 1, outdir=ctx.path("out"))


@case
def bad_handles(ctx):
    os.mkdir(ctx.path("out"))
    cases = [
        ("{\n  \"handles\": [\n    {\"vertex\": 1, \"position\": [0, 0],}\n  ]\n}\n", ["h.json:3", "column"]),
        ('{"handles": [{"vertex": 1,\n "postion": [0, 0]}]}', ["h.json:2", 'unknown key "postion"', "handles[0]"]),
        ('{"handles": [{"vertex": 451, "position": [0, 0]}]}', ["h.json:1", "out of range", "451"]),
        ('{"handles": [{"vertex": -2, "position": [0, 0]}]}', ["negative"]),
        ('{"handles": [{"vertex": "3", "position": [0, 0]}]}', ["handles[0].vertex", "integer"]),
        ('{"handles": [{"vertex": 3, "position": [0, 1]}, {"vertex": 3, "position": [1, 0]}]}',
         ["vertex 3", "handles[1]", "handles[0]"]),
        ('{"handles": [{"region": {"disk": [9, 9, 0.1]}, "name": "nothing here"}]}',
         ["selects no vertex", "nothing here"]),
        ('{"handles": [{"vertex": 3, "position": [1e999, 0]}]}', ["h.json:1", "overflow"]),
        ('{"handles": []}', ["empty"]),
        ('{"handles": [{"vertex": 0, "position": [0, 0]}], "options": {"method": "nope"}}',
         ["options.method", "unknown method 'nope'"]),
    ]
    for text, parts in cases:
        ctx.write("h.json", text)
        expect_failure(ctx, bar_args(ctx, handles="h.json"), 1, *parts, outdir=ctx.path("out"))


@case
def unconstrained_component(ctx):
    """Two separate triangles, handles on only one of them."""
    os.mkdir(ctx.path("out"))
    ctx.write("two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 4 5 6\n")
    ctx.write("h.json", '{"handles": [{"vertex": 0, "position": [0, 0]}, {"vertex": 1, "position": [1, 0]}]}')
    expect_failure(ctx, bar_args(ctx, mesh="two.obj", handles="h.json"), 1, "component", outdir=ctx.path("out"))


@case
def bad_options(ctx):
    os.mkdir(ctx.path("out"))
    out = ctx.path("out")
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.obj", "--method", "foo"), 1, "unknown method 'foo'",
                   "paper", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.obj", "--omega", "-1"), 1, "omega", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.obj", "--omega", "abc"), 1, "--omega", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.obj", "--constraints", "medium"), 1, "medium", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.obj", "--tolerance", "-1e-3"), 1, "tolerance", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.obj", "--frobnicate"), 1, "--frobnicate", outdir=out)
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "-o", "out/o.obj"], 1, "--handles", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.stl"), 1, ".stl", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/o.svg"), 1, "--svg", outdir=out)
    expect_failure(ctx, bar_args(ctx, None, None, "out/r.json"), 1, outdir=out)
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"), "-o", "out/o.obj",
                         "--report", "out/./o.obj"], 1, "two different outputs", outdir=out)


@case
def unwritable_output(ctx):
    os.mkdir(ctx.path("out"))
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"), "-o", "missing/o.obj"],
                   3, "missing", "does not exist")
    ctx.write("afile", "x")
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"), "-o", "afile/o.obj"],
                   3, "afile")
    # The report's folder is checked before any work, so the mesh is not written either.
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"), "-o", "out/o.obj",
                         "--report", "missing/r.json"], 3, "missing", outdir=ctx.path("out"))
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "--handles", ctx.ex("bar_bend90.json"), "-o", "out"], 3,
                   "folder", outdir=ctx.path("out"))


@case
def failure_keeps_previous_output(ctx):
    os.mkdir(ctx.path("out"))
    ctx.write("out/o.obj", "previous\n")
    ctx.write("h.json", '{"handles": [{"vertex": 99999, "position": [0, 0]}]}')
    expect_failure(ctx, ["deform", ctx.ex("bar.obj"), "--handles", "h.json", "-o", "out/o.obj"], 1, "out of range")
    check(open(ctx.path("out/o.obj")).read() == "previous\n", "the previous output was touched")
    check(os.listdir(ctx.path("out")) == ["o.obj"], f"left behind: {os.listdir(ctx.path('out'))}")


def big_bar(ctx, nx=240, ny=60):
    lines = [f"v {4 * i / nx!r} {j / ny!r} 0" for j in range(ny + 1) for i in range(nx + 1)]
    vid = lambda i, j: i + (nx + 1) * j + 1
    lines += [f"f {vid(i, j)} {vid(i + 1, j)} {vid(i + 1, j + 1)} {vid(i, j + 1)}" for j in range(ny) for i in range(nx)]
    ctx.write("big.obj", "\n".join(lines) + "\n")


def catches(pid, sig):
    """True once process `pid` has a handler for signal `sig` (Linux: SigCgt in /proc/PID/status)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("SigCgt:"):
                    return bool(int(line.split()[1], 16) >> (int(sig) - 1) & 1)
    except OSError:
        pass
    return False


def interrupt(ctx, sig):
    big_bar(ctx)
    os.mkdir(ctx.path("out"))
    proc = subprocess.Popen([ctx.cli, "deform", "big.obj", "--handles", ctx.ex("bar_bend180.json"), "-o", "out/o.obj",
                             "--report", "out/r.json", "--iterations", "1000000", "--tolerance", "0",
                             "--energy-tolerance", "0", "--formulation", "local-global"],
                            cwd=ctx.tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # Wait until the handlers are installed (the binary may take a while to load on a busy
    # machine), then a little longer so the run is inside the solver.
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None and not catches(proc.pid, sig):
        time.sleep(0.02)
    time.sleep(0.3)
    if proc.poll() is not None:
        print("the run ended before the signal; cannot test the interruption")
        return SKIP
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    check(proc.returncode == 130, f"exit {proc.returncode} after signal {sig}; stderr {err!r}")
    check("interrupted" in err, f"stderr: {err!r}")
    check(os.listdir(ctx.path("out")) == [], f"left behind: {os.listdir(ctx.path('out'))}")
    return 0


@case
def progress_on_terminal(ctx):
    """A long run shows a carriage-return progress line when stderr is a terminal."""
    import pty
    import select
    big_bar(ctx)
    os.mkdir(ctx.path("out"))
    master, slave = pty.openpty()
    proc = subprocess.Popen([ctx.cli, "deform", "big.obj", "--handles", ctx.ex("bar_bend180.json"), "-o", "out/o.obj",
                             "--iterations", "1000000", "--tolerance", "0", "--energy-tolerance", "0"],
                            cwd=ctx.tmp, stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    buf = b""
    deadline = time.time() + 120
    while time.time() < deadline and b"\rrigidsweep: iteration " not in buf:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                buf += os.read(master, 4096)
            except OSError:
                break
        elif proc.poll() is not None:
            break
    seen = b"\rrigidsweep: iteration " in buf
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    os.close(master)
    check(seen, f"no progress line on the terminal; got {buf[-300:]!r}")
    check(proc.returncode in (0, 130), f"exit {proc.returncode}")


@case
def interrupt_sigint(ctx):
    return interrupt(ctx, signal.SIGINT)


@case
def interrupt_sigterm(ctx):
    return interrupt(ctx, signal.SIGTERM)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--examples", required=True)
    ap.add_argument("case", nargs="?")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args()
    if a.list or not a.case:
        print("\n".join(CASES))
        return 0
    tmp = tempfile.mkdtemp(prefix=f"rigidsweep_cli_{a.case}_")
    try:
        rc = CASES[a.case](Ctx(os.path.abspath(a.cli), os.path.abspath(a.examples), tmp)) or 0
    except AssertionError as e:
        print(f"FAIL {a.case}: {e}")
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{'SKIP' if rc == SKIP else 'ok'} {a.case}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
